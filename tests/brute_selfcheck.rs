#[path = "common/brute.rs"]
mod brute;

// Checks of the brute-force oracle (`tests/common/brute.rs`) against answers derived by hand,
// against slow independent searches, against symmetries, and by sampling its optimal paths
// (they must stay out of the solid, connect P to S, and have the length returned).
//
// Facts used for the hand answers:
// - Tangent from an external point X at distance d to a circle of radius R: length √(d² − R²),
//   the tangent point at angle acos(R/d) from X's direction.
// - Unrolling: a path whose pieces have horizontal (cross-section) lengths a_i and rises h_i,
//   with Σh_i = H fixed, is shortest when h_i ∝ a_i, with length √((Σa_i)² + H²) (triangle
//   inequality). So for cylinders with parallel axes the family minimum is
//   √(L² + H²), L the minimum of the planar (cross-section) family.
// - In the plane, moving the first contact A of P → A → arc → B → S along the circle in the
//   winding sense, inside P's visible window, never lengthens the path (d/dψ of |PA| − Rψ is
//   R(d sin ψ/|PA| − 1) ≤ 0), so where the windows of P and S do not overlap the planar family
//   minimum is the tangent path; where they overlap, the zero-arc path P → A → S competes.

use brute::*;
use nalgebra::{Matrix3, Rotation3, Unit, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;
use std::f64::consts::PI;
use std::time::Instant;

type V = Vector3<f64>;

fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-300)
}

fn arr(v: &V) -> [f64; 3] {
    [v.x, v.y, v.z]
}

fn point(g: &mut ChaCha8Rng, h: f64) -> V {
    V::new(g.random_range(-h..h), g.random_range(-h..h), g.random_range(-h..h))
}

fn rotation(g: &mut ChaCha8Rng) -> Matrix3<f64> {
    let axis = Unit::new_normalize(point(g, 1.0) + V::new(1e-3, 0.0, 0.0));
    Rotation3::from_axis_angle(&axis, g.random_range(-PI..PI)).into_inner()
}

fn signed(g: &mut ChaCha8Rng, lo: f64, hi: f64) -> f64 {
    let r = g.random_range(lo..hi);
    if g.random_bool(0.5) {
        r
    } else {
        -r
    }
}

/// Samples `pieces`, checks that they connect P to S, that no sample lies deeper than
/// `tol` inside the solid (`depth` per piece index), and that the sampled length matches `len`.
fn check_path(name: &str, pieces: &[Piece], p: &V, s: &V, len: f64, depth: &dyn Fn(usize, &V) -> f64) {
    let scale = len.max(1.0);
    assert!((pieces[0].point(0.0) - p).norm() < 1e-9 * scale, "{name}: path does not start at P");
    assert!((pieces[pieces.len() - 1].point(1.0) - s).norm() < 1e-9 * scale, "{name}: path does not end at S");
    for w in pieces.windows(2) {
        assert!((w[0].point(1.0) - w[1].point(0.0)).norm() < 1e-9 * scale, "{name}: pieces do not connect: {w:?}");
    }
    let n = 4000;
    let mut sampled = 0.0;
    for (i, pc) in pieces.iter().enumerate() {
        let mut prev = pc.point(0.0);
        for k in 0..=n {
            let x = pc.point(k as f64 / n as f64);
            let d = depth(i, &x);
            assert!(d <= 1e-9 * scale, "{name}: piece {i} enters the solid by {d:e} at {x:?}");
            sampled += (x - prev).norm();
            prev = x;
        }
    }
    let formula: f64 = pieces.iter().map(|p| p.length()).sum();
    assert!(rel(formula, len) < 1e-9, "{name}: pieces sum to {formula}, reported {len}");
    assert!(rel(sampled, len) < 1e-6, "{name}: sampled length {sampled}, reported {len}");
}

// =============================================================================================
// Sphere
// =============================================================================================

/// Shortest path around a ball, by hand: in the plane O, P, S, the tangent from P, the arc, the
/// tangent to S; straight if the arc would be negative (then PS misses the ball).
fn sphere_by_hand(r: f64, p: &V, s: &V) -> f64 {
    let (dp, ds) = (p.norm(), s.norm());
    let gamma = p.cross(s).norm().atan2(p.dot(s));
    let arc = gamma - (r / dp).acos() - (r / ds).acos();
    if arc <= 0.0 {
        return (s - p).norm();
    }
    (dp * dp - r * r).sqrt() + (ds * ds - r * r).sqrt() + r * arc
}

#[test]
fn sphere_matches_planar_tangent_construction() {
    let mut g = rng(1);
    let (mut worst, mut wrapped) = (0.0f64, 0);
    for _ in 0..300 {
        let r = g.random_range(0.3..2.0);
        let (p, s) = loop {
            let p = point(&mut g, 4.0);
            // Half the cases with S roughly behind the sphere, so that most of those wrap.
            let s = if g.random_bool(0.5) {
                -p * g.random_range(0.5..2.0) + point(&mut g, 1.0)
            } else {
                point(&mut g, 4.0)
            };
            if p.norm() > 1.01 * r && s.norm() > 1.01 * r {
                break (p, s);
            }
        };
        let (got, want) = (brute_sphere(r, arr(&p), arr(&s)), sphere_by_hand(r, &p, &s));
        if want > (s - p).norm() * (1.0 + 1e-12) {
            wrapped += 1;
        }
        assert!(rel(got, want) < 1e-10, "r={r} p={p:?} s={s:?}: brute {got}, hand {want}");
        worst = worst.max(rel(got, want));
    }
    assert!(wrapped > 100, "too few wrapped cases: {wrapped}");
    println!("sphere: worst relative error {worst:e} over 300 cases ({wrapped} wrapped)");
}

