//! Musculoskeletal models: bodies in a tree joined by joints, obstacles fixed on bodies, and
//! muscles spread over lines that run from an origin to an insertion through via points and over
//! obstacle sets. The file format is in `docs/model-format.md`; [`file`](mod@file) reads it.
//!
//! All angles inside a [`Model`] are radians; lengths are in the model's [`Units`].

mod coordinate;
pub mod file;
pub mod function;
mod joint;
pub mod line;
mod muscle;
mod obstacle;
pub mod osim;
pub mod rhythm;
pub mod source;

pub use coordinate::{Coordinate, CoordinateKind, Coupler, GridAxis};
pub use function::Function;
pub use joint::{Axis, Joint, SpatialJoint, TransformAxis};
pub use muscle::{Attachment, LiftOff, MovingAxis, MovingPoint, Muscle, PathElement, PathWrap};
pub use obstacle::{Obstacle, ObstacleShape};
pub use rhythm::Rhythm;

pub use crate::numeric::polynomial;
pub use line::{Line, LineElement, LinePoint};

/// The largest coordinate value a pose may give, in degrees: beyond it no angle means anything,
/// and its value in the outputs would not survive the conversions.
pub const MAX_POSE_DEGREES: f64 = 1e6;

/// The length unit of a model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Units {
    /// Metres.
    Metre,
    /// Centimetres.
    Centimetre,
    /// Millimetres.
    Millimetre,
}

impl Units {
    /// The unit as written in files: `m`, `cm`, `mm`.
    pub fn as_str(self) -> &'static str {
        match self {
            Units::Metre => "m",
            Units::Centimetre => "cm",
            Units::Millimetre => "mm",
        }
    }

    /// How many of the unit make a metre.
    pub fn per_metre(self) -> f64 {
        match self {
            Units::Metre => 1.0,
            Units::Centimetre => 100.0,
            Units::Millimetre => 1000.0,
        }
    }
}

/// A whole model.
#[derive(Clone, Debug)]
pub struct Model {
    /// The model's name.
    pub name: String,
    /// The length unit of every number in it.
    pub units: Units,
    /// Free text from the file.
    pub description: String,
    /// Bodies, parents before children; body 0 is the fixed root.
    pub bodies: Vec<Body>,
    /// Every joint coordinate of the model, in the order the bodies declare them.
    pub coordinates: Vec<Coordinate>,
    /// Obstacles fixed on bodies.
    pub obstacles: Vec<Obstacle>,
    /// Muscles (and passive lines such as ligaments).
    pub muscles: Vec<Muscle>,
    /// The default sweep of `musclewrap sweep`: one axis per swept coordinate.
    pub sweep: Vec<GridAxis>,
    /// Coordinates that follow others (OpenSim's CoordinateCouplerConstraint).
    pub couplers: Vec<Coupler>,
    /// A shoulder rhythm: driver coordinates from which the girdle's and the humerus's joint
    /// coordinates follow.
    pub rhythm: Option<Rhythm>,
}

/// A rigid body.
#[derive(Clone, Debug)]
pub struct Body {
    /// Unique name.
    pub name: String,
    /// Index of the parent body; `None` for the root.
    pub parent: Option<usize>,
    /// How it moves relative to its parent (`Joint::Root` for the root).
    pub joint: Joint,
}

impl Model {
    /// A fingerprint of the model as musclewrap read it (every body, joint, obstacle, muscle and
    /// number, exactly, as its `Debug` text gives them; caches print nothing): shards merge
    /// only when theirs agree.
    pub fn fingerprint(&self) -> String {
        use std::fmt::Write;
        let mut h = crate::numeric::Fnv1a::default();
        write!(h, "{self:?}").expect("hashing a model cannot fail");
        h.hex()
    }

    /// Whether coordinate `c` is a rhythm's driver (no joint takes it; the rhythm moves the
    /// joints from it).
    pub fn is_driver(&self, c: usize) -> bool {
        self.rhythm.as_ref().is_some_and(|r| r.drivers.contains(&c))
    }

