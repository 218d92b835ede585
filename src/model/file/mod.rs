//! Reading a model from its TOML file (`docs/model-format.md`). Every error names the file, the
//! table and the field.

use std::collections::HashMap;

use nalgebra::{Matrix3, Unit, Vector3};
use serde::Deserialize;

use super::{
    Attachment, Axis, Body, Coordinate, GridAxis, Joint, LiftOff, Model, Muscle, Obstacle, ObstacleShape, PathElement,
    Units,
};
use crate::error::{Error, Result};
use crate::frame::Frame;

/// The K2 right shoulder of van der Helm et al. (1992), built into the binary.
pub const K2_SHOULDER: &str = include_str!("../../../data/k2_shoulder.toml");
/// The illustrative elbow after Garner & Pandy (2000), built into the binary.
pub const GARNER_ELBOW: &str = include_str!("../../../data/garner_elbow.toml");

/// The embedded K2 shoulder model, the default of `musclewrap sweep`.
pub fn k2_shoulder() -> Result<Model> {
    from_str(K2_SHOULDER, "<embedded data/k2_shoulder.toml>")
}

/// The embedded illustrative elbow model.
pub fn garner_elbow() -> Result<Model> {
    from_str(GARNER_ELBOW, "<embedded data/garner_elbow.toml>")
}

/// Reads a model file.
pub fn load(path: &std::path::Path) -> Result<Model> {
    let text =
        std::fs::read_to_string(path).map_err(|source| Error::Io { path: path.display().to_string(), source })?;
    from_str(&text, &path.display().to_string())
}

