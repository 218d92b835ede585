//! Single sphere obstacle set (Appendix C). Twin of `shaders/sphere.wgsl`.
//!
//! Contract: `p` and `s` in the sphere frame (centre at the origin), `radius > 0` (validated by
//! [`crate::wrap::Sphere::new`]). The path lies in the plane through O, P and S and goes the
//! short way round; it wraps when the segment PS enters the ball.
//!
//! Cases, each answered once:
//! - P or S inside the ball: `Inside`, straight length, `pierces`.
//! - P = S, or P, O, S collinear with O not between them: straight (PS misses the ball).
//! - P, O, S collinear with O between them: every great circle through P and S is shortest;
//!   the path wraps in the plane that contains the frame's z axis (its x axis when z lies on
//!   the line PS).
//! - P or S on the surface: that point is its own tangent point (a zero-length segment).

use nalgebra::{Vector2, Vector3};

use super::tangency::{
    arc_length, is_inside, segment_distance_to_origin, swept_angle, tangent_from_start, tangent_length, tangent_to_end,
    wrap_angle,
};
use super::{in_own_scale, Status, WrapResult};

/// Below this value of |OP × OS| / (|OP|·|OS|), i.e. about 1e-14 rad from collinear, the plane
/// of (C.3) is taken as undefined. Far below the 1e-4 rad that DESIGN.md calls ordinary.
pub const COLLINEAR_SINE: f64 = 1e-14;

/// The shortest path from `p` to `s` over a sphere of radius `radius` centred at the origin,
/// solved in the sphere's own scale (radius 1) where its numbers would leave the f64 range.
pub fn wrap_sphere(radius: f64, p: Vector3<f64>, s: Vector3<f64>) -> WrapResult {
    in_own_scale(radius, &p, &s, |k, p, s| sphere_path(radius / k, p, s))
}

/// [`wrap_sphere`] in whatever scale `radius` gives.
fn sphere_path(radius: f64, p: Vector3<f64>, s: Vector3<f64>) -> WrapResult {
    great_circle_path(radius, p, s, false)
}

/// The path from `p` to `s` over the sphere the long way round: in the same plane as the
/// shortest path, round the other side of the centre (OpenSim's WrapSphere takes it where a
/// `quadrant` rules the short side out). Straight where the segment PS misses the ball.
pub fn wrap_sphere_long_way(radius: f64, p: Vector3<f64>, s: Vector3<f64>) -> WrapResult {
    in_own_scale(radius, &p, &s, |k, p, s| great_circle_path(radius / k, p, s, true))
}

/// The path over the great circle in the plane of O, P and S: the short way (Appendix C, with
/// its wrapping condition) or, with `long`, the other way round wherever PS enters the ball.
fn great_circle_path(radius: f64, p: Vector3<f64>, s: Vector3<f64>, long: bool) -> WrapResult {
    let (rho_p, rho_s) = (p.norm(), s.norm());
    if is_inside(rho_p, radius) || is_inside(rho_s, radius) {
        return WrapResult::straight(p, s, Status::Inside, true);
    }
    let Some(normal) = plane_normal(&p, &s, rho_p, rho_s) else {
        // Collinear with O outside the segment (or P = S): PS misses the ball.
        return WrapResult::straight(p, s, Status::Straight, false);
    };
    // (C.1)-(C.2): plane frame with x along OS, z along the normal. Where P, O and S are all but
    // collinear, the normal from OP × OS is a little off perpendicular to OS (by about 1e-16
    // over the sine of their angle), so y is made unit again: Q and T stay on the sphere.
    let ex = s / rho_s;
    let ey = normal.cross(&ex).normalize();
    // (C.5): p and s in the plane frame (z components are zero).
    let p2 = Vector2::new(p.dot(&ex), p.dot(&ey));
    let s2 = Vector2::new(rho_s, 0.0);
    // (C.6)-(C.7): tangency; both exist since neither point is inside. The long way round
    // turns the other way in the plane: the radius's sign says which (B.6, B.7).
    let turn = if long { -radius } else { radius };
    let (Some(q2), Some(t2)) = (tangent_from_start(p2, turn), tangent_to_end(s2, turn)) else {
        return WrapResult::straight(p, s, Status::Inside, true);
    };
    // (C.10): wrapping condition; the long way is taken where PS enters the ball, which is
    // where the short way wraps.
    let angle = match (wrap_angle(q2, t2, radius), long) {
        (Some(angle), false) => angle,
        (None, false) => return WrapResult::straight(p, s, Status::Straight, false),
        (_, true) if !segment_enters_ball(&p, &s, radius) => {
            return WrapResult::straight(p, s, Status::Straight, false)
        }
        (_, true) => swept_angle(q2, t2, turn),
    };
    // (C.9): back to the sphere frame.
    let q = ex * q2.x + ey * q2.y;
    let t = ex * t2.x + ey * t2.y;
    let pq = tangent_length(rho_p * rho_p, radius);
    let ts = tangent_length(rho_s * rho_s, radius);
    // (C.11) in its stable form.
    WrapResult::wrapped(&[p, q, t, s], &[pq, arc_length(angle, radius), ts])
}

/// Whether the segment from `p` to `s` enters the ball of `radius` about the origin (beyond the
/// on-surface tolerance): where Appendix C's shortest path wraps.
pub fn segment_enters_ball(p: &Vector3<f64>, s: &Vector3<f64>, radius: f64) -> bool {
    is_inside(segment_distance_to_origin::<3>(p, s), radius)
}

/// (C.3) The unit normal OP × OS of the plane of wrapping, or the frame-axis plane when O lies
/// between P and S on one line; `None` when the points are collinear with O outside PS.
fn plane_normal(p: &Vector3<f64>, s: &Vector3<f64>, rho_p: f64, rho_s: f64) -> Option<Vector3<f64>> {
    let n = p.cross(s);
    let sine = n.norm() / (rho_p * rho_s);
    if sine > COLLINEAR_SINE {
        return Some(n / (sine * rho_p * rho_s));
    }
    if p.dot(s) >= 0.0 || rho_p == 0.0 {
        return None;
    }
    // O between P and S: the plane containing the frame's z axis, or its x axis.
    let along_z = p.cross(&Vector3::z());
    let n = if along_z.norm() > COLLINEAR_SINE * rho_p { along_z } else { p.cross(&Vector3::x()) };
    Some(n.normalize())
}
