//! The GPU side: a headless wgpu context (no window, no surface), the buffer layouts shared with
//! the WGSL kernels ([`layout`]), the assembled shaders ([`shaders`]), and the executors that run
//! them: the lean and full batch kernels over the closed-form plan ([`lean`], [`full`]) and the
//! single cases of `musclewrap eval` ([`cases`]).
//!
//! Adapter choice: a hardware adapter when there is one, else a software one (Vulkan lavapipe,
//! then GL llvmpipe). `MUSCLEWRAP_BACKEND=vulkan|gl|cpu` forces a choice (`cpu`: no GPU at all).

pub mod cases;
pub mod full;
pub mod layout;
pub mod lean;
pub mod shaders;
mod shared;

use super::batch::Batch;
use crate::error::{Error, Result};

/// A kernel's sphere or cylinder answer is evaluated again on the f64 reference where a bounding
/// point lies more than this many radii from the centre (the axis): from about 1e9 radii the
/// f32 products of the closed forms overflow. WGSL twin: `GPU_FAR` in `shaders/common.wgsl`.
pub const GPU_FAR: f64 = 1e8;
/// ... and where a bounding point lies within this fraction of the radius of the surface, where
/// f32 tangent lengths lose their digits (measured: beyond max(1e-5 L, 1e-6 scale) from about
/// 6e-5 of the radius). WGSL twin: `GPU_NEAR`.
pub const GPU_NEAR: f64 = 2e-4;

/// What `MUSCLEWRAP_BACKEND` asks for.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum BackendChoice {
    /// The best adapter of any backend.
    Auto,
    /// Vulkan only.
    Vulkan,
    /// OpenGL (ES) only.
    Gl,
    /// No GPU: everything on the CPU reference.
    Cpu,
}

impl BackendChoice {
    /// Reads `MUSCLEWRAP_BACKEND` (absent or empty: auto).
    pub fn from_env() -> Result<BackendChoice> {
        match std::env::var("MUSCLEWRAP_BACKEND").unwrap_or_default().to_ascii_lowercase().as_str() {
            "" | "auto" => Ok(BackendChoice::Auto),
            "vulkan" => Ok(BackendChoice::Vulkan),
            "gl" | "gles" | "opengl" => Ok(BackendChoice::Gl),
            "cpu" => Ok(BackendChoice::Cpu),
            other => Err(Error::invalid("MUSCLEWRAP_BACKEND", other, "expected vulkan, gl or cpu")),
        }
    }

    fn backends(self) -> wgpu::Backends {
        match self {
            BackendChoice::Auto => wgpu::Backends::all(),
            BackendChoice::Vulkan => wgpu::Backends::VULKAN,
            BackendChoice::Gl => wgpu::Backends::GL,
            BackendChoice::Cpu => wgpu::Backends::empty(),
        }
    }
}

/// An adapter as `musclewrap info` and every report name it.
#[derive(Clone, Debug, PartialEq)]
pub struct AdapterSummary {
    /// The adapter's name, e.g. `llvmpipe (LLVM 15.0.6, 256 bits)`.
    pub name: String,
    /// `Vulkan`, `Gl`, ...
    pub backend: String,
    /// `DiscreteGpu`, `IntegratedGpu`, `Cpu`, ...
    pub device_type: String,
    /// Driver and its version.
    pub driver: String,
}

impl AdapterSummary {
    fn of(info: &wgpu::AdapterInfo) -> AdapterSummary {
        AdapterSummary {
            name: info.name.clone(),
            backend: format!("{:?}", info.backend),
            device_type: format!("{:?}", info.device_type),
            driver: format!("{} {}", info.driver, info.driver_info).trim().to_string(),
        }
    }

    /// Whether the adapter runs on the CPU (lavapipe, llvmpipe, WARP).
    pub fn is_software(&self) -> bool {
        self.device_type == "Cpu"
    }
}

impl std::fmt::Display for AdapterSummary {
    fn fmt(&self, f: &mut std::fmt::Formatter<'_>) -> std::fmt::Result {
        write!(f, "{} ({}, {})", self.name, self.backend, self.device_type)
    }
}

