// The lean batch kernel: length and status word of every (pose, piece) of the lines, nothing
// else (no contact points, no moment arms: those take the full kernel, full.wgsl). CPU twin:
// src/evaluate/cpu/kernels.rs (lean_piece), the same reduction of Appendices C and D to one
// arctangent (its module doc derives it), here in f32. Rust twins of the structs:
// src/evaluate/gpu/layout.rs (GpuLeanParams, GpuGroup, GpuRigid, GpuPiece); host:
// src/evaluate/gpu/lean.rs, which sums the pieces of each line.
//
// A line is a run of pieces, each a straight segment or a wrap over one sphere or cylinder
// between two end points fixed on bodies (a straight segment with both ends on one body has the
// same length at every pose: the host adds it, and it is no piece here). Per pose the host
// uploads a table of rigid transforms: every frame a piece needs its end points in (the
// obstacle's frame for a wrap, P's body frame for a straight segment, whose length does not
// depend on the frame). The pieces come in groups that take the same two frames of the table.
//
// One invocation per pose runs every group's pieces, the closed form of both obstacle sets
// computed as one with no branch. Every invocation walks the same groups and pieces in the same
// order, so each reads the same piece at once: a broadcast from a uniform buffer on hardware,
// and on a software adapter (lavapipe), where the lanes of a SIMD batch run every branch that
// any of them takes and every storage load is a loop over the lanes (about 0.6 ns a float), a
// pose loads each frame it needs once, not once per piece. The host swaps the declarations of
// pieces and groups below for uniform arrays where they fit one (src/evaluate/gpu/shaders.rs,
// LeanPieces). The answers go to rows of one piece each, the poses along the row, so that on
// hardware neighbouring invocations write neighbouring words.
//
// f32 limits: products of four coordinates (ρ_P² ρ_S²) must stay finite, so coordinates up to
// about 1e9 model units; a non-finite length is re-evaluated on the CPU by the host.

struct LeanParams {
    n_poses: u32,
    n_groups: u32,
    frames_per_pose: u32,
    _pad0: u32,
}

// A rigid transform x ↦ A x + t: the rows of the 3 × 4 matrix [A | t]. A pose loads each of
// its frames once for a whole group of pieces, so the matrix's 12 floats cost little there, and
// it applies with fewer operations than a quaternion.
struct Rigid {
    x: vec4<f32>,
    y: vec4<f32>,
    z: vec4<f32>,
}

// The pieces from the previous group's end to this one's: one kind, and end points that come
// into their frames by the same two frames.
struct Group {
    frame_p: u32,       // index into a pose's table: P's body in the pieces' frames, or FIXED
    frame_s: u32,       // S's body in the pieces' frames, or FIXED
    kind: u32,          // KIND_NONE, KIND_SPHERE, KIND_CYLINDER
    end: u32,
}

// A piece's answers go to the row of the outputs that is its index.
struct Piece {
    p: vec4<f32>,       // P in its body's frame; w the radius, signed for the cylinder
    s: vec4<f32>,       // S in its body's frame; w unused
}

// An end point given in the piece's frame already (src/evaluate/gpu/lean.rs, FIXED).
const FIXED: u32 = 0xffffffffu;

@group(0) @binding(0) var<uniform> params: LeanParams;
@group(0) @binding(1) var<storage, read> pieces: array<Piece>;
@group(0) @binding(5) var<storage, read> groups: array<Group>;
@group(0) @binding(2) var<storage, read> frames: array<Rigid>;      // n_poses × frames_per_pose
@group(0) @binding(3) var<storage, read_write> out_length: array<f32>; // n_pieces × n_poses
@group(0) @binding(4) var<storage, read_write> out_status: array<u32>;

// Length and status code | FLAG_PIERCES << 8 of one piece.
struct PieceOut {
    length: f32,
    word: u32,
}

fn apply(f: Rigid, p: vec3<f32>) -> vec3<f32> {
    return vec3<f32>(dot(f.x.xyz, p), dot(f.y.xyz, p), dot(f.z.xyz, p)) + vec3<f32>(f.x.w, f.y.w, f.z.w);
}

// atan(y / x) in [0, π] for y ≥ 0 (0 when both are 0), branch-free: Cephes' atanf on the ratio
// min/max ∈ [0, 1], reduced about tan(π/4) above tan(π/8). Twin: src/evaluate/cpu/kernels.rs, atan2_upper.
fn atan2_upper(y: f32, x: f32) -> f32 {
    let ax = abs(x);
    let lo = min(y, ax);
    let hi = max(y, ax);
    let big = lo > 0.41421356 * hi;
    // The denominator is 0 only when x = y = 0, where the numerator is 0 too.
    let den = select(hi, lo + hi, big);
    let t = select(lo, lo - hi, big) / select(1.0, den, den > 0.0);
    let z = t * t;
    var a = (((8.05374449538e-2 * z - 1.38776856032e-1) * z + 1.99777106478e-1) * z - 3.33329491539e-1) * z * t + t;
    a = select(a, a + 0.78539816, big);
    a = select(a, 1.57079633 - a, y > ax);
    return select(a, PI - a, x < 0.0);
}

