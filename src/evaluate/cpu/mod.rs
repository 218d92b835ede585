//! The CPU batch path: the closed-form plan ([`super::plan`]) laid out for the vectorised
//! kernels of [`kernels`] ([`CpuPlan`]), and [`fill`], which evaluates a chunk of poses on all
//! threads: the planned lines on the kernels, the others on the f64 reference, moment arms from
//! the reference's analytic form. [`evaluate_reference`] is the same with no plan: every line on
//! the reference.

pub mod kernels;

use nalgebra::Vector3;
use rayon::prelude::*;

use super::batch::Batch;
use super::moment_arm::{moment_arms_placed, moment_arms_solved, About};
use super::plan::{FrameTable, Plan, WrapKind};
use super::reference::{evaluate_line_keeping, evaluate_line_placed};
use crate::frame::Frame;
use crate::kinematics::{place_obstacles, FrameCache};
use crate::model::{Line, Model};
use kernels::{cylinder_lengths, place, sphere_lengths, Endpoints, Lengths};

/// A planned line as the CPU path evaluates it.
#[derive(Clone, Debug)]
struct CpuLine {
    /// Index into the evaluated lines.
    line: usize,
    /// The straight pieces between points on two bodies: each end as (body, point in the
    /// body's frame).
    segments: Vec<[(usize, Vector3<f64>); 2]>,
    /// The length of the straight pieces with both ends on one body, the same at every pose.
    fixed: f64,
    /// The wrap: its kind and its entry in the [`Endpoints`] of that kind.
    wrap: Option<(WrapKind, usize)>,
}

/// Entries of one kind whose P and S come into their obstacle's frame by the same two entries
/// of the frame table: one transform each for the whole group.
#[derive(Clone, Debug)]
struct Group {
    kind: WrapKind,
    /// Entries of [`CpuPlan::table`] for P and S.
    frames: [usize; 2],
    entries: std::ops::Range<usize>,
}

/// Lines that are one wrap plus straight pieces fixed on one body, whose lines and entries both
/// count up by one: lines `line..line + n` take entries `entry..entry + n`, each plus its fixed
/// length, `fixed.len()` = n.
#[derive(Clone, Debug)]
struct Run {
    line: usize,
    entry: usize,
    fixed: Vec<f64>,
}

/// The closed-form plan laid out for the CPU kernels.
#[derive(Clone, Debug, Default)]
pub struct CpuPlan {
    lines: Vec<CpuLine>,
    /// Per kind, the lines that are one wrap and straight pieces fixed on one body, in runs, in
    /// the order of their entries: most lines, whose answers are the wrap's plus a constant.
    /// `others` indexes the rest of `lines`.
    bare: [Vec<Run>; 2],
    others: Vec<usize>,
    /// Each bounding point's body frame in its obstacle's frame, once per pose.
    table: FrameTable,
    groups: Vec<Group>,
    /// P and S in their bodies' frames, and the radius, per entry of each kind.
    local: [Endpoints; 2],
}

/// Per-thread scratch of [`CpuPlan::evaluate`].
#[derive(Clone, Debug, Default)]
pub struct Scratch {
    placed: Vec<Frame>,
    table: Vec<Frame>,
    points: [Endpoints; 2],
    out: [Lengths; 2],
}

