//! The batch kernel's host side (`shaders/batch.wgsl`): the model's lines resident on the GPU,
//! body frames uploaded per chunk of poses, two sets of buffers in flight so that one chunk
//! computes while the previous one is read back.

use wgpu::util::DeviceExt;

use super::layout::{
    vec4, GpuFrame, GpuLine, GpuMotion, GpuParams, GpuPoint, KIND_CYLINDER, KIND_NONE, KIND_SPHERE, MAX_MOMENTS,
    NO_OBSTACLE,
};
use super::{shaders, GpuContext, InFlight};
use crate::error::{Error, Result};
use crate::frame::Frame;
use crate::model::{Line, Model, ObstacleShape};
use crate::moment_arm::{moves_with, CoordinateMotion};

/// The GPU description of `line`, when the batch kernel can evaluate it: the lines of
/// [`Line::closed_form`].
pub fn gpu_line(model: &Model, line: &Line) -> Option<(GpuLine, Vec<GpuPoint>)> {
    let form = line.closed_form(model)?;
    let points: Vec<GpuPoint> =
        form.points.iter().map(|(body, p)| GpuPoint { p: vec4(p), body: *body as u32, _pad: [0; 3] }).collect();
    let mut desc = GpuLine { wrap_after: NO_OBSTACLE, kind: KIND_NONE, ..GpuLine::default() };
    if let Some((after, o)) = form.wrap {
        let obstacle = &model.obstacles[o];
        let (kind, radius, frame) = match &obstacle.shape {
            ObstacleShape::Sphere { radius, frame } => (KIND_SPHERE, *radius, frame),
            ObstacleShape::Cylinder { radius, frame } => (KIND_CYLINDER, *radius, frame),
            _ => unreachable!("a closed-form line wraps a sphere or a cylinder"),
        };
        desc.kind = kind;
        desc.radius = radius as f32;
        desc.frame = GpuFrame::from(frame);
        desc.obstacle_body = obstacle.body as u32;
        desc.wrap_after = after as u32;
    }
    desc.n_points = points.len() as u32;
    Some((desc, points))
}

struct Slot {
    params: wgpu::Buffer,
    bodies: wgpu::Buffer,
    motions: wgpu::Buffer,
    moments: wgpu::Buffer,
    read_moments: wgpu::Buffer,
    length: wgpu::Buffer,
    status: wgpu::Buffer,
    contacts: wgpu::Buffer,
    read_length: wgpu::Buffer,
    read_status: wgpu::Buffer,
    read_contacts: wgpu::Buffer,
    bind: wgpu::BindGroup,
}

/// What one chunk brought back.
pub struct GpuChunk {
    /// Number of poses.
    pub n_poses: usize,
    /// Length per (pose, GPU line).
    pub lengths: Vec<f64>,
    /// Status code | flags << 8 per (pose, GPU line).
    pub status: Vec<u32>,
    /// Q and T per (pose, GPU line), when asked for.
    pub contacts: Option<Vec<[f32; 4]>>,
    /// Moment arms per (pose, GPU line, moment coordinate).
    pub moments: Vec<f32>,
}

/// The resident model and two buffer sets for the batch kernel.
pub struct BatchRunner {
    pipeline: wgpu::ComputePipeline,
    slots: InFlight<Slot>,
    n_lines: usize,
    n_bodies: usize,
    max_poses: usize,
    want_contacts: bool,
    moment_coordinates: Vec<usize>,
}