#[test]
fn sphere_antipodal_and_collinear() {
    // P, O, S collinear: every plane through them is optimal; the length is
    // 2√(d² − r²) + r(π − 2 acos(r/d)).
    for &(r, d) in &[(1.0f64, 1.5f64), (1.0, 3.0), (0.5, 10.0), (2.0, 2.0001)] {
        let want = 2.0 * (d * d - r * r).sqrt() + r * (PI - 2.0 * (r / d).acos());
        for dir in [V::x(), V::new(1.0, 2.0, -3.0).normalize()] {
            let got = brute_sphere(r, arr(&(dir * d)), arr(&(-dir * d)));
            assert!(rel(got, want) < 1e-10, "r={r} d={d}: {got} vs {want}");
        }
    }
    // Unequal distances, still collinear.
    let (r, dp, ds): (f64, f64, f64) = (1.0, 2.0, 5.0);
    let want = (dp * dp - 1.0).sqrt() + (ds * ds - 1.0).sqrt() + r * (PI - (r / dp).acos() - (r / ds).acos());
    assert!(rel(brute_sphere(r, [0.0, 0.0, dp], [0.0, 0.0, -ds]), want) < 1e-10);
}

#[test]
fn sphere_straight_and_grazing() {
    // PS tangent to the sphere at (0, 1, 0): exactly |PS|.
    assert_eq!(brute_sphere(1.0, [-3.0, 1.0, 0.0], [3.0, 1.0, 0.0]), 6.0);
    // Far from the sphere.
    assert_eq!(brute_sphere(1.0, [2.0, 2.0, 0.0], [2.0, -2.0, 1.0]), (16.0f64 + 1.0).sqrt());
    // Just inside the grazing line: continuous, and above |PS| by a tiny amount.
    let (p, s) = (V::new(-3.0, 0.999, 0.0), V::new(3.0, 0.999, 0.0));
    let got = brute_sphere(1.0, arr(&p), arr(&s));
    assert!(got > 6.0 && got - 6.0 < 1e-4 && rel(got, sphere_by_hand(1.0, &p, &s)) < 1e-12, "{got}");
    // Endpoint inside: NaN.
    assert!(brute_sphere(1.0, [0.5, 0.0, 0.0], [3.0, 0.0, 0.0]).is_nan());
}

#[test]
fn sphere_symmetries_and_sampled_paths() {
    let mut g = rng(2);
    for i in 0..40 {
        let r = g.random_range(0.5..1.5);
        let (p, s) = loop {
            let (p, s) = (point(&mut g, 3.0), point(&mut g, 3.0));
            if p.norm() > 1.05 * r && s.norm() > 1.05 * r {
                break (p, s);
            }
        };
        let l = brute_sphere(r, arr(&p), arr(&s));
        assert!(rel(l, brute_sphere(r, arr(&s), arr(&p))) < 1e-11, "swap P, S");
        let m = rotation(&mut g);
        assert!(rel(l, brute_sphere(r, arr(&(m * p)), arr(&(m * s)))) < 1e-11, "rotation");
        assert!(rel(2.5 * l, brute_sphere(2.5 * r, arr(&(2.5 * p)), arr(&(2.5 * s)))) < 1e-11, "scale");
        let sp = Sphere::new(r, arr(&p), arr(&s)).unwrap();
        let (pieces, len) = sp.solve();
        check_path(&format!("sphere case {i}"), &pieces, &p, &s, len, &|_, x| depth_ball(r, x));
    }
}

// =============================================================================================
// Single cylinder
// =============================================================================================

/// The single-cylinder family minimum by hand: the planar tangent path (tangent points at
/// θ_P + sgn(r) acos(R/ρ_P) and θ_S − sgn(r) acos(R/ρ_S)), and, where the windows overlap, the
/// zero-arc path P → A → S by a dense scan refined by golden section; then unrolled.
fn cylinder_by_hand(r: f64, p: &V, s: &V) -> f64 {
    let (rr, sg) = (r.abs(), r.signum());
    let (rp, rs) = (p.x.hypot(p.y), s.x.hypot(s.y));
    let (wp, ws) = ((rr / rp).acos(), (rr / rs).acos());
    let (thp, ths) = (p.y.atan2(p.x), s.y.atan2(s.x));
    let q = thp + sg * wp;
    let t = ths - sg * ws;
    let delta = (sg * (t - q)).rem_euclid(2.0 * PI);
    let mut planar = (rp * rp - rr * rr).sqrt() + rr * delta + (rs * rs - rr * rr).sqrt();
    // Zero arc: A visible from both, |cos(θ − θ_P)| ≥ R/ρ_P and likewise for S.
    let zero_arc = |th: f64| -> f64 {
        let a = V::new(rr * th.cos(), rr * th.sin(), 0.0);
        if (th - thp).cos() < rr / rp - 1e-15 || (th - ths).cos() < rr / rs - 1e-15 {
            return f64::INFINITY;
        }
        (V::new(p.x, p.y, 0.0) - a).norm() + (V::new(s.x, s.y, 0.0) - a).norm()
    };
    let n = 20000;
    let (mut best, mut bt) = (f64::INFINITY, 0.0);
    for i in 0..=n {
        let th = thp - wp + 2.0 * wp * i as f64 / n as f64;
        let v = zero_arc(th);
        if v < best {
            best = v;
            bt = th;
        }
    }
    if best.is_finite() {
        let h = 2.0 * wp / n as f64;
        let (mut lo, mut hi) = (bt - h, bt + h);
        for _ in 0..100 {
            let (m1, m2) = (lo + 0.382 * (hi - lo), lo + 0.618 * (hi - lo));
            if zero_arc(m1) < zero_arc(m2) {
                hi = m2;
            } else {
                lo = m1;
            }
        }
        best = best.min(zero_arc(0.5 * (lo + hi)));
        planar = planar.min(best);
    }
    planar.hypot(s.z - p.z)
}

