//! A model against OpenSim's own answers for it (`tools/opensim_reference.py`'s file): every
//! path at every pose of the reference evaluated by musclewrap, and each path-pose put in one
//! named category, with the differences measured. `musclewrap import --compare` prints it and
//! the tests hold its numbers.
//!
//! Where both leave a path straight, or both wrap it over the same objects on the same sides,
//! the lengths should agree: to rounding where OpenSim's answer is exact (straight lines, the
//! sphere), and with musclewrap never the longer where it is not (OpenSim's cylinder path is an
//! approximate helix, its ellipsoid path a planar section summed in chords). Every other
//! path-pose is counted in the category that says why they differ.

use std::collections::BTreeMap;

use nalgebra::Vector3;
use serde::Deserialize;

use crate::codes::NOT_CONVERGED;
use crate::error::{Error, Result};
use crate::evaluate::moment_arm::moment_arms_placed;
use crate::evaluate::{evaluate_line_placed, line_path, PathPoint};
use crate::frame::Frame;
use crate::kinematics::{body_frames, coordinate_motions, place_obstacles};
use crate::model::{Line, Model, ObstacleShape};
use crate::wrap::{ObstacleSet, WrapCylinder};

/// A point of OpenSim's current path: its wrap object's name ("" for a point of the path) and
/// where it is in ground.
pub type OpenSimPoint = (String, f64, f64, f64);

/// OpenSim's answers at a set of poses (the file `tools/opensim_reference.py` writes).
#[derive(Clone, Debug, Deserialize)]
pub struct Reference {
    /// The OpenSim that computed them.
    pub opensim: String,
    /// The model's file name.
    pub model: String,
    /// Coordinate names, the order of each pose's values and of each path's moment arms.
    pub coordinates: Vec<String>,
    /// Path (force) names, the order of each pose's per-path values.
    pub paths: Vec<String>,
    /// poses[k][c], radians or metres.
    pub poses: Vec<Vec<f64>>,
    /// lengths[k][m].
    pub lengths: Vec<Vec<f64>>,
    /// moment_arms[k][m][c].
    pub moment_arms: Vec<Vec<Vec<f64>>>,
    /// points[k][m]: OpenSim's current path in ground, each point with its wrap object's name
    /// ("" for a point of the path).
    pub points: Vec<Vec<Vec<OpenSimPoint>>>,
    /// moment_arms_fd[k][m][c], where the file has them: −dL/dq by OpenSim's own lengths'
    /// central differences, along the model's couplers.
    #[serde(default)]
    pub moment_arms_fd: Option<Vec<Vec<Vec<f64>>>>,
}

impl Reference {
    /// Reads a reference file.
    pub fn load(path: &std::path::Path) -> Result<Reference> {
        let name = path.display().to_string();
        let text = std::fs::read_to_string(path).map_err(|source| Error::Io { path: name.clone(), source })?;
        let r: Reference = serde_json::from_str(&text)
            .map_err(|e| Error::Poses { source_name: name.clone(), message: e.to_string() })?;
        let n = r.poses.len();
        if [r.lengths.len(), r.moment_arms.len(), r.points.len()].iter().any(|&l| l != n) {
            return Err(Error::Poses {
                source_name: name,
                message: "its arrays do not all have one entry a pose".into(),
            });
        }
        Ok(r)
    }
}

/// Relative length differences under this are rounding.
pub const SAME: f64 = 1e-9;
/// musclewrap's exact path may be shorter than OpenSim's approximate one; longer than this
/// (relative) it may not be.
pub const NOT_LONGER: f64 = 1e-5;

/// The comparison of one group of paths (by the obstacles they wrap: `none`, `sphere`, …).
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Group {
    /// Its name: the paths' obstacle kinds.
    pub name: String,
    /// Paths in it.
    pub paths: usize,
    /// Path-poses in it.
    pub path_poses: usize,
    /// (OpenSim − musclewrap) / OpenSim of each path-pose where both agree on what wraps and
    /// on which side, sorted.
    pub agreed: Vec<f64>,
    /// The largest |moment arm difference| (model unit) where neither wraps.
    pub straight_moment_arm: f64,
    /// The largest |moment arm difference| where both wrap the same.
    pub wrapped_moment_arm: f64,
    /// Where the reference has OpenSim's finite differences: the largest |difference| from
    /// them where neither wraps, and where both wrap the same.
    pub straight_moment_arm_fd: f64,
    /// See [`Group::straight_moment_arm_fd`].
    pub wrapped_moment_arm_fd: f64,
}

