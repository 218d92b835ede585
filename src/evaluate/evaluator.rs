//! One entry point over CPU and GPU, [`Evaluator`]: the closed-form lines ([`super::plan`]) run
//! on the GPU when there is one, else on the CPU batch path; the others on the f64 reference in
//! the same call; the answers merged in line order, chunk by chunk. It prints nothing: what the
//! caller should know (a software adapter passed by, lines without a GPU kernel) it keeps as
//! [`Evaluator::notes`].

use rayon::prelude::*;

use super::batch::{Batch, Chunk};
use super::cpu::{self, CpuPlan};
use super::gpu::full::FullRunner;
use super::gpu::lean::LeanRunner;
use super::gpu::{AdapterSummary, BackendChoice, Finished, GpuContext, LineOutputs};
use super::moment_arm::{moment_arms_placed, About};
use super::plan::Plan;
use super::reference::evaluate_line;
use crate::error::{Error, Result};
use crate::kinematics::rhythm::RhythmPose;
use crate::kinematics::{body_frames, complete_pose, place_obstacles, PoseRule};
use crate::model::{Line, LineElement, Model};
use crate::poses::PoseSource;

/// Where [`Evaluator`] runs.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum DeviceChoice {
    /// A hardware GPU when one is found, else the CPU; a software adapter (lavapipe, llvmpipe)
    /// only when `MUSCLEWRAP_BACKEND` names its backend.
    Auto,
    /// The GPU, or an error when there is none.
    Gpu,
    /// The CPU only: the CPU batch path ([`super::cpu`]) for lines over one sphere or cylinder, the
    /// f64 reference for the rest.
    Cpu,
}

/// Evaluations in a chunk on a software adapter (lavapipe, llvmpipe), which computes on the
/// host's cores and memory: chunks whose buffers stay in cache, and in memory the allocator
/// reuses rather than maps afresh, ran the lean path end to end 14 % faster on lavapipe than
/// chunks of 65,536 poses (40.6 against 47.0 ns/eval, 64 cylinder lines; 5 % on the K2 lines).
pub const SOFTWARE_CHUNK_EVALUATIONS: usize = 1 << 18;

/// Poses of a run's first chunk ([`Evaluator::run`]), and the seconds of work its later chunks
/// aim at.
const FIRST_CHUNK_POSES: usize = 256;
const CHUNK_SECONDS: f64 = 0.25;

/// The kernel the GPU lines run on.
enum Runner {
    /// Lengths and status only (shaders/lean.wgsl): runs without moment arms.
    Lean(Box<LeanRunner>),
    /// With moment arms (shaders/full.wgsl).
    Full(Box<FullRunner>),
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
    /// GPU results that came back non-finite or outside what f32 holds, evaluated again on the
    /// CPU.
    fallbacks: usize,
}

/// One entry point over CPU and GPU: lines whose obstacle set has a GPU kernel run there, the
/// others on the CPU reference in the same call, merged in line order.
pub struct Evaluator<'m> {
    model: &'m Model,
    lines: Vec<Line>,
    gpu: Option<GpuPart>,
    /// The lines on the GPU, when there is one.
    on_gpu: Vec<usize>,
    /// The closed-form lines on the CPU (none when there is a GPU).
    cpu: CpuPlan,
    /// The other lines: the reference.
    on_reference: Vec<usize>,
    moments: Vec<usize>,
    /// Moment arms as partial derivatives (joint moment arms) rather than total ones.
    partial: bool,
    /// Chunks of a run start small and grow to a quarter second of work ([`Evaluator::run`]).
    progressive: bool,
    /// How poses are completed: the coordinates the source gives.
    rule: PoseRule,
    /// What the rhythm came to over the poses so far.
    rhythm: RhythmStats,
    notes: Vec<String>,
}

