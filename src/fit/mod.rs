//! Fitting the geometric forms of van der Helm et al. (1992), Appendices A-E, to digitised
//! points: planes, spheres, ellipsoids with axes along the coordinate axes, cylinders and
//! polynomial attachment lines. f64 throughout; every fit reports its mean residual ē (the
//! mean absolute distance of the points to the form, as Tables 2-5 print it), its iterations and
//! whether it converged.

pub mod cylinder;
pub mod ellipsoid;
pub mod line;
pub mod lm;
pub mod plane;
pub mod sphere;

use nalgebra::{DMatrix, Vector3};

use crate::error::{Error, Result};

/// Rejects too few or non-finite points, naming the first bad one.
pub fn check_points(points: &[Vector3<f64>], at_least: usize, form: &str) -> Result<()> {
    if points.len() < at_least {
        return Err(Error::invalid("points", points.len(), format!("a {form} needs at least {at_least} points")));
    }
    for (i, p) in points.iter().enumerate() {
        if !p.iter().all(|c| c.is_finite() && c.abs() < 1e100) {
            return Err(Error::invalid(
                format!("points[{i}]"),
                format!("{:?}", p.as_slice()),
                "must be finite and below 1e100",
            ));
        }
    }
    let first = points[0];
    let spread = points.iter().map(|p| (p - first).norm()).fold(0.0, f64::max);
    let scale = points.iter().map(|p| p.norm()).fold(0.0, f64::max);
    if spread <= 1e-12 * scale || spread < 1e-100 {
        return Err(Error::invalid("points", spread, format!("the points of a {form} must not all coincide")));
    }
    let mut distinct: Vec<&Vector3<f64>> = Vec::new();
    for p in points {
        if distinct.iter().all(|q| (*q - p).norm() > 1e-12 * spread) {
            distinct.push(p);
            if distinct.len() >= at_least {
                break;
            }
        }
    }
    if distinct.len() < at_least {
        return Err(Error::invalid(
            "points",
            distinct.len(),
            format!("distinct points: a {form} needs at least {at_least}"),
        ));
    }
    Ok(())
}

/// The total-linear-least-squares solution of Z θ ≈ 0 (Appendix A, (A5)-(A8)): the right
/// singular vector of the smallest singular value, with the singular values (largest first).
pub fn tlls(z: DMatrix<f64>) -> (nalgebra::DVector<f64>, Vec<f64>) {
    let n = z.ncols();
    // Thin SVD needs at least as many rows as columns; pad with zero rows (which change neither
    // the singular values nor the right singular vectors).
    let z = if z.nrows() < n { z.resize_vertically(n, 0.0) } else { z };
    let svd = z.svd(false, true);
    let vt = svd.v_t.expect("requested");
    let mut order: Vec<usize> = (0..n).collect();
    order.sort_by(|&a, &b| svd.singular_values[b].total_cmp(&svd.singular_values[a]));
    let last = order[n - 1];
    let sv: Vec<f64> = order.iter().map(|&k| svd.singular_values[k]).collect();
    (vt.row(last).transpose().into_owned(), sv)
}

/// The outcome of an iterative fit.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Convergence {
    /// Iterations taken.
    pub iterations: u32,
    /// Whether the criterion stopped changing within tolerance before the iteration cap.
    pub converged: bool,
}
