//! Circle tangency with a signed radius (B.6, B.7), the wrapping condition (A.2) and the
//! planar arc length (B.8): the one 2-D solver that every obstacle set reduces to.
//!
//! Signed radius (DESIGN.md): R > 0 means that, seen from the obstacle's +z, the path turns
//! counter-clockwise, its polar angle growing from Q to T; R < 0 clockwise. The square-root
//! terms printed in (B.4)-(B.7) carry the mirrored sign; the forms below are the ones that
//! agree with (A.2): Q at θ_P + sgn(R)·acos(|R|/ρ_P) and T at θ_S − sgn(R)·acos(|R|/ρ_S).

use nalgebra::Vector2;

/// Relative tolerance under which a point counts as on the surface rather than inside it:
/// a bounding point at distance ρ from the centre is inside when ρ < |R|·(1 − ON_SURFACE).
pub const ON_SURFACE: f64 = 1e-10;

/// True when a point at distance `rho` from the centre lies inside a circle (or sphere) of
/// radius `|r|`, beyond the on-surface tolerance.
#[inline]
pub fn is_inside(rho: f64, r: f64) -> bool {
    rho < r.abs() * (1.0 - ON_SURFACE)
}

/// True when a point at squared distance `rho2` from the centre lies on the surface of a circle
/// (or sphere) of radius `|r|`, within the on-surface tolerance: it is its own tangent point.
#[inline(always)]
pub fn on_surface(rho2: f64, r: f64) -> bool {
    let outer = r.abs() * (1.0 + ON_SURFACE);
    rho2 <= outer * outer
}

/// The tangent length √(ρ² − R²) from a point at squared distance `rho2` from the centre to its
/// tangent point on a circle (or sphere) of radius `|r|`: |PQ| of (C.6), (D.1) and their kin;
/// 0 for a point on the surface ([`on_surface`]: its own tangent point, where √(ρ² − R²) would
/// be all rounding, up to 1.5e-8 |R| for a point on it to the last bit) or inside it. WGSL twin:
/// `tangent_length` in `shaders/tangency.wgsl`, which takes ρ and factors the difference for
/// f32.
#[inline(always)]
pub fn tangent_length(rho2: f64, r: f64) -> f64 {
    if on_surface(rho2, r) {
        0.0
    } else {
        (rho2 - r * r).sqrt()
    }
}

/// (B.6) The obstacle via point Q where a path that leaves `p` touches the circle of signed
/// radius `r` centred at the origin. `None` when `p` is inside the circle (no tangent exists).
/// A point on the circle ([`on_surface`]) is its own tangent point.
#[inline]
pub fn tangent_from_start(p: Vector2<f64>, r: f64) -> Option<Vector2<f64>> {
    let rho2 = p.norm_squared();
    if is_inside(rho2.sqrt(), r) {
        return None;
    }
    if on_surface(rho2, r) {
        return Some(p);
    }
    let root = tangent_length(rho2, r);
    // (B.6), with the sign of the root term read as DESIGN.md says.
    Some(Vector2::new(p.x * r * r - r * p.y * root, p.y * r * r + r * p.x * root) / rho2)
}

/// (B.7) The obstacle via point T where a path that arrives at `s` leaves the circle of signed
/// radius `r`. `None` when `s` is inside the circle; a point on it is its own tangent point.
#[inline]
pub fn tangent_to_end(s: Vector2<f64>, r: f64) -> Option<Vector2<f64>> {
    let rho2 = s.norm_squared();
    if is_inside(rho2.sqrt(), r) {
        return None;
    }
    if on_surface(rho2, r) {
        return Some(s);
    }
    let root = tangent_length(rho2, r);
    // (B.7), sign of the root term read as DESIGN.md says.
    Some(Vector2::new(s.x * r * r + r * s.y * root, s.y * r * r - r * s.x * root) / rho2)
}

/// The angle swept from `q` to `t` about the origin in the direction that the sign of `r`
/// prescribes, in [0, 2π). Computed as atan2(cross, dot), which keeps full precision for
/// small and near-180° arcs (the law of cosines of (B.8) does not), with the cross product
/// from [`cross_near`].
#[inline]
pub fn swept_angle(q: Vector2<f64>, t: Vector2<f64>, r: f64) -> f64 {
    let cross = r.signum() * cross_near(q, t);
    let dot = q.dot(&t);
    if cross == 0.0 {
        // Collinear with the centre: no turn, or exactly half a turn.
        return if dot >= 0.0 { 0.0 } else { std::f64::consts::PI };
    }
    let a = cross.atan2(dot);
    if a < 0.0 {
        // A turn a hair short of a whole one would round up to 2π itself.
        (a + std::f64::consts::TAU).min(std::f64::consts::TAU.next_down())
    } else {
        a
    }
}

