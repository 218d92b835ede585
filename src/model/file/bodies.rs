//! The bodies of a model file: the tree, each body's joint to its parent and the coordinates
//! that drive it.

use nalgebra::{Matrix3, Unit, Vector3};

use super::raw::{RawBody, RawFunction, RawJoint, RawTransformAxis};
use super::{v3, Builder};
use crate::error::Result;
use crate::model::function::Spline;
use crate::model::{Axis, Body, Coordinate, CoordinateKind, Function, Joint, SpatialJoint, TransformAxis};

impl Builder<'_> {
    /// The bodies, parents before children, and every coordinate in the order they declare them.
    pub(super) fn bodies(&self, raw: &[RawBody]) -> Result<(Vec<Body>, Vec<Coordinate>)> {
        let mut bodies: Vec<Body> = Vec::new();
        let mut coordinates: Vec<Coordinate> = Vec::new();
        for (i, b) in raw.iter().enumerate() {
            let table = format!("body \"{}\"", b.name);
            if bodies.iter().any(|x| x.name == b.name) {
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
                (Some(p), _) => Some(bodies.iter().position(|x| x.name == *p).ok_or_else(|| {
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
                if c.clamped && (c.default < c.min || c.default > c.max) {
                    return Err(self.err(
                        &ctable,
                        "default",
                        format!("{} lies outside [{}, {}], and the coordinate is clamped", c.default, c.min, c.max),
                    ));
                }
                if coordinates.iter().any(|o| o.name == c.name) {
                    return Err(self.err(&ctable, "name", "a coordinate of this name is already defined"));
                }
                let kind = match c.kind.as_deref() {
                    None | Some("rotational") => CoordinateKind::Rotational,
                    Some("translational") => CoordinateKind::Translational,
                    Some("coupled") => CoordinateKind::Coupled,
                    Some(other) => {
                        return Err(self.err(
                            &ctable,
                            "kind",
                            format!("\"{other}\" is not one of \"rotational\", \"translational\", \"coupled\""),
                        ))
                    }
                };
                let f = self.factor(kind);
                coordinates.push(Coordinate {
                    name: c.name.clone(),
                    default: c.default * f,
                    min: c.min * f,
                    max: c.max * f,
                    body: i,
                    kind,
                    clamped: c.clamped,
                    locked: c.locked,
                });
            }
            let n_coords = coordinates.len() - first_coordinate;
            let joint = match (parent, &b.joint) {
                (None, None) => Joint::Root,
                (None, Some(_)) => return Err(self.err(&table, "joint", "the root body is fixed and takes no joint")),
                (Some(_), None) => {
                    return Err(self.err(&table, "joint", "missing: a body with a parent needs a joint"))
                }
                (Some(_), Some(j)) => self.joint(&table, j, &coordinates, first_coordinate)?,
            };
            if matches!(joint, Joint::Root) && n_coords > 0 {
                return Err(self.err(&table, "coordinates", "the root body has no joint to drive"));
            }
            bodies.push(Body { name: b.name.clone(), parent, joint });
        }
        Ok((bodies, coordinates))
    }

    fn joint(&self, table: &str, j: &RawJoint, coordinates: &[Coordinate], first: usize) -> Result<Joint> {
        let n = coordinates.len() - first;
        if j.kind == "spatial" {
            return self.spatial_joint(table, j, coordinates, first);
        }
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
            other => {
                Err(self.err(table, "joint.type", format!("\"{other}\" is not one of fixed, hinge, ball, spatial")))
            }
        }
    }

    /// An OpenSim joint ([`SpatialJoint`]): its two frames and six axes, each driven by one of
    /// the body's own coordinates (or constant). Every coordinate of the body drives some axis.
    fn spatial_joint(&self, table: &str, j: &RawJoint, coordinates: &[Coordinate], first: usize) -> Result<Joint> {
        let own = &coordinates[first..];
        let axes = |key: &str, raw: &Option<Vec<RawTransformAxis>>| -> Result<[TransformAxis; 3]> {
            let field = format!("joint.{key}");
            let raw = raw.as_deref().unwrap_or(&[]);
            if raw.len() > 3 {
                return Err(self.err(table, &field, format!("{} axes: a spatial joint has three", raw.len())));
            }
            let mut out = Vec::with_capacity(3);
            for k in 0..3 {
                // Axes not given turn by nothing, about the frame's x, y and z in turn.
                let Some(a) = raw.get(k) else {
                    let axis = [Vector3::x_axis(), Vector3::y_axis(), Vector3::z_axis()][k];
                    out.push(TransformAxis { axis, coordinate: None, function: Function::Constant(0.0) });
                    continue;
                };
                let field = format!("{field}[{k}]");
                self.finite(table, &format!("{field}.axis"), &a.axis)?;
                let axis = v3(a.axis);
                if axis.norm() == 0.0 {
                    return Err(self.err(table, &format!("{field}.axis"), "[0, 0, 0]: an axis needs a direction"));
                }
                let coordinate = match &a.coordinate {
                    None => None,
                    Some(name) => Some(
                        first
                            + own.iter().position(|c| c.name == *name).ok_or_else(|| {
                                self.err(
                                    table,
                                    &format!("{field}.coordinate"),
                                    format!("\"{name}\" is not one of this body's coordinates"),
                                )
                            })?,
                    ),
                };
                let function = match (&a.function, coordinate) {
                    (Some(f), _) => self.function(table, &format!("{field}.function"), f)?,
                    (None, Some(_)) => Function::IDENTITY,
                    (None, None) => Function::Constant(0.0),
                };
                if coordinate.is_none() && !matches!(function, Function::Constant(_)) {
                    return Err(self.err(
                        table,
                        &format!("{field}.function"),
                        "an axis with no coordinate takes a constant",
                    ));
                }
                out.push(TransformAxis { axis: Unit::new_normalize(axis), coordinate, function });
            }
            Ok(out.try_into().unwrap_or_else(|_| unreachable!("three axes")))
        };
        let rotations = axes("rotations", &j.rotations)?;
        let translations = axes("translations", &j.translations)?;
        for (k, c) in own.iter().enumerate() {
            if !rotations.iter().chain(&translations).any(|a| a.coordinate == Some(first + k)) {
                return Err(self.err(table, "coordinates", format!("\"{}\" drives none of the joint's axes", c.name)));
            }
        }
        Ok(Joint::Spatial(Box::new(SpatialJoint {
            parent_frame: self.frame(table, "joint.parent_frame", j.parent_frame.as_ref())?,
            child_frame: self.frame(table, "joint.child_frame", j.child_frame.as_ref())?,
            rotations,
            translations,
            coordinates: (first..coordinates.len()).collect(),
        })))
    }

    /// A function as the file gives it, its numbers checked.
    pub(super) fn function(&self, table: &str, field: &str, raw: &RawFunction) -> Result<Function> {
        let f = match raw {
            RawFunction::Constant { value } => {
                self.finite(table, field, &[*value])?;
                Function::Constant(*value)
            }
            RawFunction::Linear { slope, intercept } => {
                self.finite(table, field, &[*slope, *intercept])?;
                Function::Linear { slope: *slope, intercept: *intercept }
            }
            RawFunction::Polynomial { coefficients } => {
                self.finite(table, field, coefficients)?;
                Function::Polynomial(coefficients.clone())
            }
            RawFunction::Spline { x, y } => {
                self.finite(table, &format!("{field}.x"), x)?;
                self.finite(table, &format!("{field}.y"), y)?;
                Function::Spline(Spline::new(x.clone(), y.clone()).map_err(|e| self.err(table, field, e))?)
            }
            RawFunction::PiecewiseLinear { x, y } => {
                self.finite(table, &format!("{field}.x"), x)?;
                self.finite(table, &format!("{field}.y"), y)?;
                Function::PiecewiseLinear { x: x.clone(), y: y.clone() }
            }
            RawFunction::Multiplier { scale, function } => {
                self.finite(table, field, &[*scale])?;
                Function::Multiplier { scale: *scale, function: Box::new(self.function(table, field, function)?) }
            }
        };
        f.check().map_err(|e| self.err(table, field, e))?;
        Ok(f)
    }
}
