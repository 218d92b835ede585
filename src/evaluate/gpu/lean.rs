//! The lean batch kernel's host side (`shaders/lean.wgsl`): lengths and status of the lines of
//! the closed-form plan ([`Plan`]), nothing else. The lines stay resident as runs of pieces (a straight
//! segment between points on two bodies, or a wrap over one sphere or cylinder), grouped by the
//! frames their end points need, in uniform buffers where they fit one, else in storage
//! ([`LeanPieces`]); per chunk of poses the host uploads one table of rigid transforms per pose
//! (every frame a piece needs its end points in, from the body frames), reads back one length
//! and one status word per (piece, pose) and sums each line's pieces in f64, with its length
//! between points fixed on one body, measured once. Two sets of buffers are in flight, as for
//! the full kernel ([`super::full::FullRunner`]), which the evaluator takes when moment arms
//! are wanted.

use rayon::prelude::*;
use wgpu::util::DeviceExt;

use super::layout::{kind_code, vec4, GpuGroup, GpuLeanParams, GpuPiece, GpuRigid};
use super::shaders::{self, LeanPieces};
use super::{Finished, GpuContext, InFlight, LineOutputs};
use crate::codes::{combine_words, split_word, GPU_RECHECK};
use crate::error::{Error, Result};
use crate::evaluate::plan::{FrameTable, Plan};
use crate::frame::Frame;
use crate::kinematics::FrameCache;
use crate::model::Model;
use nalgebra::Vector3;

/// [`GpuGroup`]'s `frame_p` / `frame_s` for end points given in their pieces' frame already
/// (`FIXED` in shaders/lean.wgsl): they sit on the body of the obstacle they wrap, or of the
/// straight piece's P, so no transform is needed per pose.
pub const FIXED: u32 = u32::MAX;

/// The most bytes of pieces (and, separately, of groups) the lean kernel reads from a uniform
/// buffer ([`LeanPieces::Uniform`]); above it, or above the adapter's own limit, from storage.
pub const UNIFORM_PIECE_BYTES: u64 = 64 * 1024;

/// The resident description of the lean lines and of their per-pose frame table.
#[derive(Clone, Debug, Default)]
pub struct LeanLines {
    /// The column of each line in the outputs (its index among the evaluated lines).
    columns: Vec<usize>,
    /// The slots of each line's pieces, which [`LeanLines::rows`] takes to rows of the
    /// kernel's outputs.
    lines: Vec<std::ops::Range<usize>>,
    /// The row of the kernel's outputs (the place in `pieces`) of each slot.
    rows: Vec<usize>,
    /// Each line's length between points fixed on one body, the same at every pose: its
    /// straight segments with both ends on one body, measured once and not in the kernel.
    fixed: Vec<f64>,
    /// The pieces in the kernel's order: group by group.
    pieces: Vec<GpuPiece>,
    groups: Vec<GpuGroup>,
    /// The frames a pose's table holds: each piece's end points into its frame.
    table: FrameTable,
}

impl LeanLines {
    /// The pieces of the plan's lines.
    pub fn new(plan: &Plan) -> LeanLines {
        let mut lean = LeanLines::default();
        // The pieces in the order of the lines (their slots), each with its group's key: the two
        // table entries it needs and its kind.
        let mut by_slot: Vec<((u32, u32, u32), GpuPiece)> = Vec::new();
        for line in &plan.lines {
            let first = by_slot.len();
            for piece in &line.pieces {
                let ((body_p, p), (body_s, s)) = (piece.p, piece.s);
                // A wrap in its obstacle's frame; a straight segment in P's body frame.
                let (radius, y) = match piece.wrap {
                    None => (0.0, (body_p, Frame::IDENTITY)),
                    Some(w) => (w.radius, (w.body, w.frame)),
                };
                // An end point on the frame's own body is fixed in it: placed here, once.
                let mut end = |body: usize, x: Vector3<f64>| match body == y.0 {
                    true => (FIXED, y.1.to_local(&x)),
                    false => (lean.table.entry((body, Frame::IDENTITY), y) as u32, x),
                };
                let ((frame_p, p), (frame_s, s)) = (end(body_p, p), end(body_s, s));
                let piece_gpu = GpuPiece { p: [p.x as f32, p.y as f32, p.z as f32, radius as f32], s: vec4(&s) };
                by_slot.push(((frame_p, frame_s, kind_code(piece.wrap.map(|w| w.kind))), piece_gpu));
            }
            lean.columns.push(line.line);
            lean.lines.push(first..by_slot.len());
            lean.fixed.push(line.fixed);
        }
        // Grouped by their frames and kind, so that the kernel loads each frame of a pose once
        // and its pieces hold nothing a whole group shares.
        let mut order: Vec<usize> = (0..by_slot.len()).collect();
        order.sort_by_key(|&slot| (by_slot[slot].0, slot));
        lean.rows = vec![0; by_slot.len()];
        for (row, &slot) in order.iter().enumerate() {
            let ((frame_p, frame_s, kind), piece) = by_slot[slot];
            match lean.groups.last_mut() {
                Some(g) if (g.frame_p, g.frame_s, g.kind) == (frame_p, frame_s, kind) => g.end += 1,
                _ => lean.groups.push(GpuGroup { frame_p, frame_s, kind, end: row as u32 + 1 }),
            }
            lean.pieces.push(piece);
            lean.rows[slot] = row;
        }
        lean
    }