/// What a model's shoulder rhythm came to over the poses an [`Evaluator`] completed.
#[derive(Clone, Copy, Debug, Default, PartialEq, serde::Serialize, serde::Deserialize)]
pub struct RhythmStats {
    /// Poses the rhythm computed.
    pub poses: usize,
    /// The largest distance of TS and of AI from its ellipsoid (the model's unit).
    pub max_distance: [f64; 2],
    /// The largest turn the contact gave the scapula away from the regression (degrees).
    pub max_adjustment_degrees: f64,
    /// Poses whose contact solve did not converge.
    pub not_converged: usize,
    /// The largest error of the kept ligament's length (the model's unit).
    pub max_keep_error: f64,
}

impl RhythmStats {
    /// The stats of `self`'s poses and `other`'s together (the shards of a merge).
    pub fn join(&self, other: &RhythmStats) -> RhythmStats {
        RhythmStats {
            poses: self.poses + other.poses,
            max_distance: [
                self.max_distance[0].max(other.max_distance[0]),
                self.max_distance[1].max(other.max_distance[1]),
            ],
            max_adjustment_degrees: self.max_adjustment_degrees.max(other.max_adjustment_degrees),
            not_converged: self.not_converged + other.not_converged,
            max_keep_error: self.max_keep_error.max(other.max_keep_error),
        }
    }

    fn add(&mut self, p: &RhythmPose) {
        self.poses += 1;
        for (m, d) in self.max_distance.iter_mut().zip(p.distances) {
            *m = m.max(d);
        }
        self.max_adjustment_degrees = self.max_adjustment_degrees.max(p.adjustment.to_degrees());
        self.not_converged += usize::from(!p.converged);
        self.max_keep_error = self.max_keep_error.max(p.keep_error);
    }
}

