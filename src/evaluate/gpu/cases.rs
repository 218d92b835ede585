//! Single P/S cases on the GPU (`shaders/cases.wgsl`): the path of `musclewrap eval --device
//! gpu`, and what the twin tests hold to `src/wrap/tangency.rs`, `sphere.rs` and `cylinder.rs`.

use nalgebra::Vector3;
use wgpu::util::DeviceExt;

use super::layout::{vec4, GpuCase, GpuCaseOut, KIND_CYLINDER, KIND_SPHERE};
use super::{shaders, GpuContext};
use crate::codes::{split_word, PIERCES};
use crate::error::Result;
use crate::wrap::{ObstacleSet, Status, WrapResult};

/// The two entry points of the case kernel.
pub struct CasePipelines {
    wrap: wgpu::ComputePipeline,
    tangency: wgpu::ComputePipeline,
}

/// Which entry point to run.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum Entry {
    /// `wrap_cases`: the sphere or cylinder path.
    Wrap,
    /// `tangency_cases`: the 2-D tangent points and wrap angle alone.
    Tangency,
}

impl CasePipelines {
    /// Compiles the case kernel.
    pub fn new(ctx: &GpuContext) -> Result<CasePipelines> {
        let kernel = shaders::cases();
        Ok(CasePipelines {
            wrap: ctx.pipeline(&kernel, "wrap_cases")?,
            tangency: ctx.pipeline(&kernel, "tangency_cases")?,
        })
    }

    /// Runs `cases` through `entry`, in chunks that fit the device's bindings and dispatch limits.
    pub fn run(&self, ctx: &GpuContext, entry: Entry, cases: &[GpuCase]) -> Result<Vec<GpuCaseOut>> {
        let per = std::mem::size_of::<GpuCaseOut>() as u64;
        let chunk = (ctx.max_storage_binding() / per).clamp(1, 1 << 20) as usize;
        let mut out = Vec::with_capacity(cases.len());
        for part in cases.chunks(chunk) {
            out.extend(self.run_chunk(ctx, entry, part)?);
        }
        Ok(out)
    }

    fn run_chunk(&self, ctx: &GpuContext, entry: Entry, cases: &[GpuCase]) -> Result<Vec<GpuCaseOut>> {
        let pipeline = match entry {
            Entry::Wrap => &self.wrap,
            Entry::Tangency => &self.tangency,
        };
        let input = ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor {
            label: Some("cases"),
            contents: bytemuck::cast_slice(cases),
            usage: wgpu::BufferUsages::STORAGE,
        });
        let size = (cases.len() * std::mem::size_of::<GpuCaseOut>()) as u64;
        let output = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("case results"),
            size,
            usage: wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
            mapped_at_creation: false,
        });
        let staging = ctx.device.create_buffer(&wgpu::BufferDescriptor {
            label: Some("case staging"),
            size,
            usage: wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST,
            mapped_at_creation: false,
        });
        let bind = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
            label: Some("cases"),
            layout: &pipeline.get_bind_group_layout(0),
            entries: &[
                wgpu::BindGroupEntry { binding: 0, resource: input.as_entire_binding() },
                wgpu::BindGroupEntry { binding: 1, resource: output.as_entire_binding() },
            ],
        });
        let mut encoder = ctx.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some("cases") });
        {
            let mut pass = encoder
                .begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some("cases"), timestamp_writes: None });
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, &bind, &[]);
            let (x, y) = ctx.dispatch_size(cases.len());
            pass.dispatch_workgroups(x, y, 1);
        }
        encoder.copy_buffer_to_buffer(&output, 0, &staging, 0, size);
        ctx.queue.submit([encoder.finish()]);
        ctx.read_buffer(&staging, cases.len())
    }
}

/// The GPU case for an obstacle set with a kernel (sphere, cylinder): P and S moved into the
/// obstacle's frame in f64, then quantised to f32. `None` for the sets without a kernel.
pub fn gpu_case(set: &ObstacleSet, p: &Vector3<f64>, s: &Vector3<f64>) -> Option<GpuCase> {
    let (kind, radius, frame) = match set {
        ObstacleSet::Sphere(o) => (KIND_SPHERE, o.radius(), o.frame()),
        ObstacleSet::Cylinder(o) => (KIND_CYLINDER, o.radius(), o.frame()),
        _ => return None,
    };
    Some(GpuCase {
        kind,
        radius: radius as f32,
        _pad: [0; 2],
        p: vec4(&frame.to_local(p)),
        s: vec4(&frame.to_local(s)),
    })
}

/// A GPU result as a [`WrapResult`] in the parent frame of `set`: the via points P, Q, T, S with
/// Q and T from the GPU, the straight pieces measured between them and the arc the remainder of
/// the GPU's length.
pub fn to_wrap_result(set: &ObstacleSet, p: &Vector3<f64>, s: &Vector3<f64>, out: &GpuCaseOut) -> WrapResult {
    let frame = match set {
        ObstacleSet::Sphere(o) => o.frame(),
        ObstacleSet::Cylinder(o) => o.frame(),
        _ => unreachable!("only sets with a kernel run on the GPU"),
    };
    let (code, flags) = split_word(out.status);
    let status = Status::from_code(code).unwrap_or(Status::Inside);
    let pierces = flags & PIERCES != 0;
    let length = out.length as f64;
    if status != Status::Wrapped {
        let mut w = WrapResult::straight(*p, *s, status, pierces);
        w.length = length;
        return w.with_single_segment();
    }
    let q = frame.to_parent(&Vector3::new(out.q[0] as f64, out.q[1] as f64, out.q[2] as f64));
    let t = frame.to_parent(&Vector3::new(out.t[0] as f64, out.t[1] as f64, out.t[2] as f64));
    let (pq, ts) = ((q - p).norm(), (s - t).norm());
    let arc = (length - pq - ts).max(0.0);
    WrapResult::wrapped(&[*p, q, t, *s], &[pq, arc, ts])
}