/// A device and queue on the chosen adapter (a copy is a handle to the same device).
#[derive(Clone)]
pub struct GpuContext {
    /// The device.
    pub device: wgpu::Device,
    /// Its queue.
    pub queue: wgpu::Queue,
    /// The adapter it runs on.
    pub adapter: AdapterSummary,
    /// The limits the device was created with (the adapter's own, not wgpu's defaults).
    pub limits: wgpu::Limits,
    /// Held while an error scope is open ([`GpuContext::validated`]): a device's scopes are
    /// one stack, which threads sharing it must not interleave.
    scopes: std::sync::Arc<std::sync::Mutex<()>>,
}

/// Every wgpu instance of the process: first a runtime folder for the drivers where the
/// environment gives none ([`runtime_folder`]).
fn instance(backends: wgpu::Backends) -> wgpu::Instance {
    static RUNTIME: std::sync::Once = std::sync::Once::new();
    RUNTIME.call_once(runtime_folder);
    wgpu::Instance::new(wgpu::InstanceDescriptor { backends, ..wgpu::InstanceDescriptor::new_without_display_handle() })
}

/// Mesa's drivers (lavapipe, llvmpipe) print "error: XDG_RUNTIME_DIR is invalid or not set in
/// the environment." twice a process where it is not a folder, which reads like a failure and
/// is none: a private folder of the user's (`musclewrap-runtime-UID` in the temporary folder,
/// mode 0700) is given to the process instead, before any driver starts. Where the folder
/// cannot be made, or is not the user's alone, the environment is left as it is.
fn runtime_folder() {
    #[cfg(unix)]
    {
        use std::os::unix::fs::{DirBuilderExt, MetadataExt, PermissionsExt};
        if std::env::var_os("XDG_RUNTIME_DIR").is_some_and(|d| std::path::Path::new(&d).is_dir()) {
            return;
        }
        let Ok(uid) = std::fs::metadata("/proc/self").map(|m| m.uid()) else { return };
        let dir = std::env::temp_dir().join(format!("musclewrap-runtime-{uid}"));
        let _ = std::fs::DirBuilder::new().mode(0o700).create(&dir);
        let ours = std::fs::symlink_metadata(&dir)
            .is_ok_and(|m| m.is_dir() && m.uid() == uid && m.permissions().mode() & 0o077 == 0);
        if ours {
            std::env::set_var("XDG_RUNTIME_DIR", &dir);
        }
    }
}

/// Rank of an adapter: hardware first, then Vulkan before GL among software ones.
fn preference(info: &wgpu::AdapterInfo) -> u32 {
    let hardware = match info.device_type {
        wgpu::DeviceType::DiscreteGpu => 0,
        wgpu::DeviceType::IntegratedGpu => 1,
        wgpu::DeviceType::VirtualGpu => 2,
        wgpu::DeviceType::Other => 3,
        wgpu::DeviceType::Cpu => 4,
    };
    let backend = match info.backend {
        wgpu::Backend::Vulkan | wgpu::Backend::Metal | wgpu::Backend::Dx12 => 0,
        _ => 1,
    };
    hardware * 2 + backend
}

/// Every adapter wgpu sees for `choice`, best first.
pub fn adapters(choice: BackendChoice) -> Vec<AdapterSummary> {
    let mut all = pollster::block_on(instance(choice.backends()).enumerate_adapters(choice.backends()));
    all.sort_by_key(|a| preference(&a.get_info()));
    all.iter().map(|a| AdapterSummary::of(&a.get_info())).collect()
}

impl GpuContext {
    /// The best adapter for `choice`, with a device using the adapter's own limits. `Ok(None)`
    /// when `choice` is `Cpu` or no adapter exists.
    pub fn open(choice: BackendChoice) -> Result<Option<GpuContext>> {
        if choice == BackendChoice::Cpu {
            return Ok(None);
        }
        // Auto looks at GL only when no other backend has an adapter (opening GL just to rank
        // it costs an EGL display).
        let tiers: &[wgpu::Backends] = match choice {
            BackendChoice::Auto => &[wgpu::Backends::PRIMARY, wgpu::Backends::GL],
            _ => &[choice.backends()],
        };
        let mut found = None;
        for &backends in tiers {
            let mut all = pollster::block_on(instance(backends).enumerate_adapters(backends));
            all.sort_by_key(|a| preference(&a.get_info()));
            found = all
                .into_iter()
                .find(|a| a.get_downlevel_capabilities().flags.contains(wgpu::DownlevelFlags::COMPUTE_SHADERS));
            if found.is_some() {
                break;
            }
        }
        let Some(adapter) = found else {
            return Ok(None);
        };
        let limits = adapter.limits();
        // A software adapter's buffers are host memory already: its kernels' output buffers
        // can be mapped and read where they were written, with no copy into a buffer to read.
        let summary = AdapterSummary::of(&adapter.get_info());
        let features = match summary.is_software() {
            true => adapter.features() & wgpu::Features::MAPPABLE_PRIMARY_BUFFERS,
            false => wgpu::Features::empty(),
        };
        let (device, queue) = pollster::block_on(adapter.request_device(&wgpu::DeviceDescriptor {
            label: Some("musclewrap"),
            required_features: features,
            required_limits: limits.clone(),
            ..Default::default()
        }))
        .map_err(|e| Error::Gpu(format!("could not open a device on {}: {e}", adapter.get_info().name)))?;
        Ok(Some(GpuContext { device, queue, adapter: summary, limits, scopes: Default::default() }))
    }

