//! Reading a model from its TOML file (`docs/model-format.md`). Every error names the file, the
//! table and the field. `raw` holds the file as written; the tables are checked and built in
//! turn: bodies and their joints (`bodies`), obstacles (`obstacles`), muscles and their
//! paths (`muscles`), and the default sweep (`grid`).

mod bodies;
mod grid;
mod muscles;
mod obstacles;
pub(crate) mod raw;
mod rhythm;

use nalgebra::{Matrix3, Rotation3, Unit, Vector3};

use super::{Body, Coordinate, CoordinateKind, Coupler, Model, Obstacle, Units};
use crate::error::{Error, Result};
use crate::frame::Frame;
pub use grid::{check_grid, grid_axis, MAX_GRID_VALUES};
use raw::{RawCoupler, RawFrame, RawHeader};
pub use raw::{RawGridAxis, RawModel};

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

/// Builds a model from its tables as the file has them (the OpenSim reader's output); `file`
/// names it in errors.
pub(crate) fn build(raw: RawModel, file: &str) -> Result<Model> {
    Builder { file, angle: DEGREE }.build(raw)
}

/// A model's tables as TOML text, the model file `load` reads back into the same model
/// (every number written so that it reads back to the same bits).
pub fn to_toml(raw: &RawModel, header: &str) -> Result<String> {
    let body = toml::to_string(raw).map_err(|e| Error::Model {
        file: "<TOML writer>".into(),
        table: "file".into(),
        field: "syntax".into(),
        message: e.to_string(),
    })?;
    let comments: String = header.lines().map(|l| format!("# {l}\n")).collect();
    Ok(format!("{comments}\n{body}"))
}

/// Parses a model from TOML text; `file` names it in errors.
pub fn from_str(text: &str, file: &str) -> Result<Model> {
    let raw: RawModel = toml::from_str(text).map_err(|e| Error::Model {
        file: file.to_string(),
        table: "file".into(),
        field: "syntax".into(),
        // The parser's caret drawing keeps its lines (a newline and an indent each).
        message: e.to_string().trim().replace('\n', "\n    "),
    })?;
    Builder { file, angle: DEGREE }.build(raw)
}

/// Degrees to radians, as `f64::to_radians` multiplies.
const DEGREE: f64 = std::f64::consts::PI / 180.0;

/// The largest magnitude a number of a model may have, in its unit (or degrees): the
/// evaluation squares lengths and takes products of four of them, and a model whose numbers
/// cannot be evaluated in f64 is refused when it loads rather than answered with NaN.
pub const MAX_MAGNITUDE: f64 = 1e50;

/// The most lines one muscle takes.
pub const MAX_LINES: usize = 100_000;

fn too_large(v: f64) -> String {
    format!("{v:e} is beyond {MAX_MAGNITUDE:e}: a model's numbers must be below that in its unit")
}

struct Builder<'a> {
    file: &'a str,
    /// The factor from the file's angles to radians (`[model] angles`).
    angle: f64,
}

fn v3(a: [f64; 3]) -> Vector3<f64> {
    Vector3::from(a)
}