fn random_outside_cylinder(g: &mut ChaCha8Rng, rr: f64, h: f64) -> V {
    loop {
        let x = point(g, h);
        if x.x.hypot(x.y) > 1.01 * rr {
            return x;
        }
    }
}

#[test]
fn cylinder_matches_unrolled_construction() {
    let mut g = rng(3);
    let mut worst = 0.0f64;
    let t0 = Instant::now();
    let n = 300;
    for _ in 0..n {
        let r = signed(&mut g, 0.3, 1.5);
        let (p, s) = (random_outside_cylinder(&mut g, r.abs(), 4.0), random_outside_cylinder(&mut g, r.abs(), 4.0));
        let (got, want) = (brute_cylinder(r, arr(&p), arr(&s)), cylinder_by_hand(r, &p, &s));
        assert!(rel(got, want) < 1e-10, "r={r} p={p:?} s={s:?}: brute {got}, hand {want}");
        worst = worst.max(rel(got, want));
    }
    println!("cylinder: worst relative error {worst:e} over {n} cases, {:?} per call", t0.elapsed() / n);
}

#[test]
fn cylinder_constructed_geodesics() {
    // P → Q along the helix tangent, helix Q → T (angle Δ, elevation β), T → S along the
    // tangent: a C1 path whose length is a + RΔ/cos β + b by construction. It is the family
    // minimum when the visible windows of P and S do not overlap.
    let mut g = rng(4);
    let mut checked = 0;
    for _ in 0..300 {
        let r = signed(&mut g, 0.3, 1.5);
        let (rr, sg) = (r.abs(), r.signum());
        let (th_q, beta, delta): (f64, f64, f64) =
            (g.random_range(-PI..PI), g.random_range(-1.4..1.4), g.random_range(0.0..6.2));
        let (a, b): (f64, f64) =
            (if g.random_bool(0.1) { 0.0 } else { g.random_range(0.1..4.0) }, g.random_range(0.1..4.0));
        let dir = |th: f64| V::new(-sg * th.sin() * beta.cos(), sg * th.cos() * beta.cos(), beta.sin());
        let z_q: f64 = g.random_range(-2.0..2.0);
        let q = V::new(rr * th_q.cos(), rr * th_q.sin(), z_q);
        let th_t = th_q + sg * delta;
        let t = V::new(rr * th_t.cos(), rr * th_t.sin(), z_q + rr * delta * beta.tan());
        let (p, s) = (q - dir(th_q) * a, t + dir(th_t) * b);
        let (wp, ws) = ((rr / p.x.hypot(p.y)).min(1.0).acos(), (rr / s.x.hypot(s.y)).min(1.0).acos());
        let want = a + rr * delta / beta.cos() + b;
        let got = brute_cylinder(r, arr(&p), arr(&s));
        assert!(got <= want * (1.0 + 1e-10), "family minimum above a member: {got} > {want}");
        if delta + 2.0 * (wp + ws) < 2.0 * PI - 1e-6 {
            assert!(rel(got, want) < 1e-10, "r={r} β={beta} Δ={delta} a={a} b={b}: brute {got}, built {want}");
            checked += 1;
        }
    }
    assert!(checked > 100, "{checked}");
}

#[test]
fn cylinder_hand_cases() {
    // P and S at distance ρ on opposite sides (angles 0 and π): by unrolling,
    // √((2√(ρ² − R²) + R(π − 2 acos(R/ρ)))² + H²), either sense.
    for &(rr, rho, h) in &[(1.0f64, 2.0f64, 0.0f64), (1.0, 3.0, 2.5), (0.4, 1.0, -1.0)] {
        let want = (2.0 * (rho * rho - rr * rr).sqrt() + rr * (PI - 2.0 * (rr / rho).acos())).hypot(h);
        for r in [rr, -rr] {
            let got = brute_cylinder(r, [rho, 0.0, 0.0], [-rho, 0.0, h]);
            assert!(rel(got, want) < 1e-11, "r={r} ρ={rho}: {got} vs {want}");
        }
    }
    // P = (2, 0, 0), S = (0, 2, h), R = 1: the windows [−60°, 60°] and [30°, 150°] overlap; by
    // symmetry the zero-arc path touches at 45°, and it beats both tangent paths (CCW 330°,
    // CW 150°): √((2|PA|)² + h²), |PA|² = (2 − √½)² + ½.
    let pa = ((2.0 - 0.5f64.sqrt()).powi(2) + 0.5).sqrt();
    for r in [1.0, -1.0] {
        let got = brute_cylinder(r, [2.0, 0.0, 0.0], [0.0, 2.0, 1.5]);
        assert!(rel(got, (2.0 * pa).hypot(1.5)) < 1e-11, "r={r}: {got}");
    }
    // P = (3, 0, 0), S at 250°, distance 3, R = 1, counter-clockwise: the tangent points are at
    // 70.5° and 179.5°, a wrap of 109° (under 180°, so (A.2) keeps it) round the far side, of
    // length 2√8 + 1.903; yet PS clears the cylinder, and the windows overlap round 305°, so
    // the family holds a single-contact path barely longer than |PS|.
    let s250 = [3.0 * 250f64.to_radians().cos(), 3.0 * 250f64.to_radians().sin(), 0.0];
    let wrap = 2.0 * 8f64.sqrt() + (250f64 - 2.0 * (1.0f64 / 3.0).acos().to_degrees()).to_radians();
    let got = brute_cylinder(1.0, [3.0, 0.0, 0.0], s250);
    let ps = (V::new(3.0, 0.0, 0.0) - V::from(s250)).norm();
    assert!(cylinder_windows_overlap(1.0, [3.0, 0.0, 0.0], s250));
    assert!(got > ps && got < ps * 1.1 && got < wrap - 2.0, "{got} vs |PS| {ps}, wrap {wrap}");
    assert!(rel(got, cylinder_by_hand(1.0, &V::new(3.0, 0.0, 0.0), &V::from(s250))) < 1e-11);
    // PS tangent to the cylinder at (1, 0, 0): the straight segment, in both senses.
    for r in [1.0, -1.0] {
        assert!(rel(brute_cylinder(r, [1.0, -3.0, -1.0], [1.0, 3.0, 2.0]), 45.0f64.sqrt()) < 1e-12);
    }
    // P on the surface, S across: the path leaves P along the surface.
    let want = (2.0 * 3.0f64.sqrt() * 0.5 + (PI - (0.5f64).acos())).hypot(1.0);
    assert!(rel(brute_cylinder(1.0, [1.0, 0.0, 0.0], [-2.0, 0.0, 1.0]), want) < 1e-11);
    // Inside: NaN.
    assert!(brute_cylinder(1.0, [0.5, 0.0, 0.0], [3.0, 0.0, 0.0]).is_nan());
}