    /// [`GpuContext::open`] with the choice of `MUSCLEWRAP_BACKEND`.
    pub fn from_env() -> Result<Option<GpuContext>> {
        GpuContext::open(BackendChoice::from_env()?)
    }

    /// A compute pipeline for `entry` of `kernel` (layout derived from the shader).
    pub fn pipeline(&self, kernel: &shaders::Kernel, entry: &str) -> Result<wgpu::ComputePipeline> {
        self.validated(&format!("kernel {} entry {entry}", kernel.name), || {
            let module = self.device.create_shader_module(wgpu::ShaderModuleDescriptor {
                label: Some(kernel.name),
                source: wgpu::ShaderSource::Wgsl(kernel.source.as_str().into()),
            });
            self.device.create_compute_pipeline(&wgpu::ComputePipelineDescriptor {
                label: Some(entry),
                layout: None,
                module: &module,
                entry_point: Some(entry),
                compilation_options: Default::default(),
                cache: None,
            })
        })
    }

    /// Largest storage binding and dispatch the device allows.
    pub fn max_storage_binding(&self) -> u64 {
        self.limits.max_storage_buffer_binding_size.min(self.limits.max_buffer_size)
    }

    /// Workgroup counts (x, y) for `n` invocations of 64, within the per-dimension limit.
    pub fn dispatch_size(&self, n: usize) -> (u32, u32) {
        let groups = n.div_ceil(64).max(1) as u64;
        let max = self.limits.max_compute_workgroups_per_dimension.max(1) as u64;
        let x = groups.min(max);
        let y = groups.div_ceil(x);
        (x as u32, y as u32)
    }

    /// Whether a storage buffer may also be mapped for reading (a software adapter's, where
    /// wgpu's `MAPPABLE_PRIMARY_BUFFERS` is on), so that results need no copy to be read.
    pub fn maps_storage(&self) -> bool {
        self.device.features().contains(wgpu::Features::MAPPABLE_PRIMARY_BUFFERS)
    }

    /// Submits one dispatch of `pipeline` over `groups` (x, y) workgroups with bind group 0 =
    /// `bind` (none when `groups` is `None`), then the copies (source, destination, bytes).
    pub fn submit_dispatch(
        &self,
        label: &str,
        pipeline: &wgpu::ComputePipeline,
        bind: &wgpu::BindGroup,
        groups: Option<(u32, u32)>,
        copies: &[(&wgpu::Buffer, &wgpu::Buffer, u64)],
    ) -> wgpu::SubmissionIndex {
        let mut encoder = self.device.create_command_encoder(&wgpu::CommandEncoderDescriptor { label: Some(label) });
        if let Some((x, y)) = groups {
            let mut pass =
                encoder.begin_compute_pass(&wgpu::ComputePassDescriptor { label: Some(label), timestamp_writes: None });
            pass.set_pipeline(pipeline);
            pass.set_bind_group(0, bind, &[]);
            pass.dispatch_workgroups(x, y, 1);
        }
        for (from, to, bytes) in copies {
            encoder.copy_buffer_to_buffer(from, 0, to, 0, *bytes);
        }
        self.queue.submit([encoder.finish()])
    }

    /// Benchmarks a kernel alone: `repeats` dispatches as [`GpuContext::submit_dispatch`] makes
    /// them, on data already uploaded, with no transfer in between; waits for them and returns
    /// seconds per dispatch.
    pub fn time_dispatches(
        &self,
        pipeline: &wgpu::ComputePipeline,
        bind: &wgpu::BindGroup,
        groups: (u32, u32),
        repeats: usize,
    ) -> Result<f64> {
        let begin = std::time::Instant::now();
        let mut last = None;
        for _ in 0..repeats.max(1) {
            last = Some(self.submit_dispatch("dispatch only", pipeline, bind, Some(groups), &[]));
        }
        self.device
            .poll(wgpu::PollType::Wait { submission_index: last, timeout: None })
            .map_err(|e| Error::Gpu(format!("waiting for dispatches: {e}")))?;
        Ok(begin.elapsed().as_secs_f64() / repeats.max(1) as f64)
    }

