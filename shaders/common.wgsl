// Shared types and constants of every musclewrap kernel. Rust twins: src/evaluate/gpu/layout.rs
// (structs, sizes and offsets asserted there and checked against this file by a test).

// Status codes, as in status.npy (src/codes.rs, Status).
const STATUS_STRAIGHT: u32 = 0u;
const STATUS_WRAPPED: u32 = 1u;
const STATUS_INSIDE: u32 = 2u;

// Flag bits (src/codes.rs), stored in bits 8..15 of a status word (src/codes.rs, word).
const FLAG_PIERCES: u32 = 1u;
// Not a flag of the files: the answer is outside what f32 holds to the stated bound, and the
// host evaluates it again on the f64 reference (src/codes.rs, GPU_RECHECK).
const FLAG_RECHECK: u32 = 128u;

// Where f32 cannot hold a sphere or cylinder answer to max(1e-5 L, 1e-6 scale), measured on
// lavapipe (tests/gpu.rs): a bounding point more than GPU_FAR radii from the centre (from about
// 1e9 radii the products of the closed forms overflow and the answer turns), or within GPU_NEAR
// of the radius of the surface (the tangent lengths lose their digits there, and the inside test
// its meaning). Rust twins: src/evaluate/gpu/mod.rs, GPU_FAR and GPU_NEAR.
const GPU_FAR: f32 = 1e8;
const GPU_NEAR: f32 = 2e-4;

// Whether a wrap with bounding points at squared distances rho2_p and rho2_s from the centre
// (the axis, for a cylinder) of radius |r| is outside that domain.
fn f32_cannot_hold(rho2_p: f32, rho2_s: f32, r: f32) -> bool {
    let r2 = r * r;
    let far = max(rho2_p, rho2_s) > GPU_FAR * GPU_FAR * r2;
    let lo = (1.0 - GPU_NEAR) * (1.0 - GPU_NEAR) * r2;
    let hi = (1.0 + GPU_NEAR) * (1.0 + GPU_NEAR) * r2;
    let near = (rho2_p > lo && rho2_p < hi) || (rho2_s > lo && rho2_s < hi);
    return far || near;
}

// Obstacle kinds a kernel wraps (src/evaluate/gpu/layout.rs, KIND_*).
const KIND_NONE: u32 = 0u;
const KIND_SPHERE: u32 = 1u;
const KIND_CYLINDER: u32 = 2u;

const PI: f32 = 3.14159265358979;
const TAU: f32 = 6.28318530717959;

// Below this |OP × OS| / (|OP| |OS|) the sphere's plane of (C.3) is taken as undefined
// (the f32 counterpart of sphere.rs COLLINEAR_SINE: f32 cannot resolve 1e-14).
const COLLINEAR_SINE: f32 = 1e-6;

// A rigid frame: columns x, y, z of its axes and its origin, each in a vec4 (w unused, 0).
struct Frame {
    x: vec4<f32>,
    y: vec4<f32>,
    z: vec4<f32>,
    origin: vec4<f32>,
}

// The index of an invocation of a workgroup-size-64 kernel dispatched over (x, y) workgroups,
// the grid that src/evaluate/gpu/mod.rs (GpuContext::dispatch_size) makes past the per-dimension limit.
fn invocation_index(gid: vec3<u32>, nwg: vec3<u32>) -> u32 {
    return gid.x + gid.y * nwg.x * 64u;
}

fn frame_to_parent(f: Frame, p: vec3<f32>) -> vec3<f32> {
    return f.origin.xyz + f.x.xyz * p.x + f.y.xyz * p.y + f.z.xyz * p.z;
}

fn frame_to_local(f: Frame, p: vec3<f32>) -> vec3<f32> {
    let d = p - f.origin.xyz;
    return vec3<f32>(dot(f.x.xyz, d), dot(f.y.xyz, d), dot(f.z.xyz, d));
}

// The result of one obstacle set, as the Rust WrapResult reduced to what the GPU reports.
struct Wrap {
    length: f32,
    status: u32,
    pierces: bool,
    q: vec3<f32>,
    t: vec3<f32>,
}

fn straight(p: vec3<f32>, s: vec3<f32>, status: u32, pierces: bool) -> Wrap {
    return Wrap(distance(p, s), status, pierces, p, s);
}