    /// Frames in each pose's table.
    pub fn frames_per_pose(&self) -> usize {
        self.table.len()
    }

    /// Per (pose, line): its fixed length plus the sum of its pieces' lengths (f64), their
    /// highest status and the union of their flags, from the kernel's answers per (piece,
    /// pose), written straight into `out`. Returns the (pose, column) of every line whose sum
    /// is not finite (its status and flags are left unwritten there).
    fn write_lines(&self, lengths: &[f32], words: &[u32], out: LineOutputs<'_>) -> Vec<(usize, usize)> {
        let LineOutputs { n_lines, lengths: out_lengths, status: out_status, flags: out_flags, .. } = out;
        if self.lines.is_empty() || n_lines == 0 {
            return Vec::new();
        }
        let n_poses = out_lengths.len() / n_lines;
        // Blocks of poses: each line's sums over a block are made along the kernel's rows,
        // then written into the block's (pose, line) rows, which stay in cache.
        const BLOCK: usize = 256;
        let blocks = out_lengths
            .par_chunks_mut(BLOCK * n_lines)
            .zip(out_status.par_chunks_mut(BLOCK * n_lines))
            .zip(out_flags.par_chunks_mut(BLOCK * n_lines))
            .enumerate();
        blocks
            .map(|(b, ((length, status), flags))| {
                let (first, n) = (b * BLOCK, length.len() / n_lines);
                let (mut sum, mut word) = ([0.0f64; BLOCK], [0u32; BLOCK]);
                let mut redo = Vec::new();
                for ((range, &fixed), &c) in self.lines.iter().zip(&self.fixed).zip(&self.columns) {
                    sum[..n].fill(fixed);
                    word[..n].fill(0);
                    for j in range.clone() {
                        let row = self.rows[j] * n_poses + first..self.rows[j] * n_poses + first + n;
                        for ((s, w), (&l, &x)) in
                            sum.iter_mut().zip(&mut word).zip(lengths[row.clone()].iter().zip(&words[row]))
                        {
                            *s += l as f64;
                            *w = combine_words(*w, x);
                        }
                    }
                    for (k, (&s, &w)) in sum[..n].iter().zip(&word[..n]).enumerate() {
                        let i = k * n_lines + c;
                        length[i] = s;
                        let (code, bits) = split_word(w);
                        if s.is_finite() && bits & GPU_RECHECK == 0 {
                            (status[i], flags[i]) = (code, bits);
                        } else {
                            redo.push((first + k, c));
                        }
                    }
                }
                redo
            })
            .reduce(Vec::new, |mut a, b| {
                a.extend(b);
                a
            })
    }
}

struct Slot {
    params: wgpu::Buffer,
    frames: wgpu::Buffer,
    length: wgpu::Buffer,
    status: wgpu::Buffer,
    /// Buffers the lengths and status are copied into to be read, unless the device maps
    /// `length` and `status` themselves ([`GpuContext::maps_storage`]).
    read: Option<[wgpu::Buffer; 2]>,
    bind: wgpu::BindGroup,
}

impl Slot {
    /// The buffers the answers are read from.
    fn readable(&self) -> [&wgpu::Buffer; 2] {
        self.read.as_ref().map_or([&self.length, &self.status], |[l, s]| [l, s])
    }
}

/// The resident lean lines and two buffer sets for the lean kernel.
pub struct LeanRunner {
    pipeline: wgpu::ComputePipeline,
    plan: LeanLines,
    slots: InFlight<Slot>,
    /// The frame tables of the chunk being started, kept between chunks.
    table: Vec<GpuRigid>,
    max_poses: usize,
    piece_binding: LeanPieces,
}

