//! Where OpenSim's frames are: Ground, the bodies, and the offset frames fixed on them (a
//! joint's, a body's own), each found by its path (`/bodyset/humerus_r`,
//! `/jointset/gh/humerus_offset`, a socket's path relative to its owner) and resolved to a body
//! and a transform in that body's frame.

use std::collections::HashMap;

use nalgebra::{Matrix3, Vector3};
use roxmltree::Node;

use super::xml::{child, elements, name, objects, Doc};
use crate::error::Result;
use crate::model::file::body_xyz;
use crate::model::file::raw::RawFrame;

/// A frame fixed on a body: its origin and axes in the body's frame, kept as OpenSim gives them
/// (a translation and body-fixed X-Y-Z angles) while it is one offset, as axes once offsets
/// are composed.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Offset {
    /// The origin in the body's frame.
    pub origin: [f64; 3],
    /// How its axes are turned.
    pub turn: Turn,
}

/// The axes of an [`Offset`].
#[derive(Clone, Copy, Debug, PartialEq)]
pub enum Turn {
    /// Body-fixed X-Y-Z angles, radians.
    Xyz([f64; 3]),
    /// The axes as columns.
    Axes(Matrix3<f64>),
}

impl Offset {
    /// The body's own frame.
    pub const NONE: Offset = Offset { origin: [0.0; 3], turn: Turn::Xyz([0.0; 3]) };

    fn axes(&self) -> Matrix3<f64> {
        match self.turn {
            Turn::Xyz(a) => body_xyz(a),
            Turn::Axes(m) => m,
        }
    }

    /// `inner`, an offset from this frame, as an offset from this frame's body.
    pub fn then(&self, inner: &Offset) -> Offset {
        if *self == Offset::NONE {
            return *inner;
        }
        let r = self.axes();
        let origin = Vector3::from(self.origin) + r * Vector3::from(inner.origin);
        Offset { origin: origin.into(), turn: Turn::Axes(r * inner.axes()) }
    }

    /// A point given in this frame, in the body's frame.
    pub fn place(&self, point: [f64; 3]) -> [f64; 3] {
        if *self == Offset::NONE {
            return point;
        }
        (Vector3::from(self.origin) + self.axes() * Vector3::from(point)).into()
    }

    /// The frame as the TOML writes it: origin and rotation (radians), or origin and axes.
    pub fn raw(&self) -> Option<RawFrame> {
        if *self == Offset::NONE {
            return None;
        }
        let origin = Some(self.origin);
        Some(match self.turn {
            Turn::Xyz(a) => RawFrame { origin, x: None, z: None, rotation: (a != [0.0; 3]).then_some(a) },
            Turn::Axes(m) => RawFrame {
                origin,
                x: Some(m.column(0).into_owned().into()),
                z: Some(m.column(2).into_owned().into()),
                rotation: None,
            },
        })
    }
}

/// A frame resolved: on which body (its name; `ground` for Ground) and where on it.
#[derive(Clone, Debug, PartialEq)]
pub struct Placed {
    /// The body's name.
    pub body: String,
    /// The frame in the body's frame.
    pub offset: Offset,
}

/// Every frame of a 4.x model by its absolute path.
pub struct Frames<'a, 'i> {
    /// Bodies by path (`/ground`, `/bodyset/<name>`), to their names.
    bodies: HashMap<String, String>,
    /// Offset frames by path, to their element and their owner's path.
    offsets: HashMap<String, (Node<'a, 'i>, String)>,
}

/// `path` (absolute, or relative to the component at `owner`) made absolute, `..` and `.`
/// resolved.
pub fn absolute(owner: &str, path: &str) -> String {
    let mut parts: Vec<&str> =
        if path.starts_with('/') { Vec::new() } else { owner.split('/').filter(|p| !p.is_empty()).collect() };
    for p in path.split('/').filter(|p| !p.is_empty()) {
        match p {
            "." => {}
            ".." => {
                parts.pop();
            }
            p => parts.push(p),
        }
    }
    format!("/{}", parts.join("/"))
}

impl<'a, 'i> Frames<'a, 'i> {
    /// The frames of the 4.x model element `model`.
    pub fn new(model: Node<'a, 'i>) -> Frames<'a, 'i> {
        let mut frames = Frames { bodies: HashMap::new(), offsets: HashMap::new() };
        let ground = child(model, "Ground").map_or("ground", |g| name(g)).to_string();
        frames.bodies.insert(format!("/{ground}"), "ground".to_string());
        let mut add_offsets = |owner: &str, list: Option<Node<'a, 'i>>| {
            for f in list.into_iter().flat_map(elements).filter(|f| f.tag_name().name() == "PhysicalOffsetFrame") {
                frames.offsets.insert(format!("{owner}/{}", name(f)), (f, owner.to_string()));
            }
        };
        for body in child(model, "BodySet").into_iter().flat_map(objects) {
            let path = format!("/bodyset/{}", name(body));
            add_offsets(&path, child(body, "components"));
            frames.bodies.insert(path, name(body).to_string());
        }
        for joint in child(model, "JointSet").into_iter().flat_map(objects) {
            add_offsets(&format!("/jointset/{}", name(joint)), child(joint, "frames"));
        }
        add_offsets("/componentset", child(model, "ComponentSet").and_then(|c| child(c, "objects")));
        frames
    }

    /// The frame at `path` (already absolute), resolved through its chain of offsets; `node`
    /// names the element that asked, for errors.
    pub fn resolve(&self, doc: &Doc, node: Node, path: &str) -> Result<Placed> {
        let mut chain = Vec::new();
        let mut at = path.to_string();
        loop {
            if let Some(body) = self.bodies.get(&at) {
                let offset = chain.iter().rev().fold(Offset::NONE, |o: Offset, inner: &Offset| o.then(inner));
                return Ok(Placed { body: body.clone(), offset });
            }
            let Some((frame, owner)) = self.offsets.get(&at) else {
                return Err(doc.err(node, format!("names the frame \"{path}\", which the model does not have")));
            };
            if chain.len() > 64 {
                return Err(doc.err(*frame, "its frames' parents form a loop"));
            }
            let parent = doc.required(*frame, "socket_parent")?;
            chain.push(Offset {
                origin: doc.vec3(*frame, "translation", [0.0; 3])?,
                turn: Turn::Xyz(doc.vec3(*frame, "orientation", [0.0; 3])?),
            });
            at = absolute(&format!("{owner}/{}", name(*frame)), parent);
        }
    }
}

#[cfg(test)]
mod tests {
    use super::absolute;

    #[test]
    fn socket_paths_resolve_from_their_owner() {
        assert_eq!(absolute("/jointset/sc1", "thorax_offset"), "/jointset/sc1/thorax_offset");
        assert_eq!(absolute("/jointset/sc1/thorax_offset", "/bodyset/thorax"), "/bodyset/thorax");
        assert_eq!(absolute("/bodyset/thorax/geom", ".."), "/bodyset/thorax");
        assert_eq!(absolute("/forceset/m/path/p1", "../../../../bodyset/ulna"), "/bodyset/ulna");
    }
}