#[test]
fn cylinder_symmetries_and_sampled_paths() {
    let mut g = rng(5);
    for i in 0..40 {
        let r = signed(&mut g, 0.5, 1.5);
        let (p, s) = (random_outside_cylinder(&mut g, r.abs(), 3.0), random_outside_cylinder(&mut g, r.abs(), 3.0));
        let l = brute_cylinder(r, arr(&p), arr(&s));
        // P ↔ S with r → −r (the reversed path winds the other way).
        assert!(rel(l, brute_cylinder(-r, arr(&s), arr(&p))) < 1e-11, "swap");
        // Mirror y → −y with r → −r.
        let my = |x: &V| V::new(x.x, -x.y, x.z);
        assert!(rel(l, brute_cylinder(-r, arr(&my(&p)), arr(&my(&s)))) < 1e-11, "mirror");
        // Rotation about z and translation along z.
        let m = Rotation3::from_axis_angle(&V::z_axis(), g.random_range(-PI..PI)).into_inner();
        let dz = V::new(0.0, 0.0, g.random_range(-5.0..5.0));
        assert!(rel(l, brute_cylinder(r, arr(&(m * p + dz)), arr(&(m * s + dz)))) < 1e-11, "rotation about z");
        assert!(rel(3.0 * l, brute_cylinder(3.0 * r, arr(&(3.0 * p)), arr(&(3.0 * s)))) < 1e-11, "scale");
        let cy = Cylinder::new(r, arr(&p), arr(&s)).unwrap();
        let (pieces, len) = cy.solve();
        let (o, id) = (V::zeros(), Matrix3::identity());
        check_path(&format!("cylinder case {i}"), &pieces, &p, &s, len, &|_, x| depth_cylinder(&o, &id, r, x));
    }
}

// =============================================================================================
// Double cylinder
// =============================================================================================

const ID: [[f64; 3]; 3] = [[1.0, 0.0, 0.0], [0.0, 1.0, 0.0], [0.0, 0.0, 1.0]];

/// A frame's axes as the [[x], [y], [z]] columns `brute_double_cylinder` takes.
fn axes_of(m: &Matrix3<f64>) -> [[f64; 3]; 3] {
    [arr(&m.column(0).into_owned()), arr(&m.column(1).into_owned()), arr(&m.column(2).into_owned())]
}

/// The double-cylinder family with everything mapped by the similarity x → k m x + t (m a
/// rotation; the radii scale by k too).
#[allow(clippy::too_many_arguments)]
fn double_moved(
    m: &Matrix3<f64>,
    k: f64,
    t: &V,
    ou: &V,
    au: &Matrix3<f64>,
    ru: f64,
    ov: &V,
    av: &Matrix3<f64>,
    rv: f64,
    p: &V,
    s: &V,
) -> f64 {
    brute_double_cylinder(
        arr(&(m * ou * k + t)),
        axes_of(&(m * au)),
        k * ru,
        arr(&(m * ov * k + t)),
        axes_of(&(m * av)),
        k * rv,
        arr(&(m * p * k + t)),
        arr(&(m * s * k + t)),
    )
}

#[test]
fn double_parallel_belts_by_hand() {
    let mut g = rng(6);
    // U at the origin, V at (2c, 0), equal radii R, axes along z; P = (−d, 0, 0), S = (2c + d, 0, Z)
    // on the line of centres, which cuts both discs. Both clockwise: the open belt over the tops,
    // tangent from P (touching U at 180° − acos(R/d)), arc asin(R/d) to U's top, along y = R to
    // V's top, arc asin(R/d), tangent to S: 2√(d² − R²) + 2R asin(R/d) + 2c in the plane. Both
    // counter-clockwise: its mirror image under the bottoms, the same length.
    for &(rr, c, d, z) in &[(1.0f64, 2.0f64, 3.0f64, 0.0f64), (0.5, 1.5, 2.0, 1.7), (1.2, 3.0, 1.5, -2.0)] {
        let want = (2.0 * (d * d - rr * rr).sqrt() + 2.0 * rr * (rr / d).asin() + 2.0 * c).hypot(z);
        let (p, s) = (V::new(-d, 0.0, 0.0), V::new(2.0 * c + d, 0.0, z));
        let (ov, id) = (V::new(2.0 * c, 0.0, 0.0), Matrix3::identity());
        for r in [-rr, rr] {
            let got = brute_double_cylinder([0.0; 3], ID, r, arr(&ov), ID, r, arr(&p), arr(&s));
            assert!(rel(got, want) < 1e-10, "open belt R={r}: {got} vs {want}");
        }
        // Crossed belt, U clockwise (over its top) then V counter-clockwise (under its bottom):
        // the internal tangent touches U at φ = acos(R/c) and V at π + φ; planar length
        // 2√(d² − R²) + 2R(π/2 + asin(R/d) − φ) + 2√(c² − R²).
        let phi = (rr / c).acos();
        let crossed = (2.0 * (d * d - rr * rr).sqrt()
            + 2.0 * rr * (PI / 2.0 + (rr / d).asin() - phi)
            + 2.0 * (c * c - rr * rr).sqrt())
        .hypot(z);
        let got_x = brute_double_cylinder([0.0; 3], ID, -rr, arr(&ov), ID, rr, arr(&p), arr(&s));
        assert!(rel(got_x, crossed) < 1e-10, "crossed belt R={rr}: {got_x} vs {crossed}");
        // The same under a random rigid motion, and with V's frame turned upside down
        // (x, −y, −z) and its radius's sign flipped.
        let (m, t) = (rotation(&mut g), point(&mut g, 5.0));
        let flip = Matrix3::from_diagonal(&V::new(1.0, -1.0, -1.0));
        let moved = double_moved(&m, 1.0, &t, &V::zeros(), &id, -rr, &ov, &flip, rr, &p, &s);
        assert!(rel(moved, want) < 1e-10, "open belt moved, V flipped: {moved} vs {want}");
    }
}

