//! Bodies, joints and coordinates: OpenSim's tree of bodies under Ground, each joined to its
//! parent by a joint between a frame on the parent and one on the child, every joint type as
//! the spatial joint OpenSim builds it from (docs/opensim.md, "Joints").

use std::collections::HashMap;

use roxmltree::Node;

use super::frames::{absolute, Frames, Offset, Placed, Turn};
use super::functions::function_child;
use super::xml::{child, elements, name, objects};
use super::Reader;
use crate::error::Result;
use crate::model::file::raw::{RawBody, RawCoordinate, RawFunction, RawJoint, RawTransformAxis};

/// A joint as read, before the tree is put in order.
struct ReadJoint<'a, 'i> {
    node: Node<'a, 'i>,
    parent: Placed,
    child: Placed,
    coordinates: Vec<RawCoordinate>,
    rotations: Vec<RawTransformAxis>,
    translations: Vec<RawTransformAxis>,
}

const X: [f64; 3] = [1.0, 0.0, 0.0];
const Y: [f64; 3] = [0.0, 1.0, 0.0];
const Z: [f64; 3] = [0.0, 0.0, 1.0];

/// An axis driven straight by coordinate `c`.
fn driven(axis: [f64; 3], c: &RawCoordinate) -> RawTransformAxis {
    RawTransformAxis { axis, coordinate: Some(c.name.clone()), function: None }
}

