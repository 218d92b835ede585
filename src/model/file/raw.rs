//! The TOML file as written: one serde struct per table, every field as the file gives it,
//! unknown fields refused. `super` checks and builds the model from them.

use serde::Deserialize;

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawModel {
    pub model: RawHeader,
    pub body: Vec<RawBody>,
    #[serde(default)]
    pub obstacle: Vec<RawObstacle>,
    #[serde(default)]
    pub muscle: Vec<RawMuscle>,
    pub sweep: Option<RawSweep>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawHeader {
    pub name: String,
    pub units: Option<String>,
    #[serde(default)]
    pub description: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawBody {
    pub name: String,
    pub parent: Option<String>,
    pub joint: Option<RawJoint>,
    #[serde(default)]
    pub coordinates: Vec<RawCoordinate>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawJoint {
    #[serde(rename = "type")]
    pub kind: String,
    pub centre: Option<[f64; 3]>,
    pub child_centre: Option<[f64; 3]>,
    pub axis: Option<[f64; 3]>,
    pub sequence: Option<String>,
    pub axes: Option<RawFrame>,
    #[serde(default)]
    pub extrinsic: bool,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawCoordinate {
    pub name: String,
    pub default: f64,
    pub min: f64,
    pub max: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawFrame {
    pub origin: Option<[f64; 3]>,
    pub x: Option<[f64; 3]>,
    pub z: Option<[f64; 3]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawObstacle {
    pub name: String,
    pub body: Option<String>,
    #[serde(rename = "type")]
    pub kind: String,
    pub radius: Option<f64>,
    pub radii: Option<[f64; 3]>,
    pub frame: Option<RawFrame>,
    pub u: Option<RawCylinder>,
    pub v: Option<RawCylinder>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawCylinder {
    pub body: String,
    pub radius: f64,
    pub frame: Option<RawFrame>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawMuscle {
    pub name: String,
    pub origin: RawAttachment,
    pub insertion: RawAttachment,
    pub lines: Option<usize>,
    pub t_map: Option<Vec<f64>>,
    #[serde(default)]
    pub path: Vec<RawPathElement>,
    pub flag: Option<String>,
    pub lift_off: Option<RawLiftOff>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLiftOff {
    pub obstacle: String,
    pub clearance: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawAttachment {
    pub body: String,
    pub point: Option<[f64; 3]>,
    pub plane: Option<RawPlane>,
    pub line: Option<RawLine>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawPlane {
    pub centroid: [f64; 3],
    pub normal: [f64; 3],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawLine {
    pub x: Vec<f64>,
    pub y: Vec<f64>,
    pub z: Vec<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawPathElement {
    pub via: Option<[f64; 3]>,
    pub body: Option<String>,
    pub coordinate: Option<String>,
    pub min: Option<f64>,
    pub max: Option<f64>,
    pub obstacle: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawSweep {
    pub grid: Vec<RawGridAxis>,
}

/// One axis of a grid: `start`, `stop` and either `step` or `count`, degrees.
#[derive(Clone, Debug, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RawGridAxis {
    /// Coordinate name.
    pub coordinate: String,
    /// First value.
    pub start: f64,
    /// Last value (included when the steps land on it).
    pub stop: f64,
    /// Spacing.
    pub step: Option<f64>,
    /// Number of values, spaced evenly from start to stop.
    pub count: Option<usize>,
}