/// Planar family of two circles (U centre cu, V centre cv) by a zoomed 4-D grid over
/// (θ_Q in P's window, Δ_U, θ_T in S's window, Δ_V), GH checked against both discs.
#[allow(clippy::too_many_arguments)]
fn double_planar_grid(
    cu: (f64, f64),
    ru: f64,
    su: f64,
    cv: (f64, f64),
    rv: f64,
    sv: f64,
    p: (f64, f64),
    s: (f64, f64),
) -> f64 {
    let pu = (p.0 - cu.0, p.1 - cu.1);
    let sv_ = (s.0 - cv.0, s.1 - cv.1);
    let (cp, wp) = (pu.1.atan2(pu.0), (ru / pu.0.hypot(pu.1)).acos());
    let (cs, ws) = (sv_.1.atan2(sv_.0), (rv / sv_.0.hypot(sv_.1)).acos());
    let f = |x: [f64; 4]| -> f64 {
        let (tq, du, tt, dv) = (cp + wp * x[0], x[1], cs + ws * x[2], x[3]);
        let (tg, th) = (tq + su * du, tt - sv * dv);
        let q = (cu.0 + ru * tq.cos(), cu.1 + ru * tq.sin());
        let gg = (cu.0 + ru * tg.cos(), cu.1 + ru * tg.sin());
        let t = (cv.0 + rv * tt.cos(), cv.1 + rv * tt.sin());
        let h = (cv.0 + rv * th.cos(), cv.1 + rv * th.sin());
        if (h.0 - gg.0) * (gg.0 - cu.0) + (h.1 - gg.1) * (gg.1 - cu.1) < 0.0
            || (gg.0 - h.0) * (h.0 - cv.0) + (gg.1 - h.1) * (h.1 - cv.1) < 0.0
        {
            return f64::INFINITY;
        }
        (p.0 - q.0).hypot(p.1 - q.1) + ru * du + (gg.0 - h.0).hypot(gg.1 - h.1) + rv * dv + (s.0 - t.0).hypot(s.1 - t.1)
    };
    let clamp = |x: [f64; 4]| {
        [x[0].clamp(-1.0, 1.0), x[1].clamp(0.0, 2.0 * PI), x[2].clamp(-1.0, 1.0), x[3].clamp(0.0, 2.0 * PI)]
    };
    let n = 36;
    let mut cands: Vec<(f64, [f64; 4])> = Vec::new();
    for i in 0..=n {
        for j in 0..=n {
            for k in 0..=n {
                for l in 0..=n {
                    let u = |m: usize| m as f64 / n as f64;
                    let x = [2.0 * u(i) - 1.0, 2.0 * PI * u(j), 2.0 * u(k) - 1.0, 2.0 * PI * u(l)];
                    let v = f(x);
                    if v.is_finite() {
                        cands.push((v, x));
                        if cands.len() > 100_000 {
                            cands.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap());
                            cands.truncate(1000);
                        }
                    }
                }
            }
        }
    }
    cands.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap());
    let mut best = f64::INFINITY;
    for c in cands.iter().take(6) {
        let (mut bv, mut bx) = *c;
        let mut h = [2.0 / n as f64, 2.0 * PI / n as f64, 2.0 / n as f64, 2.0 * PI / n as f64];
        for _ in 0..30 {
            let cx = bx;
            for i in -4..=4 {
                for j in -4..=4 {
                    for k in -4..=4 {
                        for l in -4..=4 {
                            let d = [i, j, k, l];
                            let x = clamp(std::array::from_fn(|m| cx[m] + h[m] * d[m] as f64 / 4.0));
                            let v = f(x);
                            if v < bv {
                                bv = v;
                                bx = x;
                            }
                        }
                    }
                }
            }
            h.iter_mut().for_each(|q| *q *= 0.5);
        }
        best = best.min(bv);
    }
    best
}

#[test]
fn double_parallel_random_vs_planar_grid() {
    let mut g = rng(7);
    let mut worst = 0.0f64;
    for case in 0..5 {
        let (ru, rv) = (signed(&mut g, 0.5, 1.5), signed(&mut g, 0.5, 1.5));
        let cv = (g.random_range(3.0..5.0), g.random_range(-1.0..1.0));
        let (p, s) = loop {
            let p = V::new(g.random_range(-4.0..2.0), g.random_range(-3.0..3.0), g.random_range(-3.0..3.0));
            let s = V::new(g.random_range(2.0..8.0), g.random_range(-3.0..3.0), g.random_range(-3.0..3.0));
            let ok = |x: &V| x.x.hypot(x.y) > 1.05 * ru.abs() && (x.x - cv.0).hypot(x.y - cv.1) > 1.05 * rv.abs();
            if ok(&p) && ok(&s) {
                break (p, s);
            }
        };
        let got = brute_double_cylinder([0.0, 0.0, 0.3], ID, ru, [cv.0, cv.1, -0.7], ID, rv, arr(&p), arr(&s));
        let want =
            double_planar_grid((0.0, 0.0), ru.abs(), ru.signum(), cv, rv.abs(), rv.signum(), (p.x, p.y), (s.x, s.y))
                .hypot(s.z - p.z);
        assert!(
            rel(got, want) < 1e-9,
            "case {case}: ru={ru} rv={rv} cv={cv:?} p={p:?} s={s:?}: brute {got}, grid {want}"
        );
        worst = worst.max(rel(got, want));
    }
    println!("double cylinder vs planar grid: worst relative error {worst:e}");
}