// One piece in its frame, both obstacle sets in one branch-free form (its CPU twin:
// src/evaluate/cpu/kernels.rs, lean_piece). With ρ_P², ρ_S², P·S and the turn c from OP to OS in the
// plane of wrapping (the sphere's plane of O, P and S (C.3), where c = |P × S| ≥ 0; the
// cylinder's cross-section, where c = sgn(R)(P × S)_z), the tangent lengths |PQ|, |TS| are
// (C.6), (C.7) / (D.1), (D.2), and e^{iφ} is, up to a positive factor,
// (P·S + ic)(|R| − i|PQ|)(|R| − i|TS|): (A.2) holds when its imaginary part is ≥ 0.
fn lean_piece(kind: u32, r: f32, p: vec3<f32>, s: vec3<f32>) -> PieceOut {
    let sphere = kind == KIND_SPHERE;
    let plane = select(vec3<f32>(1.0, 1.0, 0.0), vec3<f32>(1.0), sphere);
    let rho2_p = dot(p * plane, p);
    let rho2_s = dot(s * plane, s);
    let d = dot(p * plane, s);
    let e = s - p;
    // The turn, as P × (S − P) where S and P lie close: exact there (its CPU twin and the
    // reference's cross_near do the same).
    let b = select(s, e, 4.0 * dot(e * plane, e) < min(rho2_p, rho2_s));
    let c = select((p.x * b.y - p.y * b.x) * sign(r), length(cross(p, b)), sphere);
    let ra = abs(r);
    let ap = sqrt(max(rho2_p - ra * ra, 0.0));
    let as_ = sqrt(max(rho2_s - ra * ra, 0.0));
    // e^{-i(α_P + α_S)} times ρ_P ρ_S, then e^{iφ} up to a positive factor.
    let wr = ra * ra - ap * as_;
    let wi = -ra * (ap + as_);
    let zr = d * wr - c * wi;
    let zi = d * wi + c * wr;
    let planar = ap + as_ + ra * atan2_upper(max(zi, 0.0), zr);
    let inside = kind != KIND_NONE && (rho2_p < ra * ra || rho2_s < ra * ra);
    // P, O, S collinear with O outside PS: the sphere's plane is undefined and PS misses it.
    let wraps = kind != KIND_NONE && zi >= 0.0 && !inside && !(sphere && c == 0.0 && d > 0.0);
    // (D.3)-(D.7): the cylinder's unrolled straight line; the sphere's path is planar.
    let dz = select(e.z, 0.0, sphere);
    let l2 = select(dot(e, e), planar * planar + dz * dz, wraps);
    // (D.6): does the cylinder's straight segment cut it? Its closest approach to the axis,
    // without a division (as its CPU twin); a straight sphere path never does.
    let dd = dot(e.xy, e.xy);
    let pd = dot(p.xy, e.xy);
    let cuts = kind == KIND_CYLINDER && pd <= 0.0 && -pd <= dd && rho2_p * dd - pd * pd < ra * ra * dd;
    let straight_word = select(STATUS_STRAIGHT, STATUS_STRAIGHT | (FLAG_PIERCES << 8u), cuts);
    let word = select(select(straight_word, STATUS_WRAPPED, wraps), STATUS_INSIDE | (FLAG_PIERCES << 8u), inside);
    // Outside what f32 holds: the host evaluates it again (common.wgsl, f32_cannot_hold).
    let recheck = kind != KIND_NONE && f32_cannot_hold(rho2_p, rho2_s, r);
    return PieceOut(sqrt(l2), word | select(0u, FLAG_RECHECK << 8u, recheck));
}

@compute @workgroup_size(64)
fn evaluate_lean(@builtin(global_invocation_id) gid: vec3<u32>, @builtin(num_workgroups) nwg: vec3<u32>) {
    let pose = invocation_index(gid, nwg);
    if (pose >= params.n_poses) {
        return;
    }
    let t = pose * params.frames_per_pose;
    var k = 0u;
    for (var g = 0u; g < params.n_groups; g++) {
        let group = groups[g];
        // An end point on the pieces' own body comes in their frame already (FIXED).
        var to_p: Rigid;
        if (group.frame_p != FIXED) {
            to_p = frames[t + group.frame_p];
        }
        var to_s: Rigid;
        if (group.frame_s != FIXED) {
            to_s = frames[t + group.frame_s];
        }
        for (; k < group.end; k++) {
            let piece = pieces[k];
            var p = piece.p.xyz;
            if (group.frame_p != FIXED) {
                p = apply(to_p, p);
            }
            var s = piece.s.xyz;
            if (group.frame_s != FIXED) {
                s = apply(to_s, s);
            }
            let out = lean_piece(group.kind, piece.p.w, p, s);
            let i = k * params.n_poses + pose;
            out_length[i] = out.length;
            out_status[i] = out.word;
        }
    }
}
