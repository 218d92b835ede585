//! A shoulder rhythm: the clavicle and scapula follow the humerus. Three driver coordinates,
//! which no joint uses, give the humerus's orientation in the thorax (plane of elevation,
//! elevation and axial rotation, Y-Z-Y as the ISB and DAS3 take them); from them the rhythm
//! computes the coordinates of the sternoclavicular, acromioclavicular and glenohumeral joints.
//! The kinematics stop evaluates it (src/kinematics/rhythm.rs); this module holds what the
//! model file gives.
//!
//! de Groot & Brand (2001), Clin. Biomech. 16(9): 735-743, regress the clavicle's (C) and
//! scapula's (S) orientation in the thorax, Y-Z-X, on the humerus's plane of elevation Hy and
//! elevation Hz in the thorax, all in degrees, with each subject's rest orientation C0, S0:
//!
//! ```text
//! Cy = −4.983 + 0.120 Hy − 0.242 Hz + 0.851 C0y      Sy = −1.203 + 0.140 Hy − 0.049 Hz + 0.901 S0y
//! Cz =  3.917 − 0.046 Hy + 0.123 Hz + 0.493 C0z      Sz =  3.095 − 0.079 Hy + 0.396 Hz + 0.414 S0z
//!                                                    Sx =  0.659 − 0.028 Hy + 0.184 Hz + 0.886 S0x
//! ```
//!
//! as DAS3 applies it (its pose files hold these angles to 1.4e-6° over 101,039 rows:
//! tests/rhythm.rs). The clavicle's axial rotation Cx is not regressed: the rhythm turns the
//! clavicle about its long axis so that a named ligament (K2: the conoid) keeps its length at
//! the rest pose, as van der Helm's model keeps the conoid ligament taut. After the
//! regression the scapula's medial border is brought onto the thorax (van der Helm 1992,
//! "Joints": two SURFACE elements): its protraction Sy and tilt Sx are solved so that the
//! trigonum spinae (TS) and the angulus inferior (AI) each lie on an ellipsoid concentric with
//! and similar to the thorax's, through the point at the rest pose.

use nalgebra::{Matrix3, Vector3};

/// One regressed angle: constant + per degree of Hy + per degree of Hz + per degree of the
/// rest angle.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Regressed {
    /// The constant, degrees.
    pub constant: f64,
    /// Per degree of the humerus's plane of elevation.
    pub plane: f64,
    /// Per degree of the humerus's elevation.
    pub elevation: f64,
    /// Per degree of the rest angle.
    pub rest: f64,
}

impl Regressed {
    /// The angle (degrees) at plane of elevation `hy`, elevation `hz` and rest angle `rest`,
    /// all degrees.
    pub fn at(&self, hy: f64, hz: f64, rest: f64) -> f64 {
        self.constant + self.plane * hy + self.elevation * hz + self.rest * rest
    }
}

/// de Groot & Brand (2001), Table 3 as DAS3 applies it: the clavicle's Cy, Cz.
pub const CLAVICLE: [Regressed; 2] = [
    Regressed { constant: -4.983, plane: 0.120, elevation: -0.242, rest: 0.851 },
    Regressed { constant: 3.917, plane: -0.046, elevation: 0.123, rest: 0.493 },
];

/// de Groot & Brand (2001): the scapula's Sy, Sz, Sx.
pub const SCAPULA: [Regressed; 3] = [
    Regressed { constant: -1.203, plane: 0.140, elevation: -0.049, rest: 0.901 },
    Regressed { constant: 3.095, plane: -0.079, elevation: 0.396, rest: 0.414 },
    Regressed { constant: 0.659, plane: -0.028, elevation: 0.184, rest: 0.886 },
];

/// A shoulder rhythm of a model.
#[derive(Clone, Debug)]
pub struct Rhythm {
    /// Its name.
    pub name: String,
    /// The driver coordinates (indices into `Model::coordinates`): the humerus's plane of
    /// elevation, elevation and axial rotation in the thorax, Y-Z-Y.
    pub drivers: [usize; 3],
    /// The bodies: thorax, clavicle, scapula, humerus (each the parent of the next).
    pub bodies: Bones,
    /// The coordinates the rhythm computes: the clavicle's, the scapula's and the humerus's
    /// joint coordinates, three each, in that order.
    pub driven: [usize; 9],
    /// Each bone's anatomical axes in its own body's frame (columns x, y, z), thorax first:
    /// the thorax's frame itself (x right, y up, z dorsal).
    pub axes: [Matrix3<f64>; 4],
    /// The rest orientations C0 and S0 (degrees, Y-Z-X in the thorax) where the file gives
    /// them; else they are read from the bones at the model's default pose.
    pub rest: Option<([f64; 3], [f64; 3])>,
    /// The line whose length the clavicle's axial rotation keeps: its two end points, each in
    /// its body's frame (one on the clavicle, one on the scapula), and that length at rest.
    pub keep: Keep,
    /// The scapulothoracic contact, if the rhythm has one.
    pub contact: Option<Contact>,
    /// The rest pose's numbers, computed on first use from the model's default pose (the
    /// kinematics stop fills it; the model never changes after it is built).
    pub rest_cache: RestCache,
}

/// A rhythm's rest numbers once computed: a cache, not part of the model, so that its `Debug`
/// (and the model's fingerprint, [`super::Model::fingerprint`]) is the same filled or not.
#[derive(Clone, Default)]
pub struct RestCache(pub std::sync::OnceLock<Rest>);

impl std::fmt::Debug for RestCache {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        f.write_str("RestCache")
    }
}

/// What the rhythm takes from the rest pose: C0 and S0 (radians, Y-Z-X in the thorax), the
/// kept line's length and each contact point's ellipsoid "radius".
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Rest {
    /// C0.
    pub clavicle: [f64; 3],
    /// S0.
    pub scapula: [f64; 3],
    /// The kept line's length at rest.
    pub keep_length: f64,
    /// Each contact point's ellipsoid "radius" at rest (1 on the thorax's ellipsoid).
    pub scales: [f64; 2],
}

/// The four bones of a rhythm (indices into `Model::bodies`).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Bones {
    /// The thorax.
    pub thorax: usize,
    /// The clavicle, whose parent is the thorax.
    pub clavicle: usize,
    /// The scapula, whose parent is the clavicle.
    pub scapula: usize,
    /// The humerus, whose parent is the scapula.
    pub humerus: usize,
}

/// What the clavicle's axial rotation holds: a line from the clavicle to the scapula at its
/// rest length.
#[derive(Clone, Debug)]
pub struct Keep {
    /// The line's name (a muscle of the model).
    pub name: String,
    /// Its end on the clavicle, in the clavicle's frame.
    pub on_clavicle: Vector3<f64>,
    /// Its end on the scapula, in the scapula's frame.
    pub on_scapula: Vector3<f64>,
}

/// Two points of the scapula held on ellipsoids of the thorax.
#[derive(Clone, Debug)]
pub struct Contact {
    /// The thorax ellipsoid's name.
    pub ellipsoid: String,
    /// Its centre in the thorax's frame.
    pub centre: Vector3<f64>,
    /// Its axes in the thorax's frame (columns).
    pub axes: Matrix3<f64>,
    /// Its semi-axes.
    pub radii: Vector3<f64>,
    /// The points held (TS, AI), each with its name, in the scapula's frame.
    pub points: [(String, Vector3<f64>); 2],
}