/// A random skew double-cylinder configuration with P and S outside both cylinders.
#[allow(clippy::type_complexity)]
fn random_double(g: &mut ChaCha8Rng) -> (V, Matrix3<f64>, f64, V, Matrix3<f64>, f64, V, V) {
    let (ru, rv) = (signed(g, 0.5, 1.2), signed(g, 0.5, 1.2));
    // Axes at least r_u + r_v + 0.2 apart, so that the cylinders do not meet.
    let (au, av, ov) = loop {
        let (au, av) = (rotation(g), rotation(g));
        let ov = V::new(g.random_range(3.0..4.0), g.random_range(-1.0..1.0), g.random_range(-1.0..1.0));
        let (a, b) = (au.column(2).into_owned(), av.column(2).into_owned());
        let n = a.cross(&b);
        let dist = if n.norm() > 1e-9 { ov.dot(&n).abs() / n.norm() } else { (ov - a * a.dot(&ov)).norm() };
        if dist > ru.abs() + rv.abs() + 0.2 {
            break (au, av, ov);
        }
    };
    let ou = V::zeros();
    let out = |x: &V| depth_cylinder(&ou, &au, ru, x) < -0.05 && depth_cylinder(&ov, &av, rv, x) < -0.05;
    let (p, s) = loop {
        let (p, s) = (point(g, 3.0) - V::new(1.0, 0.0, 0.0), point(g, 3.0) + V::new(4.0, 0.0, 0.0));
        if out(&p) && out(&s) {
            break (p, s);
        }
    };
    (ou, au, ru, ov, av, rv, p, s)
}

#[test]
fn double_symmetries_and_sampled_paths() {
    let mut g = rng(8);
    let t0 = Instant::now();
    let mut calls = 0u32;
    for i in 0..12 {
        let (ou, au, ru, ov, av, rv, p, s) = random_double(&mut g);
        let dc = DoubleCylinder::new(arr(&ou), axes_of(&au), ru, arr(&ov), axes_of(&av), rv, arr(&p), arr(&s)).unwrap();
        let (path, l) = dc.solve();
        calls += 1;
        // A minimum that touches a cylinder at a single point (a zero arc) is a kink of the
        // objective, where Nelder-Mead converges to about 1e-7 only.
        let tol = if path.lengths[1].min(path.lengths[3]) < 1e-6 { 1e-6 } else { 1e-10 };
        assert!(path.viol.iter().all(|v| *v < 1e-9), "case {i}: optimum violates GH: {:?}", path.viol);
        let depth = |k: usize, x: &V| {
            let (du, dv) = (depth_cylinder(&ou, &au, ru, x), depth_cylinder(&ov, &av, rv, x));
            match k {
                0 => du,
                1 => du.abs() - 1e-9, // on U's surface
                2 => du.max(dv),
                3 => dv.abs() - 1e-9, // on V's surface
                _ => dv,
            }
        };
        check_path(&format!("double case {i}"), &path.pieces, &p, &s, l, &depth);
        // Swap: (U, V, P, S, r_u, r_v) → (V, U, S, P, −r_v, −r_u).
        let swapped = brute_double_cylinder(arr(&ov), axes_of(&av), -rv, arr(&ou), axes_of(&au), -ru, arr(&s), arr(&p));
        assert!(rel(l, swapped) < tol, "case {i}: swap {l} vs {swapped}: lengths {:?}", path.lengths);
        // Rigid motion of the common frame.
        let (m, t) = (rotation(&mut g), point(&mut g, 5.0));
        let moved = double_moved(&m, 1.0, &t, &ou, &au, ru, &ov, &av, rv, &p, &s);
        assert!(rel(l, moved) < tol, "case {i}: moved {l} vs {moved}");
        let k = 20.0; // a model in mm
        let scaled = double_moved(&m, k, &(t * k), &ou, &au, ru, &ov, &av, rv, &p, &s);
        assert!(rel(k * l, scaled) < tol, "case {i}: scaled {} vs {scaled}", k * l);
        // V's frame turned about its x axis (x, −y, −z) with r_v → −r_v: same cylinder, same sense.
        let flip = av * Matrix3::from_diagonal(&V::new(1.0, -1.0, -1.0));
        let flipped =
            brute_double_cylinder(arr(&ou), axes_of(&au), ru, arr(&ov), axes_of(&flip), -rv, arr(&p), arr(&s));
        assert!(rel(l, flipped) < tol, "case {i}: flipped {l} vs {flipped}");
        calls += 3;
    }
    println!("double cylinder: {:?} per call", t0.elapsed() / calls);
}

