//! Buffer element types shared with the WGSL kernels, each `#[repr(C)]` and `Pod`, padded by
//! hand to 16 bytes, with its size asserted. WGSL twins: `shaders/common.wgsl` (Frame),
//! `shaders/cases.wgsl` (Case, CaseOut), `shaders/full.wgsl` (Params, LineDesc, Point, Motion),
//! `shaders/lean.wgsl` (LeanParams, Group, Rigid, Piece). A test reflects the shaders with naga
//! and checks every size and member offset against these.

use bytemuck::{Pod, Zeroable};
use nalgebra::Vector3;

use crate::evaluate::plan::WrapKind;
use crate::frame::Frame;

/// Obstacle kind: no obstacle (a straight line).
pub const KIND_NONE: u32 = 0;
/// Obstacle kind: single sphere.
pub const KIND_SPHERE: u32 = 1;
/// Obstacle kind: single cylinder.
pub const KIND_CYLINDER: u32 = 2;

/// The `KIND_*` of a piece or line that wraps `kind`, or none.
pub fn kind_code(kind: Option<WrapKind>) -> u32 {
    match kind {
        None => KIND_NONE,
        Some(WrapKind::Sphere) => KIND_SPHERE,
        Some(WrapKind::Cylinder) => KIND_CYLINDER,
    }
}

/// `wrap_after` of a line without an obstacle.
pub const NO_OBSTACLE: u32 = u32::MAX;

/// A vector as a WGSL `vec4<f32>` with w = 0.
pub fn vec4(v: &Vector3<f64>) -> [f32; 4] {
    [v.x as f32, v.y as f32, v.z as f32, 0.0]
}

/// WGSL `Frame`: axes x, y, z and origin, each a vec4 with w = 0.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuFrame {
    /// x axis in the parent frame.
    pub x: [f32; 4],
    /// y axis.
    pub y: [f32; 4],
    /// z axis.
    pub z: [f32; 4],
    /// Origin.
    pub origin: [f32; 4],
}
const _: () = assert!(std::mem::size_of::<GpuFrame>() == 64);

impl From<&Frame> for GpuFrame {
    fn from(f: &Frame) -> GpuFrame {
        let c = |i: usize| vec4(&f.axes.column(i).into_owned());
        GpuFrame { x: c(0), y: c(1), z: c(2), origin: vec4(&f.origin) }
    }
}

/// WGSL `Case` (shaders/cases.wgsl): one P/S pair in its obstacle's frame.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuCase {
    /// `KIND_SPHERE` or `KIND_CYLINDER`.
    pub kind: u32,
    /// Signed radius.
    pub radius: f32,
    /// Padding.
    pub _pad: [u32; 2],
    /// P, w = 0.
    pub p: [f32; 4],
    /// S, w = 0.
    pub s: [f32; 4],
}
const _: () = assert!(std::mem::size_of::<GpuCase>() == 48);

/// WGSL `CaseOut`.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuCaseOut {
    /// Path length (the tangency kernel: the wrap angle).
    pub length: f32,
    /// Status code | flags << 8.
    pub status: u32,
    /// Padding.
    pub _pad: [u32; 2],
    /// Q (the tangency kernel: Q, ok, 0).
    pub q: [f32; 4],
    /// T (the tangency kernel: T, ok, 0).
    pub t: [f32; 4],
}
const _: () = assert!(std::mem::size_of::<GpuCaseOut>() == 48);

/// WGSL `Params` (shaders/full.wgsl), a uniform.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuParams {
    /// Poses in this dispatch.
    pub n_poses: u32,
    /// Lines on the GPU.
    pub n_lines: u32,
    /// Bodies per pose.
    pub n_bodies: u32,
    /// Coordinates to take moment arms about (at most [`MAX_MOMENTS`]).
    pub n_moments: u32,
}
const _: () = assert!(std::mem::size_of::<GpuParams>() == 16);

/// The most coordinates the full kernel takes moment arms about in one run (the length of its
/// `dl` array and of a body's bit mask).
pub const MAX_MOMENTS: usize = 32;