impl LeanRunner {
    /// Uploads the lines of `plan` and sizes chunks of at most `max_poses` poses to the device's
    /// limits.
    pub fn new(ctx: &GpuContext, plan: &Plan, max_poses: usize) -> Result<LeanRunner> {
        let plan = LeanLines::new(plan);
        let (per_pose, n_pieces) = (plan.frames_per_pose(), plan.pieces.len().max(1));
        let binding = ctx.max_storage_binding();
        let per_pose_bytes = ((per_pose * std::mem::size_of::<GpuRigid>()).max(n_pieces * 4)) as u64;
        let by_dispatch = (ctx.limits.max_compute_workgroups_per_dimension as usize).pow(2).saturating_mul(64);
        let max_poses = max_poses.min((binding / per_pose_bytes.max(1)) as usize).min(by_dispatch).max(1);
        let piece_bytes = (n_pieces * std::mem::size_of::<GpuPiece>()) as u64;
        let group_bytes = (plan.groups.len() * std::mem::size_of::<GpuGroup>()) as u64;
        if piece_bytes.max(group_bytes).max(per_pose_bytes) > binding {
            return Err(Error::Gpu(format!(
                "{n_pieces} pieces in {} groups and {per_pose} frames a pose do not fit one storage binding of \
                 {binding} bytes",
                plan.groups.len()
            )));
        }
        // Bindings may not be empty.
        let (no_piece, no_group) = ([GpuPiece::default()], [GpuGroup::default()]);
        let pieces = if plan.pieces.is_empty() { &no_piece } else { &plan.pieces[..] };
        let groups = if plan.groups.is_empty() { &no_group } else { &plan.groups[..] };
        // At most 64 KiB, whatever an adapter allows: a broadcast pays only from the constant
        // cache, and some adapters report uniform bindings of gigabytes.
        let fits = |bytes: usize| bytes as u64 <= ctx.limits.max_uniform_buffer_binding_size.min(UNIFORM_PIECE_BYTES);
        let piece_binding = match fits(std::mem::size_of_val(pieces)) && fits(std::mem::size_of_val(groups)) {
            true => LeanPieces::Uniform { pieces: pieces.len(), groups: groups.len() },
            false => LeanPieces::Storage,
        };
        let usage = match piece_binding {
            LeanPieces::Uniform { .. } => wgpu::BufferUsages::UNIFORM,
            LeanPieces::Storage => wgpu::BufferUsages::STORAGE,
        };
        let resident = |label: &str, contents: &[u8]| {
            ctx.device.create_buffer_init(&wgpu::util::BufferInitDescriptor { label: Some(label), contents, usage })
        };
        let pieces_buf = resident("lean pieces", bytemuck::cast_slice(pieces));
        let groups_buf = resident("lean groups", bytemuck::cast_slice(groups));
        let pipeline = ctx.pipeline(&shaders::lean(piece_binding), "evaluate_lean")?;
        let buffer = |label: &str, size: u64, usage: wgpu::BufferUsages| {
            ctx.device.create_buffer(&wgpu::BufferDescriptor {
                label: Some(label),
                size: size.max(48),
                usage,
                mapped_at_creation: false,
            })
        };
        let evals = (max_poses * n_pieces) as u64;
        let out = match ctx.maps_storage() {
            true => wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::MAP_READ,
            false => wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_SRC,
        };
        let read = wgpu::BufferUsages::MAP_READ | wgpu::BufferUsages::COPY_DST;
        let make_slot = |k: usize| {
            let params = buffer("lean params", 16, wgpu::BufferUsages::UNIFORM | wgpu::BufferUsages::COPY_DST);
            let frames = buffer(
                "lean frames",
                (max_poses * per_pose * std::mem::size_of::<GpuRigid>()) as u64,
                wgpu::BufferUsages::STORAGE | wgpu::BufferUsages::COPY_DST,
            );
            let length = buffer("lean lengths", evals * 4, out);
            let status = buffer("lean status", evals * 4, out);
            let read = (!ctx.maps_storage())
                .then(|| [buffer("lean read lengths", evals * 4, read), buffer("lean read status", evals * 4, read)]);
            let bind = ctx.device.create_bind_group(&wgpu::BindGroupDescriptor {
                label: Some(if k == 0 { "lean 0" } else { "lean 1" }),
                layout: &pipeline.get_bind_group_layout(0),
                entries: &[
                    wgpu::BindGroupEntry { binding: 0, resource: params.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 1, resource: pieces_buf.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 2, resource: frames.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 3, resource: length.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 4, resource: status.as_entire_binding() },
                    wgpu::BindGroupEntry { binding: 5, resource: groups_buf.as_entire_binding() },
                ],
            });
            Slot { params, frames, length, status, read, bind }
        };
        let slots =
            ctx.validated("setting up the lean kernel's buffers", || InFlight::new(make_slot(0), make_slot(1)))?;
        Ok(LeanRunner { pipeline, plan, slots, table: Vec::new(), max_poses, piece_binding })
    }