impl Group {
    /// The fraction of its agreed path-poses within `tolerance` of OpenSim (relative).
    pub fn within(&self, tolerance: f64) -> f64 {
        fraction(self.agreed.iter().filter(|d| d.abs() <= tolerance).count(), self.agreed.len())
    }

    /// The fraction of its agreed path-poses where musclewrap is not longer than OpenSim beyond
    /// [`NOT_LONGER`].
    pub fn not_longer(&self) -> f64 {
        fraction(self.agreed.iter().filter(|d| **d >= -NOT_LONGER).count(), self.agreed.len())
    }

    /// The q-quantile of the agreed differences.
    pub fn quantile(&self, q: f64) -> f64 {
        match self.agreed.len() {
            0 => f64::NAN,
            n => self.agreed[((n - 1) as f64 * q).round() as usize],
        }
    }
}

fn fraction(k: usize, n: usize) -> f64 {
    if n == 0 {
        1.0
    } else {
        k as f64 / n as f64
    }
}

/// Why a path-pose's answers differ (or that they agree).
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Category {
    /// Both straight.
    BothStraight,
    /// Both wrap the same objects on the same sides.
    SameWrap,
    /// Both wrap, OpenSim round a cylinder more than a full turn (its helix's angle over 2π;
    /// OpenSim 4.6's cylinder does this on some long-way wraps, and where several wraps share a
    /// segment).
    OpenSimExtraTurn,
    /// Both wrap the same objects, OpenSim on another side of one.
    OtherSide,
    /// OpenSim wraps a finite cylinder that musclewrap leaves straight as beyond its ends,
    /// where on the infinite cylinder the two would wrap alike (musclewrap decides the finite
    /// length from OpenSim's own contacts, so only rounding at the threshold should land here).
    CylinderEnds,
    /// Several wraps on one path took each other's contacts away turn after turn (OpenSim's
    /// rounds did not settle; musclewrap flags the path not converged).
    NotSettled,
    /// OpenSim wraps an object that musclewrap's exact test leaves straight.
    OnlyOpenSimWraps,
    /// musclewrap wraps an object that OpenSim leaves straight.
    OnlyMusclewrapWraps,
}

impl Category {
    /// How reports name it.
    pub fn describe(self) -> &'static str {
        match self {
            Category::BothStraight => "both straight",
            Category::SameWrap => "both wrap the same objects, same sides",
            Category::OpenSimExtraTurn => "OpenSim goes round a cylinder more than a full turn (wrap angle > 360°)",
            Category::OtherSide => "both wrap, OpenSim round another side",
            Category::CylinderEnds => "OpenSim wraps a cylinder that musclewrap finds beyond its ends",
            Category::NotSettled => "the wraps' turns did not settle (musclewrap flags it not converged)",
            Category::OnlyOpenSimWraps => "OpenSim wraps, musclewrap's exact test does not",
            Category::OnlyMusclewrapWraps => "musclewrap wraps, OpenSim does not",
        }
    }
}

/// The comparison of a model with a reference.
#[derive(Clone, Debug, Default)]
pub struct Comparison {
    /// The OpenSim that computed the reference.
    pub opensim: String,
    /// Poses compared.
    pub poses: usize,
    /// Groups by obstacle kinds, in name order.
    pub groups: Vec<Group>,
    /// Path-poses per category (with the group each fell in).
    pub categories: BTreeMap<(Category, String), usize>,
    /// For each category, one example: (path, pose index, OpenSim's length, musclewrap's).
    pub examples: BTreeMap<Category, (String, usize, f64, f64)>,
}

/// The distinct objects a path's points touch, in order, with the first contact on each.
fn touched(points: &[(Option<String>, Vector3<f64>)]) -> Vec<(String, Vector3<f64>)> {
    let mut out: Vec<(String, Vector3<f64>)> = Vec::new();
    for (o, x) in points {
        if let Some(o) = o {
            if !out.iter().any(|(n, _)| n == o) {
                out.push((o.clone(), *x));
            }
        }
    }
    out
}

