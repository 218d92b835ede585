//! The full batch kernel's host side (`shaders/full.wgsl`): lengths, status and moment arms of
//! the closed-form plan's lines, one invocation per (pose, line). The lines stay resident; per
//! chunk of poses the host uploads the body frames and the motions of the moment coordinates,
//! and two sets of buffers are in flight, so that one chunk computes while the previous one is
//! read back. The evaluator takes it when moment arms are wanted, the lean kernel
//! ([`super::lean`]) otherwise.

use nalgebra::Vector3;
use rayon::prelude::*;
use wgpu::util::DeviceExt;

use super::layout::{kind_code, vec4, GpuFrame, GpuLine, GpuMotion, GpuParams, GpuPoint, MAX_MOMENTS, NO_OBSTACLE};
use super::{shaders, Finished, GpuContext, InFlight, LineOutputs};
use crate::codes::{split_word, GPU_RECHECK};
use crate::error::{Error, Result};
use crate::evaluate::batch::Batch;
use crate::evaluate::moment_arm::About;
use crate::evaluate::plan::{Plan, PlannedLine};
use crate::frame::Frame;
use crate::kinematics::{moves_with, CoordinateMotion, FrameCache};
use crate::model::Model;

/// The GPU description of a planned line: its points and its wrap.
fn gpu_line(line: &PlannedLine) -> (GpuLine, Vec<GpuPoint>) {
    let points: Vec<GpuPoint> =
        line.form.points.iter().map(|(body, p)| GpuPoint { p: vec4(p), body: *body as u32, _pad: [0; 3] }).collect();
    let mut desc = GpuLine { wrap_after: NO_OBSTACLE, kind: kind_code(None), ..GpuLine::default() };
    if let Some(w) = line.form.wrap {
        desc.kind = kind_code(Some(w.kind));
        desc.radius = w.radius as f32;
        desc.frame = GpuFrame::from(&w.frame);
        desc.obstacle_body = w.body as u32;
        desc.wrap_after = w.after as u32;
    }
    desc.n_points = points.len() as u32;
    (desc, points)
}

struct Slot {
    params: wgpu::Buffer,
    bodies: wgpu::Buffer,
    motions: wgpu::Buffer,
    length: wgpu::Buffer,
    status: wgpu::Buffer,
    moments: wgpu::Buffer,
    read_length: wgpu::Buffer,
    read_status: wgpu::Buffer,
    read_moments: wgpu::Buffer,
    bind: wgpu::BindGroup,
}

/// The resident lines and points, and each body's mask of the moment coordinates that move it.
struct Resident {
    lines: wgpu::Buffer,
    points: wgpu::Buffer,
    masks: wgpu::Buffer,
}

/// The resident model and two buffer sets for the full kernel.
pub struct FullRunner {
    pipeline: wgpu::ComputePipeline,
    slots: InFlight<Slot>,
    /// The column of each line in the outputs (its index among the evaluated lines).
    columns: Vec<usize>,
    n_bodies: usize,
    max_poses: usize,
    moment_coordinates: Vec<usize>,
    /// Moment arms as partial derivatives (each coordinate's own joint alone).
    partial: bool,
    /// The body frames and coordinate motions of the chunk being started, kept between chunks.
    frames: Vec<GpuFrame>,
    motions: Vec<GpuMotion>,
}

impl FullRunner {
    /// Uploads the lines of `plan` and sizes chunks of at most `max_poses` poses to the
    /// device's limits; moment arms are taken about `moment_coordinates` (at most
    /// [`MAX_MOMENTS`]).
    pub fn new(
        ctx: &GpuContext,
        model: &Model,
        plan: &Plan,
        max_poses: usize,
        moment_coordinates: &[usize],
    ) -> Result<FullRunner> {
        let n_m = moment_coordinates.len();
        if n_m > MAX_MOMENTS {
            return Err(Error::Gpu(format!("moment arms about {n_m} coordinates (the kernel takes {MAX_MOMENTS})")));
        }
        let (n_lines, n_bodies) = (plan.lines.len(), model.bodies.len());
        let binding = ctx.max_storage_binding();
        if (n_lines.max(1) as u64) * 32 > binding {
            return Err(Error::Gpu(format!("{n_lines} lines do not fit one storage binding of {binding} bytes")));
        }
        let per_pose_out = (n_lines.max(1) * (4 * n_m).max(4)) as u64;
        let per_pose_in =
            (n_bodies * std::mem::size_of::<GpuFrame>()).max(n_m * n_bodies * std::mem::size_of::<GpuMotion>()) as u64;
        let by_binding = (binding / per_pose_out.max(per_pose_in)).max(1) as usize;
        let by_dispatch =
            (ctx.limits.max_compute_workgroups_per_dimension as usize).pow(2).saturating_mul(64) / n_lines.max(1);
        let max_poses = max_poses.min(by_binding).min(by_dispatch).max(1);
        let pipeline = ctx.pipeline(&shaders::full(), "evaluate")?;
        let resident = Self::resident(ctx, model, plan, moment_coordinates);
        let make_slot = |k| Self::slot(ctx, &pipeline, &resident, k, max_poses, n_lines, per_pose_in, n_m);
        let slots =
            ctx.validated("setting up the full kernel's buffers", || InFlight::new(make_slot(0), make_slot(1)))?;
        Ok(FullRunner {
            pipeline,
            slots,
            columns: plan.lines.iter().map(|l| l.line).collect(),
            n_bodies,
            max_poses,
            moment_coordinates: moment_coordinates.to_vec(),
            partial: false,
            frames: Vec::new(),
            motions: Vec::new(),
        })
    }