    /// The most poses one chunk takes.
    pub fn max_poses(&self) -> usize {
        self.max_poses
    }

    /// Frames in each pose's table.
    pub fn frames_per_pose(&self) -> usize {
        self.plan.frames_per_pose()
    }

    /// Where the kernel reads its pieces and groups from: uniform buffers when they fit one,
    /// else storage buffers ([`LeanPieces`]).
    pub fn piece_binding(&self) -> LeanPieces {
        self.piece_binding
    }

    /// (x, y) workgroups for `n_poses`, and the parameters of that dispatch.
    fn dispatch(&self, ctx: &GpuContext, n_poses: usize) -> ((u32, u32), GpuLeanParams) {
        let params = GpuLeanParams {
            n_poses: n_poses as u32,
            n_groups: self.plan.groups.len() as u32,
            frames_per_pose: self.plan.frames_per_pose() as u32,
            _pad: 0,
        };
        (ctx.dispatch_size(n_poses), params)
    }

    /// Builds the frame tables of a chunk of `n_poses` poses (`poses`: row-major, one value per
    /// model coordinate, radians) from their body frames, uploads them and starts the kernel.
    /// At most two chunks are in flight: [`LeanRunner::finish_into`] the oldest first.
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
        let per_pose = self.plan.frames_per_pose();
        self.table.resize(n_poses * per_pose, GpuRigid::default());
        if per_pose > 0 {
            let table = &self.plan.table;
            self.table.par_chunks_mut(per_pose).enumerate().for_each_init(
                Default::default,
                |(placed, cache): &mut (Vec<Frame>, FrameCache), (k, out)| {
                    let frames = cache.frames(model, &poses[k * n..(k + 1) * n]);
                    table.fill(frames, placed, |e, f| out[e] = GpuRigid::from(&f))
                },
            );
        }
        let ((x, y), params) = self.dispatch(ctx, n_poses);
        let slot = self.slots.free()?;
        ctx.queue.write_buffer(&slot.params, 0, bytemuck::bytes_of(&params));
        ctx.queue.write_buffer(&slot.frames, 0, bytemuck::cast_slice(&self.table));
        let evals = (n_poses * self.plan.pieces.len()) as u64;
        let copies: Vec<_> = match &slot.read {
            Some([l, s]) if evals > 0 => vec![(&slot.length, l, evals * 4), (&slot.status, s, evals * 4)],
            _ => Vec::new(),
        };
        let groups = (evals > 0).then_some((x, y));
        let index = ctx.submit_dispatch("lean", &self.pipeline, &slot.bind, groups, &copies);
        self.slots.started(n_poses, index);
        Ok(())
    }

    /// Benchmarks the kernel alone: uploads one chunk (as for [`LeanRunner::start`]) once, then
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
        let n_lines = self.plan.columns.iter().max().map_or(0, |&c| c + 1);
        let mut batch = crate::evaluate::batch::Batch::zeros(n_poses, n_lines, 0);
        self.finish_into(ctx, LineOutputs::of(&mut batch))?;
        let slot = self.slots.last();
        ctx.time_dispatches(&self.pipeline, &slot.bind, self.dispatch(ctx, n_poses).0, repeats)
    }

    /// Waits for the oldest chunk in flight and writes its lines' answers into `out`, straight
    /// from the mapped buffers; `None` when nothing is in flight.
    pub fn finish_into(&mut self, ctx: &GpuContext, out: LineOutputs<'_>) -> Result<Option<Finished>> {
        // Checked before the chunk is taken, so that a wrong call loses nothing.
        let Some(n_poses) = self.slots.oldest_poses() else {
            return Ok(None);
        };
        out.check(n_poses, &self.plan.columns, 0)?;
        let Some((slot, n_poses, index)) = self.slots.oldest() else {
            return Ok(None);
        };
        let bytes = (n_poses * self.plan.pieces.len() * 4) as u64;
        let (plan, [length, status]) = (&self.plan, slot.readable());
        let redo = ctx.with_mapped(&[(length, bytes), (status, bytes)], Some(index), |data| {
            // Mapped ranges are 8-byte aligned; with no piece there is nothing to cast.
            match (bytemuck::try_cast_slice(data[0]), bytemuck::try_cast_slice(data[1])) {
                // No piece for the kernel: every line is fixed on one body.
                _ if bytes == 0 => Ok(plan.write_lines(&[], &[], out)),
                (Ok(lengths), Ok(words)) => Ok(plan.write_lines(lengths, words, out)),
                _ => Err(Error::Gpu("a mapped result buffer is not 4-byte aligned".into())),
            }
        })??;
        Ok(Some(Finished { n_poses, redo }))
    }
}