    /// Reads back a buffer created with `MAP_READ`, blocking until the GPU is done with it.
    pub fn read_buffer<T: bytemuck::Pod>(&self, buffer: &wgpu::Buffer, len: usize) -> Result<Vec<T>> {
        let bytes = (len * std::mem::size_of::<T>()) as u64;
        let mut out = self.read_buffers(&[(buffer, bytes)], None)?;
        Ok(bytemuck::pod_collect_to_vec::<u8, T>(&out.pop().unwrap_or_default()))
    }

    /// Maps several `MAP_READ` buffers (the first `bytes` of each), waits for submission `index`
    /// (or for all work when `None`) and copies their contents out.
    pub fn read_buffers(
        &self,
        buffers: &[(&wgpu::Buffer, u64)],
        index: Option<wgpu::SubmissionIndex>,
    ) -> Result<Vec<Vec<u8>>> {
        self.with_mapped(buffers, index, |views| views.iter().map(|v| v.to_vec()).collect())
    }

    /// [`GpuContext::read_buffers`] without the copy: hands the mapped bytes of each buffer
    /// (empty where `bytes` is 0) to `read`, then unmaps them.
    pub fn with_mapped<T>(
        &self,
        buffers: &[(&wgpu::Buffer, u64)],
        index: Option<wgpu::SubmissionIndex>,
        read: impl FnOnce(&[&[u8]]) -> T,
    ) -> Result<T> {
        let (tx, rx) = std::sync::mpsc::channel();
        let mut requested = 0;
        for (k, (buffer, bytes)) in buffers.iter().enumerate() {
            if *bytes > 0 {
                let tx = tx.clone();
                buffer.slice(..*bytes).map_async(wgpu::MapMode::Read, move |r| {
                    let _ = tx.send((k, r));
                });
                requested += 1;
            }
        }
        // Which buffers ended up mapped, so that each of them, and only they, are unmapped
        // whatever goes wrong (unmapping one that is not mapped is an error of its own).
        let mut mapped = vec![false; buffers.len()];
        let waited = self
            .device
            .poll(wgpu::PollType::Wait { submission_index: index, timeout: None })
            .map_err(|e| Error::Gpu(format!("waiting for the GPU: {e}")));
        let mut failure = waited.err();
        if failure.is_none() {
            for _ in 0..requested {
                match rx.recv() {
                    Ok((k, Ok(()))) => mapped[k] = true,
                    Ok((_, Err(e))) => {
                        failure.get_or_insert(Error::Gpu(format!("mapping a result buffer: {e}")));
                    }
                    Err(_) => {
                        failure.get_or_insert(Error::Gpu("the GPU never answered a read".into()));
                    }
                }
            }
        } else {
            // Still pending: unmapping aborts them.
            for (k, (_, bytes)) in buffers.iter().enumerate() {
                mapped[k] = *bytes > 0;
            }
        }
        let result = match failure {
            Some(e) => Err(e),
            None => {
                let views: std::result::Result<Vec<_>, _> = buffers
                    .iter()
                    .map(|(buffer, bytes)| (*bytes > 0).then(|| buffer.slice(..*bytes).get_mapped_range()).transpose())
                    .collect();
                views
                    .map(|views| {
                        let slices: Vec<&[u8]> = views.iter().map(|v| v.as_deref().unwrap_or(&[])).collect();
                        read(&slices)
                    })
                    .map_err(|e| Error::Gpu(format!("reading a result buffer: {e}")))
            }
        };
        for ((buffer, _), &m) in buffers.iter().zip(&mapped) {
            if m {
                buffer.unmap();
            }
        }
        result
    }
}

/// Two buffer sets used in turn, so that one chunk computes while the previous one is read back:
/// each set with the chunk in flight on it (its poses and its submission), if any.
pub struct InFlight<S> {
    sets: [(S, Option<(usize, wgpu::SubmissionIndex)>); 2],
    next: usize,
}

