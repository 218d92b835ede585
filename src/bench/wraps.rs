//! The ellipsoid workloads of `musclewrap bench`: every wrap of a model's lines over its
//! ellipsoids (K2: the serratus anterior over the thorax) along the model's sweep, each solved
//! on the f64 reference, one after another in sweep order (`ellipsoid`: each line's run of
//! poses in turn, a thread taking a contiguous share) or shuffled (`ellipsoid_cold`: no case
//! follows the pose before it). Also the walk of a workload's poses to its wraps, which the
//! root-solve table takes too.

use std::time::Instant;

use nalgebra::Vector3;
use rayon::prelude::*;

use super::{grid_rule, workload_grid, Iterations};
use crate::error::{Error, Result};
use crate::kinematics::{body_frames, complete_pose, place_obstacles, visit_pieces, LinePiece};
use crate::model::{Line, Model};
use crate::numeric::SplitMix;
use crate::wrap::{ObstacleSet, Solve};

/// One wrap: the placed ellipsoid and its bounding points, in the root frame.
pub(super) type Case = (ObstacleSet, Vector3<f64>, Vector3<f64>);

/// The lines of `model` that wrap an ellipsoid.
pub(super) fn ellipsoid_lines(model: &Model) -> Vec<Line> {
    model.lines().into_iter().filter(|l| l.obstacles().any(|o| model.obstacles[o].kind() == "ellipsoid")).collect()
}

/// About `n` wraps of `lines` over ellipsoids along the model's sweep, line by line, each
/// line's in the sweep's order.
pub(super) fn ellipsoid_cases(model: &Model, lines: &[Line], n: usize) -> Vec<Case> {
    let mut per_line: Vec<Vec<Case>> = vec![Vec::new(); lines.len()];
    for_each_wrap(model, lines, n, |l, set, p, s| {
        if let ObstacleSet::Ellipsoid(_) = set {
            per_line[l].push((set, *p, *s));
        }
    });
    per_line.concat()
}

/// The cases in an order no sweep has (a fixed seed: the same order every run).
pub(super) fn shuffled(mut cases: Vec<Case>) -> Vec<Case> {
    let mut rng = SplitMix(19);
    for k in (1..cases.len()).rev() {
        let j = (rng.next_u64() % (k as u64 + 1)) as usize;
        cases.swap(k, j);
    }
    cases
}

/// Seconds of each of `reps` solves of every case (after one warm-up), on `threads` threads
/// (all when `None`), each taking a contiguous share in order.
pub(super) fn time_cases(cases: &[Case], reps: usize, threads: Option<usize>) -> Result<Vec<f64>> {
    let pool = rayon::ThreadPoolBuilder::new()
        .num_threads(threads.unwrap_or(0))
        .build()
        .map_err(|e| Error::invalid("threads", threads.unwrap_or(0), e.to_string()))?;
    pool.install(|| {
        let share = cases.len().div_ceil(rayon::current_num_threads()).max(1);
        let once = || {
            let start = Instant::now();
            cases.par_chunks(share).for_each(|run| {
                for (set, p, s) in run {
                    std::hint::black_box(set.wrap_finite(p, s));
                }
            });
            start.elapsed().as_secs_f64()
        };
        once();
        Ok((0..reps).map(|_| once()).collect())
    })
}

/// The geodesics integrated per solve over the cases, as the table of root solves gives them:
/// the cases that solve (a bounding point inside, or a straight line past the ellipsoid, solves
/// nothing).
pub(super) fn geodesics(workload: &str, cases: &[Case]) -> Iterations {
    let mut it = Iterations::new(workload, "ellipsoid");
    for solve in cases.iter().filter_map(|(set, p, s)| set.wrap_finite(p, s).solve) {
        it.add(&solve);
    }
    it
}

/// Every obstacle set of `lines` at the workload's poses ([`workload_grid`], completed as a
/// sweep completes them), pose by pose: the line's index, the placed set and its bounding
/// points in the root frame.
pub(super) fn for_each_wrap(
    model: &Model,
    lines: &[Line],
    evals: usize,
    mut f: impl FnMut(usize, ObstacleSet, &Vector3<f64>, &Vector3<f64>),
) {
    let grid = workload_grid(model, lines, evals);
    let rule = grid_rule(model, &grid);
    let mut q = model.default_pose();
    for pose in 0..grid.axes().iter().map(|a| a.len()).product() {
        grid.pose(pose, &mut q);
        complete_pose(model, &rule, &mut q);
        let frames = body_frames(model, &q);
        let placed = place_obstacles(model, &frames);
        for (l, line) in lines.iter().enumerate() {
            visit_pieces(line, &q, &frames, &placed, |piece| {
                if let LinePiece::Wrap { placed: set, p, s, .. } = piece {
                    f(l, set, &p.x, &s.x);
                }
            });
        }
    }
}

impl Iterations {
    pub(super) fn new(workload: &str, set: &str) -> Iterations {
        Iterations {
            workload: workload.to_string(),
            set: set.to_string(),
            evaluations: 0,
            mean: 0.0,
            max: 0,
            not_converged: 0,
        }
    }

    /// Counts one more solve.
    pub(super) fn add(&mut self, solve: &Solve) {
        self.evaluations += 1;
        self.mean += (solve.iterations as f64 - self.mean) / self.evaluations as f64;
        self.max = self.max.max(solve.iterations);
        self.not_converged += usize::from(!solve.converged);
    }
}