/// The cross product q × t, taken as q × (t − q) where t and q lie within half the smaller of
/// their distances from the origin of each other: the same number, but there the difference is
/// all but exact (Sterbenz) and the rounding relative to |t − q| rather than to |q||t| (two
/// points 6e-9 R apart on a cylinder lost 2e-8 of their arc, and the path came out shorter than
/// its chord); elsewhere as it is, since the difference of points of very different size loses
/// the smaller one's digits.
#[inline(always)]
pub fn cross_near(q: Vector2<f64>, t: Vector2<f64>) -> f64 {
    let d = t - q;
    if 4.0 * d.norm_squared() < q.norm_squared().min(t.norm_squared()) {
        q.x * d.y - q.y * d.x
    } else {
        q.x * t.y - q.y * t.x
    }
}

/// Σ c_k w^k by Estrin's scheme (pairs, then pairs of pairs): the same sum as Horner's rule in
/// half its chain of dependent steps, which is what a solve that waits on every result pays.
#[inline]
fn series(w: f64, c: [f64; 8]) -> f64 {
    let (w2, w4) = (w * w, w * w * w * w);
    let low = (c[0] + c[1] * w) + (c[2] + c[3] * w) * w2;
    let high = (c[4] + c[5] * w) + (c[6] + c[7] * w) * w2;
    low + high * w4
}

/// The signed angle (−π, π] that turns the direction of `from` onto that of `to` about the
/// origin, counter-clockwise positive: atan2(from × to, from · to). A solver that moves a
/// tangent point a little at a time asks for this angle often and for small values, so below
/// a tenth of a radian it is the Taylor series of atan, summed to the z¹⁵ term (the first term
/// left out is below 1e-17 of the sum), at a third of atan2's cost.
#[inline]
pub fn turn_angle(from: Vector2<f64>, to: Vector2<f64>) -> f64 {
    let (cross, dot) = (from.x * to.y - from.y * to.x, from.dot(&to));
    if dot > 0.0 && cross.abs() <= 0.1 * dot {
        let z = cross / dot;
        // atan z = z (1 − z²/3 + z⁴/5 − … − z¹⁴/15).
        z * series(z * z, [1.0, -1.0 / 3.0, 1.0 / 5.0, -1.0 / 7.0, 1.0 / 9.0, -1.0 / 11.0, 1.0 / 13.0, -1.0 / 15.0])
    } else {
        cross.atan2(dot)
    }
}

/// `v` turned counter-clockwise about the origin by `angle`. The solver that asks for this
/// turns by small angles most of the time, so below a tenth of a radian sin and cos are their
/// Taylor series, summed to the x⁹ and x¹⁰ terms (the first terms left out are below 1e-17 of
/// the sums); above it, libm's.
#[inline]
pub fn rotate(v: Vector2<f64>, angle: f64) -> Vector2<f64> {
    let (s, c) = if angle.abs() <= 0.1 {
        let x2 = angle * angle;
        // sin x = x (1 − x²/3! + … + x⁸/9!), cos x = 1 − x²/2! + … − x¹⁰/10!.
        let sin = angle * series(x2, [1.0, -1.0 / 6.0, 1.0 / 120.0, -1.0 / 5040.0, 1.0 / 362_880.0, 0.0, 0.0, 0.0]);
        let cos = series(x2, [1.0, -0.5, 1.0 / 24.0, -1.0 / 720.0, 1.0 / 40_320.0, -1.0 / 3_628_800.0, 0.0, 0.0]);
        (sin, cos)
    } else {
        angle.sin_cos()
    };
    Vector2::new(c * v.x - s * v.y, s * v.x + c * v.y)
}

/// (A.2) The wrapping condition: the obstacle via points are active unless R·Det < 0, with
/// Det = Q_x T_y − Q_y T_x; equivalently the swept angle in the prescribed direction lies in
/// [0, π]. Returns that angle, the wrap angle, when the points are active.
#[inline]
pub fn wrap_angle(q: Vector2<f64>, t: Vector2<f64>, r: f64) -> Option<f64> {
    let a = swept_angle(q, t, r);
    (a <= std::f64::consts::PI).then_some(a)
}

/// (B.8) The planar arc length from Q to T, |R|·(wrap angle); replaces the law-of-cosines
/// form of (B.8), (C.11) and (D.3), which loses all precision for small arcs.
#[inline]
pub fn arc_length(wrap_angle: f64, r: f64) -> f64 {
    r.abs() * wrap_angle
}

/// √(a² + b²) without libm's `hypot`, which costs a quarter of a cylinder wrap (perf profile);
/// exact enough for any coordinate below 1e150.
#[inline]
pub fn norm2(a: f64, b: f64) -> f64 {
    (a * a + b * b).sqrt()
}

