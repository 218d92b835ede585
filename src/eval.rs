//! Evaluation of muscle lines at poses: length, status and flags per (pose, line).
//!
//! [`evaluate_line`] is the f64 reference for one line at one pose; [`Evaluator`] runs a whole
//! batch, on the GPU where a kernel exists for a line's obstacle set and on the CPU reference
//! otherwise, and merges the two in order.

use rayon::prelude::*;

use crate::error::{Error, Result};
use crate::frame::Frame;
use crate::gpu::batch::{self, BatchRunner};
use crate::gpu::lean::{Finished, LeanRunner, LineOutputs};
use crate::gpu::{AdapterSummary, GpuContext};
use crate::kinematics::{body_frames, place_obstacles, visit_pieces, FrameCache, Piece};
use crate::lean::{self, LeanPlan};
use crate::model::{Line, Model};
use crate::moment_arm::{coordinate_motions, moment_arms, moment_arms_placed};
use crate::poses::PoseSource;
use crate::wrap::{ObstacleSet, Status};

/// Bits of the per-(pose, line) flags byte (`flags.npy`).
pub mod flags {
    /// A straight piece of the path cuts an obstacle's solid (see `WrapResult::pierces`).
    pub const PIERCES: u8 = 1;
    /// An iterative obstacle set's solve did not converge.
    pub const NOT_CONVERGED: u8 = 4;
    /// The capped cylinder's decision tree had no valid answer; the fall-back path was used.
    pub const FALLBACK: u8 = 8;
}

/// The status codes of `status.npy`.
pub fn status_code(s: Status) -> u8 {
    match s {
        Status::Straight => 0,
        Status::Wrapped => 1,
        Status::Inside => 2,
    }
}

/// The status of a code of `status.npy`.
pub fn status_from_code(c: u8) -> Option<Status> {
    match c {
        0 => Some(Status::Straight),
        1 => Some(Status::Wrapped),
        2 => Some(Status::Inside),
        _ => None,
    }
}

/// One line at one pose.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LineResult {
    /// Total length from origin to insertion.
    pub length: f64,
    /// `Inside` if any obstacle had a bounding point inside it, else `Wrapped` if any obstacle
    /// wrapped, else `Straight`.
    pub status: Status,
    /// [`flags`] bits.
    pub flags: u8,
}

/// The f64 reference: line `line` at pose `q` (radians), given the body frames at that pose.
pub fn evaluate_line(model: &Model, line: &Line, q: &[f64], frames: &[Frame]) -> LineResult {
    evaluate_line_placed(line, q, frames, &place_obstacles(model, frames))
}

/// [`evaluate_line`] with the pose's obstacles already placed ([`place_obstacles`]), as batch
/// evaluation calls it once per pose for all lines.
pub fn evaluate_line_placed(line: &Line, q: &[f64], frames: &[Frame], placed: &[ObstacleSet]) -> LineResult {
    let mut r = LineResult { length: 0.0, status: Status::Straight, flags: 0 };
    visit_pieces(line, q, frames, placed, |piece| match piece {
        Piece::Straight(a, b) => r.length += (b.x - a.x).norm(),
        Piece::Wrap { placed: set, p, s, .. } => {
            let w = set.wrap_finite(&p.x, &s.x);
            r.length += w.length;
            r.status = match (r.status, w.status) {
                (Status::Inside, _) | (_, Status::Inside) => Status::Inside,
                (Status::Wrapped, _) | (_, Status::Wrapped) => Status::Wrapped,
                _ => Status::Straight,
            };
            if w.pierces {
                r.flags |= flags::PIERCES;
            }
            if w.solve.is_some_and(|s| !s.converged) {
                r.flags |= flags::NOT_CONVERGED;
            }
            if w.fallback {
                r.flags |= flags::FALLBACK;
            }
        }
    });
    r
}

/// Results of a batch: row-major (pose, line) arrays.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Batch {
    /// Number of poses.
    pub n_poses: usize,
    /// Number of lines.
    pub n_lines: usize,
    /// Length per (pose, line), in the model's unit.
    pub lengths: Vec<f64>,
    /// Status code per (pose, line) ([`status_code`]).
    pub status: Vec<u8>,
    /// [`flags`] per (pose, line).
    pub flags: Vec<u8>,
    /// Moment arms per (pose, line, moment coordinate), empty when none were asked for.
    pub moment_arms: Vec<f64>,
    /// Number of moment coordinates.
    pub n_moments: usize,
}

