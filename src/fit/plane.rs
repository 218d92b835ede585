//! Plane by total linear least squares (van der Helm, Appendix A, (A1)-(A8)), with the centroid
//! and the first-order moment distribution (d_x, d_y, d_z) Tables 2-5 report.
//!
//! (A2)-(A8) solve Z θ = 0 for the rows (x, y, z, 1) by the SVD. Centring the points first gives
//! the same total-least-squares plane, through the centroid, with its normal the right singular
//! vector of the smallest singular value, and needs no scaling of the constant column.

use nalgebra::{DMatrix, Vector3};

use super::{check_points, tlls};
use crate::error::{Error, Result};

/// A fitted plane.
#[derive(Clone, Debug, PartialEq)]
pub struct PlaneFit {
    /// Unit normal (n_x, n_y, n_z).
    pub normal: Vector3<f64>,
    /// Centroid of the points (c_x, c_y, c_z).
    pub centroid: Vector3<f64>,
    /// First-order moments about the centroid, mean |x − c_x| etc. (the discrete form of the
    /// paper's area integrals).
    pub distribution: Vector3<f64>,
    /// Mean absolute distance of the points to the plane, ē.
    pub residual: f64,
}

/// Fits a plane to at least three non-collinear points.
pub fn fit_plane(points: &[Vector3<f64>]) -> Result<PlaneFit> {
    check_points(points, 3, "plane")?;
    let n = points.len() as f64;
    let centroid = points.iter().sum::<Vector3<f64>>() / n;
    let z = DMatrix::from_fn(points.len(), 3, |i, j| points[i][j] - centroid[j]);
    let (v, sv) = tlls(z);
    // Collinear points leave two singular values at zero: the plane is not determined.
    if sv[1] <= 1e-9 * sv[0].max(1e-300) {
        return Err(Error::invalid("points", "collinear", "a plane needs points that are not on one line"));
    }
    let mut normal = Vector3::new(v[0], v[1], v[2]).normalize();
    // (A1) writes Ax + By + Cz + 1 = 0, so (A, B, C)·c = −1: the tables' normals point towards
    // the origin's side (n·c < 0), and so does ours.
    if normal.dot(&centroid) > 0.0 {
        normal = -normal;
    }
    let residual = points.iter().map(|p| (p - centroid).dot(&normal).abs()).sum::<f64>() / n;
    let distribution = points.iter().map(|p| (p - centroid).abs()).sum::<Vector3<f64>>() / n;
    Ok(PlaneFit { normal, centroid, distribution, residual })
}