impl<'m> Evaluator<'m> {
    /// An evaluator of `lines` of `model`, with moment arms about the coordinates `moments`.
    /// With the GPU (the process's one device, [`GpuContext::shared_from_env`], opened by the
    /// first evaluator that needs it), the lines stay resident on it and chunks take at most
    /// `max_chunk_poses` poses (fewer where the device's limits say so).
    pub fn new(
        model: &'m Model,
        lines: Vec<Line>,
        choice: DeviceChoice,
        max_chunk_poses: usize,
        moments: &[usize],
    ) -> Result<Evaluator<'m>> {
        let all: Vec<usize> = (0..lines.len()).collect();
        let (plan, rest) = Plan::new(model, &lines, &all);
        let mut ev = Evaluator {
            model,
            lines,
            gpu: None,
            on_gpu: Vec::new(),
            cpu: CpuPlan::default(),
            on_reference: rest,
            moments: moments.to_vec(),
            partial: false,
            progressive: false,
            rule: PoseRule::new(model, moments),
            rhythm: RhythmStats::default(),
            notes: Vec::new(),
        };
        let ctx = match choice {
            DeviceChoice::Cpu => None,
            DeviceChoice::Auto => match GpuContext::shared_from_env()? {
                // A software adapter runs the kernels on these same CPU cores, slower than the
                // CPU path (BENCHMARKS.md): auto takes it only when MUSCLEWRAP_BACKEND asks.
                Some(ctx) if ctx.adapter.is_software() && BackendChoice::from_env()? == BackendChoice::Auto => {
                    ev.notes.push(format!(
                        "{} is a software adapter, slower than the CPU path; evaluating on the CPU (--device gpu forces it)",
                        ctx.adapter
                    ));
                    None
                }
                other => other,
            },
            DeviceChoice::Gpu => Some(GpuContext::shared_from_env()?.ok_or_else(|| {
                Error::Gpu(
                    "no GPU adapter found (install mesa-vulkan-drivers for the software one, or use --device cpu)"
                        .into(),
                )
            })?),
        };
        let Some(ctx) = ctx else {
            ev.cpu = CpuPlan::new(&plan);
            return Ok(ev);
        };
        // A software adapter's chunks hold at most SOFTWARE_CHUNK_EVALUATIONS, and its buffers
        // (host memory) are sized for no more.
        let max_chunk_poses = match ctx.adapter.is_software() {
            true => max_chunk_poses.min(SOFTWARE_CHUNK_EVALUATIONS / plan.lines.len().max(1)),
            false => max_chunk_poses,
        }
        .max(1);
        let runner = match ev.moments.is_empty() {
            true => LeanRunner::new(&ctx, &plan, max_chunk_poses).map(|r| Runner::Lean(Box::new(r))),
            false => {
                FullRunner::new(&ctx, model, &plan, max_chunk_poses, &ev.moments).map(|r| Runner::Full(Box::new(r)))
            }
        };
        match runner {
            Ok(runner) => {
                ev.on_gpu = plan.lines.iter().map(|l| l.line).collect();
                ev.gpu = Some(GpuPart { ctx, runner, fallbacks: 0 });
                if !ev.on_reference.is_empty() {
                    ev.notes.push(ev.reference_note());
                }
            }
            // Auto falls back to the CPU when the GPU cannot take the model.
            Err(e) if choice == DeviceChoice::Auto => {
                ev.notes.push(format!("the GPU cannot take this model ({e}); evaluating on the CPU"));
                ev.cpu = CpuPlan::new(&plan);
            }
            Err(e) => return Err(e),
        }
        Ok(ev)
    }

    /// What the lines without a GPU kernel are, for the note that says so.
    fn reference_note(&self) -> String {
        let conditional =
            |l: &Line| l.elements.iter().any(|e| matches!(e, LineElement::Point(p) if p.condition.is_some()));
        let mut kinds: Vec<String> = self
            .on_reference
            .iter()
            .map(|&l| match conditional(&self.lines[l]) {
                true => "conditional via point".into(),
                false => self.lines[l].obstacle_set(self.model),
            })
            .collect();
        kinds.sort();
        kinds.dedup();
        format!(
            "{} of {} lines have no GPU kernel ({}): they run on the CPU reference",
            self.on_reference.len(),
            self.lines.len(),
            kinds.join(", ")
        )
    }

    /// Poses are completed as a source giving the coordinates `given` has them
    /// ([`complete_pose`]); by default, as one giving the moment-arm coordinates.
    pub fn with_given(mut self, given: &[usize]) -> Self {
        self.rule = PoseRule::new(self.model, given);
        self
    }

    /// Moment arms as partial derivatives, −∂L/∂q with every other coordinate held (a
    /// rhythm's driver: 0), rather than total ones along couplers and the rhythm.
    pub fn with_partial_moment_arms(mut self) -> Self {
        self.partial = true;
        if let Some(GpuPart { runner: Runner::Full(r), .. }) = self.gpu.as_mut() {
            r.set_partial(true);
        }
        self
    }

    /// Chunks of [`Evaluator::run`] start at 256 poses and grow to about a quarter second of
    /// work each (at most the run's `chunk_poses`), for a caller that shows progress.
    pub fn with_progressive_chunks(mut self) -> Self {
        self.progressive = true;
        self
    }

    /// Whether the model's rhythm computes its coordinates at every pose (the poses give a
    /// driver).
    pub fn drives_rhythm(&self) -> bool {
        self.rule.drives()
    }

    /// What the model's rhythm came to over the poses so far (`None` where it never ran).
    pub fn rhythm_stats(&self) -> Option<RhythmStats> {
        (self.rhythm.poses > 0).then_some(self.rhythm)
    }

    /// What the caller should know about where the lines run, one sentence each.
    pub fn notes(&self) -> &[String] {
        &self.notes
    }

    /// The lines evaluated.
    pub fn lines(&self) -> &[Line] {
        &self.lines
    }

    /// The model evaluated.
    pub fn model(&self) -> &'m Model {
        self.model
    }

    /// The coordinates moment arms are taken about.
    pub fn moment_coordinates(&self) -> &[usize] {
        &self.moments
    }

    /// The adapter the GPU lines run on, if any.
    pub fn adapter(&self) -> Option<&AdapterSummary> {
        self.gpu.as_ref().map(|g| &g.ctx.adapter)
    }

    /// For each line, whether it runs on the GPU.
    pub fn on_gpu(&self) -> Vec<bool> {
        let mut v = vec![false; self.lines.len()];
        for &i in &self.on_gpu {
            v[i] = true;
        }
        v
    }

    /// The most poses a chunk holds: `wanted`, within the GPU's limits (on a software adapter at
    /// most [`SOFTWARE_CHUNK_EVALUATIONS`] evaluations: [`Evaluator::new`] sizes its runner so).
    pub fn chunk_poses(&self, wanted: usize) -> usize {
        self.gpu.as_ref().map_or(wanted, |g| g.runner.max_poses().min(wanted)).max(1)
    }

    /// How many GPU results so far came back non-finite (a length or a moment arm) or outside
    /// what f32 holds ([`super::gpu::GPU_FAR`], [`super::gpu::GPU_NEAR`]) and were evaluated
    /// again on the CPU reference; 0 on the CPU.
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
    /// hands each chunk to `sink` in order, each pose first made what the model allows
    /// ([`complete_pose`]; the chunk's poses are the completed ones). On the GPU two chunks are in flight: one computes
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
        // With progressive chunks, they start small and grow to about CHUNK_SECONDS of work
        // each (at most `chunk_poses`), so that the caller hears of progress within a second
        // or so however slow a pose is; a pose's answer does not depend on its chunk.
        let first = if self.progressive { FIRST_CHUNK_POSES } else { chunk_poses };
        let mut size = chunk_poses.min(first);
        let mut next_first = 0;
        let mut in_flight: std::collections::VecDeque<(usize, usize, Vec<f64>, Vec<RhythmPose>)> = Default::default();
        loop {
            let started = std::time::Instant::now();
            let mut poses = Vec::with_capacity(size * n);
            let got = source.next_chunk(n, size, &mut poses)?;
            let mut rhythm = Vec::new();
            if self.model.constrains_poses() && n > 0 {
                // Locked coordinates at their defaults, the rhythm, couplers' dependents; the
                // poses in parallel (the rhythm's solves take tens of microseconds a pose).
                let (model, rule) = (self.model, &self.rule);
                rhythm = poses.par_chunks_exact_mut(n).filter_map(|q| complete_pose(model, rule, q)).collect();
                rhythm.iter().for_each(|p| self.rhythm.add(p));
            }
            if got > 0 {
                if self.gpu.is_some() {
                    self.start_chunk(&poses, got)?;
                    in_flight.push_back((next_first, got, poses, rhythm));
                } else {
                    let batch = self.evaluate_on_cpu(&poses, got);
                    sink(Chunk { first_pose: next_first, poses: &poses, batch, rhythm: &rhythm })?;
                }
                next_first += got;
            }
            let drain = got == 0 || in_flight.len() == 2;
            if drain {
                if let Some((first, count, poses, rhythm)) = in_flight.pop_front() {
                    let batch = self.finish_chunk(&poses, count)?;
                    sink(Chunk { first_pose: first, poses: &poses, batch, rhythm: &rhythm })?;
                }
            }
            if got > 0 && self.progressive {
                let per_pose = started.elapsed().as_secs_f64() / got as f64;
                let wanted = if per_pose > 0.0 { (CHUNK_SECONDS / per_pose) as usize } else { chunk_poses };
                size = wanted.clamp(FIRST_CHUNK_POSES.min(chunk_poses), chunk_poses);
            }
            if got == 0 && in_flight.is_empty() {
                return Ok(next_first);
            }
        }
    }

    /// Every line at the `n_poses` poses of `poses` (row-major, radians), at once.
    pub fn evaluate(&mut self, poses: &[f64], n_poses: usize) -> Result<Batch> {
        if self.gpu.is_none() || n_poses == 0 {
            return Ok(self.evaluate_on_cpu(poses, n_poses));
        }
        let (n, step) = (self.model.coordinates.len(), self.chunk_poses(n_poses));
        let mut batch = Batch::zeros(n_poses, self.lines.len(), self.moments.len());
        for first in (0..n_poses).step_by(step) {
            let count = step.min(n_poses - first);
            let chunk = &poses[first * n..(first + count) * n];
            self.start_chunk(chunk, count)?;
            let part = self.finish_chunk(chunk, count)?;
            let (a, b) = (first * self.lines.len(), (first + count) * self.lines.len());
            batch.lengths[a..b].copy_from_slice(&part.lengths);
            batch.status[a..b].copy_from_slice(&part.status);
            batch.flags[a..b].copy_from_slice(&part.flags);
            let m = self.moments.len();
            batch.moment_arms[a * m..b * m].copy_from_slice(&part.moment_arms);
        }
        Ok(batch)
    }

    /// A chunk on the CPU alone.
    fn evaluate_on_cpu(&self, poses: &[f64], n_poses: usize) -> Batch {
        let mut batch = Batch::zeros(n_poses, self.lines.len(), self.moments.len());
        let about = About { coordinates: &self.moments, partial: self.partial };
        cpu::fill(self.model, &self.lines, &self.cpu, &self.on_reference, poses, about, &mut batch);
        batch
    }

    /// Starts a chunk on the GPU.
    fn start_chunk(&mut self, poses: &[f64], n_poses: usize) -> Result<()> {
        let g = self.gpu.as_mut().expect("GPU chunks exist only with a GPU");
        match &mut g.runner {
            Runner::Lean(r) => r.start(&g.ctx, self.model, poses, n_poses),
            Runner::Full(r) => r.start(&g.ctx, self.model, poses, n_poses),
        }
    }

    /// The CPU lines of the oldest GPU chunk (while the GPU works), then its GPU results, merged;
    /// the GPU's answers that are not finite (a length, or with the full kernel a moment arm)
    /// evaluated again on the reference: no NaN leaves unflagged.
    fn finish_chunk(&mut self, poses: &[f64], n_poses: usize) -> Result<Batch> {
        let mut batch = self.evaluate_on_cpu(poses, n_poses);
        let g = self.gpu.as_mut().expect("GPU chunks exist only with a GPU");
        let outputs = LineOutputs {
            n_lines: batch.n_lines,
            lengths: &mut batch.lengths,
            status: &mut batch.status,
            flags: &mut batch.flags,
            moment_arms: &mut batch.moment_arms,
        };
        let finished = match &mut g.runner {
            Runner::Lean(r) => r.finish_into(&g.ctx, outputs)?,
            Runner::Full(r) => r.finish_into(&g.ctx, outputs)?,
        };
        let Finished { n_poses: n, redo } = finished.ok_or_else(|| Error::Gpu("a chunk went missing".into()))?;
        if n != n_poses {
            return Err(Error::Gpu(format!("chunk of {n} poses came back for {n_poses}")));
        }
        let (model, n_lines, m) = (self.model, batch.n_lines, self.moments.len());
        let n_c = model.coordinates.len();
        for &(k, l) in &redo {
            let q = &poses[k * n_c..(k + 1) * n_c];
            let frames = body_frames(model, q);
            let r = evaluate_line(model, &self.lines[l], q, &frames);
            let i = k * n_lines + l;
            (batch.lengths[i], batch.status[i], batch.flags[i]) = (r.length, r.status.code(), r.flags);
            if m > 0 {
                let about = About { coordinates: &self.moments, partial: self.partial };
                let placed = place_obstacles(model, &frames);
                let motions = about.motions(model, q, &frames);
                let arms = moment_arms_placed(model, &self.lines[l], q, &frames, &placed, &motions, &self.moments);
                batch.moment_arms[i * m..(i + 1) * m].copy_from_slice(&arms);
            }
        }
        g.fallbacks += redo.len();
        Ok(batch)
    }
}
