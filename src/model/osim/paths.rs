//! Paths: the GeometryPath of every force that has one (any muscle, PathActuator, Ligament,
//! PathSpring), as one muscle of one line. Its points become the origin, the via points and
//! the insertion; its PathWraps become wraps that find their own segments, or, where a wrap's
//! range holds a single segment between points that are always on the path, an obstacle
//! between those two points (the same path, and one the batch executors take).

use roxmltree::Node;

use super::frames::{absolute, Frames, Placed};
use super::functions::property;
use super::wraps::Wrap;
use super::xml::{child, elements, name, objects};
use super::Reader;
use crate::error::Result;
use crate::model::file::raw::{RawAttachment, RawMoving, RawMovingAxis, RawMuscle, RawPathElement, RawWrap};

/// OpenSim's tolerance on a ConditionalPathPoint's range (radians or metres): it is on the path
/// within this of either end.
const CONDITION_TOLERANCE: f64 = 1e-5;

/// One point of a path as read.
enum Point {
    Fixed { body: String, at: [f64; 3] },
    Conditional { body: String, at: [f64; 3], coordinate: String, range: [f64; 2] },
    Moving { body: String, moving: RawMoving },
}

impl<'a, 'i> Reader<'_, 'a, 'i> {
    /// Every path of the model's forces, in the order of its ForceSet.
    pub(super) fn paths(
        &mut self,
        model: Node<'a, 'i>,
        frames: Option<&Frames>,
        ground_3x: Option<&str>,
        wraps: &[(String, Wrap)],
    ) -> Result<Vec<RawMuscle>> {
        let mut out = Vec::new();
        for force in child(model, "ForceSet").into_iter().flat_map(objects) {
            let Some(path) = child(force, "GeometryPath") else {
                // A path of another kind (FunctionBasedPath, Scholz2015GeometryPath) is not read.
                if let Some(other) = elements(force).find(|e| e.tag_name().name().ends_with("Path")) {
                    self.notes.push(format!(
                        "{}: its path is a {}, which musclewrap does not read: left out",
                        name(force),
                        other.tag_name().name()
                    ));
                }
                continue;
            };
            let owner = format!("/forceset/{}/{}", name(force), name(path));
            let points = child(path, "PathPointSet")
                .into_iter()
                .flat_map(objects)
                .map(|p| self.point(p, &owner, frames, ground_3x))
                .collect::<Result<Vec<_>>>()?;
            if points.len() < 2 {
                return Err(self
                    .doc
                    .err(force, format!("its path has {} point(s): at least two are needed", points.len())));
            }
            for (k, p) in points.iter().enumerate() {
                if matches!(p, Point::Conditional { .. }) && (k == 0 || k == points.len() - 1) {
                    return Err(self
                        .doc
                        .err(force, "a ConditionalPathPoint as a path's first or last point is not supported"));
                }
            }
            let mut path_wraps = Vec::new();
            for pw in child(path, "PathWrapSet").into_iter().flat_map(objects) {
                let object = self.doc.required(pw, "wrap_object")?;
                let Some((_, wrap)) = wraps.iter().find(|(n, _)| n == object) else {
                    return Err(self.doc.err(pw, format!("names the wrap object \"{object}\", which no body has")));
                };
                match wrap {
                    Wrap::Obstacle(o) => {
                        let range = self.doc.fixed::<2>(pw, "range")?.map(|[a, b]| [a as i64, b as i64]);
                        path_wraps.push(RawWrap { obstacle: o.clone(), range });
                    }
                    Wrap::Dropped(why) => self.notes.push(format!("{}: {why}", name(force))),
                }
            }
            out.push(muscle(name(force), points, path_wraps));
        }
        Ok(out)
    }

    /// One path point, placed in its body.
    fn point(&mut self, p: Node, owner: &str, frames: Option<&Frames>, ground_3x: Option<&str>) -> Result<Point> {
        let kind = p.tag_name().name();
        let placed = match frames {
            Some(frames) => {
                let socket = self.doc.required(p, "socket_parent_frame")?;
                frames.resolve(self.doc, p, &absolute(&format!("{owner}/{}", name(p)), socket))?
            }
            None => {
                let body = self.doc.required(p, "body")?;
                let body = if Some(body) == ground_3x { "ground" } else { body };
                Placed { body: body.to_string(), offset: super::frames::Offset::NONE }
            }
        };
        let coordinate_of = |key4: &str, key3: &str| -> Result<String> {
            let text = self.doc.text(p, key4).or_else(|| self.doc.text(p, key3));
            let text = text.ok_or_else(|| self.doc.err(p, format!("missing <{key4}>")))?;
            Ok(text.rsplit('/').next().unwrap_or(text).to_string())
        };
        match kind {
            "PathPoint" => {
                Ok(Point::Fixed { at: placed.offset.place(self.doc.vec3(p, "location", [0.0; 3])?), body: placed.body })
            }
            "ConditionalPathPoint" => {
                let [lo, hi] = self.doc.fixed::<2>(p, "range")?.ok_or_else(|| self.doc.err(p, "missing <range>"))?;
                Ok(Point::Conditional {
                    at: placed.offset.place(self.doc.vec3(p, "location", [0.0; 3])?),
                    coordinate: coordinate_of("socket_coordinate", "coordinate")?,
                    range: [lo - CONDITION_TOLERANCE, hi + CONDITION_TOLERANCE],
                    body: placed.body,
                })
            }
            "MovingPathPoint" => {
                if placed.offset != super::frames::Offset::NONE {
                    return Err(self
                        .doc
                        .err(p, "a MovingPathPoint on an offset frame is not supported (only on a body)"));
                }
                let axis = |c: char| -> Result<RawMovingAxis> {
                    let function = property(p, &format!("{c}_location"))
                        .ok_or_else(|| self.doc.err(p, format!("missing its {c}_location function")))?;
                    Ok(RawMovingAxis {
                        coordinate: coordinate_of(&format!("socket_{c}_coordinate"), &format!("{c}_coordinate"))?,
                        function: self.doc.function(function)?,
                    })
                };
                Ok(Point::Moving {
                    moving: RawMoving { x: axis('x')?, y: axis('y')?, z: axis('z')? },
                    body: placed.body,
                })
            }
            other => Err(self.doc.err(p, format!("the path point type {other} is not supported"))),
        }
    }
}

