// Single P/S cases in their obstacle's frame: the kernel behind `musclewrap eval --device gpu`
// and the twin tests of tangency.wgsl, sphere.wgsl and cylinder.wgsl against src/wrap/.
// Rust twins of the structs: src/evaluate/gpu/layout.rs (GpuCase, GpuCaseOut).

struct Case {
    kind: u32,
    radius: f32,
    _pad0: u32,
    _pad1: u32,
    p: vec4<f32>, // w unused
    s: vec4<f32>, // w unused
}

struct CaseOut {
    length: f32,
    status: u32, // status code | flags << 8
    _pad0: u32,
    _pad1: u32,
    q: vec4<f32>, // w unused
    t: vec4<f32>, // w unused
}

@group(0) @binding(0) var<storage, read> cases: array<Case>;
@group(0) @binding(1) var<storage, read_write> results: array<CaseOut>;

@compute @workgroup_size(64)
fn wrap_cases(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = invocation_index(gid, nwg);
    if (i >= arrayLength(&cases)) {
        return;
    }
    let c = cases[i];
    let w = wrap_kind(c.kind, c.radius, c.p.xyz, c.s.xyz);
    let recheck = select(0u, FLAG_RECHECK, recheck_kind(c.kind, c.radius, c.p.xyz, c.s.xyz));
    let flags = select(0u, FLAG_PIERCES, w.pierces) | recheck;
    results[i] = CaseOut(w.length, w.status | (flags << 8u), 0u, 0u, vec4<f32>(w.q, 0.0), vec4<f32>(w.t, 0.0));
}

// The 2-D tangency functions alone: p.xy and s.xy with radius; q = (Q, ok, 0), t = (T, ok, 0),
// length = wrap angle (−1 when inactive).
@compute @workgroup_size(64)
fn tangency_cases(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = invocation_index(gid, nwg);
    if (i >= arrayLength(&cases)) {
        return;
    }
    let c = cases[i];
    let q = tangent_from_start(c.p.xy, c.radius);
    let t = tangent_to_end(c.s.xy, c.radius);
    var angle = -2.0;
    if (q.ok && t.ok) {
        angle = wrap_angle(q.point, t.point, c.radius);
    }
    results[i] = CaseOut(angle, 0u, 0u, 0u, vec4<f32>(q.point, select(0.0, 1.0, q.ok), 0.0), vec4<f32>(t.point, select(0.0, 1.0, t.ok), 0.0));
}