impl BatchRunner {
    /// Uploads `lines` (each already known to have a GPU description) and sizes chunks of at
    /// most `max_poses` poses to the device's limits; moment arms are taken about
    /// `moment_coordinates` (at most [`MAX_MOMENTS`]).
    pub fn new(
        ctx: &GpuContext,
        model: &Model,
        lines: &[(GpuLine, Vec<GpuPoint>)],
        max_poses: usize,
        want_contacts: bool,
        moment_coordinates: &[usize],
    ) -> Result<BatchRunner> {
        if moment_coordinates.len() > MAX_MOMENTS {
            return Err(Error::Gpu(format!(
                "moment arms about {} coordinates (the kernel takes {MAX_MOMENTS})",
                moment_coordinates.len()
            )));
        }
        let n_m = moment_coordinates.len();
        // Bit k of a body's mask: moment coordinate k moves it.
        let masks: Vec<u32> = (0..model.bodies.len())
            .map(|b| {
                moment_coordinates
                    .iter()
                    .enumerate()
                    .filter(|(_, &c)| moves_with(model, b, model.coordinates[c].body))
                    .fold(0u32, |m, (k, _)| m | (1 << k))
            })
            .collect();
        let pipeline = ctx.pipeline(&shaders::batch(), "evaluate")?;
        let mut descs = Vec::with_capacity(lines.len());
        let mut points = Vec::new();
        for (d, p) in lines {
            let mut d = *d;
            d.first_point = points.len() as u32;
            points.extend_from_slice(p);
            descs.push(d);
        }
        // Storage bindings may not be empty.
        if descs.is_empty() {
            descs.push(GpuLine::default());
        }
        if points.is_empty() {
            points.push(GpuPoint::default());
        }
        let n_lines = lines.len();
        let n_bodies = model.bodies.len();
        let binding = ctx.max_storage_binding();
        let per_pose_out = (n_lines.max(1) * if want_contacts { 32 } else { 4 }.max(4 * n_m)) as u64;
        let per_pose_in =
            (n_bodies * std::mem::size_of::<GpuFrame>()).max(n_m * std::mem::size_of::<GpuMotion>()) as u64;
        let by_binding = (binding / per_pose_out.max(per_pose_in)).max(1) as usize;
        let by_dispatch =
            (ctx.limits.max_compute_workgroups_per_dimension as usize).pow(2).saturating_mul(64) / n_lines.max(1);
        let max_poses = max_poses.min(by_binding).min(by_dispatch).max(1);
        if (n_lines.max(1) as u64) * 32 > binding {
            return Err(Error::Gpu(format!("{n_lines} lines do not fit one storage binding of {binding} bytes")));
        }
        let storage = |label: &str, contents: &[u8]| {
            ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
                label: Some(label),
                contents,
                usage: wgpu::BufferUsages::STORAGE,
            })
        };
        let lines_buf = storage("lines", bytemuck::cast_slice(&descs));
        let masks_buf = storage("body masks", bytemuck::cast_slice(&masks));
        let points_buf = storage("points", bytemuck::cast_slice(&points));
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
        let out = wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC;
        let read = wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST;
        let make_slot = |k: usize| {
            let params = buffer("params", 32, wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST);
            let motions = buffer(
                "motions",
                (max_poses * n_m * 32) as u64,
                wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            );
            let moments = buffer("moments", evals * 4 * n_m as u64, out);
            let read_moments = buffer("read moments", evals * 4 * n_m as u64, read);
            let bodies = buffer(
                "bodies",
                max_poses as u64 * per_pose_in,
                wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            );
            let length = buffer("lengths", evals * 4, out);
            let status = buffer("status", evals * 4, out);
            let contacts = buffer("contacts", if want_contacts { evals * 32 } else { 16 }, out);
            let read_length = buffer("read lengths", evals * 4, read);
            let read_status = buffer("read status", evals * 4, read);
            let read_contacts = buffer("read contacts", if want_contacts { evals * 32 } else { 16 }, read);
            let bind = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(if k == 0 { "batch 0" } else { "batch 1" }),
                layout: &pipeline.get_bind_group_layout(0),
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: params.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 1, resource: lines_buf.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 2, resource: points_buf.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 3, resource: bodies.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 4, resource: length.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 5, resource: status.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 6, resource: contacts.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 7, resource: motions.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 8, resource: masks_buf.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 9, resource: moments.as_entire_binding() },
                ],
            });
            Slot {
                params,
                bodies,
                motions,
                moments,
                read_moments,
                length,
                status,
                contacts,
                read_length,
                read_status,
                read_contacts,
                bind,
            }
        };
        let scope = ctx.device.push_error_scope(wgpu::ErrorFilter::Validation);
        let slots = InFlight::new(make_slot(0), make_slot(1));
        if let Some(e) = pollster::block_on(scope.pop()) {
            return Err(Error::Gpu(format!("setting up the batch buffers: {e}")));
        }
        Ok(BatchRunner {
            pipeline,
            slots,
            n_lines,
            n_bodies,
            max_poses,
            want_contacts,
            moment_coordinates: moment_coordinates.to_vec(),
        })
    }

    /// The most poses one chunk takes.
    pub fn max_poses(&self) -> usize {
        self.max_poses
    }

    /// Uploads the body frames of a chunk of poses (`n_bodies` per pose, root frame) and the
    /// motions of every model coordinate at each pose (`motions`, model-coordinate order, one
    /// set a pose; empty without moment arms), and starts the kernel on it. At most two chunks
    /// are in flight: [`BatchRunner::finish`] the oldest first.
    pub fn start(&mut self, ctx: &GpuContext, frames: &[Frame], motions: &[Vec<CoordinateMotion>]) -> Result<()> {
        let n_poses = frames.len() / self.n_bodies.max(1);
        if n_poses > self.max_poses || n_poses == 0 {
            return Err(Error::Gpu(format!("a chunk of {n_poses} poses (at most {} fit)", self.max_poses)));
        }
        let slot = self.slots.free()?;
        let gpu: Vec<GpuFrame> = frames.iter().map(GpuFrame::from).collect();
        let n_m = self.moment_coordinates.len();
        let params = GpuParams {
            n_poses: n_poses as u32,
            n_lines: self.n_lines as u32,
            n_bodies: self.n_bodies as u32,
            want_contacts: self.want_contacts as u32,
            n_moments: n_m as u32,
            _pad: [0; 3],
        };
        ctx.queue.write_buffer(&slot.params, 0, bytemuck::bytes_of(&params));
        ctx.queue.write_buffer(&slot.bodies, 0, bytemuck::cast_slice(&gpu));
        if n_m > 0 {
            if motions.len() != n_poses {
                return Err(Error::Gpu(format!("{} motion sets for {n_poses} poses", motions.len())));
            }
            let m: Vec<GpuMotion> = motions
                .iter()
                .flat_map(|pose| {
                    self.moment_coordinates
                        .iter()
                        .map(|&c| GpuMotion { axis: vec4(&pose[c].axis), centre: vec4(&pose[c].centre) })
                })
                .collect();
            ctx.queue.write_buffer(&slot.motions, 0, bytemuck::cast_slice(&m));
        }
        let evals = n_poses * self.n_lines;
        let bytes = evals as u64 * 4;
        let mut copies = vec![(&slot.length, &slot.read_length, bytes), (&slot.status, &slot.read_status, bytes)];
        if self.want_contacts {
            copies.push((&slot.contacts, &slot.read_contacts, bytes * 8));
        }
        if n_m > 0 {
            copies.push((&slot.moments, &slot.read_moments, bytes * n_m as u64));
        }
        let groups = (evals > 0).then(|| ctx.dispatch_size(evals));
        let index =
            ctx.submit_dispatch("batch", &self.pipeline, &slot.bind, groups, if evals > 0 { &copies } else { &[] });
        self.slots.started(n_poses, index);
        Ok(())
    }

    /// Benchmarks the kernel alone: uploads one chunk (`frames`, `motions` as for
    /// [`BatchRunner::start`]) once, then runs `repeats` dispatches on it with no transfer in
    /// between and waits for them; returns seconds per dispatch. Nothing may be in flight.
    pub fn time_dispatch(
        &mut self,
        ctx: &GpuContext,
        frames: &[Frame],
        motions: &[Vec<CoordinateMotion>],
        repeats: usize,
    ) -> Result<f64> {
        self.start(ctx, frames, motions)?;
        self.finish(ctx)?;
        let slot = self.slots.last();
        let n_poses = frames.len() / self.n_bodies.max(1);
        ctx.time_dispatches(&self.pipeline, &slot.bind, ctx.dispatch_size(n_poses * self.n_lines), repeats)
    }

    /// Waits for the oldest chunk in flight and reads it back; `None` when nothing is in flight.
    pub fn finish(&mut self, ctx: &GpuContext) -> Result<Option<GpuChunk>> {
        let Some((slot, n_poses, index)) = self.slots.oldest() else {
            return Ok(None);
        };
        let evals = (n_poses * self.n_lines) as u64;
        let contact_bytes = if self.want_contacts { evals * 32 } else { 0 };
        let moment_bytes = evals * 4 * self.moment_coordinates.len() as u64;
        let data = ctx.read_buffers(
            &[
                (&slot.read_length, evals * 4),
                (&slot.read_status, evals * 4),
                (&slot.read_contacts, contact_bytes),
                (&slot.read_moments, moment_bytes),
            ],
            Some(index),
        )?;
        let moments = bytemuck::pod_collect_to_vec::<u8, f32>(&data[3]);
        let contacts = self.want_contacts.then(|| bytemuck::pod_collect_to_vec::<u8, [f32; 4]>(&data[2]));
        let status = bytemuck::pod_collect_to_vec::<u8, u32>(&data[1]);
        let lengths = bytemuck::pod_collect_to_vec::<u8, f32>(&data[0]).into_iter().map(f64::from).collect();
        Ok(Some(GpuChunk { n_poses, lengths, status, contacts, moments }))
    }
}
