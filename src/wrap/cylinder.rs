//! Single cylinder obstacle set (Appendix D). Twin of `shaders/cylinder.wgsl`.
//!
//! Contract: `p` and `s` in the cylinder frame (axis = z), signed radius `r != 0` (validated by
//! [`crate::wrap::Cylinder::new`]). The cylinder is infinite, as in the paper. The path wraps in
//! the direction sgn(r) prescribes when its wrap angle lies in [0°, 180°] (A.2); otherwise it is
//! straight, and flagged `pierces` when that straight line cuts the cylinder.
//!
//! Cases: P or S inside (ρ < |r|) gives `Inside` with the straight length; P or S on the
//! surface is its own tangent point; P = S gives length 0.

use nalgebra::{Vector2, Vector3};

use super::tangency::{
    arc_length, norm2, segment_distance_to_origin, swept_angle, tangent_from_start, tangent_length, tangent_to_end,
};
use super::{in_own_scale, Status, WrapResult};

/// The contacts of a path over a cylinder computed as if Q and T were active (Appendix D,
/// step 2), before the wrapping condition is applied.
#[derive(Clone, Copy, Debug)]
pub struct CylinderContacts {
    /// First obstacle via point.
    pub q: Vector3<f64>,
    /// Second obstacle via point.
    pub t: Vector3<f64>,
    /// Angle swept from Q to T in the prescribed direction, in [0, 2π) (the double cylinder's
    /// solve carries it on past 0 or 2π, to keep its equations continuous).
    pub swept: f64,
    /// ‖PQ‖_xy, ‖QT‖_xy and ‖TS‖_xy.
    pub lengths_xy: [f64; 3],
}

impl CylinderContacts {
    /// (A.2): active when the swept angle lies in [0°, 180°].
    pub fn active(&self) -> bool {
        (0.0..=std::f64::consts::PI).contains(&self.swept)
    }
}

/// Steps 1-2 of Appendix D: the contacts Q and T, with their z from the unrolled straight line
/// (D.4, D.5). `None` when P or S is inside the cylinder.
#[inline]
pub fn cylinder_contacts(r: f64, p: &Vector3<f64>, s: &Vector3<f64>) -> Option<CylinderContacts> {
    // (D.1), (D.2)
    let q2 = tangent_from_start(p.xy(), r)?;
    let t2 = tangent_to_end(s.xy(), r)?;
    Some(contacts_from_tangents(r, p, s, q2, t2, swept_angle(q2, t2, r)))
}

/// [`cylinder_contacts`] from the tangent points Q and T of the cross-section, (D.1) from `p`
/// and (D.2) to `s`, and the angle `swept` from Q to T, already known (a solver that moves one
/// end point only keeps the other's, and chooses which turn of the angle it follows).
#[inline]
pub fn contacts_from_tangents(
    r: f64,
    p: &Vector3<f64>,
    s: &Vector3<f64>,
    q2: Vector2<f64>,
    t2: Vector2<f64>,
    swept: f64,
) -> CylinderContacts {
    let (p2, s2) = (p.xy(), s.xy());
    let pq = tangent_length(p2.norm_squared(), r);
    let ts = tangent_length(s2.norm_squared(), r);
    // (D.3) in its stable form.
    let qt = arc_length(swept, r);
    let total = pq + qt + ts;
    let dz = s.z - p.z;
    // (D.4), (D.5)
    let (qz, tz) = if total > 0.0 { (p.z + dz * pq / total, s.z - dz * ts / total) } else { (p.z, s.z) };
    CylinderContacts {
        q: Vector3::new(q2.x, q2.y, qz),
        t: Vector3::new(t2.x, t2.y, tz),
        swept,
        lengths_xy: [pq, qt, ts],
    }
}

impl CylinderContacts {
    /// The wrapped path P, Q, T, S with its segment lengths (D.7).
    pub fn path(&self, p: &Vector3<f64>, s: &Vector3<f64>) -> WrapResult {
        let [pq, qt, ts] = self.lengths_xy;
        let seg_pq = norm2(pq, self.q.z - p.z);
        let seg_qt = norm2(qt, self.t.z - self.q.z); // (D.7)
        let seg_ts = norm2(ts, s.z - self.t.z);
        WrapResult::wrapped(&[*p, self.q, self.t, *s], &[seg_pq, seg_qt, seg_ts])
    }
}

/// The shortest path from `p` to `s` over a cylinder of signed radius `r` about the z axis.
pub fn wrap_cylinder(r: f64, p: Vector3<f64>, s: Vector3<f64>) -> WrapResult {
    in_own_scale(r.abs(), &p, &s, |k, p, s| cylinder_path(r / k, p, s))
}

/// [`wrap_cylinder`] in whatever scale `r` gives.
fn cylinder_path(r: f64, p: Vector3<f64>, s: Vector3<f64>) -> WrapResult {
    match cylinder_contacts(r, &p, &s) {
        None => WrapResult::straight(p, s, Status::Inside, true),
        Some(c) if c.active() => c.path(&p, &s),
        // (D.6): inactive.
        Some(_) => WrapResult::straight(p, s, Status::Straight, segment_cuts_cylinder(r, &p, &s)),
    }
}

/// True when the segment PS passes through the inside of the infinite cylinder.
pub fn segment_cuts_cylinder(r: f64, p: &Vector3<f64>, s: &Vector3<f64>) -> bool {
    let d = segment_distance_to_origin::<2>(&Vector2::new(p.x, p.y), &Vector2::new(s.x, s.y));
    super::tangency::is_inside(d, r)
}
