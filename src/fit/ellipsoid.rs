//! Ellipsoid with its axes along the coordinate axes (van der Helm, Appendix C): the linear form
//! (C7)/(C9) by total linear least squares for a first estimate, then Levenberg-Marquardt with
//! the paper's schedule and turbo factor ((C6), [`super::lm`]) on the distances of the points to
//! the ellipsoid, each from F(μ) = 0 of (C3) (the third denominator read a_z + 2μ/a_z: the text
//! prints a_x). Optionally m_x is held at 0, as the paper holds the thorax in the median plane.
//!
//! F(μ) is solved on the branch μ > −a_min²/2, where F falls monotonically from +∞ to −1: the
//! root there gives the nearest point (C2); bisection brackets it, Newton steps refine it.

use nalgebra::{DMatrix, DVector, Vector3};

use super::{check_points, lm, tlls, Convergence};
use crate::error::{Error, Result};

/// A fitted ellipsoid.
#[derive(Clone, Debug, PartialEq)]
pub struct EllipsoidFit {
    /// Centre (m_x, m_y, m_z).
    pub centre: Vector3<f64>,
    /// Semi-axes (a_x, a_y, a_z).
    pub axes: Vector3<f64>,
    /// Mean distance of the points to the ellipsoid, ē.
    pub residual: f64,
    /// How the iteration went.
    pub convergence: Convergence,
}

/// (C3): F(μ) for point `p` (relative to the centre) and semi-axes `a`.
fn f(p: &Vector3<f64>, a: &Vector3<f64>, mu: f64) -> f64 {
    (0..3).map(|k| (p[k] / (a[k] + 2.0 * mu / a[k])).powi(2)).sum::<f64>() - 1.0
}

/// The signed distance from `p` (relative to the centre) to the ellipsoid with semi-axes `a`:
/// positive outside. `None` if the solve fails (it does not for positive semi-axes).
pub fn distance(p: &Vector3<f64>, a: &Vector3<f64>) -> Option<f64> {
    nearest_point(p, a).map(|(_, d)| d)
}

/// The point of the ellipsoid with semi-axes `a` nearest `p` (both relative to the centre), and
/// the signed distance to it (positive outside).
pub fn nearest_point(p: &Vector3<f64>, a: &Vector3<f64>) -> Option<(Vector3<f64>, f64)> {
    let amin = a.min();
    // On (−a_min²/2, ∞) F falls from +∞ to −1 (when p has a component along the smallest axis).
    let start = -amin * amin / 2.0 * (1.0 - 1e-12);
    let mut hi = a.max() * a.max().max(p.norm());
    while f(p, a, hi) > 0.0 {
        hi *= 2.0;
        if !hi.is_finite() {
            return None;
        }
    }
    if f(p, a, start) <= 0.0 {
        // A point inside, on the plane of the smallest axis: the nearest point leaves that plane.
        // Its other coordinates follow (C2) at μ = −a_min²/2; the smallest axis's coordinate
        // puts it on the surface.
        let k = (0..3).min_by(|&i, &j| a[i].total_cmp(&a[j])).unwrap_or(0);
        let mut x = nearest(p, a, start);
        let rest: f64 = (0..3).filter(|&j| j != k).map(|j| (x[j] / a[j]).powi(2)).sum();
        x[k] = a[k] * (1.0 - rest).max(0.0).sqrt() * if p[k] < 0.0 { -1.0 } else { 1.0 };
        return Some((x, -(p - x).norm()));
    }
    let mut lo = start;
    let mut mu = 0.5 * (lo + hi);
    for _ in 0..200 {
        let fm = f(p, a, mu);
        if fm > 0.0 {
            lo = mu;
        } else {
            hi = mu;
        }
        // F(μ) = Σ p_k² a_k² / (a_k² + 2μ)², so F'(μ) = −4 Σ p_k² a_k² / (a_k² + 2μ)³.
        let d: f64 = (0..3).map(|k| -4.0 * p[k] * p[k] * a[k] * a[k] / (a[k] * a[k] + 2.0 * mu).powi(3)).sum();
        let newton = mu - fm / d;
        mu = if d < 0.0 && newton > lo && newton < hi { newton } else { 0.5 * (lo + hi) };
        if hi - lo <= 1e-15 * (hi.abs() + lo.abs()) || fm == 0.0 {
            break;
        }
    }
    let x = nearest(p, a, mu);
    Some((x, (p - x).norm() * mu.signum()))
}