    /// Index of a coordinate by name.
    pub fn coordinate(&self, name: &str) -> Option<usize> {
        self.coordinates.iter().position(|c| c.name == name)
    }

    /// Every coordinate at its default (the couplers' dependent coordinates following theirs).
    pub fn default_pose(&self) -> Vec<f64> {
        let mut q: Vec<f64> = self.coordinates.iter().map(|c| c.default).collect();
        self.complete(&mut q);
        q
    }

    /// Makes a pose what the model's locked coordinates and couplers allow ([`Model::hold_locked`],
    /// then [`Model::follow_couplers`]); a rhythm, which needs the body frames, is the pose
    /// rule's (the kinematics stop's `complete_pose`, which does all three).
    pub fn complete(&self, q: &mut [f64]) {
        self.hold_locked(q);
        self.follow_couplers(q);
    }

    /// A locked coordinate at its default (OpenSim ignores a value set on a locked coordinate).
    pub fn hold_locked(&self, q: &mut [f64]) {
        for (v, c) in q.iter_mut().zip(&self.coordinates) {
            if c.locked {
                *v = c.default;
            }
        }
    }

    /// A coupler's dependent coordinate at its function of the others (OpenSim's couplers hold
    /// the dependent ones).
    pub fn follow_couplers(&self, q: &mut [f64]) {
        for k in &self.couplers {
            q[k.dependent] = k.value(q);
        }
    }

    /// Whether any pose needs completing: locked coordinates, couplers or a rhythm.
    pub fn constrains_poses(&self) -> bool {
        !self.couplers.is_empty() || self.coordinates.iter().any(|c| c.locked) || self.rhythm.is_some()
    }

    /// Every line of every muscle, muscle by muscle.
    pub fn lines(&self) -> Vec<Line> {
        self.muscles
            .iter()
            .enumerate()
            .flat_map(|(m, muscle)| {
                (0..muscle.lines).map(move |k| {
                    let mut line = Line::new(m, muscle, k);
                    if let Some(lift) = &muscle.lift_off {
                        self.lift_off(&mut line, lift);
                    }
                    line
                })
            })
            .collect()
    }

    /// Applies `lift` to the end points of `line` ([`LiftOff`]).
    fn lift_off(&self, line: &mut Line, lift: &LiftOff) {
        let o = &self.obstacles[lift.obstacle];
        let ObstacleShape::Ellipsoid { radii, frame } = &o.shape else { return };
        let last = line.elements.len() - 1;
        for i in [0, last] {
            let LineElement::Point(p) = &mut line.elements[i] else { continue };
            if p.body != o.body {
                continue;
            }
            let q = frame.to_local(&p.point);
            let Some((x, d)) = crate::fit::ellipsoid::nearest_point(&q, radii) else { continue };
            if d < lift.clearance {
                let n = x.component_div(&radii.component_mul(radii)).normalize();
                p.point = frame.to_parent(&(x + n * lift.clearance));
            }
        }
    }
}

#[cfg(test)]
mod tests {
    /// A model's fingerprint is the same before and after its rhythm's rest cache fills (the
    /// merge loads the model afresh; the shards had evaluated theirs), and changes with a
    /// number of the model.
    #[test]
    fn the_fingerprint_is_of_the_model_alone() {
        let model = super::file::k2_shoulder().unwrap();
        let before = model.fingerprint();
        let rule = crate::kinematics::PoseRule::new(&model, &model.rhythm.as_ref().unwrap().drivers);
        let mut pose = model.default_pose();
        crate::kinematics::complete_pose(&model, &rule, &mut pose).expect("the rhythm runs");
        assert!(model.rhythm.as_ref().unwrap().rest_cache.0.get().is_some());
        assert_eq!(model.fingerprint(), before);
        let mut other = model.clone();
        other.coordinates[0].default += 1e-12;
        assert_ne!(other.fingerprint(), before);
    }
}