    /// The buffers that stay on the GPU: the lines, their points and the bodies' masks.
    fn resident(ctx: &GpuContext, model: &Model, plan: &Plan, moment_coordinates: &[usize]) -> Resident {
        // Bit k of a body's mask: moment coordinate k moves it (a joint above it among the
        // joints the coordinate moves: its own, a coupler's, a rhythm's).
        let moved = moved_joints(model, moment_coordinates);
        let masks: Vec<u32> = (0..model.bodies.len())
            .map(|b| {
                moved
                    .iter()
                    .enumerate()
                    .filter(|(_, joints)| joints.iter().any(|&j| moves_with(model, b, j)))
                    .fold(0u32, |m, (k, _)| m | (1 << k))
            })
            .collect();
        let mut descs = Vec::with_capacity(plan.lines.len());
        let mut points = Vec::new();
        for (mut d, p) in plan.lines.iter().map(gpu_line) {
            d.first_point = points.len() as u32;
            points.extend_from_slice(&p);
            descs.push(d);
        }
        // Storage bindings may not be empty.
        if descs.is_empty() {
            descs.push(GpuLine::default());
        }
        if points.is_empty() {
            points.push(GpuPoint::default());
        }
        let storage = |label: &str, contents: &[u8]| {
            ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage: wgpu::BufferUsages::STORAGE,
            })
        };
        Resident {
            lines: storage("lines", bytemuck::cast_slice(&descs)),
            points: storage("points", bytemuck::cast_slice(&points)),
            masks: storage("body masks", bytemuck::cast_slice(&masks)),
        }
    }

    /// One buffer set for chunks of at most `max_poses` poses.
    #[allow(clippy::too_many_arguments)]
    fn slot(
        ctx: &GpuContext,
        pipeline: &wgpu::ComputePipeline,
        resident: &Resident,
        k: usize,
        max_poses: usize,
        n_lines: usize,
        per_pose_in: u64,
        n_m: usize,
    ) -> Slot {
        let buffer = |label: &str, size: u64, usage: wgpu::BufferUsages| {
            ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                // Never below the largest element (64-byte frames): an empty binding is invalid.
                size: size.max(64),
                usage,
                mapped_at_creation: false,
            })
        };
        let evals = (max_poses * n_lines.max(1)) as u64;
        let input = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST;
        let out = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC;
        let read = wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST;
        let params = buffer("params", 16, wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST);
        let bodies = buffer("bodies", max_poses as u64 * per_pose_in, input);
        let motions = buffer("motions", max_poses as u64 * per_pose_in, input);
        let (length, status, moments) = (
            buffer("lengths", evals * 4, out),
            buffer("status", evals * 4, out),
            buffer("moments", evals * 4 * n_m as u64, out),
        );
        let (read_length, read_status, read_moments) = (
            buffer("read lengths", evals * 4, read),
            buffer("read status", evals * 4, read),
            buffer("read moments", evals * 4 * n_m as u64, read),
        );
        let bind = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some(if k == 0 { "full 0" } else { "full 1" }),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: params.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: resident.lines.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 2, resource: resident.points.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 3, resource: bodies.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 4, resource: length.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 5, resource: status.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 6, resource: motions.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 7, resource: resident.masks.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 8, resource: moments.as_entire_binding() },
            ],
        });
        Slot { params, bodies, motions, length, status, moments, read_length, read_status, read_moments, bind }
    }

    /// Moment arms as partial derivatives (each coordinate's own joint alone) or total ones.
    pub fn set_partial(&mut self, partial: bool) {
        self.partial = partial;
    }

    /// The most poses one chunk takes.
    pub fn max_poses(&self) -> usize {
        self.max_poses
    }

    /// Computes the body frames of a chunk of `n_poses` poses (`poses`: row-major, one value
    /// per model coordinate, radians) and the motions of the moment coordinates at each, uploads
    /// them and starts the kernel. At most two chunks are in flight: [`FullRunner::finish_into`]
    /// the oldest first.
    pub fn start(&mut self, ctx: &GpuContext, model: &Model, poses: &[f64], n_poses: usize) -> Result<()> {
        let n = model.coordinates.len();
        if n_poses > self.max_poses || n_poses == 0 || poses.len() != n_poses * n {
            return Err(Error::Gpu(format!(
                "a chunk of {n_poses} poses in {} values (at most {} poses fit)",
                poses.len(),
                self.max_poses
            )));
        }
        self.slots.free()?;
        let (per_pose, moments, partial) = (self.n_bodies, &self.moment_coordinates, self.partial);
        let n_m = moments.len();
        self.frames.resize(n_poses * per_pose, GpuFrame::default());
        self.motions.resize(n_poses * n_m * per_pose, GpuMotion::default());
        let mut none = vec![GpuMotion::default(); n_poses];
        let motions: &mut [GpuMotion] = if n_m > 0 { &mut self.motions } else { &mut none };
        let per_pose_motions = (n_m * per_pose).max(1);
        self.frames
            .par_chunks_mut(per_pose.max(1))
            .zip(motions.par_chunks_mut(per_pose_motions))
            .enumerate()
            .for_each_init(FrameCache::default, |cache, (k, (frames_out, motions_out))| {
                let q = &poses[k * n..(k + 1) * n];
                let frames: &[Frame] = cache.frames(model, q);
                for (o, f) in frames_out.iter_mut().zip(frames) {
                    *o = GpuFrame::from(f);
                }
                if n_m > 0 {
                    let all = About { coordinates: moments, partial }.motions(model, q, frames);
                    for (per_body, &c) in motions_out.chunks_exact_mut(per_pose).zip(moments) {
                        for (b, o) in per_body.iter_mut().enumerate() {
                            *o = body_motion(model, &all[c], b);
                        }
                    }
                }
            });
        let slot = self.slots.free()?;
        let n_lines = self.columns.len();
        let params = GpuParams {
            n_poses: n_poses as u32,
            n_lines: n_lines as u32,
            n_bodies: per_pose as u32,
            n_moments: n_m as u32,
        };
        ctx.queue.write_buffer(&slot.params, 0, bytemuck::bytes_of(&params));
        ctx.queue.write_buffer(&slot.bodies, 0, bytemuck::cast_slice(&self.frames));
        if n_m > 0 {
            ctx.queue.write_buffer(&slot.motions, 0, bytemuck::cast_slice(&self.motions));
        }
        let evals = n_poses * n_lines;
        let bytes = evals as u64 * 4;
        let mut copies = vec![(&slot.length, &slot.read_length, bytes), (&slot.status, &slot.read_status, bytes)];
        if n_m > 0 {
            copies.push((&slot.moments, &slot.read_moments, bytes * n_m as u64));
        }
        let groups = (evals > 0).then(|| ctx.dispatch_size(evals));
        let index =
            ctx.submit_dispatch("full", &self.pipeline, &slot.bind, groups, if evals > 0 { &copies } else { &[] });
        self.slots.started(n_poses, index);
        Ok(())
    }

    /// Benchmarks the kernel alone: uploads one chunk (as for [`FullRunner::start`]) once, then
    /// runs `repeats` dispatches on it with no transfer in between and waits for them; returns
    /// seconds per dispatch. Nothing may be in flight.
    pub fn time_dispatch(
        &mut self,
        ctx: &GpuContext,
        model: &Model,
        poses: &[f64],
        n_poses: usize,
        repeats: usize,
    ) -> Result<f64> {
        self.start(ctx, model, poses, n_poses)?;
        let n_lines = self.columns.iter().max().map_or(0, |&c| c + 1);
        let mut batch = Batch::zeros(n_poses, n_lines, self.moment_coordinates.len());
        self.finish_into(ctx, LineOutputs::of(&mut batch))?;
        let slot = self.slots.last();
        ctx.time_dispatches(&self.pipeline, &slot.bind, ctx.dispatch_size(n_poses * self.columns.len()), repeats)
    }

    /// Waits for the oldest chunk in flight and writes its lines' answers into `out`, poses in
    /// parallel (on a fast GPU this merge, not the kernel, bounds the whole run); `None` when
    /// nothing is in flight.
    pub fn finish_into(&mut self, ctx: &GpuContext, out: LineOutputs<'_>) -> Result<Option<Finished>> {
        // Checked before the chunk is taken, so that a wrong call loses nothing.
        let Some(n_poses) = self.slots.oldest_poses() else {
            return Ok(None);
        };
        let n_m = self.moment_coordinates.len();
        out.check(n_poses, &self.columns, n_m)?;
        let Some((slot, n_poses, index)) = self.slots.oldest() else {
            return Ok(None);
        };
        let (m, columns) = (self.columns.len(), &self.columns);
        let evals = (n_poses * m) as u64;
        let data = ctx.read_buffers(
            &[
                (&slot.read_length, evals * 4),
                (&slot.read_status, evals * 4),
                (&slot.read_moments, evals * 4 * n_m as u64),
            ],
            Some(index),
        )?;
        if m == 0 {
            return Ok(Some(Finished { n_poses, redo: Vec::new() }));
        }
        let lengths = bytemuck::pod_collect_to_vec::<u8, f32>(&data[0]);
        let words = bytemuck::pod_collect_to_vec::<u8, u32>(&data[1]);
        let moments = bytemuck::pod_collect_to_vec::<u8, f32>(&data[2]);
        let LineOutputs { n_lines, lengths: out_lengths, status, flags, moment_arms } = out;
        let mut none = vec![0.0; n_poses];
        let arms: &mut [f64] = if n_m > 0 { moment_arms } else { &mut none };
        let redo = out_lengths
            .par_chunks_mut(n_lines)
            .zip(status.par_chunks_mut(n_lines))
            .zip(flags.par_chunks_mut(n_lines))
            .zip(arms.par_chunks_mut((n_lines * n_m).max(1)))
            .enumerate()
            .map(|(k, (((lengths_out, status_out), flags_out), arms_out))| {
                let mut bad = Vec::new();
                for (j, &l) in columns.iter().enumerate() {
                    let (length, word) = (lengths[k * m + j], words[k * m + j]);
                    let arms = &moments[(k * m + j) * n_m..(k * m + j + 1) * n_m];
                    if !(length.is_finite() && arms.iter().all(|a| a.is_finite()))
                        || split_word(word).1 & GPU_RECHECK != 0
                    {
                        bad.push((k, l));
                        continue;
                    }
                    lengths_out[l] = length as f64;
                    (status_out[l], flags_out[l]) = split_word(word);
                    for (d, a) in arms_out[l * n_m..(l + 1) * n_m].iter_mut().zip(arms) {
                        *d = *a as f64;
                    }
                }
                bad
            })
            .reduce(Vec::new, |mut a, b| {
                a.extend(b);
                a
            });
        Ok(Some(Finished { n_poses, redo }))
    }
}