impl Batch {
    fn zeros(n_poses: usize, n_lines: usize, n_moments: usize) -> Batch {
        let n = n_poses * n_lines;
        Batch {
            n_poses,
            n_lines,
            lengths: vec![0.0; n],
            status: vec![0; n],
            flags: vec![0; n],
            moment_arms: vec![0.0; n * n_moments],
            n_moments,
        }
    }
}

/// Every line at every pose of `poses` (row-major, `model.coordinates.len()` values a pose,
/// `n_poses` poses) on the f64 reference alone, with analytic moment arms about `moments`: the
/// oracle that the faster paths ([`Evaluator`]) are tested against.
pub fn evaluate_cpu(model: &Model, lines: &[Line], poses: &[f64], n_poses: usize, moments: &[usize]) -> Batch {
    let mut batch = Batch::zeros(n_poses, lines.len(), moments.len());
    let all: Vec<usize> = (0..lines.len()).collect();
    fill_cpu(model, lines, &LeanPlan::default(), &all, poses, moments, &mut batch);
    batch
}

/// Evaluates the lines of `lean` on the lean path and the lines `which` on the CPU reference
/// into `batch`, poses in parallel on the current rayon pool (all cores by default; the bench
/// runs it in a one-thread pool too). Moment arms always come from the reference.
fn fill_cpu(
    model: &Model,
    lines: &[Line],
    lean: &LeanPlan,
    which: &[usize],
    poses: &[f64],
    moments: &[usize],
    batch: &mut Batch,
) {
    if (which.is_empty() && lean.is_empty()) || batch.n_poses == 0 {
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
            |(scratch, cache): &mut (lean::Scratch, FrameCache), (k, (((lengths, status), flags), arms))| {
                let q = if n == 0 { &[][..] } else { &poses[k * n..(k + 1) * n] };
                let frames = cache.frames(model, q);
                let mut overflowed = Vec::new();
                lean.evaluate(frames, scratch, lengths, status, flags, &mut overflowed);
                if which.is_empty() && overflowed.is_empty() && m == 0 {
                    return;
                }
                let placed = place_obstacles(model, frames);
                let motions = if m > 0 { coordinate_motions(model, q, frames) } else { Vec::new() };
                for &l in which.iter().chain(&overflowed) {
                    let r = evaluate_line_placed(&lines[l], q, frames, &placed);
                    (lengths[l], status[l], flags[l]) = (r.length, status_code(r.status), r.flags);
                }
                if m > 0 {
                    for l in lean.lines().chain(which.iter().copied()) {
                        let a = moment_arms_placed(model, &lines[l], q, frames, &placed, &motions, moments);
                        arms[l * m..(l + 1) * m].copy_from_slice(&a);
                    }
                }
            },
        );
}

/// Where [`Evaluator`] runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DeviceChoice {
    /// A hardware GPU when one is found, else the CPU; a software adapter (lavapipe, llvmpipe)
    /// only when `MUSCLEWRAP_BACKEND` names its backend.
    Auto,
    /// The GPU, or an error when there is none.
    Gpu,
    /// The CPU only: the lean path ([`crate::lean`]) for lines over one sphere or cylinder, the
    /// f64 reference for the rest.
    Cpu,
}

/// Evaluations in a chunk on a software adapter (lavapipe, llvmpipe), which computes on the
/// host's cores and memory: chunks whose buffers stay in cache, and in memory the allocator
/// reuses rather than maps afresh, ran the lean path end to end 14 % faster on lavapipe than
/// chunks of 65,536 poses (40.6 against 47.0 ns/eval, 64 cylinder lines; 5 % on the K2 lines).
pub const SOFTWARE_CHUNK_EVALUATIONS: usize = 1 << 18;

/// The kernel the GPU lines run on.
enum Runner {
    /// Lengths and status only (shaders/lean.wgsl): runs without moment arms.
    Lean(Box<LeanRunner>),
    /// With moment arms (shaders/batch.wgsl).
    Full(Box<BatchRunner>),
}

impl Runner {
    fn max_poses(&self) -> usize {
        match self {
            Runner::Lean(r) => r.max_poses(),
            Runner::Full(r) => r.max_poses(),
        }
    }
}

struct GpuPart {
    ctx: GpuContext,
    runner: Runner,
    on_gpu: Vec<usize>,
    /// GPU results that came back non-finite and were evaluated again on the CPU.
    fallbacks: usize,
}

/// One chunk of a run: the poses and every line's results at them.
pub struct Chunk<'a> {
    /// Index of the chunk's first pose in the whole batch.
    pub first_pose: usize,
    /// The poses, row-major, radians.
    pub poses: &'a [f64],
    /// Results for every line.
    pub batch: Batch,
}

