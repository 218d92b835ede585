//! Sphere (van der Helm, Appendix B): the algebraic form (B3), A(x² + y² + z²) + Bx + Cy + Dz +
//! E = 0, solved by total linear least squares for a first estimate, then Gauss-Newton (with the
//! Levenberg-Marquardt safeguards of [`super::lm`]) on the geometric distance (B1), (B2).

use nalgebra::{DMatrix, DVector, Vector3};

use super::{check_points, lm, tlls, Convergence};
use crate::error::{Error, Result};

/// A fitted sphere.
#[derive(Clone, Debug, PartialEq)]
pub struct SphereFit {
    /// Centre (m_x, m_y, m_z).
    pub centre: Vector3<f64>,
    /// Radius r.
    pub radius: f64,
    /// Mean |eᵢ| of (B1), ē.
    pub residual: f64,
    /// How the iteration went.
    pub convergence: Convergence,
}

/// Fits a sphere to at least four points that are not coplanar.
pub fn fit_sphere(points: &[Vector3<f64>]) -> Result<SphereFit> {
    check_points(points, 4, "sphere")?;
    let plane = super::plane::fit_plane(points)?;
    let size = points.iter().map(|p| (p - plane.centroid).norm()).fold(0.0, f64::max);
    if plane.residual <= 1e-9 * size {
        return Err(Error::invalid("points", "coplanar", "a sphere needs points that are not on one plane"));
    }
    // (B3) in coordinates centred on the centroid and scaled to unit size, for conditioning.
    let c = plane.centroid;
    let q: Vec<Vector3<f64>> = points.iter().map(|p| (p - c) / size).collect();
    let z = DMatrix::from_fn(q.len(), 5, |i, j| match j {
        0 => q[i].norm_squared(),
        1..=3 => q[i][j - 1],
        _ => 1.0,
    });
    let (v, _) = tlls(z);
    let (a, b, cc, d, e) = (v[0], v[1], v[2], v[3], v[4]);
    let (m0, r0) = if a.abs() > 1e-12 {
        let m = -Vector3::new(b, cc, d) / (2.0 * a);
        (m, (m.norm_squared() - e / a).max(1e-12).sqrt())
    } else {
        (Vector3::zeros(), 1.0)
    };
    let theta = DVector::from_vec(vec![m0.x, m0.y, m0.z, r0]);
    let (t, convergence) = lm::minimise(theta, &[1e-7; 4], q.len(), |t, out| {
        let m = Vector3::new(t[0], t[1], t[2]);
        for (o, p) in out.iter_mut().zip(&q) {
            *o = (p - m).norm() - t[3]; // (B1)
        }
        true
    });
    let centre = c + Vector3::new(t[0], t[1], t[2]) * size;
    let radius = t[3].abs() * size;
    let residual = points.iter().map(|p| ((p - centre).norm() - radius).abs()).sum::<f64>() / points.len() as f64;
    Ok(SphereFit { centre, radius, residual, convergence })
}