/// The joints (their child bodies) each moment coordinate moves at any pose: its own, a
/// coupler's other coordinate's, every joint a rhythm drives from a driver.
fn moved_joints(model: &Model, moment_coordinates: &[usize]) -> Vec<Vec<usize>> {
    moment_coordinates
        .iter()
        .map(|&c| {
            let mut others = vec![c];
            others.extend(model.couplers.iter().filter_map(|k| k.partner(c)));
            if let Some(r) = model.rhythm.as_ref().filter(|r| r.drivers.contains(&c)) {
                others = r.driven.to_vec();
            }
            others.into_iter().filter(|&o| !model.is_driver(o)).map(|o| model.coordinates[o].body).collect()
        })
        .collect()
}

/// Body `b`'s motion under a coordinate's motion `m`: the parts whose joints lie above `b`
/// summed into one rigid motion, about the centre of the deepest of them (the body's own
/// joint where it is moved), so that f32 takes x − centre from nearby points.
fn body_motion(model: &Model, m: &CoordinateMotion, b: usize) -> GpuMotion {
    let parts: Vec<_> = m.parts.iter().map(|p| &p.2).filter(|j| moves_with(model, b, j.body)).collect();
    let Some(deepest) = parts.iter().max_by_key(|j| depth(model, j.body)) else { return GpuMotion::default() };
    let centre = deepest.centre;
    let (axis, linear) = parts.iter().fold((Vector3::zeros(), Vector3::zeros()), |(w, v), j| {
        (w + j.axis, v + j.linear + j.axis.cross(&(centre - j.centre)))
    });
    GpuMotion { axis: vec4(&axis), centre: vec4(&centre), linear: vec4(&linear) }
}

/// How many joints lie between body `b` and the root.
fn depth(model: &Model, mut b: usize) -> usize {
    let mut n = 0;
    while let Some(p) = model.bodies[b].parent {
        (b, n) = (p, n + 1);
    }
    n
}