/// The axes of a frame turned by body-fixed X-Y-Z angles (radians): Rx(a) · Ry(b) · Rz(c), as
/// OpenSim orients its offset frames and wrap objects.
pub fn body_xyz(angles: [f64; 3]) -> Matrix3<f64> {
    let r = |axis: Vector3<f64>, a: f64| Rotation3::from_axis_angle(&Unit::new_unchecked(axis), a).into_inner();
    r(Vector3::x(), angles[0]) * r(Vector3::y(), angles[1]) * r(Vector3::z(), angles[2])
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

    /// Every value finite and within [`MAX_MAGNITUDE`].
    fn finite(&self, table: &str, field: &str, values: &[f64]) -> Result<()> {
        match values.iter().find(|v| !v.is_finite()) {
            Some(v) => Err(self.err(table, field, format!("{v} is not a finite number"))),
            None => match values.iter().find(|v| v.abs() > MAX_MAGNITUDE) {
                Some(v) => Err(self.err(table, field, too_large(*v))),
                None => Ok(()),
            },
        }
    }

    /// The factor from a file's value of a coordinate of `kind` to the model's (radians for an
    /// angle).
    fn factor(&self, kind: CoordinateKind) -> f64 {
        match kind {
            CoordinateKind::Rotational => self.angle,
            CoordinateKind::Translational | CoordinateKind::Coupled => 1.0,
        }
    }

    fn frame(&self, table: &str, field: &str, raw: Option<&RawFrame>) -> Result<Frame> {
        let Some(raw) = raw else { return Ok(Frame::IDENTITY) };
        if let Some(o) = raw.origin.filter(|o| o.iter().all(|v| v.is_finite())) {
            self.finite(table, &format!("{field}.origin"), &o)?;
        }
        let origin = v3(raw.origin.unwrap_or([0.0; 3]));
        if let Some(angles) = raw.rotation {
            if raw.x.is_some() || raw.z.is_some() {
                return Err(self.err(table, field, "give its axes as x and z or as a rotation, not both"));
            }
            self.finite(table, &format!("{field}.rotation"), &angles)?;
            return Ok(Frame { origin, axes: body_xyz(angles.map(|a| a * self.angle)) });
        }
        let z = v3(raw.z.unwrap_or([0.0, 0.0, 1.0]));
        let frame = match raw.x {
            Some(x) => Frame::from_x_z(field, origin, v3(x), z),
            None => Frame::from_z(field, origin, z),
        };
        frame.map_err(|e| self.rewrap(table, e))
    }

    fn build(mut self, raw: RawModel) -> Result<Model> {
        let units = self.units(&raw.model)?;
        self.angle = match raw.model.angles.as_deref() {
            None | Some("deg") => DEGREE,
            Some("rad") => 1.0,
            Some(other) => {
                return Err(self.err("model", "angles", format!("\"{other}\" is not one of \"deg\", \"rad\"")))
            }
        };
        let (bodies, coordinates) = self.bodies(&raw.body)?;
        let obstacles = self.obstacles(&raw.obstacle, &bodies)?;
        let muscles = self.muscles(&raw.muscle, &bodies, &coordinates, &obstacles)?;
        let mut model = Model {
            name: raw.model.name,
            units,
            description: raw.model.description,
            bodies,
            coordinates,
            obstacles,
            muscles,
            sweep: Vec::new(),
            couplers: Vec::new(),
            rhythm: None,
        };
        model.couplers = self.couplers(&raw.coupler, &model.coordinates)?;
        if let Some(r) = &raw.rhythm {
            model.rhythm = Some(self.rhythm(r, &mut model)?);
        }
        if let Some(sweep) = raw.sweep {
            model.sweep = self.sweep(&model, &sweep.grid)?;
        }
        self.line_points(&model)?;
        Ok(model)
    }

    /// The couplers: each a dependent coordinate as the sum of functions of others, as many
    /// functions as independent coordinates, no coordinate dependent twice, none both dependent
    /// and followed.
    fn couplers(&self, raw: &[RawCoupler], coordinates: &[Coordinate]) -> Result<Vec<Coupler>> {
        let mut out: Vec<Coupler> = Vec::new();
        for k in raw {
            let table = format!("coupler \"{}\"", k.name);
            let dependent = self.coordinate(coordinates, &table, "dependent", &k.dependent)?;
            let (names, functions) = (k.independent.as_slice(), k.function.as_slice());
            if names.is_empty() || names.len() != functions.len() {
                let (n, m) = (names.len(), functions.len());
                return Err(self.err(
                    &table,
                    "function",
                    format!("{m} function(s) for {n} independent coordinate(s): one each"),
                ));
            }
            let mut terms = Vec::with_capacity(names.len());
            for (j, (name, f)) in names.iter().zip(functions).enumerate() {
                let field = if names.len() == 1 { "independent".to_string() } else { format!("independent[{j}]") };
                let independent = self.coordinate(coordinates, &table, &field, name)?;
                if independent == dependent {
                    return Err(self.err(&table, &field, "a coordinate cannot follow itself"));
                }
                if terms.iter().any(|(i, _)| *i == independent) {
                    return Err(self.err(&table, &field, format!("\"{name}\" is named twice")));
                }
                terms.push((independent, self.function(&table, "function", f)?));
            }
            if out.iter().any(|o| o.dependent == dependent) {
                return Err(self.err(&table, "dependent", format!("\"{}\" already follows a coupler", k.dependent)));
            }
            out.push(Coupler { name: k.name.clone(), dependent, terms });
        }
        for k in &out {
            if let Some((i, _)) = k.terms.iter().find(|(i, _)| out.iter().any(|o| o.dependent == *i)) {
                return Err(self.err(
                    &format!("coupler \"{}\"", k.name),
                    "independent",
                    format!(
                        "\"{}\" follows a coupler itself: chains of couplers are not supported",
                        coordinates[*i].name
                    ),
                ));
            }
        }
        Ok(out)
    }

    /// Every point of every line within [`MAX_MAGNITUDE`]: attachment polynomials, their t
    /// maps and lift-offs can take a line's points far from the numbers that gave them.
    fn line_points(&self, model: &Model) -> Result<()> {
        for line in model.lines() {
            for (k, e) in line.elements.iter().enumerate() {
                let super::LineElement::Point(p) = e else { continue };
                if let Some(v) = p.point.iter().find(|v| !v.is_finite() || v.abs() > MAX_MAGNITUDE) {
                    let table = format!("muscle \"{}\"", model.muscles[line.muscle].name);
                    let field = format!("line {} point {k} ({:?})", line.index_in_muscle, p.point.as_slice());
                    return Err(self.err(&table, &field, too_large(*v)));
                }
            }
        }
        Ok(())
    }

    fn units(&self, header: &RawHeader) -> Result<Units> {
        match header.units.as_deref() {
            None => Err(self.err("model", "units", "missing: say the length unit, \"m\", \"cm\" or \"mm\"")),
            Some("m") => Ok(Units::Metre),
            Some("cm") => Ok(Units::Centimetre),
            Some("mm") => Ok(Units::Millimetre),
            Some(other) => Err(self.err("model", "units", format!("\"{other}\" is not one of \"m\", \"cm\", \"mm\""))),
        }
    }

    /// The index of the body `name` among `bodies`.
    fn body(&self, bodies: &[Body], table: &str, field: &str, name: &str) -> Result<usize> {
        bodies
            .iter()
            .position(|b| b.name == name)
            .ok_or_else(|| self.err(table, field, format!("unknown body \"{name}\"")))
    }

    /// The index of the coordinate `name` among `coordinates`.
    fn coordinate(&self, coordinates: &[Coordinate], table: &str, field: &str, name: &str) -> Result<usize> {
        coordinates
            .iter()
            .position(|c| c.name == name)
            .ok_or_else(|| self.err(table, field, format!("unknown coordinate \"{name}\"")))
    }

    /// The index of the obstacle `name` among `obstacles`.
    fn obstacle(&self, obstacles: &[Obstacle], table: &str, field: &str, name: &str) -> Result<usize> {
        obstacles
            .iter()
            .position(|o| o.name == name)
            .ok_or_else(|| self.err(table, field, format!("unknown obstacle \"{name}\"")))
    }
}
