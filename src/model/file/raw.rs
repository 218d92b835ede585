//! The TOML file as written: one serde struct per table, every field as the file gives it,
//! unknown fields refused. `super` checks and builds the model from them; the OpenSim reader
//! (`crate::model::osim`) writes them, and `musclewrap import` writes them out as TOML.

use serde::{Deserialize, Serialize};

fn is_false(b: &bool) -> bool {
    !*b
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawModel {
    pub model: RawHeader,
    pub body: Vec<RawBody>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub obstacle: Vec<RawObstacle>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub muscle: Vec<RawMuscle>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sweep: Option<RawSweep>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub coupler: Vec<RawCoupler>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rhythm: Option<RawRhythm>,
}

/// A shoulder rhythm (`crate::model::rhythm`): drivers, the four bones with their landmarks
/// (each in its body's frame), the line the clavicle's axial rotation keeps, the contact.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawRhythm {
    pub name: String,
    #[serde(rename = "type")]
    pub kind: String,
    pub drivers: Vec<RawCoordinate>,
    pub thorax: String,
    pub clavicle: RawClavicle,
    pub scapula: RawScapula,
    pub humerus: RawHumerus,
    pub clavicle_axial_rotation: RawKeep,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub contact: Option<RawContact>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rest: Option<RawRest>,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawClavicle {
    pub body: String,
    /// The sternoclavicular end (SC).
    pub medial: [f64; 3],
    /// The acromioclavicular end (AC).
    pub lateral: [f64; 3],
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawScapula {
    pub body: String,
    /// Trigonum spinae, angulus inferior, angulus acromialis.
    pub ts: [f64; 3],
    pub ai: [f64; 3],
    pub aa: [f64; 3],
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawHumerus {
    pub body: String,
    /// The head's centre (GH) and the medial and lateral epicondyles.
    pub head: [f64; 3],
    pub em: [f64; 3],
    pub el: [f64; 3],
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawKeep {
    /// A muscle (line) from the clavicle to the scapula whose length stays at rest.
    pub keep_length: String,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawContact {
    /// The thorax's ellipsoid (an obstacle on the thorax).
    pub ellipsoid: String,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawRest {
    /// C0 and S0, degrees, Y-Z-X in the thorax.
    pub clavicle: [f64; 3],
    pub scapula: [f64; 3],
}

/// A coordinate that follows others: one independent coordinate and its function, or lists of
/// them, the dependent the sum of the terms.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawCoupler {
    pub name: String,
    pub dependent: String,
    pub independent: OneOrMany<String>,
    pub function: OneOrMany<RawFunction>,
}

/// One value, or a list of them.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(untagged)]
pub enum OneOrMany<T> {
    One(T),
    Many(Vec<T>),
}

impl<T> OneOrMany<T> {
    pub fn as_slice(&self) -> &[T] {
        match self {
            OneOrMany::One(t) => std::slice::from_ref(t),
            OneOrMany::Many(v) => v,
        }
    }
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawHeader {
    pub name: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub units: Option<String>,
    /// The unit of the model's own angles: "deg" (the default) or "rad".
    #[serde(skip_serializing_if = "Option::is_none")]
    pub angles: Option<String>,
    #[serde(default, skip_serializing_if = "String::is_empty")]
    pub description: String,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawBody {
    pub name: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub parent: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub joint: Option<RawJoint>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub coordinates: Vec<RawCoordinate>,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawJoint {
    #[serde(rename = "type")]
    pub kind: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub centre: Option<[f64; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub child_centre: Option<[f64; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub axis: Option<[f64; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub sequence: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub axes: Option<RawFrame>,
    #[serde(default, skip_serializing_if = "is_false")]
    pub extrinsic: bool,
    /// A spatial joint's frame in the parent body and in the child body.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub parent_frame: Option<RawFrame>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub child_frame: Option<RawFrame>,
    /// A spatial joint's three rotation axes and three translation axes.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rotations: Option<Vec<RawTransformAxis>>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub translations: Option<Vec<RawTransformAxis>>,
}

/// One axis of a spatial joint: its direction in the joint's parent frame and what drives it.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawTransformAxis {
    pub axis: [f64; 3],
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coordinate: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub function: Option<RawFunction>,
}

/// A function of one coordinate (`crate::model::Function`).
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum RawFunction {
    Constant { value: f64 },
    Linear { slope: f64, intercept: f64 },
    Polynomial { coefficients: Vec<f64> },
    Spline { x: Vec<f64>, y: Vec<f64> },
    PiecewiseLinear { x: Vec<f64>, y: Vec<f64> },
    Multiplier { scale: f64, function: Box<RawFunction> },
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawCoordinate {
    pub name: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub kind: Option<String>,
    pub default: f64,
    pub min: f64,
    pub max: f64,
    #[serde(default, skip_serializing_if = "is_false")]
    pub clamped: bool,
    #[serde(default, skip_serializing_if = "is_false")]
    pub locked: bool,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawFrame {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub origin: Option<[f64; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub x: Option<[f64; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub z: Option<[f64; 3]>,
    /// Body-fixed X-Y-Z rotation angles (OpenSim's orientation), in the model's angle unit.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub rotation: Option<[f64; 3]>,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawObstacle {
    pub name: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub body: Option<String>,
    #[serde(rename = "type")]
    pub kind: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub radius: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub radii: Option<[f64; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frame: Option<RawFrame>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub u: Option<RawCylinder>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub v: Option<RawCylinder>,
    /// OpenSim's wrap objects: the side they wrap on, and a cylinder's length.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub quadrant: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub length: Option<f64>,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawCylinder {
    pub body: String,
    pub radius: f64,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub frame: Option<RawFrame>,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawMuscle {
    pub name: String,
    pub origin: RawAttachment,
    pub insertion: RawAttachment,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lines: Option<usize>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub t_map: Option<Vec<f64>>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub path: Vec<RawPathElement>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub flag: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub lift_off: Option<RawLiftOff>,
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub wraps: Vec<RawWrap>,
}

/// An OpenSim PathWrap: an obstacle and the points, 1-based, between which it may wrap (−1:
/// the last point).
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawWrap {
    pub obstacle: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub range: Option<[i64; 2]>,
}

/// A point that moves in its body: x, y and z each a function of a coordinate.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawMoving {
    pub x: RawMovingAxis,
    pub y: RawMovingAxis,
    pub z: RawMovingAxis,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawMovingAxis {
    pub coordinate: String,
    pub function: RawFunction,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawLiftOff {
    pub obstacle: String,
    pub clearance: f64,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawAttachment {
    pub body: String,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub point: Option<[f64; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub plane: Option<RawPlane>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub line: Option<RawLine>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub moving: Option<RawMoving>,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawPlane {
    pub centroid: [f64; 3],
    pub normal: [f64; 3],
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawLine {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<f64>,
}

#[derive(Clone, Debug, Default, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawPathElement {
    #[serde(skip_serializing_if = "Option::is_none")]
    pub via: Option<[f64; 3]>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub body: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub coordinate: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub min: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub max: Option<f64>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub obstacle: Option<String>,
    #[serde(skip_serializing_if = "Option::is_none")]
    pub moving: Option<RawMoving>,
}

#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawSweep {
    pub grid: Vec<RawGridAxis>,
}

/// One axis of a grid: `start`, `stop` and either `step` or `count`, degrees.
#[derive(Clone, Debug, Deserialize, Serialize)]
#[serde(deny_unknown_fields)]
pub struct RawGridAxis {
    /// Coordinate name.
    pub coordinate: String,
    /// First value.
    pub start: f64,
    /// Last value (included when the steps land on it).
    pub stop: f64,
    /// Spacing.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub step: Option<f64>,
    /// Number of values, spaced evenly from start to stop.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub count: Option<usize>,
}
