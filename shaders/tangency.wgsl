// Circle tangency (B.6, B.7), the wrapping condition (A.2) and the planar arc length (B.8).
// Twin of src/wrap/tangency.rs, function by function.

// A tangent point; ok is false when the point is inside the circle (no tangent exists).
struct Tangent {
    point: vec2<f32>,
    ok: bool,
}

// A point counts as on the surface rather than inside within this relative distance (the Rust
// twin's ON_SURFACE, src/wrap/tangency.rs). In f32, 1 − ON_SURFACE rounds to 1: inside here
// is strictly within the radius.
const ON_SURFACE: f32 = 1e-10;

fn is_inside(rho: f32, r: f32) -> bool {
    return rho < abs(r) * (1.0 - ON_SURFACE);
}

// The tangent length sqrt(ρ² − R²), as sqrt((ρ − |R|)(ρ + |R|)) to keep f32 precision near
// the surface (the Rust twin, src/wrap/tangency.rs tangent_length, takes ρ² in f64).
fn tangent_length(rho: f32, r: f32) -> f32 {
    return sqrt(max((rho - abs(r)) * (rho + abs(r)), 0.0));
}

// (B.6), the sign of the root term read as DESIGN.md says.
fn tangent_from_start(p: vec2<f32>, r: f32) -> Tangent {
    let rho = length(p);
    if (is_inside(rho, r)) {
        return Tangent(p, false);
    }
    let root = tangent_length(rho, r);
    let q = vec2<f32>(p.x * r * r - r * p.y * root, p.y * r * r + r * p.x * root) / (rho * rho);
    return Tangent(q, true);
}

// (B.7), the sign of the root term read as DESIGN.md says.
fn tangent_to_end(s: vec2<f32>, r: f32) -> Tangent {
    let rho = length(s);
    if (is_inside(rho, r)) {
        return Tangent(s, false);
    }
    let root = tangent_length(rho, r);
    let t = vec2<f32>(s.x * r * r + r * s.y * root, s.y * r * r - r * s.x * root) / (rho * rho);
    return Tangent(t, true);
}

// The angle swept from q to t in the direction sgn(r) prescribes, in [0, 2π), from
// atan2(cross, dot) (stable where the law of cosines of (B.8) is not).
fn swept_angle(q: vec2<f32>, t: vec2<f32>, r: f32) -> f32 {
    // q × (t − q) where t and q lie close: exact there (the Rust twin's cross_near).
    let e = t - q;
    let b = select(t, e, 4.0 * dot(e, e) < min(dot(q, q), dot(t, t)));
    let cross = sign(r) * (q.x * b.y - q.y * b.x);
    let d = dot(q, t);
    if (cross == 0.0) {
        return select(PI, 0.0, d >= 0.0);
    }
    let a = atan2(cross, d);
    return select(a, a + TAU, a < 0.0);
}

// (A.2): the wrap angle in [0, π] when the via points are active, −1 when they are not.
fn wrap_angle(q: vec2<f32>, t: vec2<f32>, r: f32) -> f32 {
    let a = swept_angle(q, t, r);
    return select(-1.0, a, a <= PI);
}

// Shortest distance from the origin to the segment a–b.
fn segment_distance_to_origin_2d(a: vec2<f32>, b: vec2<f32>) -> f32 {
    let d = b - a;
    let dd = dot(d, d);
    let t = select(0.0, clamp(-dot(a, d) / dd, 0.0, 1.0), dd > 0.0);
    return length(a + d * t);
}