impl<'a, 'i> Reader<'_, 'a, 'i> {
    /// Every body of the model, Ground first as the root, parents before children.
    pub(super) fn bodies(&mut self, model: Node<'a, 'i>, ground_3x: Option<&str>) -> Result<Vec<RawBody>> {
        let joints = match ground_3x {
            None => self.joints_4x(model)?,
            Some(ground) => self.joints_3x(model, ground)?,
        };
        let body_names: Vec<&str> =
            child(model, "BodySet").into_iter().flat_map(objects).map(name).filter(|b| Some(*b) != ground_3x).collect();
        // Which joint brings each body in.
        let mut by_child: HashMap<String, ReadJoint> = HashMap::new();
        for j in joints {
            if j.child.body == "ground" {
                return Err(self.doc.err(j.node, "has Ground as its child: musclewrap's tree has Ground at its root"));
            }
            if let Some(other) = by_child.get(&j.child.body) {
                return Err(self.doc.err(
                    j.node,
                    format!(
                        "joins the body \"{}\", which the joint \"{}\" already joins",
                        j.child.body,
                        name(other.node)
                    ),
                ));
            }
            by_child.insert(j.child.body.clone(), j);
        }
        let mut out = vec![RawBody { name: "ground".into(), parent: None, joint: None, coordinates: Vec::new() }];
        let mut placed: Vec<String> = vec!["ground".into()];
        // Bodies in the order the file lists them, each as soon as its parent is in.
        let mut pending: Vec<&str> = body_names.iter().copied().filter(|b| *b != "ground").collect();
        while !pending.is_empty() {
            let before = pending.len();
            pending.retain(|b| {
                let Some(j) = by_child.get(*b) else { return true };
                if !placed.contains(&j.parent.body) {
                    return true;
                }
                out.push(RawBody {
                    name: b.to_string(),
                    parent: Some(j.parent.body.clone()),
                    joint: Some(RawJoint {
                        kind: "spatial".into(),
                        centre: None,
                        child_centre: None,
                        axis: None,
                        sequence: None,
                        axes: None,
                        extrinsic: false,
                        parent_frame: j.parent.offset.raw(),
                        child_frame: j.child.offset.raw(),
                        rotations: (!j.rotations.is_empty()).then(|| j.rotations.clone()),
                        translations: (!j.translations.is_empty()).then(|| j.translations.clone()),
                    }),
                    coordinates: j.coordinates.clone(),
                });
                placed.push(b.to_string());
                false
            });
            if pending.len() == before {
                let body = pending[0];
                let node =
                    child(model, "BodySet").into_iter().flat_map(objects).find(|n| name(*n) == body).unwrap_or(model);
                return Err(match by_child.get(body) {
                    None => self.doc.err(node, "no joint joins this body to the model"),
                    Some(j) => {
                        self.doc.err(j.node, format!("its parent \"{}\" is not joined to Ground", j.parent.body))
                    }
                });
            }
        }
        Ok(out)
    }

    /// OpenSim 4.x: the JointSet, each joint's frames found by its sockets.
    fn joints_4x(&mut self, model: Node<'a, 'i>) -> Result<Vec<ReadJoint<'a, 'i>>> {
        let frames = Frames::new(model);
        let mut out = Vec::new();
        for j in child(model, "JointSet").into_iter().flat_map(objects) {
            let owner = format!("/jointset/{}", name(j));
            let socket = |key: &str| -> Result<Placed> {
                let path = self.doc.required(j, key)?;
                frames.resolve(self.doc, j, &absolute(&owner, path))
            };
            let (parent, child_frame) = (socket("socket_parent_frame")?, socket("socket_child_frame")?);
            let coordinates: Vec<Node> = child(j, "coordinates").into_iter().flat_map(elements).collect();
            out.push(self.joint(j, parent, child_frame, &coordinates)?);
        }
        Ok(out)
    }

    /// OpenSim 3.x: a joint inside each body, its frames given by `location_in_parent`,
    /// `orientation_in_parent`, `location` and `orientation`.
    fn joints_3x(&mut self, model: Node<'a, 'i>, ground: &str) -> Result<Vec<ReadJoint<'a, 'i>>> {
        let mut out = Vec::new();
        for body in child(model, "BodySet").into_iter().flat_map(objects).filter(|b| name(*b) != ground) {
            let Some(j) = child(body, "Joint").and_then(|n| elements(n).next()) else { continue };
            if self.doc.flag(j, "reverse", false)? {
                return Err(self.doc.err(j, "a reversed joint is not supported"));
            }
            let offset = |t: &str, o: &str| -> Result<Offset> {
                Ok(Offset { origin: self.doc.vec3(j, t, [0.0; 3])?, turn: Turn::Xyz(self.doc.vec3(j, o, [0.0; 3])?) })
            };
            let parent_body = self.doc.required(j, "parent_body")?;
            let parent_body = if parent_body == ground { "ground" } else { parent_body };
            let parent = Placed {
                body: parent_body.to_string(),
                offset: offset("location_in_parent", "orientation_in_parent")?,
            };
            let child_frame = Placed { body: name(body).to_string(), offset: offset("location", "orientation")? };
            let coordinates: Vec<Node> = child(j, "CoordinateSet").into_iter().flat_map(objects).collect();
            out.push(self.joint(j, parent, child_frame, &coordinates)?);
        }
        Ok(out)
    }

    /// One joint, of any type, as a spatial joint.
    fn joint(
        &mut self,
        j: Node<'a, 'i>,
        parent: Placed,
        child_frame: Placed,
        coordinate_nodes: &[Node],
    ) -> Result<ReadJoint<'a, 'i>> {
        let mut coordinates = coordinate_nodes.iter().map(|c| self.coordinate(*c)).collect::<Result<Vec<_>>>()?;
        let kind = j.tag_name().name();
        let need = |n: usize| -> Result<()> {
            match coordinates.len() == n {
                true => Ok(()),
                false => Err(self.doc.err(j, format!("a {kind} has {n} coordinate(s), {} given", coordinates.len()))),
            }
        };
        let c = &coordinates;
        let (rotations, translations) = match kind {
            "WeldJoint" => (need(0).map(|_| vec![])?, vec![]),
            "PinJoint" => (need(1).map(|_| vec![driven(Z, &c[0])])?, vec![]),
            "SliderJoint" => (need(1).map(|_| vec![])?, vec![driven(X, &c[0])]),
            "UniversalJoint" => (need(2).map(|_| vec![driven(X, &c[0]), driven(Y, &c[1])])?, vec![]),
            "BallJoint" | "GimbalJoint" => {
                (need(3).map(|_| vec![driven(X, &c[0]), driven(Y, &c[1]), driven(Z, &c[2])])?, vec![])
            }
            "FreeJoint" => {
                need(6)?;
                (
                    vec![driven(X, &c[0]), driven(Y, &c[1]), driven(Z, &c[2])],
                    vec![driven(X, &c[3]), driven(Y, &c[4]), driven(Z, &c[5])],
                )
            }
            "PlanarJoint" => {
                need(3)?;
                (vec![driven(Z, &c[0])], vec![driven(X, &c[1]), driven(Y, &c[2])])
            }
            "CustomJoint" => self.spatial_transform(j, c)?,
            other => return Err(self.doc.err(j, format!("the joint type {other} is not supported"))),
        };
        // OpenSim's motion type where the file does not say it (4.x never does): an angle where
        // a rotation axis takes the coordinate as it is (slope 1), a length likewise on a
        // translation axis, else a number that drives the joint through functions only.
        for coord in coordinates.iter_mut().filter(|c| c.kind.is_none()) {
            let straight = |axes: &[RawTransformAxis]| {
                axes.iter().any(|a| {
                    a.coordinate.as_deref() == Some(coord.name.as_str())
                        && matches!(a.function, None | Some(RawFunction::Linear { slope: 1.0, .. }))
                })
            };
            coord.kind = Some(
                if straight(&rotations) {
                    "rotational"
                } else if straight(&translations) {
                    "translational"
                } else {
                    "coupled"
                }
                .into(),
            );
        }
        Ok(ReadJoint { node: j, parent, child: child_frame, coordinates, rotations, translations })
    }

    /// A CustomJoint's six TransformAxes, rotations first.
    fn spatial_transform(
        &mut self,
        j: Node,
        coordinates: &[RawCoordinate],
    ) -> Result<(Vec<RawTransformAxis>, Vec<RawTransformAxis>)> {
        let st =
            child(j, "SpatialTransform").ok_or_else(|| self.doc.err(j, "a CustomJoint needs its SpatialTransform"))?;
        let mut axes: [Option<RawTransformAxis>; 6] = Default::default();
        const NAMES: [&str; 6] =
            ["rotation1", "rotation2", "rotation3", "translation1", "translation2", "translation3"];
        for ta in elements(st).filter(|n| n.tag_name().name() == "TransformAxis") {
            let k = NAMES
                .iter()
                .position(|n| *n == name(ta))
                .ok_or_else(|| self.doc.err(ta, format!("\"{}\" is not one of {}", name(ta), NAMES.join(", "))))?;
            let names: Vec<&str> = self.doc.text(ta, "coordinates").unwrap_or("").split_whitespace().collect();
            if names.len() > 1 {
                return Err(self.doc.err(ta, "an axis driven by more than one coordinate is not supported"));
            }
            if let Some(n) = names.first() {
                if !coordinates.iter().any(|c| c.name == *n) {
                    return Err(self.doc.err(ta, format!("names the coordinate \"{n}\", which is not this joint's")));
                }
            }
            let axis = self.doc.fixed::<3>(ta, "axis")?.ok_or_else(|| self.doc.err(ta, "missing <axis>"))?;
            if axis == [0.0; 3] {
                return Err(self.doc.err(ta, "its axis is 0 0 0"));
            }
            let unknown = elements(ta).find(|e| !matches!(e.tag_name().name(), "coordinates" | "axis" | "function"));
            let function = match function_child(ta) {
                Some(f) => Some(self.doc.function(f)?),
                None if unknown.is_some() => {
                    let tag = unknown.map_or("", |e| e.tag_name().name());
                    return Err(self.doc.err(ta, format!("the function {tag} is not supported")));
                }
                None if names.is_empty() => Some(RawFunction::Constant { value: 0.0 }),
                None => None, // OpenSim: a coordinate and no function is the coordinate itself
            };
            axes[k] = Some(RawTransformAxis { axis, coordinate: names.first().map(|n| n.to_string()), function });
        }
        let axis = |k: usize| {
            axes[k].clone().unwrap_or(RawTransformAxis {
                axis: [X, Y, Z][k % 3],
                coordinate: None,
                function: Some(RawFunction::Constant { value: 0.0 }),
            })
        };
        Ok(((0..3).map(axis).collect(), (3..6).map(axis).collect()))
    }

    /// A Coordinate element: its value, range and flags, radians or metres as OpenSim keeps
    /// them.
    fn coordinate(&mut self, c: Node) -> Result<RawCoordinate> {
        let [min, max] = self.doc.fixed::<2>(c, "range")?.unwrap_or([-10.0, 10.0]); // OpenSim's default range
        let kind = match self.doc.text(c, "motion_type") {
            None => None,
            Some(t @ ("rotational" | "translational" | "coupled")) => Some(t.to_string()),
            Some(other) => {
                return Err(self
                    .doc
                    .err(c, format!("motion_type \"{other}\" is not rotational, translational or coupled")))
            }
        };
        if self.doc.flag(c, "prescribed", false)? {
            self.notes.push(format!(
                "coordinate {}: prescribed in the file; musclewrap takes its value from the poses",
                name(c)
            ));
        }
        Ok(RawCoordinate {
            name: name(c).to_string(),
            kind,
            default: self.doc.number(c, "default_value", 0.0)?,
            min,
            max,
            clamped: self.doc.flag(c, "clamped", false)?,
            locked: self.doc.flag(c, "locked", false)?,
        })
    }
}