/// (C2) solved for the nearest point: x' = a² p / (a² + 2μ), component by component.
fn nearest(p: &Vector3<f64>, a: &Vector3<f64>, mu: f64) -> Vector3<f64> {
    Vector3::from_fn(|k, _| p[k] * a[k] * a[k] / (a[k] * a[k] + 2.0 * mu))
}

/// Fits an ellipsoid (axes along x, y, z) to at least 6 points (5 with `fix_mx0`).
pub fn fit_ellipsoid(points: &[Vector3<f64>], fix_mx0: bool) -> Result<EllipsoidFit> {
    check_points(points, if fix_mx0 { 5 } else { 6 }, "ellipsoid")?;
    let plane = super::plane::fit_plane(points)?;
    let size = points.iter().map(|p| (p - plane.centroid).norm()).fold(0.0, f64::max);
    if plane.residual <= 1e-9 * size {
        return Err(Error::invalid("points", "coplanar", "an ellipsoid needs points that are not on one plane"));
    }
    // Work in coordinates scaled to unit size; with m_x fixed the x origin must stay at 0.
    let c = Vector3::new(if fix_mx0 { 0.0 } else { plane.centroid.x }, plane.centroid.y, plane.centroid.z);
    let q: Vec<Vector3<f64>> = points.iter().map(|p| (p - c) / size).collect();
    // (C7): A x² + B y² + C z² + D x + E y + F z + G = 0; with m_x held at 0, D = 0 by (C9),
    // so the x column is left out and the first estimate already respects the constraint.
    let z = DMatrix::from_fn(q.len(), 7, |i, j| match j {
        0..=2 => q[i][j] * q[i][j],
        3 if fix_mx0 => 0.0,
        3..=5 => q[i][j - 3],
        _ => 1.0,
    });
    let z = if fix_mx0 { z.remove_column(3) } else { z };
    let (v, _) = tlls(z);
    let v = if fix_mx0 { nalgebra::DVector::from_vec(vec![v[0], v[1], v[2], 0.0, v[3], v[4], v[5]]) } else { v };
    let mut m = Vector3::zeros();
    let mut a = Vector3::repeat(1.0);
    if v[0] * v[1] > 0.0 && v[1] * v[2] > 0.0 {
        // (C9): m_k = −D_k / (2 A_k), a_k² = κ / A_k with κ = Σ A_k m_k² − G.
        let s = if v[0] > 0.0 { 1.0 } else { -1.0 };
        let quad = Vector3::new(v[0], v[1], v[2]) * s;
        let lin = Vector3::new(v[3], v[4], v[5]) * s;
        m = Vector3::from_fn(|k, _| -lin[k] / (2.0 * quad[k]));
        let kappa: f64 = (0..3).map(|k| quad[k] * m[k] * m[k]).sum::<f64>() - v[6] * s;
        if kappa > 0.0 {
            a = Vector3::from_fn(|k, _| (kappa / quad[k]).sqrt());
        }
    }
    if fix_mx0 {
        m.x = 0.0;
    }
    // θ = (m_x?, m_y, m_z, a_x, a_y, a_z); semi-axes kept positive through their logarithm.
    let mut theta = vec![m.x, m.y, m.z, a.x.ln(), a.y.ln(), a.z.ln()];
    if fix_mx0 {
        theta.remove(0);
    }
    let unpack = |t: &DVector<f64>| -> (Vector3<f64>, Vector3<f64>) {
        let o = if fix_mx0 { 0 } else { 1 };
        let mx = if fix_mx0 { 0.0 } else { t[0] };
        (Vector3::new(mx, t[o], t[o + 1]), Vector3::new(t[o + 2].exp(), t[o + 3].exp(), t[o + 4].exp()))
    };
    let n_theta = theta.len();
    let (t, convergence) = lm::minimise(DVector::from_vec(theta), &vec![1e-7; n_theta], q.len(), |t, out| {
        let (m, a) = unpack(t);
        for (o, p) in out.iter_mut().zip(&q) {
            match distance(&(p - m), &a) {
                Some(d) => *o = d,
                None => return false,
            }
        }
        true
    });
    let (mq, aq) = unpack(&t);
    let centre = c + mq * size;
    let axes = aq * size;
    // Semi-axes far beyond the data's extent: the data do not determine the form.
    let convergence = super::Convergence { converged: convergence.converged && aq.max() < 100.0, ..convergence };
    let residual =
        points.iter().filter_map(|p| distance(&(p - centre), &axes)).map(f64::abs).sum::<f64>() / points.len() as f64;
    Ok(EllipsoidFit { centre, axes, residual, convergence })
}