/// WGSL `Motion`: one coordinate's instantaneous rotation at one pose, root frame.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuMotion {
    /// Axis times rate of turn, w = 0.
    pub axis: [f32; 4],
    /// A point on the axis, w = 0.
    pub centre: [f32; 4],
    /// The velocity of `centre`, w = 0.
    pub linear: [f32; 4],
}
const _: () = assert!(std::mem::size_of::<GpuMotion>() == 48);

/// WGSL `LineDesc`: one line, resident.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuLine {
    /// Index of its first point in the point buffer.
    pub first_point: u32,
    /// Number of points (origin, via points, insertion).
    pub n_points: u32,
    /// The obstacle sits between points `wrap_after` and `wrap_after + 1` ([`NO_OBSTACLE`]: none).
    pub wrap_after: u32,
    /// `KIND_*`.
    pub kind: u32,
    /// The body the obstacle is fixed on.
    pub obstacle_body: u32,
    /// Signed radius.
    pub radius: f32,
    /// Padding.
    pub _pad: [u32; 2],
    /// The obstacle's frame in its body's frame.
    pub frame: GpuFrame,
}
const _: () = assert!(std::mem::size_of::<GpuLine>() == 96);

/// WGSL `Point`: a point fixed on a body.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuPoint {
    /// The point in its body's frame, w = 0.
    pub p: [f32; 4],
    /// Body index.
    pub body: u32,
    /// Padding.
    pub _pad: [u32; 3],
}
const _: () = assert!(std::mem::size_of::<GpuPoint>() == 32);

/// WGSL `LeanParams` (shaders/lean.wgsl), a uniform.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuLeanParams {
    /// Poses in this dispatch.
    pub n_poses: u32,
    /// Groups of pieces ([`GpuGroup`]).
    pub n_groups: u32,
    /// Frames in each pose's table.
    pub frames_per_pose: u32,
    /// Padding.
    pub _pad: u32,
}
const _: () = assert!(std::mem::size_of::<GpuLeanParams>() == 16);

/// WGSL `Group` (shaders/lean.wgsl): the pieces from the previous group's `end` to its own (in
/// the kernel's order), all of one kind, whose end points P and S come into their pieces'
/// frames by the same two frames of a pose's table.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Pod, Zeroable)]
pub struct GpuGroup {
    /// Index into a pose's frame table that takes P into its piece's frame, or `FIXED`.
    pub frame_p: u32,
    /// The same for S.
    pub frame_s: u32,
    /// `KIND_*` of its pieces.
    pub kind: u32,
    /// One past its last piece.
    pub end: u32,
}
const _: () = assert!(std::mem::size_of::<GpuGroup>() == 16);

/// WGSL `Rigid` (shaders/lean.wgsl): a rigid transform x ↦ A x + t as the three rows of the
/// 3 × 4 matrix [A | t].
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuRigid {
    /// First row of A, and t's x.
    pub x: [f32; 4],
    /// Second row of A, and t's y.
    pub y: [f32; 4],
    /// Third row of A, and t's z.
    pub z: [f32; 4],
}
const _: () = assert!(std::mem::size_of::<GpuRigid>() == 48);

impl From<&Frame> for GpuRigid {
    /// The map from `f`'s coordinates to its parent's.
    fn from(f: &Frame) -> GpuRigid {
        let (a, t) = (&f.axes, &f.origin);
        let row = |i: usize| [a[(i, 0)] as f32, a[(i, 1)] as f32, a[(i, 2)] as f32, t[i] as f32];
        GpuRigid { x: row(0), y: row(1), z: row(2) }
    }
}

/// WGSL `Piece`: one straight segment or wrap of a line in the lean kernel, resident; its kind
/// and frames are its [`GpuGroup`]'s, and its answers go to the row of the (piece, pose) output
/// arrays that is its place in the kernel's order.
#[repr(C)]
#[derive(Clone, Copy, Debug, Default, PartialEq, Pod, Zeroable)]
pub struct GpuPiece {
    /// P in its body's frame, and w the signed radius (0 for a straight segment).
    pub p: [f32; 4],
    /// S in its body's frame, w = 0.
    pub s: [f32; 4],
}
const _: () = assert!(std::mem::size_of::<GpuPiece>() == 32);
