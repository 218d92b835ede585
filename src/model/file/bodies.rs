//! The bodies of a model file: the tree, each body's joint to its parent and the coordinates
//! that drive it.

use nalgebra::{Matrix3, Unit};

use super::raw::{RawBody, RawJoint};
use super::{v3, Builder};
use crate::error::Result;
use crate::model::{Axis, Body, Coordinate, Joint};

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
            bodies.push(Body { name: b.name.clone(), parent, joint });
        }
        Ok((bodies, coordinates))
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
}
