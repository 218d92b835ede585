//! Cylinder (van der Helm, Appendix D): a straight line fitted to the points (the principal axis,
//! Appendix E with n = 1) as the first axis, the mean distance to it as the first radius, then
//! Levenberg-Marquardt ([`super::lm`]) on eᵢ = dᵢ − r of (D4).
//!
//! The paper's parameters (d_x, d_y, x₀, y₀ with z₀ = 0 and d_z = √(1 − d_x² − d_y²), (D3))
//! cannot represent an axis with d_z ≤ 0 or one parallel to the (z = 0)-plane. The iteration
//! therefore works in a local form, the axis as a point and a direction perturbed in the plane
//! perpendicular to the current axis, re-centred after every fit; the result is reported in the
//! paper's form where it applies (d_z > 0 after choosing the sign, z₀ = 0).

use nalgebra::{DMatrix, DVector, Vector3};

use super::{check_points, lm, Convergence};
use crate::error::{Error, Result};

/// A fitted cylinder.
#[derive(Clone, Debug, PartialEq)]
pub struct CylinderFit {
    /// A point on the axis: where it crosses z = 0 (x₀, y₀, 0) when the axis is not parallel to
    /// that plane, else the point nearest the points' centroid.
    pub origin: Vector3<f64>,
    /// Unit axis direction (d_x, d_y, d_z), d_z ≥ 0.
    pub direction: Vector3<f64>,
    /// Radius r.
    pub radius: f64,
    /// Mean |eᵢ| of (D4), ē.
    pub residual: f64,
    /// How the iteration went.
    pub convergence: Convergence,
}

fn perpendicular_basis(d: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let pick = if d.x.abs() < 0.9 { Vector3::x() } else { Vector3::y() };
    let e1 = (pick - d * pick.dot(d)).normalize();
    (e1, d.cross(&e1))
}

/// Fits a cylinder to at least 5 points.
pub fn fit_cylinder(points: &[Vector3<f64>]) -> Result<CylinderFit> {
    check_points(points, 5, "cylinder")?;
    let n = points.len() as f64;
    let centroid = points.iter().sum::<Vector3<f64>>() / n;
    let size = points.iter().map(|p| (p - centroid).norm()).fold(0.0, f64::max);
    if size == 0.0 {
        return Err(Error::invalid("points", "identical", "a cylinder needs distinct points"));
    }
    let q: Vec<Vector3<f64>> = points.iter().map(|p| (p - centroid) / size).collect();
    // First axes: each principal direction of the points (the largest is the axis for a long
    // patch, a smaller one for a short arc), each fitted, the lowest criterion kept.
    let z = DMatrix::from_fn(q.len(), 3, |i, j| q[i][j]);
    let svd = z.svd(false, true);
    let vt = svd.v_t.expect("requested");
    let dist = |p: &Vector3<f64>, x0: &Vector3<f64>, d: &Vector3<f64>| (p - x0).cross(d).norm(); // (D2)
    type Candidate = (f64, Vector3<f64>, Vector3<f64>, f64, Convergence);
    let mut best: Option<Candidate> = None;
    for k in 0..3 {
        let d0 = Vector3::new(vt[(k, 0)], vt[(k, 1)], vt[(k, 2)]).normalize();
        let (x0, d, r, conv) = refine(&q, d0, &dist);
        let v = q.iter().map(|p| (dist(p, &x0, &d) - r).powi(2)).sum::<f64>() / (2.0 * n);
        if best.as_ref().is_none_or(|b| v < b.0) {
            best = Some((v, x0, d, r, conv));
        }
    }
    let (_, x0, d, r, total) = best.expect("three starts");
    if r.abs() < 1e-12 {
        return Err(Error::invalid("points", "collinear", "a cylinder needs points that are not on one line"));
    }
    // Back to the input's coordinates and the paper's form.
    let mut direction = d;
    if direction.z < 0.0 {
        direction = -direction;
    }
    let mut origin = centroid + x0 * size;
    // Nearest point of the axis to the centroid, then along the axis to z = 0 (the paper's
    // form) when that stays within a few data sizes; else the nearest point is kept.
    origin -= direction * (origin - centroid).dot(&direction);
    if direction.z.abs() > 1e-9 && (origin.z / direction.z).abs() <= 10.0 * size + origin.z.abs().min(10.0 * size) {
        origin -= direction * (origin.z / direction.z);
    }
    let radius = r.abs() * size;
    let residual = points.iter().map(|p| ((p - origin).cross(&direction).norm() - radius).abs()).sum::<f64>() / n;
    Ok(CylinderFit { origin, direction, radius, residual, convergence: total })
}

/// LM from the axis direction `d0` through the centroid (the origin of `q`), re-centring the
/// local parameters until the axis stops moving.
fn refine(
    q: &[Vector3<f64>],
    d0: Vector3<f64>,
    dist: &impl Fn(&Vector3<f64>, &Vector3<f64>, &Vector3<f64>) -> f64,
) -> (Vector3<f64>, Vector3<f64>, f64, Convergence) {
    let n = q.len() as f64;
    let (mut x0, mut d) = (Vector3::zeros(), d0);
    let mut r = q.iter().map(|p| dist(p, &x0, &d)).sum::<f64>() / n;
    let mut total = Convergence { iterations: 0, converged: false };
    for _ in 0..20 {
        let (e1, e2) = perpendicular_basis(&d);
        let local = |t: &DVector<f64>| ((d + e1 * t[0] + e2 * t[1]).normalize(), x0 + e1 * t[2] + e2 * t[3], t[4]);
        let (t, c) = lm::minimise(DVector::from_vec(vec![0.0, 0.0, 0.0, 0.0, r]), &[1e-7; 5], q.len(), |t, out| {
            let (dn, xn, rn) = local(t);
            for (o, p) in out.iter_mut().zip(q) {
                *o = dist(p, &xn, &dn) - rn; // (D4)
            }
            true
        });
        let (dn, xn, rn) = local(&t);
        let moved = (dn - d).norm() + (xn - x0).norm();
        (x0, d, r) = (xn, dn, rn);
        total.iterations += c.iterations;
        if moved < 1e-12 {
            total.converged = c.converged;
            break;
        }
    }
    (x0, d, r, total)
}