/// Whether two first contacts `x` and `y` (root frame) with the obstacle `name` lie on one side
/// of it: for a cylinder, their directions from its axis within 90° of each other (OpenSim's
/// contacts slide along the axis where its helix is not the exact one); else within the
/// obstacle's smallest radius of each other.
fn same_side(model: &Model, frames: &[Frame], name: &str, x: &Vector3<f64>, y: &Vector3<f64>) -> bool {
    let Some(o) = model.obstacles.iter().find(|o| o.name == name) else { return false };
    let body = &frames[o.body];
    match &o.shape {
        ObstacleShape::Cylinder { frame, .. } | ObstacleShape::WrapCylinder { frame, .. } => {
            let f = body.compose(frame);
            f.to_local(x).xy().dot(&f.to_local(y).xy()) > 0.0
        }
        ObstacleShape::Sphere { radius, .. }
        | ObstacleShape::CappedCylinder { radius, .. }
        | ObstacleShape::WrapSphere { radius, .. } => (x - y).norm() < radius.abs(),
        ObstacleShape::DoubleCylinder { u_radius, v_radius, .. } => (x - y).norm() < u_radius.abs().min(v_radius.abs()),
        ObstacleShape::Ellipsoid { radii, .. } => (x - y).norm() < radii.min(),
    }
}

/// Compares `model` with `reference` at every pose of it.
pub fn compare(model: &Model, reference: &Reference) -> Result<Comparison> {
    let bad = |message: String| Error::Poses { source_name: reference.model.clone(), message };
    let coordinates: Vec<usize> = reference
        .coordinates
        .iter()
        .map(|n| model.coordinate(n).ok_or_else(|| bad(format!("the model has no coordinate \"{n}\""))))
        .collect::<Result<_>>()?;
    let lines = model.lines();
    let line_of: Vec<&Line> = reference
        .paths
        .iter()
        .map(|n| {
            lines
                .iter()
                .find(|l| model.muscles[l.muscle].name == *n)
                .ok_or_else(|| bad(format!("the model has no path \"{n}\"")))
        })
        .collect::<Result<_>>()?;
    let mut groups: BTreeMap<String, Group> = BTreeMap::new();
    for l in &line_of {
        let name = l.obstacle_set(model);
        let g = groups.entry(name.clone()).or_insert_with(|| Group { name, ..Group::default() });
        g.paths += 1;
    }
    let mut out =
        Comparison { opensim: reference.opensim.clone(), poses: reference.poses.len(), ..Comparison::default() };
    for (k, pose) in reference.poses.iter().enumerate() {
        let mut q = model.default_pose();
        for (&c, v) in coordinates.iter().zip(pose) {
            q[c] = *v;
        }
        model.complete(&mut q);
        let frames = body_frames(model, &q);
        let placed = place_obstacles(model, &frames);
        let motions = coordinate_motions(model, &q, &frames, &coordinates);
        for (m, line) in line_of.iter().enumerate() {
            let ours = evaluate_line_placed(model, line, &q, &frames, &placed);
            let arms = moment_arms_placed(model, line, &q, &frames, &placed, &motions, &coordinates);
            let theirs = reference.lengths[k][m];
            let ours_points: Vec<(Option<String>, Vector3<f64>)> = line_path(model, line, &q, &frames, &placed)
                .into_iter()
                .map(|PathPoint { x, obstacle }| (obstacle.map(|o| model.obstacles[o].name.clone()), x))
                .collect();
            let theirs_points: Vec<(Option<String>, Vector3<f64>)> = reference.points[k][m]
                .iter()
                .map(|(o, x, y, z)| ((!o.is_empty()).then(|| o.clone()), Vector3::new(*x, *y, *z)))
                .collect();
            let (a, b) = (touched(&ours_points), touched(&theirs_points));
            let largest = |other: &[f64]| arms.iter().zip(other).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
            let arm_difference = largest(&reference.moment_arms[k][m]);
            // OpenSim's differences hold a locked coordinate still; its moment arm is a rate.
            let fd_difference = reference.moment_arms_fd.as_ref().map_or(0.0, |fd| {
                let unlocked =
                    |(&c, (x, y)): (&usize, (&f64, &f64))| (!model.coordinates[c].locked).then(|| (x - y).abs());
                coordinates.iter().zip(arms.iter().zip(&fd[k][m])).filter_map(unlocked).fold(0.0, f64::max)
            });
            let unsettled = !line.wraps.is_empty() && ours.flags & NOT_CONVERGED != 0;
            let category = if a.is_empty() && b.is_empty() {
                Category::BothStraight
            } else if unsettled {
                Category::NotSettled
            } else if a.iter().map(|x| &x.0).ne(b.iter().map(|x| &x.0)) {
                if b.len() > a.len() || a.iter().all(|x| b.iter().any(|y| y.0 == x.0)) {
                    match b.iter().find(|y| !a.iter().any(|x| x.0 == y.0)) {
                        Some((name, _)) if beyond_ends(model, &placed, name, &theirs_points) => Category::CylinderEnds,
                        _ => Category::OnlyOpenSimWraps,
                    }
                } else {
                    Category::OnlyMusclewrapWraps
                }
            } else {
                let same_side = a.iter().zip(&b).all(|((name, x), (_, y))| same_side(model, &frames, name, x, y));
                match same_side {
                    false => Category::OtherSide,
                    true if extra_turn(model, &b, theirs, &theirs_points) => Category::OpenSimExtraTurn,
                    true => Category::SameWrap,
                }
            };
            let group = groups.get_mut(&line.obstacle_set(model)).unwrap_or_else(|| unreachable!("grouped above"));
            group.path_poses += 1;
            match category {
                Category::BothStraight => {
                    group.agreed.push((theirs - ours.length) / theirs);
                    group.straight_moment_arm = group.straight_moment_arm.max(arm_difference);
                    group.straight_moment_arm_fd = group.straight_moment_arm_fd.max(fd_difference);
                }
                Category::SameWrap => {
                    group.agreed.push((theirs - ours.length) / theirs);
                    group.wrapped_moment_arm = group.wrapped_moment_arm.max(arm_difference);
                    group.wrapped_moment_arm_fd = group.wrapped_moment_arm_fd.max(fd_difference);
                }
                _ => {}
            }
            *out.categories.entry((category, group.name.clone())).or_insert(0) += 1;
            out.examples.entry(category).or_insert_with(|| (reference.paths[m].clone(), k, theirs, ours.length));
        }
    }
    out.groups = groups
        .into_values()
        .map(|mut g| {
            g.agreed.sort_by(f64::total_cmp);
            g
        })
        .collect();
    Ok(out)
}