impl<S> InFlight<S> {
    /// Two idle sets.
    pub fn new(a: S, b: S) -> InFlight<S> {
        InFlight { sets: [(a, None), (b, None)], next: 0 }
    }

    /// The set the next chunk goes into; an error while both are in flight.
    pub fn free(&mut self) -> Result<&mut S> {
        match &mut self.sets[self.next] {
            (set, None) => Ok(set),
            _ => Err(Error::Gpu("both buffer sets are in flight: finish one first".into())),
        }
    }

    /// Marks the free set as computing a chunk of `n_poses` poses, submitted as `index`.
    pub fn started(&mut self, n_poses: usize, index: wgpu::SubmissionIndex) {
        self.sets[self.next].1 = Some((n_poses, index));
        self.next = 1 - self.next;
    }

    /// The number of poses of the oldest chunk in flight, which stays in flight.
    pub fn oldest_poses(&self) -> Option<usize> {
        let k = self.oldest_index()?;
        self.sets[k].1.as_ref().map(|(n, _)| *n)
    }

    /// Takes the oldest chunk in flight: its set, poses and submission; `None` when idle.
    pub fn oldest(&mut self) -> Option<(&mut S, usize, wgpu::SubmissionIndex)> {
        let k = self.oldest_index()?;
        let (set, flight) = &mut self.sets[k];
        flight.take().map(|(n, index)| (set, n, index))
    }

    /// The oldest chunk is in the set after the one the next chunk will use.
    fn oldest_index(&self) -> Option<usize> {
        [self.next, 1 - self.next].into_iter().find(|&k| self.sets[k].1.is_some())
    }

    /// The set the last chunk went into.
    pub fn last(&self) -> &S {
        &self.sets[1 - self.next].0
    }
}

/// A chunk a batch runner wrote ([`lean::LeanRunner::finish_into`], [`full::FullRunner::finish_into`]).
pub struct Finished {
    /// Its number of poses.
    pub n_poses: usize,
    /// The (pose, line) of every answer the kernel cannot vouch for, for the caller to evaluate
    /// again on the reference: not finite (a length, or a moment arm), or outside what f32
    /// holds ([`GPU_FAR`], [`GPU_NEAR`]). What is left there is not to be read.
    pub redo: Vec<(usize, usize)>,
}

/// Where a batch runner writes a chunk's answers: the whole batch's row-major (pose, line)
/// arrays, `n_lines` lines a pose, of which the runner's lines are the columns its plan names.
pub struct LineOutputs<'a> {
    /// Lines a pose in the arrays.
    pub n_lines: usize,
    /// Length per (pose, line).
    pub lengths: &'a mut [f64],
    /// Status code per (pose, line).
    pub status: &'a mut [u8],
    /// Flags per (pose, line).
    pub flags: &'a mut [u8],
    /// Moment arms per (pose, line, moment coordinate); empty without them.
    pub moment_arms: &'a mut [f64],
}

impl LineOutputs<'_> {
    /// The arrays of `batch`.
    pub fn of(batch: &mut Batch) -> LineOutputs<'_> {
        LineOutputs {
            n_lines: batch.n_lines,
            lengths: &mut batch.lengths,
            status: &mut batch.status,
            flags: &mut batch.flags,
            moment_arms: &mut batch.moment_arms,
        }
    }

    /// An error unless the arrays hold `n_poses` poses of the lines `columns` (each below
    /// `n_lines`) with `n_moments` moment arms each.
    fn check(&self, n_poses: usize, columns: &[usize], n_moments: usize) -> Result<()> {
        let evals = n_poses * self.n_lines;
        let fits = columns.iter().all(|&c| c < self.n_lines)
            && [self.lengths.len(), self.status.len(), self.flags.len()].iter().all(|&n| n == evals)
            && self.moment_arms.len() == evals * n_moments;
        match fits {
            true => Ok(()),
            false => Err(Error::Gpu(format!(
                "outputs of {} values for {} lines a pose do not fit a chunk of {n_poses} poses of {} lines with {n_moments} moment arms",
                self.lengths.len(),
                self.n_lines,
                columns.len()
            ))),
        }
    }
}

/// Whether GPU tests must fail rather than skip without an adapter: `CI=true` or
/// `MUSCLEWRAP_REQUIRE_GPU=1`.
pub fn gpu_required() -> bool {
    std::env::var("CI").is_ok_and(|v| v == "true" || v == "1")
        || std::env::var("MUSCLEWRAP_REQUIRE_GPU").is_ok_and(|v| v == "1")
}