#[test]
fn double_with_a_thin_cylinder_reduces_to_single() {
    // A cylinder of radius ε whose axis crosses the straight T → S part of the optimal
    // single-U path adds a detour of O(ε²): the family minimum is the single-cylinder one.
    let mut g = rng(9);
    let eps = 1e-6;
    for i in 0..6 {
        let r = signed(&mut g, 0.5, 1.5);
        let (p, s) = (random_outside_cylinder(&mut g, r.abs(), 3.0), random_outside_cylinder(&mut g, r.abs(), 3.0));
        let cy = Cylinder::new(r, arr(&p), arr(&s)).unwrap();
        let (pieces, single) = cy.solve();
        let last = pieces.last().unwrap();
        let (a, b) = (last.point(0.0), last.point(1.0));
        if (b - a).norm() < 0.5 {
            continue;
        }
        let x = a + (b - a) * 0.5;
        let d = (b - a).normalize();
        let e1 = d.cross(&point(&mut g, 1.0)).normalize();
        let av = Matrix3::from_columns(&[d, e1.cross(&d), e1]); // V's axis ⊥ TS, through x
        for rv in [eps, -eps] {
            let got = brute_double_cylinder([0.0; 3], ID, r, arr(&x), axes_of(&av), rv, arr(&p), arr(&s));
            assert!(rel(got, single) < 1e-9, "case {i} thin V (r_v={rv}): {got} vs single {single}");
        }
        // Mirror: a thin U across the P → Q part of the single-V path.
        let first = &pieces[0];
        let (a, b) = (first.point(0.0), first.point(1.0));
        if (b - a).norm() < 0.5 {
            continue;
        }
        let x = a + (b - a) * 0.5;
        let d = (b - a).normalize();
        let e1 = d.cross(&point(&mut g, 1.0)).normalize();
        let au = Matrix3::from_columns(&[d, e1.cross(&d), e1]);
        let got = brute_double_cylinder(arr(&x), axes_of(&au), eps, [0.0; 3], ID, r, arr(&p), arr(&s));
        assert!(rel(got, single) < 1e-9, "case {i} thin U: {got} vs single {single}");
    }
}

// =============================================================================================
// Sphere-capped cylinder
// =============================================================================================

#[test]
fn capped_planar_by_hand() {
    // P on the cylinder's surface, P = (R, 0, −L); S = (S_x, 0, S_z) in the same plane through
    // the axis, high above the cap. The path climbs the wall (L), crosses the seam at (R, 0, 0),
    // follows the meridian to the tangent point of S, at polar angle φ_S − acos(R/|S|) in the
    // xz-plane, then runs to S: L + R(φ_S − acos(R/|S|)) + √(|S|² − R²). (With S lower and
    // further across, e.g. R = 1, L = 2, S = (−1.5, 0, 2), that planar path is only a saddle:
    // a helix round the side and a short arc are 1.9% shorter.)
    for &(rr, l, sx, sz) in &[
        (1.0f64, 2.0f64, -0.3f64, 3.0f64),
        (1.0, 2.0, -0.8, 2.5),
        (0.5, 1.0, 0.1, 1.5),
        (2.0, 5.0, -1.0, 4.0),
        (1.0, 2.0, 0.3, 2.0),
    ] {
        let d = sx.hypot(sz);
        let phi = sz.atan2(sx) - (rr / d).acos();
        assert!(phi > 0.0);
        let want = l + rr * phi + (d * d - rr * rr).sqrt();
        for r in [rr, -rr] {
            let got = brute_capped_cylinder(r, [rr, 0.0, -l], [sx, 0.0, sz]);
            assert!(rel(got, want) < 1e-10, "R={r}: {got} vs {want}");
        }
    }
    assert!(brute_capped_cylinder(1.0, [0.5, 0.0, -1.0], [0.0, 0.0, 3.0]).is_nan(), "P inside");
    assert!(brute_capped_cylinder(1.0, [2.0, 0.0, -1.0], [0.0, 0.0, 0.5]).is_nan(), "S inside");
}

/// A C1 path P → Q (tangent) → helix (Δ, elevation β) → W on the seam → great circle (γ) → B →
/// S (tangent), built from its parameters; returns (r, P, S, its length).
fn capped_geodesic(g: &mut ChaCha8Rng, beta: (f64, f64), delta: (f64, f64), gamma: (f64, f64)) -> (f64, V, V, f64) {
    loop {
        let r = signed(g, 0.5, 1.5);
        let (rr, sg) = (r.abs(), r.signum());
        let th_q = g.random_range(-PI..PI);
        let (be, de, ga): (f64, f64, f64) =
            (g.random_range(beta.0..beta.1), g.random_range(delta.0..delta.1), g.random_range(gamma.0..gamma.1));
        let (a, b) = (g.random_range(0.2..3.0), g.random_range(0.2..3.0));
        let dir = |th: f64| V::new(-sg * th.sin() * be.cos(), sg * th.cos() * be.cos(), be.sin());
        let q = V::new(rr * th_q.cos(), rr * th_q.sin(), -rr * de * be.tan());
        let th_w = th_q + sg * de;
        let wh = V::new(th_w.cos(), th_w.sin(), 0.0);
        let dw = dir(th_w);
        let bb = (wh * ga.cos() + dw * ga.sin()) * rr;
        let s = bb + (-wh * ga.sin() + dw * ga.cos()) * b;
        if s.z < 0.0 && s.x.hypot(s.y) < 1.01 * rr {
            continue;
        }
        return (r, q - dir(th_q) * a, s, a + rr * de / be.cos() + rr * ga + b);
    }
}

#[test]
fn capped_small_wraps_match_constructed_geodesics() {
    // A C1 path with small wraps on both sections is usually the family minimum; where it is
    // not, a different route is shorter by far more than the oracle's error. So: equal to 1e-10,
    // or shorter by more than 1e-6, never in between; and mostly equal.
    let mut g = rng(10);
    let (mut worst, mut equal) = (0.0f64, 0);
    let t0 = Instant::now();
    let n = 100;
    for _ in 0..n {
        let (r, p, s, built) = capped_geodesic(&mut g, (0.8, 1.5), (0.05, 0.3), (0.05, 0.4));
        let got = brute_capped_cylinder(r, arr(&p), arr(&s));
        assert!(got <= built * (1.0 + 1e-10), "family minimum {got} above a member {built}");
        if rel(got, built) < 1e-10 {
            equal += 1;
            worst = worst.max(rel(got, built));
        } else {
            assert!(got < built * (1.0 - 1e-6), "r={r} p={p:?} s={s:?}: brute {got}, built {built}");
        }
    }
    assert!(equal >= 80, "{equal}/{n}");
    println!(
        "capped cylinder: {equal}/{n} small-wrap C1 paths reproduced, worst {worst:e}, {:?} per call",
        t0.elapsed() / n
    );
}