/// Parses a model from TOML text; `file` names it in errors.
pub fn from_str(text: &str, file: &str) -> Result<Model> {
    let raw: RawModel = toml::from_str(text).map_err(|e| Error::Model {
        file: file.to_string(),
        table: "file".into(),
        field: "syntax".into(),
        message: e.to_string().trim().replace('\n', " "),
    })?;
    Builder { file }.build(raw)
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawModel {
    model: RawHeader,
    body: Vec<RawBody>,
    #[serde(default)]
    obstacle: Vec<RawObstacle>,
    #[serde(default)]
    muscle: Vec<RawMuscle>,
    sweep: Option<RawSweep>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawHeader {
    name: String,
    units: Option<String>,
    #[serde(default)]
    description: String,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawBody {
    name: String,
    parent: Option<String>,
    joint: Option<RawJoint>,
    #[serde(default)]
    coordinates: Vec<RawCoordinate>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawJoint {
    #[serde(rename = "type")]
    kind: String,
    centre: Option<[f64; 3]>,
    child_centre: Option<[f64; 3]>,
    axis: Option<[f64; 3]>,
    sequence: Option<String>,
    axes: Option<RawFrame>,
    #[serde(default)]
    extrinsic: bool,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCoordinate {
    name: String,
    default: f64,
    min: f64,
    max: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawFrame {
    origin: Option<[f64; 3]>,
    x: Option<[f64; 3]>,
    z: Option<[f64; 3]>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawObstacle {
    name: String,
    body: Option<String>,
    #[serde(rename = "type")]
    kind: String,
    radius: Option<f64>,
    radii: Option<[f64; 3]>,
    frame: Option<RawFrame>,
    u: Option<RawCylinder>,
    v: Option<RawCylinder>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawCylinder {
    body: String,
    radius: f64,
    frame: Option<RawFrame>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawMuscle {
    name: String,
    origin: RawAttachment,
    insertion: RawAttachment,
    lines: Option<usize>,
    t_map: Option<Vec<f64>>,
    #[serde(default)]
    path: Vec<RawPathElement>,
    flag: Option<String>,
    lift_off: Option<RawLiftOff>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLiftOff {
    obstacle: String,
    clearance: f64,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawAttachment {
    body: String,
    point: Option<[f64; 3]>,
    plane: Option<RawPlane>,
    line: Option<RawLine>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPlane {
    centroid: [f64; 3],
    normal: [f64; 3],
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawLine {
    x: Vec<f64>,
    y: Vec<f64>,
    z: Vec<f64>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawPathElement {
    via: Option<[f64; 3]>,
    body: Option<String>,
    coordinate: Option<String>,
    min: Option<f64>,
    max: Option<f64>,
    obstacle: Option<String>,
}

#[derive(Deserialize)]
#[serde(deny_unknown_fields)]
struct RawSweep {
    grid: Vec<RawGridAxis>,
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

struct Builder<'a> {
    file: &'a str,
}

fn v3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::from(a)
}

impl Builder<'_> {
    fn err(&self, table: &str, field: &str, message: impl Into<String>) -> Error {
        Error::Model {
            file: self.file.to_string(),
            table: table.to_string(),
            field: field.to_string(),
            message: message.into(),
        }
    }

    /// Re-labels an error from a lower layer (a frame, a radius) with the table.
    fn rewrap(&self, table: &str, e: Error) -> Error {
        match e {
            Error::InvalidInput { field, value, reason } => self.err(table, &field, format!("{value}: {reason}")),
            other => other,
        }
    }

    fn finite(&self, table: &str, field: &str, values: &[f64]) -> Result<()> {
        match values.iter().find(|v| !v.is_finite()) {
            Some(v) => Err(self.err(table, field, format!("{v} is not a finite number"))),
            None => Ok(()),
        }
    }

    fn frame(&self, table: &str, field: &str, raw: Option<&RawFrame>) -> Result<Frame> {
        let Some(raw) = raw else { return Ok(Frame::IDENTITY) };
        let origin = v3(raw.origin.unwrap_or([0.0; 3]));
        let z = v3(raw.z.unwrap_or([0.0, 0.0, 1.0]));
        let frame = match raw.x {
            Some(x) => Frame::from_x_z(field, origin, v3(x), z),
            None => Frame::from_z(field, origin, z),
        };
        frame.map_err(|e| self.rewrap(table, e))
    }

    fn build(&self, raw: RawModel) -> Result<Model> {
        let units = match raw.model.units.as_deref() {
            None => return Err(self.err("model", "units", "missing: say the length unit, \"m\", \"cm\" or \"mm\"")),
            Some("m") => Units::Metre,
            Some("cm") => Units::Centimetre,
            Some("mm") => Units::Millimetre,
            Some(other) => {
                return Err(self.err("model", "units", format!("\"{other}\" is not one of \"m\", \"cm\", \"mm\"")))
            }
        };
        let mut bodies: Vec<Body> = Vec::new();
        let mut coordinates: Vec<Coordinate> = Vec::new();
        let mut body_index: HashMap<String, usize> = HashMap::new();
        for (i, b) in raw.body.iter().enumerate() {
            let table = format!("body \"{}\"", b.name);
            if body_index.contains_key(&b.name) {
                return Err(self.err(&table, "name", "a body of this name is already defined"));
            }
            let parent = match (&b.parent, i) {
                (None, 0) => None,
                (None, _) => {
                    return Err(self.err(&table, "parent", "missing: only the first body, the root, has no parent"))
                }
                (Some(p), 0) => {
                    return Err(self.err(
                        &table,
                        "parent",
                        format!("\"{p}\": the first body is the fixed root and has no parent"),
                    ))
                }
                (Some(p), _) => Some(*body_index.get(p).ok_or_else(|| {
                    self.err(&table, "parent", format!("unknown body \"{p}\" (parents come before children)"))
                })?),
            };
            let first_coordinate = coordinates.len();
            for c in &b.coordinates {
                let ctable = format!("{table} coordinate \"{}\"", c.name);
                self.finite(&ctable, "default/min/max", &[c.default, c.min, c.max])?;
                if c.min > c.max {
                    return Err(self.err(&ctable, "min", format!("min {} is greater than max {}", c.min, c.max)));
                }
                if c.default < c.min || c.default > c.max {
                    return Err(self.err(
                        &ctable,
                        "default",
                        format!("{} lies outside [{}, {}]", c.default, c.min, c.max),
                    ));
                }
                if coordinates.iter().any(|o| o.name == c.name) {
                    return Err(self.err(&ctable, "name", "a coordinate of this name is already defined"));
                }
                coordinates.push(Coordinate {
                    name: c.name.clone(),
                    default: c.default.to_radians(),
                    min: c.min.to_radians(),
                    max: c.max.to_radians(),
                    body: i,
                });
            }
            let n_coords = coordinates.len() - first_coordinate;
            let joint = match (parent, &b.joint) {
                (None, None) => Joint::Root,
                (None, Some(_)) => return Err(self.err(&table, "joint", "the root body is fixed and takes no joint")),
                (Some(_), None) => {
                    return Err(self.err(&table, "joint", "missing: a body with a parent needs a joint"))
                }
                (Some(_), Some(j)) => self.joint(&table, j, first_coordinate, n_coords)?,
            };
            if matches!(joint, Joint::Root) && n_coords > 0 {
                return Err(self.err(&table, "coordinates", "the root body has no joint to drive"));
            }
            body_index.insert(b.name.clone(), i);
            bodies.push(Body { name: b.name.clone(), parent, joint });
        }
        let body = |table: &str, field: &str, name: &str| -> Result<usize> {
            body_index.get(name).copied().ok_or_else(|| self.err(table, field, format!("unknown body \"{name}\"")))
        };

        let mut obstacles = Vec::new();
        for o in &raw.obstacle {
            let table = format!("obstacle \"{}\"", o.name);
            if obstacles.iter().any(|x: &Obstacle| x.name == o.name) {
                return Err(self.err(&table, "name", "an obstacle of this name is already defined"));
            }
            let radius = |signed: bool| -> Result<f64> {
                let r = o.radius.ok_or_else(|| self.err(&table, "radius", "missing"))?;
                if !r.is_finite() || r == 0.0 || (!signed && r < 0.0) {
                    let need = if signed { "a finite, non-zero signed radius" } else { "a finite radius > 0" };
                    return Err(self.err(&table, "radius", format!("{r}: needs {need}")));
                }
                Ok(r)
            };
            let frame = || self.frame(&table, "frame", o.frame.as_ref());
            let own_body =
                || body(&table, "body", o.body.as_deref().ok_or_else(|| self.err(&table, "body", "missing"))?);
            let (b, shape) = match o.kind.as_str() {
                "sphere" => (own_body()?, ObstacleShape::Sphere { radius: radius(false)?, frame: frame()? }),
                "cylinder" => (own_body()?, ObstacleShape::Cylinder { radius: radius(true)?, frame: frame()? }),
                "capped_cylinder" => {
                    (own_body()?, ObstacleShape::CappedCylinder { radius: radius(true)?, frame: frame()? })
                }
                "ellipsoid" => {
                    let radii = o.radii.ok_or_else(|| self.err(&table, "radii", "missing"))?;
                    if radii.iter().any(|r| !r.is_finite() || *r <= 0.0) {
                        return Err(self.err(&table, "radii", format!("{radii:?}: semi-axes must be finite and > 0")));
                    }
                    (own_body()?, ObstacleShape::Ellipsoid { radii: v3(radii), frame: frame()? })
                }
                "double_cylinder" => {
                    let cyl = |key: &str, c: Option<&RawCylinder>| -> Result<(usize, f64, Frame)> {
                        let c = c.ok_or_else(|| self.err(&table, key, "missing: a double cylinder needs u and v"))?;
                        if !c.radius.is_finite() || c.radius == 0.0 {
                            return Err(self.err(
                                &table,
                                &format!("{key}.radius"),
                                format!("{}: needs a finite, non-zero signed radius", c.radius),
                            ));
                        }
                        Ok((
                            body(&table, &format!("{key}.body"), &c.body)?,
                            c.radius,
                            self.frame(&table, &format!("{key}.frame"), c.frame.as_ref())?,
                        ))
                    };
                    let (u_body, u_radius, u_frame) = cyl("u", o.u.as_ref())?;
                    let (v_body, v_radius, v_frame) = cyl("v", o.v.as_ref())?;
                    (u_body, ObstacleShape::DoubleCylinder { u_body, u_radius, u_frame, v_body, v_radius, v_frame })
                }
                other => {
                    return Err(self.err(
                        &table,
                        "type",
                        format!(
                            "\"{other}\" is not one of sphere, cylinder, double_cylinder, capped_cylinder, ellipsoid"
                        ),
                    ))
                }
            };
            obstacles.push(Obstacle { name: o.name.clone(), body: b, shape });
        }

        let coordinate = |table: &str, field: &str, name: &str| -> Result<usize> {
            coordinates
                .iter()
                .position(|c| c.name == name)
                .ok_or_else(|| self.err(table, field, format!("unknown coordinate \"{name}\"")))
        };
        let mut muscles: Vec<Muscle> = Vec::new();
        for m in &raw.muscle {
            let table = format!("muscle \"{}\"", m.name);
            if muscles.iter().any(|x| x.name == m.name) {
                return Err(self.err(&table, "name", "a muscle of this name is already defined"));
            }
            let origin = self.attachment(&table, "origin", &m.origin, &body)?;
            let insertion = self.attachment(&table, "insertion", &m.insertion, &body)?;
            let lines = m.lines.unwrap_or(1);
            if lines == 0 {
                return Err(self.err(&table, "lines", "0: a muscle needs at least one line"));
            }
            let t_map = m.t_map.clone().unwrap_or_else(|| vec![0.0, 1.0]);
            if t_map.is_empty() {
                return Err(self.err(&table, "t_map", "an empty polynomial: give at least one coefficient"));
            }
            self.finite(&table, "t_map", &t_map)?;
            let mut path = Vec::new();
            let mut last_was_obstacle = false;
            for (k, e) in m.path.iter().enumerate() {
                let field = format!("path[{k}]");
                match (e.via, &e.obstacle) {
                    (Some(via), None) => {
                        self.finite(&table, &format!("{field}.via"), &via)?;
                        let b = body(
                            &table,
                            &format!("{field}.body"),
                            e.body.as_deref().ok_or_else(|| {
                                self.err(&table, &format!("{field}.body"), "missing: a via point needs its body")
                            })?,
                        )?;
                        let condition = match (&e.coordinate, e.min, e.max) {
                            (None, None, None) => None,
                            (Some(c), Some(min), Some(max)) => {
                                if min > max {
                                    return Err(self.err(
                                        &table,
                                        &format!("{field}.min"),
                                        format!("min {min} is greater than max {max}"),
                                    ));
                                }
                                Some((
                                    coordinate(&table, &format!("{field}.coordinate"), c)?,
                                    min.to_radians(),
                                    max.to_radians(),
                                ))
                            }
                            _ => {
                                return Err(self.err(
                                    &table,
                                    &field,
                                    "a conditional via point needs coordinate, min and max",
                                ))
                            }
                        };
                        path.push(PathElement::Via { body: b, point: v3(via), condition });
                        last_was_obstacle = false;
                    }
                    (None, Some(name)) => {
                        if last_was_obstacle {
                            return Err(self.err(
                                &table,
                                &field,
                                "two obstacles in a row need a via point between them",
                            ));
                        }
                        let o = obstacles.iter().position(|x| &x.name == name).ok_or_else(|| {
                            self.err(&table, &format!("{field}.obstacle"), format!("unknown obstacle \"{name}\""))
                        })?;
                        path.push(PathElement::Obstacle(o));
                        last_was_obstacle = true;
                    }
                    _ => {
                        return Err(self.err(
                            &table,
                            &field,
                            "each path element is either { via, body } or { obstacle }",
                        ))
                    }
                }
            }
            let lift_off = match &m.lift_off {
                None => None,
                Some(l) => {
                    let o = obstacles.iter().position(|x| x.name == l.obstacle).ok_or_else(|| {
                        self.err(&table, "lift_off.obstacle", format!("unknown obstacle \"{}\"", l.obstacle))
                    })?;
                    if !matches!(obstacles[o].shape, ObstacleShape::Ellipsoid { .. }) {
                        return Err(self.err(
                            &table,
                            "lift_off.obstacle",
                            format!(
                                "\"{}\" is a {}: only an ellipsoid's surface is lifted off",
                                l.obstacle,
                                obstacles[o].kind()
                            ),
                        ));
                    }
                    if !(l.clearance.is_finite() && l.clearance >= 0.0) {
                        return Err(self.err(
                            &table,
                            "lift_off.clearance",
                            format!("{}: must be a finite number >= 0", l.clearance),
                        ));
                    }
                    if origin.body() != obstacles[o].body && insertion.body() != obstacles[o].body {
                        return Err(self.err(
                            &table,
                            "lift_off.obstacle",
                            format!(
                                "\"{}\" is on neither the origin's nor the insertion's body: there is nothing to lift",
                                l.obstacle
                            ),
                        ));
                    }
                    Some(LiftOff { obstacle: o, clearance: l.clearance })
                }
            };
            muscles.push(Muscle {
                name: m.name.clone(),
                origin,
                insertion,
                lines,
                t_map,
                path,
                flag: m.flag.clone(),
                lift_off,
            });
        }

        let mut model = Model {
            name: raw.model.name,
            units,
            description: raw.model.description,
            bodies,
            coordinates,
            obstacles,
            muscles,
            sweep: Vec::new(),
        };
        if let Some(sweep) = raw.sweep {
            model.sweep = sweep
                .grid
                .iter()
                .map(|g| grid_axis(&model, g).map_err(|e| self.err("sweep", "grid", e)))
                .collect::<Result<_>>()?;
            check_grid(&model, &model.sweep).map_err(|e| self.err("sweep", "grid", e))?;
        }
        Ok(model)
    }

    fn joint(&self, table: &str, j: &RawJoint, first: usize, n: usize) -> Result<Joint> {
        let centre = v3(j.centre.unwrap_or([0.0; 3]));
        self.finite(table, "joint.centre", centre.as_slice())?;
        let child_centre = j.child_centre.map(v3).unwrap_or(centre);
        self.finite(table, "joint.child_centre", child_centre.as_slice())?;
        let need = |want: usize| -> Result<()> {
            if n != want {
                return Err(self.err(
                    table,
                    "coordinates",
                    format!("a {} joint has {want} coordinate(s), {n} given", j.kind),
                ));
            }
            Ok(())
        };
        match j.kind.as_str() {
            "fixed" => {
                need(0)?;
                Ok(Joint::Fixed { centre, child_centre })
            }
            "hinge" => {
                need(1)?;
                let axis =
                    v3(j.axis.ok_or_else(|| self.err(table, "joint.axis", "missing: a hinge needs its axis"))?);
                self.finite(table, "joint.axis", axis.as_slice())?;
                if (axis.norm() - 1.0).abs() > crate::frame::ORTHONORMAL_TOLERANCE {
                    return Err(self.err(
                        table,
                        "joint.axis",
                        format!("{:?} (length {}): must be a unit vector", axis.as_slice(), axis.norm()),
                    ));
                }
                Ok(Joint::Hinge { centre, child_centre, axis: Unit::new_normalize(axis), coordinate: first })
            }
            "ball" => {
                need(3)?;
                let seq = j.sequence.as_deref().ok_or_else(|| {
                    self.err(table, "joint.sequence", "missing: a ball joint needs an Euler sequence such as \"YXY\"")
                })?;
                let axes: Vec<Axis> = seq
                    .chars()
                    .map(|c| match c.to_ascii_uppercase() {
                        'X' => Ok(Axis::X),
                        'Y' => Ok(Axis::Y),
                        'Z' => Ok(Axis::Z),
                        _ => Err(self.err(table, "joint.sequence", format!("\"{seq}\": letters must be X, Y or Z"))),
                    })
                    .collect::<Result<_>>()?;
                if axes.len() != 3 || axes[0] == axes[1] || axes[1] == axes[2] {
                    return Err(self.err(
                        table,
                        "joint.sequence",
                        format!("\"{seq}\": three axes, no two in a row the same"),
                    ));
                }
                let frame = self.frame(table, "joint.axes", j.axes.as_ref())?;
                let axes_matrix: Matrix3<f64> = frame.axes;
                Ok(Joint::Ball {
                    centre,
                    child_centre,
                    axes: axes_matrix,
                    sequence: [axes[0], axes[1], axes[2]],
                    extrinsic: j.extrinsic,
                    coordinates: [first, first + 1, first + 2],
                })
            }
            other => Err(self.err(table, "joint.type", format!("\"{other}\" is not one of fixed, hinge, ball"))),
        }
    }

    fn attachment(
        &self,
        table: &str,
        field: &str,
        a: &RawAttachment,
        body: &impl Fn(&str, &str, &str) -> Result<usize>,
    ) -> Result<Attachment> {
        let b = body(table, &format!("{field}.body"), &a.body)?;
        match (a.point, &a.plane, &a.line) {
            (Some(p), None, None) => {
                self.finite(table, &format!("{field}.point"), &p)?;
                Ok(Attachment::Point { body: b, point: v3(p) })
            }
            (None, Some(pl), None) => {
                self.finite(table, &format!("{field}.plane"), &[pl.centroid, pl.normal].concat())?;
                Ok(Attachment::Plane { body: b, centroid: v3(pl.centroid), normal: v3(pl.normal) })
            }
            (None, None, Some(l)) => {
                for (axis, c) in [("x", &l.x), ("y", &l.y), ("z", &l.z)] {
                    if c.is_empty() {
                        return Err(self.err(
                            table,
                            &format!("{field}.line.{axis}"),
                            "an attachment polynomial with no coefficients",
                        ));
                    }
                    self.finite(table, &format!("{field}.line.{axis}"), c)?;
                }
                Ok(Attachment::Line { body: b, coefficients: [l.x.clone(), l.y.clone(), l.z.clone()] })
            }
            _ => Err(self.err(table, field, "give exactly one of point, plane or line")),
        }
    }
}

/// The most values one grid axis takes.
pub const MAX_GRID_VALUES: usize = 1 << 30;

/// Checks a grid as a whole: no coordinate twice, and a product of axis lengths that fits.
pub fn check_grid(model: &Model, axes: &[GridAxis]) -> std::result::Result<(), String> {
    let mut total: usize = 1;
    for (k, a) in axes.iter().enumerate() {
        if axes[..k].iter().any(|b| b.coordinate == a.coordinate) {
            return Err(format!("coordinate \"{}\" appears in two grid axes", model.coordinates[a.coordinate].name));
        }
        total = total.checked_mul(a.len()).filter(|&t| t <= 1 << 40).ok_or("the grid has more than 2^40 poses")?;
    }
    Ok(())
}

/// The values of a grid axis over a model coordinate (degrees in, radians out); the message
/// says what is wrong.
pub fn grid_axis(model: &Model, g: &RawGridAxis) -> std::result::Result<GridAxis, String> {
    let coordinate = model.coordinate(&g.coordinate).ok_or_else(|| {
        format!(
            "unknown coordinate \"{}\" (the model has: {})",
            g.coordinate,
            model.coordinates.iter().map(|c| c.name.as_str()).collect::<Vec<_>>().join(", ")
        )
    })?;
    if !g.start.is_finite() || !g.stop.is_finite() {
        return Err(format!("{}: start {} and stop {} must be finite", g.coordinate, g.start, g.stop));
    }
    match (g.step, g.count) {
        (Some(step), None) => {
            if !(step.is_finite() && step > 0.0) {
                return Err(format!("{}: step {step} must be > 0", g.coordinate));
            }
            let span = g.stop - g.start;
            let steps = (span.abs() / step * (1.0 + 1e-12)).floor();
            if steps >= MAX_GRID_VALUES as f64 {
                return Err(format!(
                    "{}: {steps} steps of {step} from {} to {}: at most {MAX_GRID_VALUES} values an axis",
                    g.coordinate, g.start, g.stop
                ));
            }
            let dir = if span < 0.0 { -1.0 } else { 1.0 };
            Ok(GridAxis::stepped(coordinate, g.start, dir * step, steps as usize + 1))
        }
        (None, Some(count)) => {
            if count == 0 || count > MAX_GRID_VALUES {
                return Err(format!("{}: count {count} must lie in 1..={MAX_GRID_VALUES}", g.coordinate));
            }
            Ok(GridAxis::spanning(coordinate, g.start, g.stop, count))
        }
        _ => Err(format!("{}: give exactly one of step or count", g.coordinate)),
    }
}