/// One entry point over CPU and GPU: lines whose obstacle set has a GPU kernel run there, the
/// others on the CPU reference in the same call, merged in line order.
pub struct Evaluator<'m> {
    model: &'m Model,
    lines: Vec<Line>,
    gpu: Option<GpuPart>,
    /// CPU lines over one sphere or cylinder (or none): the lean path.
    lean: LeanPlan,
    /// The other CPU lines: the reference.
    on_cpu: Vec<usize>,
    moments: Vec<usize>,
}

impl<'m> Evaluator<'m> {
    /// An evaluator of `lines` of `model`, with moment arms about the coordinates `moments`.
    /// With the GPU, the lines stay resident on it and chunks take at most `max_chunk_poses`
    /// poses (fewer where the device's limits say so).
    pub fn new(
        model: &'m Model,
        lines: Vec<Line>,
        choice: DeviceChoice,
        max_chunk_poses: usize,
        moments: &[usize],
    ) -> Result<Evaluator<'m>> {
        let moments = moments.to_vec();
        let ctx = match choice {
            DeviceChoice::Cpu => None,
            DeviceChoice::Auto => match GpuContext::from_env()? {
                // A software adapter runs the kernels on these same CPU cores, slower than the
                // CPU path (BENCHMARKS.md): auto takes it only when MUSCLEWRAP_BACKEND asks.
                Some(ctx)
                    if ctx.adapter.is_software()
                        && crate::gpu::BackendChoice::from_env()? == crate::gpu::BackendChoice::Auto =>
                {
                    eprintln!(
                        "musclewrap: {} is a software adapter, slower than the CPU path; evaluating on the CPU (--device gpu forces it)",
                        ctx.adapter
                    );
                    None
                }
                other => other,
            },
            DeviceChoice::Gpu => Some(GpuContext::from_env()?.ok_or_else(|| {
                Error::Gpu(
                    "no GPU adapter found (install mesa-vulkan-drivers for the software one, or use --device cpu)"
                        .into(),
                )
            })?),
        };
        let Some(ctx) = ctx else {
            return Ok(Evaluator::cpu_only(model, lines, moments));
        };
        // The GPU takes the lines with a closed form (Line::closed_form), the CPU the rest.
        let (on_gpu, on_cpu): (Vec<usize>, Vec<usize>) =
            (0..lines.len()).partition(|&i| lines[i].closed_form(model).is_some());
        let gpu_lines: Vec<Line> = on_gpu.iter().map(|&i| lines[i].clone()).collect();
        // A software adapter's chunks hold at most SOFTWARE_CHUNK_EVALUATIONS, and its buffers
        // (host memory) are sized for no more.
        let max_chunk_poses = match ctx.adapter.is_software() {
            true => max_chunk_poses.min(SOFTWARE_CHUNK_EVALUATIONS / gpu_lines.len().max(1)),
            false => max_chunk_poses,
        };
        let runner = match moments.is_empty() {
            true => LeanRunner::new(&ctx, model, &gpu_lines, max_chunk_poses.max(1)).map(|r| Runner::Lean(Box::new(r))),
            false => {
                let descs: Vec<_> = gpu_lines.iter().filter_map(|l| batch::gpu_line(model, l)).collect();
                BatchRunner::new(&ctx, model, &descs, max_chunk_poses.max(1), false, &moments)
                    .map(|r| Runner::Full(Box::new(r)))
            }
        };
        let runner = match runner {
            Ok(r) => r,
            // Auto falls back to the CPU when the GPU cannot take the model.
            Err(e) if choice == DeviceChoice::Auto => {
                eprintln!("musclewrap: the GPU cannot take this model ({e}); evaluating on the CPU");
                return Ok(Evaluator::cpu_only(model, lines, moments));
            }
            Err(e) => return Err(e),
        };
        let (lean, on_cpu) = LeanPlan::new(model, &lines, &on_cpu);
        if !on_cpu.is_empty() {
            let conditional = |l: &Line| {
                l.elements.iter().any(|e| matches!(e, crate::model::LineElement::Point(p) if p.condition.is_some()))
            };
            let mut kinds: Vec<String> =
                on_cpu
                    .iter()
                    .map(|&l| {
                        if conditional(&lines[l]) {
                            "conditional via point".into()
                        } else {
                            lines[l].obstacle_set(model)
                        }
                    })
                    .collect();
            kinds.sort();
            kinds.dedup();
            eprintln!(
                "musclewrap: {} of {} lines have no GPU kernel ({}): they run on the CPU reference",
                on_cpu.len(),
                lines.len(),
                kinds.join(", ")
            );
        }
        Ok(Evaluator { model, lines, gpu: Some(GpuPart { ctx, runner, on_gpu, fallbacks: 0 }), lean, on_cpu, moments })
    }

    fn cpu_only(model: &'m Model, lines: Vec<Line>, moments: Vec<usize>) -> Evaluator<'m> {
        let all: Vec<usize> = (0..lines.len()).collect();
        let (lean, on_cpu) = LeanPlan::new(model, &lines, &all);
        Evaluator { model, lines, gpu: None, lean, on_cpu, moments }
    }

    /// The lines evaluated.
    pub fn lines(&self) -> &[Line] {
        &self.lines
    }

    /// The adapter the GPU lines run on, if any.
    pub fn adapter(&self) -> Option<&AdapterSummary> {
        self.gpu.as_ref().map(|g| &g.ctx.adapter)
    }

    /// For each line, whether it runs on the GPU.
    pub fn on_gpu(&self) -> Vec<bool> {
        let mut v = vec![false; self.lines.len()];
        if let Some(g) = &self.gpu {
            for &i in &g.on_gpu {
                v[i] = true;
            }
        }
        v
    }

    /// The most poses a chunk holds: `wanted`, within the GPU's limits (on a software adapter at
    /// most [`SOFTWARE_CHUNK_EVALUATIONS`] evaluations: [`Evaluator::new`] sizes its runner so).
    pub fn chunk_poses(&self, wanted: usize) -> usize {
        self.gpu.as_ref().map_or(wanted, |g| g.runner.max_poses().min(wanted)).max(1)
    }

    /// How many GPU results so far came back non-finite (a length or a moment arm) and were
    /// evaluated again on the CPU reference; 0 on the CPU.
    pub fn gpu_fallbacks(&self) -> usize {
        self.gpu.as_ref().map_or(0, |g| g.fallbacks)
    }

    /// The kernel the GPU lines run on: `"lean"` (lengths and status) or `"full"` (with
    /// moment arms); `None` on the CPU.
    pub fn gpu_kernel(&self) -> Option<&'static str> {
        self.gpu.as_ref().map(|g| match g.runner {
            Runner::Lean(_) => "lean",
            Runner::Full(_) => "full",
        })
    }

    /// Evaluates every pose of `source`, chunk by chunk (at most `chunk_poses` poses each), and
    /// hands each chunk to `sink` in order. On the GPU two chunks are in flight: one computes
    /// while the CPU lines of the previous one are evaluated and its results read back.
    /// Returns the number of poses.
    pub fn run(
        &mut self,
        source: &mut PoseSource,
        chunk_poses: usize,
        mut sink: impl FnMut(Chunk<'_>) -> Result<()>,
    ) -> Result<usize> {
        let chunk_poses = self.chunk_poses(chunk_poses);
        let n = self.model.coordinates.len();
        let mut next_first = 0;
        let mut in_flight: std::collections::VecDeque<(usize, usize, Vec<f64>)> = Default::default();
        loop {
            let mut poses = Vec::with_capacity(chunk_poses * n);
            let got = source.next_chunk(n, chunk_poses, &mut poses)?;
            if got > 0 {
                match &mut self.gpu {
                    Some(g) => {
                        let model = self.model;
                        match &mut g.runner {
                            Runner::Lean(r) => r.start(&g.ctx, model, &poses, got)?,
                            Runner::Full(r) => {
                                let per_pose = model.bodies.len();
                                let mut frames = vec![Frame::IDENTITY; got * per_pose];
                                frames.par_chunks_mut(per_pose.max(1)).enumerate().for_each_init(
                                    FrameCache::default,
                                    |cache, (k, out)| {
                                        out.copy_from_slice(cache.frames(model, &poses[k * n..(k + 1) * n]))
                                    },
                                );
                                // The full kernel runs only for moment arms: every pose's motions.
                                let motions: Vec<_> = (0..got)
                                    .into_par_iter()
                                    .map(|k| {
                                        let f = &frames[k * per_pose..(k + 1) * per_pose];
                                        coordinate_motions(model, &poses[k * n..(k + 1) * n], f)
                                    })
                                    .collect();
                                r.start(&g.ctx, &frames, &motions)?
                            }
                        }
                        in_flight.push_back((next_first, got, poses));
                    }
                    None => {
                        let mut batch = Batch::zeros(got, self.lines.len(), self.moments.len());
                        fill_cpu(self.model, &self.lines, &self.lean, &self.on_cpu, &poses, &self.moments, &mut batch);
                        sink(Chunk { first_pose: next_first, poses: &poses, batch })?;
                    }
                }
                next_first += got;
            }
            let drain = got == 0 || in_flight.len() == 2;
            if drain {
                if let Some((first, count, poses)) = in_flight.pop_front() {
                    let batch = self.finish_chunk(&poses, count)?;
                    sink(Chunk { first_pose: first, poses: &poses, batch })?;
                }
            }
            if got == 0 && in_flight.is_empty() {
                return Ok(next_first);
            }
        }
    }

    /// The CPU lines of the oldest GPU chunk (while the GPU works), then its GPU results, merged.
    fn finish_chunk(&mut self, poses: &[f64], n_poses: usize) -> Result<Batch> {
        let n_lines = self.lines.len();
        let n_m = self.moments.len();
        let mut batch = Batch::zeros(n_poses, n_lines, n_m);
        fill_cpu(self.model, &self.lines, &self.lean, &self.on_cpu, poses, &self.moments, &mut batch);
        let g = self.gpu.as_mut().expect("GPU chunks exist only with a GPU");
        let missing = || Error::Gpu("a chunk went missing".into());
        let wrong = |n: usize| Error::Gpu(format!("chunk of {n} poses came back for {n_poses}"));
        let (model, lines, moments, on_gpu) = (self.model, &self.lines, &self.moments, &g.on_gpu);
        let n_c = model.coordinates.len();
        let out = match &mut g.runner {
            // The lean kernel's answers go straight from the mapped buffers into the batch;
            // the few that are not finite are evaluated again here.
            Runner::Lean(r) => {
                let outputs = LineOutputs {
                    n_lines,
                    columns: on_gpu,
                    lengths: &mut batch.lengths,
                    status: &mut batch.status,
                    flags: &mut batch.flags,
                };
                let Finished { n_poses: n, not_finite } = r.finish_into(&g.ctx, outputs)?.ok_or_else(missing)?;
                if n != n_poses {
                    return Err(wrong(n));
                }
                for &(k, l) in &not_finite {
                    let q = &poses[k * n_c..(k + 1) * n_c];
                    let r = evaluate_line(model, &lines[l], q, &body_frames(model, q));
                    let i = k * n_lines + l;
                    (batch.lengths[i], batch.status[i], batch.flags[i]) = (r.length, status_code(r.status), r.flags);
                }
                g.fallbacks += not_finite.len();
                return Ok(batch);
            }
            Runner::Full(r) => r.finish(&g.ctx)?.ok_or_else(missing)?,
        };
        if out.n_poses != n_poses {
            return Err(wrong(out.n_poses));
        }
        // The full kernel's answers with their moment arms (it runs only when moment arms are
        // asked for: n_m ≥ 1) into the batch, poses in parallel (on a fast GPU this merge, not
        // the kernel, bounds the whole run).
        let m = on_gpu.len();
        if m == 0 {
            return Ok(batch);
        }
        let fallbacks: usize = batch
            .lengths
            .par_chunks_mut(n_lines)
            .zip(batch.status.par_chunks_mut(n_lines))
            .zip(batch.flags.par_chunks_mut(n_lines))
            .zip(batch.moment_arms.par_chunks_mut(n_lines * n_m))
            .enumerate()
            .map(|(k, (((lengths, status), flags), arms_out))| {
                let mut redone = 0;
                for (j, &l) in on_gpu.iter().enumerate() {
                    let (length, word) = (out.lengths[k * m + j], out.status[k * m + j]);
                    // No NaN leaves unflagged: a non-finite GPU answer is re-evaluated on the CPU.
                    let arms = &out.moments[(k * m + j) * n_m..(k * m + j + 1) * n_m];
                    let dst = &mut arms_out[l * n_m..(l + 1) * n_m];
                    if length.is_finite() && arms.iter().all(|a| a.is_finite()) {
                        lengths[l] = length;
                        status[l] = (word & 0xff) as u8;
                        flags[l] = (word >> 8) as u8;
                        for (d, a) in dst.iter_mut().zip(arms) {
                            *d = *a as f64;
                        }
                    } else {
                        redone += 1;
                        let q = &poses[k * n_c..(k + 1) * n_c];
                        let frames = body_frames(model, q);
                        let r = evaluate_line(model, &lines[l], q, &frames);
                        lengths[l] = r.length;
                        status[l] = status_code(r.status);
                        flags[l] = r.flags;
                        dst.copy_from_slice(&moment_arms(model, &lines[l], q, &frames, moments));
                    }
                }
                redone
            })
            .sum();
        g.fallbacks += fallbacks;
        Ok(batch)
    }
}
