// The full batch kernel: one invocation per (pose, line), lengths, status words and moment
// arms. The model's lines stay resident; per pose only the body frames and the moment
// coordinates' motions of each body are uploaded. Each invocation walks its line's points in the root frame,
// wraps its obstacle (sphere or cylinder) between the points around it, and writes the length,
// the status word and −dL/dq per moment coordinate. Rust twins: src/evaluate/gpu/layout.rs
// (GpuParams, GpuLine, GpuPoint, GpuMotion, GpuFrame); host: src/evaluate/gpu/full.rs; CPU
// twins: src/evaluate/reference.rs (evaluate_line) and src/evaluate/moment_arm.rs.

struct Params {
    n_poses: u32,
    n_lines: u32,
    n_bodies: u32,
    n_moments: u32,     // coordinates to take moment arms about (0: none)
}

// The instantaneous motion of one body under one coordinate at one pose: rotation about `axis`
// (times the rate of turn) through `centre`, which moves at `linear`, root frame; the sum of
// the motions of every joint above the body that the coordinate moves, its own, a coupler's or
// a rhythm's (src/kinematics/motion.rs, CoordinateMotion; src/evaluate/gpu/full.rs, body_motion).
struct Motion {
    axis: vec4<f32>,    // w unused
    centre: vec4<f32>,  // w unused
    linear: vec4<f32>,  // w unused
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
@group(0) @binding(6) var<storage, read> motions: array<Motion>;     // n_poses × n_moments × n_bodies
@group(0) @binding(7) var<storage, read> body_masks: array<u32>;     // bit k: moment coordinate k moves the body
@group(0) @binding(8) var<storage, read_write> out_moments: array<f32>; // n_evaluations × n_moments

// Velocity of the point x of `body` under moment coordinate k at `pose`.
fn velocity(pose: u32, k: u32, body: u32, x: vec3<f32>) -> vec3<f32> {
    if ((body_masks[body] & (1u << k)) == 0u) {
        return vec3<f32>(0.0);
    }
    let m = motions[(pose * params.n_moments + k) * params.n_bodies + body];
    return cross(m.axis.xyz, x - m.centre.xyz) + m.linear.xyz;
}

// Adds û·(v_b − v_a) of the straight piece a → b to every moment coordinate's dL/dq.
fn add_piece(pose: u32, a: vec3<f32>, body_a: u32, b: vec3<f32>, body_b: u32, dl: ptr<function, array<f32, 32>>) {
    let d = b - a;
    let n = length(d);
    if (n == 0.0) {
        return;
    }
    let u = d / n;
    for (var k = 0u; k < params.n_moments; k = k + 1u) {
        (*dl)[k] = (*dl)[k] + dot(u, velocity(pose, k, body_b, b) - velocity(pose, k, body_a, a));
    }
}

fn world_point(pose: u32, pt: Point) -> vec3<f32> {
    return frame_to_parent(bodies[pose * params.n_bodies + pt.body], pt.p.xyz);
}

@compute @workgroup_size(64)
fn evaluate(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let i = invocation_index(gid, nwg);
    if (i >= params.n_poses * params.n_lines) {
        return;
    }
    let pose = i / params.n_lines;
    let line = lines[i % params.n_lines];
    var length = 0.0;
    var status = STATUS_STRAIGHT;
    var flags = 0u;
    // dL/dq per moment coordinate: the straight pieces' directions against their ends'
    // velocities (src/evaluate/moment_arm.rs); arcs ride on their rigid obstacle and add nothing.
    var dl: array<f32, 32>;
    var prev_point = points[line.first_point];
    var prev = world_point(pose, prev_point);
    for (var k = 1u; k < line.n_points; k = k + 1u) {
        let next_point = points[line.first_point + k];
        let next = world_point(pose, next_point);
        if (line.kind != KIND_NONE && k - 1u == line.wrap_after) {
            // The obstacle's frame in the root frame: its body's frame composed with its own.
            let b = bodies[pose * params.n_bodies + line.obstacle_body];
            let p_local = frame_to_local(line.frame, frame_to_local(b, prev));
            let s_local = frame_to_local(line.frame, frame_to_local(b, next));
            let w = wrap_kind(line.kind, line.radius, p_local, s_local);
            length = length + w.length;
            status = max(status, w.status);
            flags = flags | select(0u, FLAG_PIERCES, w.pierces);
            flags = flags | select(0u, FLAG_RECHECK, recheck_kind(line.kind, line.radius, p_local, s_local));
            if (params.n_moments > 0u) {
                let q = frame_to_parent(b, frame_to_parent(line.frame, w.q));
                let t = frame_to_parent(b, frame_to_parent(line.frame, w.t));
                if (w.status == STATUS_WRAPPED) {
                    add_piece(pose, prev, prev_point.body, q, line.obstacle_body, &dl);
                    add_piece(pose, t, line.obstacle_body, next, next_point.body, &dl);
                } else {
                    add_piece(pose, prev, prev_point.body, next, next_point.body, &dl);
                }
            }
        } else {
            length = length + distance(prev, next);
            if (params.n_moments > 0u) {
                add_piece(pose, prev, prev_point.body, next, next_point.body, &dl);
            }
        }
        prev = next;
        prev_point = next_point;
    }
    for (var k = 0u; k < params.n_moments; k = k + 1u) {
        out_moments[i * params.n_moments + k] = 0.0 - dl[k]; // never -0.0
    }
    out_length[i] = length;
    out_status[i] = status | (flags << 8u);
}