#[test]
fn capped_large_wraps_are_bounded_by_constructed_geodesics() {
    // With larger wraps the C1 path built above is often not the family minimum (routes round
    // the other side, or spiralling up the cylinder and leaving at the seam, are shorter);
    // being a member, it is always an upper bound.
    let mut g = rng(11);
    let mut shorter = 0;
    for _ in 0..100 {
        let (r, p, s, built) = capped_geodesic(&mut g, (0.05, 1.5), (0.05, 3.0), (0.05, 2.5));
        let cc = CappedCylinder::new(r, arr(&p), arr(&s)).unwrap();
        let (path, got) = cc.solve();
        assert!(got <= built * (1.0 + 1e-10), "family minimum {got} above a member {built}");
        if got < built * (1.0 - 1e-8) {
            shorter += 1;
        }
        check_path("capped large wrap", &path.pieces, &p, &s, got, &|_, x| depth_capped(r, x));
    }
    println!("capped cylinder: {shorter}/100 large-wrap C1 paths are not the family minimum");
}

#[test]
fn capped_bounds_symmetries_and_sampled_paths() {
    let mut g = rng(12);
    for i in 0..30 {
        let r = signed(&mut g, 0.5, 1.5);
        let rr = r.abs();
        let p = loop {
            let p = V::new(g.random_range(-3.0..3.0), g.random_range(-3.0..3.0), g.random_range(-4.0..0.0));
            if p.x.hypot(p.y) > 1.05 * rr {
                break p;
            }
        };
        let s = loop {
            let s = point(&mut g, 3.0);
            if depth_capped(r, &s) < -0.05 {
                break s;
            }
        };
        let cc = CappedCylinder::new(r, arr(&p), arr(&s)).unwrap();
        let (path, l) = cc.solve();
        assert!(path.viol[0] < 1e-9 && path.viol[1] < 1e-9, "case {i}: violation {:?}", path.viol);
        check_path(&format!("capped case {i}"), &path.pieces, &p, &s, l, &|_, x| depth_capped(r, x));
        // Any member avoids the ball: never shorter than the shortest path round the sphere.
        assert!(l >= brute_sphere(rr, arr(&p), arr(&s)) * (1.0 - 1e-12), "case {i}: below the sphere bound");
        let my = |x: &V| V::new(x.x, -x.y, x.z);
        let lm = brute_capped_cylinder(-r, arr(&my(&p)), arr(&my(&s)));
        assert!(rel(l, lm) < 1e-10, "case {i}: mirror {l} vs {lm}: r={r} p={p:?} s={s:?} lengths {:?}", path.lengths);
        let m = Rotation3::from_axis_angle(&V::z_axis(), g.random_range(-PI..PI)).into_inner();
        assert!(rel(l, brute_capped_cylinder(r, arr(&(m * p)), arr(&(m * s)))) < 1e-10, "case {i}: rotation");
        let k = 20.0; // a model in mm
        assert!(rel(k * l, brute_capped_cylinder(k * r, arr(&(p * k)), arr(&(s * k)))) < 1e-10, "case {i}: scale");
    }
}

#[test]
fn capped_random_vs_grid_search() {
    // An independent search of the same family: a coarse 5-D grid over (θ_A, ℓ, β, B's cap
    // coordinates), the best points refined by a shrinking pattern search.
    let mut g = rng(13);
    for case in 0..3 {
        let r = signed(&mut g, 0.7, 1.3);
        let p = V::new(g.random_range(1.5..3.0), g.random_range(-1.0..1.0), g.random_range(-3.0..-0.5));
        let s = loop {
            let s = V::new(g.random_range(-2.0..0.0), g.random_range(-2.0..2.0), g.random_range(0.5..2.5));
            if depth_capped(r, &s) < -0.05 {
                break s;
            }
        };
        let cc = CappedCylinder::new(r, arr(&p), arr(&s)).unwrap();
        let got = cc.solve().1;
        let lmax = 3.0 * (s - p).norm();
        let n = [9usize, 12, 7, 7, 12];
        let mut cands: Vec<(f64, [f64; 5])> = Vec::new();
        for i in 0..n[0] {
            for j in 0..n[1] {
                for k in 0..n[2] {
                    for l in 0..n[3] {
                        for m in 0..n[4] {
                            let u = |a: usize, b: usize| a as f64 / (b - 1).max(1) as f64;
                            let x = [
                                -PI / 2.0 + PI * u(i, n[0]),
                                (lmax * u(j, n[1])).sqrt(),
                                -PI / 2.0 + PI * u(k, n[2]),
                                PI / 2.0 * u(l, n[3]),
                                2.0 * PI * m as f64 / n[4] as f64,
                            ];
                            cands.push((cc.objective(&x), x));
                        }
                    }
                }
            }
        }
        cands.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap());
        let mut best = f64::INFINITY;
        for c in cands.iter().take(8) {
            let (mut bv, mut bx) = *c;
            let mut h = [0.3, 0.3, 0.4, 0.2, 0.5];
            for _ in 0..60 {
                let mut moved = false;
                for k in 0..5 {
                    for sgn in [-1.0, 1.0] {
                        let mut x = bx;
                        x[k] += sgn * h[k];
                        let v = cc.objective(&x);
                        if v < bv {
                            bv = v;
                            bx = x;
                            moved = true;
                        }
                    }
                }
                if !moved {
                    h.iter_mut().for_each(|q| *q *= 0.6);
                }
            }
            best = best.min(bv);
        }
        assert!(got <= best * (1.0 + 1e-9), "case {case}: NM {got} above grid search {best}");
        println!("capped cylinder case {case}: NM {got}, grid search {best} (relative {:e})", rel(got, best));
    }
}