/// Shortest distance from the origin to the segment from `a` to `b` (any dimension).
#[inline]
pub fn segment_distance_to_origin<const D: usize>(a: &nalgebra::SVector<f64, D>, b: &nalgebra::SVector<f64, D>) -> f64 {
    let d = b - a;
    let dd = d.norm_squared();
    let t = if dd > 0.0 { (-a.dot(&d) / dd).clamp(0.0, 1.0) } else { 0.0 };
    (a + d * t).norm()
}

#[cfg(test)]
mod tests {
    use super::*;
    use std::f64::consts::{FRAC_PI_2, PI};

    #[test]
    fn tangent_points_follow_the_signed_radius_rule() {
        let p = Vector2::new(2.0, 0.0);
        let alpha = (0.5f64).acos(); // acos(|R| / ρ) with R = 1, ρ = 2
        let q = tangent_from_start(p, 1.0).unwrap();
        assert!((q.y.atan2(q.x) - alpha).abs() < 1e-15);
        let q = tangent_from_start(p, -1.0).unwrap();
        assert!((q.y.atan2(q.x) + alpha).abs() < 1e-15);
        let t = tangent_to_end(p, 1.0).unwrap();
        assert!((t.y.atan2(t.x) + alpha).abs() < 1e-15);
        // Tangency: the radius to Q is perpendicular to PQ.
        assert!(q.dot(&(q - p)).abs() < 1e-15);
    }

    #[test]
    fn inside_points_have_no_tangent_and_surface_points_are_their_own() {
        assert!(tangent_from_start(Vector2::new(0.5, 0.0), 1.0).is_none());
        assert!(tangent_to_end(Vector2::new(0.0, -0.9), -1.0).is_none());
        let on = Vector2::new(0.0, 1.0);
        assert!((tangent_from_start(on, 1.0).unwrap() - on).norm() < 1e-15);
    }

    /// The series branch against atan2 across its range and just outside it: within 2 ulp.
    #[test]
    fn turn_angle_matches_atan2() {
        let mut worst = 0.0f64;
        for k in 0..200_001 {
            let angle = (k as f64 - 100_000.0) * 1.2e-6; // ±0.12 rad, through both branches
            let (from, to) = (Vector2::new(0.3, -1.7), Vector2::new(0.3, -1.7) * 2.5);
            let to = Vector2::new(to.x * angle.cos() - to.y * angle.sin(), to.x * angle.sin() + to.y * angle.cos());
            let (cross, dot) = (from.x * to.y - from.y * to.x, from.dot(&to));
            let exact = cross.atan2(dot);
            let err = (turn_angle(from, to) - exact).abs() / (exact.abs() * f64::EPSILON).max(f64::MIN_POSITIVE);
            worst = worst.max(err);
        }
        assert!(worst <= 2.0, "worst {worst} ulp");
        assert_eq!(turn_angle(Vector2::new(1.0, 0.0), Vector2::new(-1.0, 0.0)), PI);
        assert_eq!(turn_angle(Vector2::new(1.0, 0.0), Vector2::new(0.0, -2.0)), -FRAC_PI_2);
    }

    /// The series branch against sin_cos across its range and just outside it: within 2 ulp
    /// of the rotated point's size.
    #[test]
    fn rotate_matches_sin_cos() {
        let v = Vector2::new(0.3, -1.7);
        let mut worst = 0.0f64;
        for k in 0..200_001 {
            let angle = (k as f64 - 100_000.0) * 1.2e-6;
            let (s, c) = angle.sin_cos();
            let exact = Vector2::new(c * v.x - s * v.y, s * v.x + c * v.y);
            worst = worst.max((rotate(v, angle) - exact).norm() / (v.norm() * f64::EPSILON));
        }
        assert!(worst <= 2.0, "worst {worst} ulp");
    }

    #[test]
    fn wrap_angle_is_the_a2_condition() {
        let q = Vector2::new(1.0, 0.0);
        let t = Vector2::new(0.0, 1.0);
        assert!((wrap_angle(q, t, 1.0).unwrap() - FRAC_PI_2).abs() < 1e-15);
        assert!(wrap_angle(q, t, -1.0).is_none()); // 270° clockwise
        assert_eq!(wrap_angle(q, -q, 1.0), Some(PI)); // exactly 180°: Det = 0, active
        assert_eq!(wrap_angle(q, q, -1.0), Some(0.0));
        // Small arcs keep their precision.
        let tiny = Vector2::new(1e-9f64.cos(), 1e-9f64.sin());
        assert!((wrap_angle(q, tiny, 1.0).unwrap() - 1e-9).abs() < 1e-24);
    }
}
