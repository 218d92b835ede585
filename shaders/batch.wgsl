// The batch kernel: one invocation per (pose, line). The model's lines stay resident; per pose
// only the body frames are uploaded. Each invocation walks its line's points in the root frame,
// wraps its obstacle (sphere or cylinder) between the points around it, and writes the length
// and the status word. Rust twins: src/gpu/layout.rs (GpuParams, GpuLine, GpuPoint, Frame);
// CPU twin: src/eval.rs (evaluate_line).

struct Params {
    n_poses: u32,
    n_lines: u32,
    n_bodies: u32,
    want_contacts: u32,
}

struct LineDesc {
    first_point: u32,
    n_points: u32,
    wrap_after: u32,    // the obstacle sits between points wrap_after and wrap_after + 1
    kind: u32,          // KIND_NONE, KIND_SPHERE, KIND_CYLINDER
    obstacle_body: u32,
    radius: f32,
    _pad0: u32,
    _pad1: u32,
    frame: Frame,       // the obstacle's frame in its body's frame
}

struct Point {
    p: vec4<f32>,       // the point in its body's frame; w unused
    body: u32,
    _pad0: u32,
    _pad1: u32,
    _pad2: u32,
}

@group(0) @binding(0) var<uniform> params: Params;
@group(0) @binding(1) var<storage, read> lines: array<LineDesc>;
@group(0) @binding(2) var<storage, read> points: array<Point>;
@group(0) @binding(3) var<storage, read> bodies: array<Frame>;     // n_poses × n_bodies
@group(0) @binding(4) var<storage, read_write> out_length: array<f32>;
@group(0) @binding(5) var<storage, read_write> out_status: array<u32>;
@group(0) @binding(6) var<storage, read_write> out_contacts: array<vec4<f32>>; // 2 per evaluation when wanted

fn world_point(pose: u32, pt: Point) -> vec3<f32> {
    return frame_to_parent(bodies[pose * params.n_bodies + pt.body], pt.p.xyz);
}

@compute @workgroup_size(64)
fn evaluate(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = gid.x + gid.y * nwg.x * 64u;
    if (i >= params.n_poses * params.n_lines) {
        return;
    }
    let pose = i / params.n_lines;
    let line = lines[i % params.n_lines];
    var length = 0.0;
    var status = STATUS_STRAIGHT;
    var flags = 0u;
    var q = vec3<f32>(0.0);
    var t = vec3<f32>(0.0);
    var prev = world_point(pose, points[line.first_point]);
    for (var k = 1u; k < line.n_points; k = k + 1u) {
        let next = world_point(pose, points[line.first_point + k]);
        if (line.kind != KIND_NONE && k - 1u == line.wrap_after) {
            // The obstacle's frame in the root frame: its body's frame composed with its own.
            let b = bodies[pose * params.n_bodies + line.obstacle_body];
            let p_local = frame_to_local(line.frame, frame_to_local(b, prev));
            let s_local = frame_to_local(line.frame, frame_to_local(b, next));
            let w = wrap_kind(line.kind, line.radius, p_local, s_local);
            length = length + w.length;
            status = max(status, w.status);
            flags = flags | select(0u, FLAG_PIERCES, w.pierces);
            q = frame_to_parent(b, frame_to_parent(line.frame, w.q));
            t = frame_to_parent(b, frame_to_parent(line.frame, w.t));
        } else {
            length = length + distance(prev, next);
        }
        prev = next;
    }
    out_length[i] = length;
    out_status[i] = status | (flags << 8u);
    if (params.want_contacts != 0u) {
        out_contacts[2u * i] = vec4<f32>(q, 0.0);
        out_contacts[2u * i + 1u] = vec4<f32>(t, 0.0);
    }
}
