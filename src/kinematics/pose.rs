//! What a pose means, one rule for every pose source (a grid, CSV, .npy, a motion file, the
//! library): a coordinate the source gives is taken as given; a locked one is held at its
//! default; where the source gives a rhythm's driver, the rhythm computes each coordinate it
//! drives that the source does not give; where it gives none, the drivers are read back from
//! the joints (so that they always describe the humerus); a coupler's dependent coordinate
//! follows its independent one. So `--grid gh_elevation=...` sweeps the humerus with the
//! girdle at its defaults, a grid over a driver moves the whole shoulder, and a poses.npy fed
//! back (every coordinate given) reproduces its lengths.

use super::rhythm::{drive, read_drivers, RhythmPose};
use crate::model::Model;

/// How a source's poses are completed: which coordinates it gives.
#[derive(Clone, Debug)]
pub struct PoseRule {
    given: Vec<bool>,
    drives: bool,
}

impl PoseRule {
    /// The rule for a source that gives the coordinates `given` (indices into
    /// `model.coordinates`).
    pub fn new(model: &Model, given: &[usize]) -> PoseRule {
        let mut g = vec![false; model.coordinates.len()];
        for &c in given {
            g[c] = true;
        }
        let drives = model.rhythm.as_ref().is_some_and(|r| r.drivers.iter().any(|&d| g[d]));
        PoseRule { given: g, drives }
    }

    /// Whether the model's rhythm computes the coordinates it drives (the source gives a
    /// driver).
    pub fn drives(&self) -> bool {
        self.drives
    }
}

/// Makes `q` (every coordinate, radians) what the model allows by `rule` (the module's
/// rule); returns the rhythm's outcome where the rhythm ran.
pub fn complete_pose(model: &Model, rule: &PoseRule, q: &mut [f64]) -> Option<RhythmPose> {
    model.hold_locked(q);
    let mut outcome = None;
    if let Some(r) = &model.rhythm {
        if rule.drives {
            let given: Vec<(usize, f64)> = r.driven.iter().filter(|&&c| rule.given[c]).map(|&c| (c, q[c])).collect();
            outcome = Some(drive(model, r, q));
            for (c, v) in given {
                q[c] = v;
            }
        } else {
            read_drivers(model, r, q);
        }
    }
    model.follow_couplers(q);
    outcome
}
