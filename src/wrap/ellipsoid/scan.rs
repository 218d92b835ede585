//! Where to look for the ellipsoid wrap's roots: the angles of P's horizon that the scan tries
//! (where the planes through P and S meet it, and about its points nearest PS), and an upper
//! bound of the shortest path's length.

use nalgebra::Vector3;

use super::geodesic::{basis, Problem, Start};
use crate::wrap::tangency::segment_distance_to_origin;

impl Problem {
    /// Angles of the horizon where it meets the planes through P and S, at `planes` angles
    /// about the line PS, both meeting points of each: the taut string in every such plane
    /// starts there, so this samples every side the path can take evenly however long the
    /// ellipsoid is. For P on the surface, 2 × `planes` directions evenly.
    pub(super) fn plane_angles(&self, planes: usize) -> Vec<f64> {
        let Start::Horizon { centre, u, w, radius } = &self.start else {
            // P on the surface: its directions, evenly.
            return (0..2 * planes).map(|k| std::f64::consts::PI * k as f64 / planes as f64).collect();
        };
        let axis = (self.s - self.p).normalize();
        let (e1, e2) = basis(&axis);
        let ps = self.p.component_div(&self.shape.r);
        let mut out = Vec::new();
        // The plane of the tie-breaking rule first (where P, the centre and S are collinear it
        // holds a candidate), then the even ones.
        let even = (0..planes).map(|k| std::f64::consts::PI * k as f64 / planes as f64);
        for normal in std::iter::once(self.rule_normal()).chain(even.map(|t| e1 * t.cos() + e2 * t.sin())) {
            // The plane's normal in scaled coordinates (m·x = (m∘r)·x').
            let m = normal.component_mul(&self.shape.r);
            // A cos φ + B sin φ = C on the horizon circle.
            let (a, b, c) = (radius * m.dot(u), radius * m.dot(w), m.dot(&(ps - centre)));
            let amp = a.hypot(b);
            if amp > 0.0 && c.abs() <= amp {
                let (mid, half) = (b.atan2(a), (c / amp).acos());
                out.extend([mid + half, mid - half].map(|x| x.rem_euclid(std::f64::consts::TAU)));
            }
        }
        out
    }

    /// The unit normal of the plane through P, S and the frame's z axis (its x axis where z lies
    /// along PS): where two paths tie, the one nearer it is taken.
    pub(super) fn rule_normal(&self) -> Vector3<f64> {
        let d = self.s - self.p;
        let n = d.cross(&Vector3::z());
        let n = if n.norm() > 1e-9 * d.norm() { n } else { d.cross(&Vector3::x()) };
        n.normalize()
    }

    /// Angles to scan densely about: where T₁ comes nearest the segment PS (each local minimum
    /// over a fine grid of the horizon, refined by golden section), or for P on the surface the
    /// direction towards S. For the sphere and at the onset of wrapping these are the answer;
    /// on a long ellipsoid T₁ moves far along it for a small change of φ, and only these find
    /// the narrow band of φ whose geodesics pass near S.
    pub(super) fn seeds(&self) -> Vec<f64> {
        let tau = std::f64::consts::TAU;
        match &self.start {
            Start::Surface { u, w } => {
                let d = self.s - self.p;
                vec![d.dot(w).atan2(d.dot(u))]
            }
            Start::Horizon { .. } => {
                let at = |t1: Vector3<f64>| segment_distance_to_origin::<3>(&(self.p - t1), &(self.s - t1));
                let dist = |phi: f64| at(self.begin(phi).0);
                const GRID: usize = 256;
                // The grid's cosines and sines, once a process.
                static TURN: std::sync::OnceLock<Vec<(f64, f64)>> = std::sync::OnceLock::new();
                let turn = TURN.get_or_init(|| {
                    (0..GRID).map(|k| (tau * k as f64 / GRID as f64).sin_cos()).map(|(s, c)| (c, s)).collect()
                });
                let d: Vec<f64> = turn.iter().map(|&(c, s)| at(self.begin_at(c, s).0)).collect();
                let mut seeds = Vec::new();
                for k in 0..GRID {
                    let (before, after) = (d[(k + GRID - 1) % GRID], d[(k + 1) % GRID]);
                    if d[k] <= before && d[k] < after {
                        // Golden section on [φ_{k-1}, φ_{k+1}].
                        let (a, b) = (tau * (k as f64 - 1.0) / GRID as f64, tau * (k as f64 + 1.0) / GRID as f64);
                        seeds.push(crate::numeric::golden_section_min(dist, a, b, 40).rem_euclid(tau));
                    }
                }
                seeds
            }
        }
    }
}

/// An upper bound of the shortest path's length: the path over the unit sphere in scaled
/// coordinates (Appendix C's closed form) mapped back, which lies on or outside the ellipsoid,
/// its arc measured by 64 chords, with 1% to spare.
pub(super) fn upper_bound(radii: &Vector3<f64>, p: &Vector3<f64>, s: &Vector3<f64>) -> f64 {
    let w = crate::wrap::sphere::wrap_sphere(1.0, p.component_div(radii), s.component_div(radii));
    let pts = w.points();
    let mut length = 0.0;
    if let [_, q, t, _] = pts {
        let angle = q.cross(t).norm().atan2(q.dot(t));
        let axis = q.cross(t);
        // The unit vector completing Q towards T in their plane (any, for a half turn).
        let e = if axis.norm() > 0.0 { axis.normalize().cross(q) } else { basis(q).0 };
        let mut prev = radii.component_mul(q);
        for k in 1..=64 {
            let a = angle * k as f64 / 64.0;
            let x = radii.component_mul(&(q * a.cos() + e * a.sin()));
            length += (x - prev).norm();
            prev = x;
        }
        length += (radii.component_mul(q) - p).norm() + (s - radii.component_mul(t)).norm();
    } else {
        length = (s - p).norm();
    }
    1.01 * length
}