impl CpuPlan {
    /// The layout of `plan`'s lines for the kernels.
    pub fn new(plan: &Plan) -> CpuPlan {
        let mut cpu = CpuPlan::default();
        // Each line's wrap before entries are assigned: (kind, group key, P, S, radius).
        let mut wraps = Vec::new();
        for planned in &plan.lines {
            let (mut segments, mut wrap) = (Vec::new(), None);
            for piece in &planned.pieces {
                match piece.wrap {
                    None => segments.push([piece.p, piece.s]),
                    Some(w) => {
                        let obstacle = (w.body, w.frame);
                        let fp = cpu.table.entry((piece.p.0, Frame::IDENTITY), obstacle);
                        let fs = cpu.table.entry((piece.s.0, Frame::IDENTITY), obstacle);
                        wrap = Some((w.kind, [fp, fs], piece.p.1, piece.s.1, w.radius));
                    }
                }
            }
            wraps.push(wrap);
            cpu.lines.push(CpuLine { line: planned.line, segments, fixed: planned.fixed, wrap: None });
        }
        // Entries group by group, groups in order of first appearance.
        let mut keys: Vec<(WrapKind, [usize; 2])> = Vec::new();
        for (kind, frames, ..) in wraps.iter().flatten() {
            if !keys.contains(&(*kind, *frames)) {
                keys.push((*kind, *frames));
            }
        }
        let mut next = [0usize; 2];
        for (kind, frames) in keys {
            let k = kind as usize;
            let start = next[k];
            for (line, w) in cpu.lines.iter_mut().zip(&wraps) {
                if let Some((wk, wf, p, s, radius)) = w {
                    if (*wk, *wf) == (kind, frames) {
                        cpu.local[k].resize(next[k] + 1);
                        cpu.local[k].set(next[k], p, s, *radius);
                        line.wrap = Some((kind, next[k]));
                        next[k] += 1;
                    }
                }
            }
            cpu.groups.push(Group { kind, frames, entries: start..next[k] });
        }
        let mut bare: [Vec<(usize, usize, f64)>; 2] = Default::default();
        for (i, line) in cpu.lines.iter().enumerate() {
            match line.wrap {
                Some((kind, entry)) if line.segments.is_empty() => {
                    bare[kind as usize].push((line.line, entry, line.fixed))
                }
                _ => cpu.others.push(i),
            }
        }
        for (bare, runs) in bare.iter_mut().zip(&mut cpu.bare) {
            bare.sort_by_key(|&(_, entry, _)| entry);
            for &(line, entry, fixed) in bare.iter() {
                match runs.last_mut() {
                    Some(r) if r.line + r.fixed.len() == line && r.entry + r.fixed.len() == entry => {
                        r.fixed.push(fixed)
                    }
                    _ => runs.push(Run { line, entry, fixed: vec![fixed] }),
                }
            }
        }
        cpu
    }

    /// The indices of the lines it evaluates.
    pub fn lines(&self) -> impl Iterator<Item = usize> + '_ {
        self.lines.iter().map(|l| l.line)
    }

    /// Whether it evaluates no line.
    pub fn is_empty(&self) -> bool {
        self.lines.is_empty()
    }

    /// Evaluates every planned line at one pose with body frames `frames`, writing line l's
    /// length, status code and flags to `length[l]`, `status[l]` and `flags[l]`. A non-finite
    /// answer (only possible for coordinates near 1e77, where the products of the kernels
    /// overflow: they then give NaN) is written as such and its line pushed onto `overflowed`,
    /// for the caller to re-evaluate.
    pub fn evaluate(
        &self,
        frames: &[Frame],
        scratch: &mut Scratch,
        length: &mut [f64],
        status: &mut [u8],
        flags: &mut [u8],
        overflowed: &mut Vec<usize>,
    ) {
        scratch.table.resize(self.table.len(), Frame::IDENTITY);
        let table = &mut scratch.table;
        self.table.fill(frames, &mut scratch.placed, |k, f| table[k] = f);
        for k in 0..2 {
            scratch.points[k].resize(self.local[k].len());
        }
        for g in &self.groups {
            let k = g.kind as usize;
            let (fp, fs) = (&scratch.table[g.frames[0]], &scratch.table[g.frames[1]]);
            place(fp, fs, &self.local[k], g.entries.clone(), &mut scratch.points[k]);
        }
        sphere_lengths(&scratch.points[0], &mut scratch.out[0]);
        cylinder_lengths(&scratch.points[1], &mut scratch.out[1]);
        for (runs, out) in self.bare.iter().zip(&scratch.out) {
            for run in runs {
                if !hand_over(run, out, length, status, flags) {
                    let lines = run.line..run.line + run.fixed.len();
                    overflowed.extend(lines.filter(|&l| !length[l].is_finite()));
                }
            }
        }
        for line in self.others.iter().map(|&i| &self.lines[i]) {
            let (mut total, code, bits) = match line.wrap {
                None => (0.0, 0, 0),
                Some((kind, entry)) => {
                    let out = &scratch.out[kind as usize];
                    (out.length[entry], out.status[entry], out.flags[entry])
                }
            };
            // The straight pieces, those between two bodies in the root frame.
            total += line.fixed;
            for [(b, p), (c, s)] in &line.segments {
                total += (frames[*c].to_parent(s) - frames[*b].to_parent(p)).norm();
            }
            let l = line.line;
            (length[l], status[l], flags[l]) = (total, code, bits);
            if !total.is_finite() {
                overflowed.push(l);
            }
        }
    }
}