/// A path as a muscle of one line. A path with one wrap whose range holds a single segment
/// between two points that are always on the path takes it as an obstacle between them.
fn muscle(force: &str, mut points: Vec<Point>, wraps: Vec<RawWrap>) -> RawMuscle {
    let n = points.len();
    let single = match wraps.as_slice() {
        [w] => {
            let [a, b] = w.range.unwrap_or([-1, -1]);
            let (a, b) = (if a < 1 { 1 } else { a as usize }, if b < 1 { n } else { b as usize });
            let always = |k: usize| !matches!(points.get(k.wrapping_sub(1)), Some(Point::Conditional { .. }) | None);
            (b == a + 1 && always(a) && always(b)).then_some(a) // the wrap lies after point a (1-based)
        }
        _ => None,
    };
    let insertion = attachment(points.pop().unwrap_or_else(|| unreachable!("two points at least")));
    let mut rest = points.into_iter();
    let origin = attachment(rest.next().unwrap_or_else(|| unreachable!("two points at least")));
    let mut path: Vec<RawPathElement> = rest.map(element).collect();
    let wraps = match single {
        Some(after) => {
            path.insert(
                after - 1,
                RawPathElement { obstacle: Some(wraps[0].obstacle.clone()), ..RawPathElement::default() },
            );
            Vec::new()
        }
        None => wraps,
    };
    RawMuscle {
        name: force.to_string(),
        origin,
        insertion,
        lines: None,
        t_map: None,
        path,
        flag: None,
        lift_off: None,
        wraps,
    }
}

fn attachment(p: Point) -> RawAttachment {
    match p {
        Point::Fixed { body, at } | Point::Conditional { body, at, .. } => {
            RawAttachment { body, point: Some(at), plane: None, line: None, moving: None }
        }
        Point::Moving { body, moving } => {
            RawAttachment { body, point: None, plane: None, line: None, moving: Some(moving) }
        }
    }
}

fn element(p: Point) -> RawPathElement {
    match p {
        Point::Fixed { body, at } => RawPathElement { via: Some(at), body: Some(body), ..RawPathElement::default() },
        Point::Conditional { body, at, coordinate, range } => RawPathElement {
            via: Some(at),
            body: Some(body),
            coordinate: Some(coordinate),
            min: Some(range[0]),
            max: Some(range[1]),
            ..RawPathElement::default()
        },
        Point::Moving { body, moving } => {
            RawPathElement { body: Some(body), moving: Some(moving), ..RawPathElement::default() }
        }
    }
}