/// Whether the cylinder `name`, which OpenSim wraps and musclewrap does not, would wrap were
/// it infinite: the segment OpenSim wraps (from the point before its contacts to the point after
/// them) against the same cylinder with no ends.
fn beyond_ends(model: &Model, placed: &[ObstacleSet], name: &str, points: &[(Option<String>, Vector3<f64>)]) -> bool {
    let Some(o) = model.obstacles.iter().position(|o| o.name == name) else { return false };
    let ObstacleSet::WrapCylinder(c) = placed[o] else { return false };
    let on = |p: &(Option<String>, Vector3<f64>)| p.0.as_deref() == Some(name);
    let (Some(first), Some(last)) = (points.iter().position(on), points.iter().rposition(on)) else { return false };
    if first == 0 || last + 1 >= points.len() {
        return false;
    }
    let Ok(endless) = WrapCylinder::new(name, c.radius(), f64::MAX, c.quadrant(), *c.frame()) else { return false };
    let (a, b) = (points[first - 1].1, points[last + 1].1);
    ObstacleSet::WrapCylinder(endless).engage(&a, &b).path.status == crate::codes::Status::Wrapped
}

/// Whether OpenSim's path over its one cylinder goes round more than a full turn: its length
/// less its straight pieces (every pair of consecutive points but the two of a wrap) exceeds 2π
/// times the cylinder's radius.
fn extra_turn(
    model: &Model,
    objects: &[(String, Vector3<f64>)],
    length: f64,
    points: &[(Option<String>, Vector3<f64>)],
) -> bool {
    let [(name, _)] = objects else { return false };
    let Some(ObstacleShape::WrapCylinder { radius, .. }) =
        model.obstacles.iter().find(|o| o.name == *name).map(|o| &o.shape)
    else {
        return false;
    };
    let straight: f64 =
        points.windows(2).filter(|p| p[0].0.is_none() || p[0].0 != p[1].0).map(|p| (p[1].1 - p[0].1).norm()).sum();
    length - straight > std::f64::consts::TAU * radius
}