/// The answers of a run of lines that are one wrap plus fixed pieces into the pose's row; false
/// when one of them is not finite. Slices of the same length zipped, so that the compiler knows
/// the row and the kernel's output apart and needs no index checks: it vectorises the loop.
#[inline(always)]
fn hand_over(run: &Run, out: &Lengths, length: &mut [f64], status: &mut [u8], flags: &mut [u8]) -> bool {
    let n = run.fixed.len();
    let (from, to) = (run.entry..run.entry + n, run.line..run.line + n);
    let answers = out.length[from.clone()].iter().zip(&out.status[from.clone()]).zip(&out.flags[from]).zip(&run.fixed);
    let row = length[to.clone()].iter_mut().zip(&mut status[to.clone()]).zip(&mut flags[to]);
    let mut finite = true;
    for (((l, s), f), (((&wrap, &code), &bits), &fixed)) in row.zip(answers) {
        let v = fixed + wrap;
        (*l, *s, *f) = (v, code, bits);
        finite &= v.is_finite();
    }
    finite
}

/// Every line at every pose of `poses` (row-major, `model.coordinates.len()` values a pose,
/// `n_poses` poses) on the f64 reference alone, with analytic moment arms about `moments`: the
/// oracle that the faster paths ([`super::Evaluator`]) are tested against.
pub fn evaluate_reference(model: &Model, lines: &[Line], poses: &[f64], n_poses: usize, moments: &[usize]) -> Batch {
    let mut batch = Batch::zeros(n_poses, lines.len(), moments.len());
    let all: Vec<usize> = (0..lines.len()).collect();
    fill(model, lines, &CpuPlan::default(), &all, poses, About::total(moments), &mut batch);
    batch
}

/// Evaluates the lines of `plan` on the kernels and the lines `which` on the CPU reference into
/// `batch`, poses in parallel on the current rayon pool (all cores by default; the bench runs it
/// in a one-thread pool too). Moment arms always come from the reference.
pub fn fill(
    model: &Model,
    lines: &[Line],
    plan: &CpuPlan,
    which: &[usize],
    poses: &[f64],
    about: About<'_>,
    batch: &mut Batch,
) {
    let moments = about.coordinates;
    if (which.is_empty() && plan.is_empty()) || batch.n_poses == 0 {
        return;
    }
    let n = model.coordinates.len();
    let (n_lines, m) = (batch.n_lines, moments.len());
    let arms_per_pose = (n_lines * m).max(1);
    let mut empty = vec![0.0; batch.n_poses];
    let arms: &mut [f64] = if m > 0 { &mut batch.moment_arms } else { &mut empty };
    batch
        .lengths
        .par_chunks_mut(n_lines)
        .zip(batch.status.par_chunks_mut(n_lines))
        .zip(batch.flags.par_chunks_mut(n_lines))
        .zip(arms.par_chunks_mut(arms_per_pose))
        .enumerate()
        .for_each_init(
            Default::default,
            |(scratch, cache): &mut (Scratch, FrameCache), (k, (((lengths, status), flags), arms))| {
                let q = if n == 0 { &[][..] } else { &poses[k * n..(k + 1) * n] };
                let frames = cache.frames(model, q);
                let mut overflowed = Vec::new();
                plan.evaluate(frames, scratch, lengths, status, flags, &mut overflowed);
                if which.is_empty() && overflowed.is_empty() && m == 0 {
                    return;
                }
                let placed = place_obstacles(model, frames);
                let motions = if m > 0 { about.motions(model, q, frames) } else { Vec::new() };
                for &l in &overflowed {
                    let r = evaluate_line_placed(model, &lines[l], q, frames, &placed);
                    (lengths[l], status[l], flags[l]) = (r.length, r.status.code(), r.flags);
                }
                // The reference's lines: each obstacle set solved once for the length and the
                // moment arms both (an ellipsoid's geodesics are most of a sweep's time).
                let mut kept = Vec::new();
                for &l in which {
                    let keep = (m > 0).then_some(&mut kept);
                    let r = evaluate_line_keeping(model, &lines[l], q, frames, &placed, keep);
                    (lengths[l], status[l], flags[l]) = (r.length, r.status.code(), r.flags);
                    if m > 0 {
                        let a =
                            moment_arms_solved(model, &lines[l], q, frames, &placed, &motions, moments, Some(&kept));
                        arms[l * m..(l + 1) * m].copy_from_slice(&a);
                    }
                }
                if m > 0 {
                    for l in plan.lines() {
                        let a = moment_arms_placed(model, &lines[l], q, frames, &placed, &motions, moments);
                        arms[l * m..(l + 1) * m].copy_from_slice(&a);
                    }
                }
            },
        );
}
