//! Polynomial attachment lines (van der Helm, Appendix E, (E1)-(E3)): t by cumulative chord
//! length over the points in the order given, scaled to [0, 1], and each coordinate fitted by
//! least squares, θ = (TᵀT)⁻¹TᵀX (solved by the SVD for conditioning); and the polynomial map from
//! t at the origin to t at the insertion from paired bead points (Fig. 7, Example 3).

use nalgebra::{DMatrix, Vector3};

use super::check_points;
use crate::error::{Error, Result};
use crate::numeric::polynomial;

/// A fitted attachment line.
#[derive(Clone, Debug, PartialEq)]
pub struct LineFit {
    /// Coefficients of x(t), y(t), z(t), constant first (the tables' t_x, t_y, t_z).
    pub coefficients: [Vec<f64>; 3],
    /// The t given to each point.
    pub t: Vec<f64>,
    /// Mean distance of the points to their fitted positions, ē.
    pub residual: f64,
}

/// Least-squares polynomial of `order` through (tᵢ, yᵢ), constant first.
pub fn polyfit(t: &[f64], y: &[f64], order: usize) -> Result<Vec<f64>> {
    if t.len() <= order {
        return Err(Error::invalid(
            "points",
            t.len(),
            format!("a polynomial of order {order} needs at least {} points", order + 1),
        ));
    }
    let a = DMatrix::from_fn(t.len(), order + 1, |i, j| t[i].powi(j as i32));
    let b = DMatrix::from_fn(y.len(), 1, |i, _| y[i]);
    let x = a
        .svd(true, true)
        .solve(&b, 1e-12)
        .map_err(|e| Error::invalid("points", "", format!("polynomial fit failed: {e}")))?;
    Ok(x.column(0).iter().copied().collect())
}

/// Fits a line of `order` to points sorted along the attachment (E2), (E3).
pub fn fit_line(points: &[Vector3<f64>], order: usize) -> Result<LineFit> {
    check_points(points, order + 1, "line")?;
    let mut t = vec![0.0];
    for w in points.windows(2) {
        t.push(t.last().copied().unwrap_or(0.0) + (w[1] - w[0]).norm());
    }
    let total = *t.last().unwrap_or(&0.0);
    if total == 0.0 {
        return Err(Error::invalid("points", "identical", "a line needs distinct points"));
    }
    for v in &mut t {
        *v /= total;
    }
    let col = |k: usize| points.iter().map(|p| p[k]).collect::<Vec<_>>();
    let coefficients = [polyfit(&t, &col(0), order)?, polyfit(&t, &col(1), order)?, polyfit(&t, &col(2), order)?];
    let at = |tv: f64| {
        Vector3::new(
            polynomial(&coefficients[0], tv),
            polynomial(&coefficients[1], tv),
            polynomial(&coefficients[2], tv),
        )
    };
    let residual = points.iter().zip(&t).map(|(p, &tv)| (p - at(tv)).norm()).sum::<f64>() / points.len() as f64;
    Ok(LineFit { coefficients, t, residual })
}

/// The t ∈ [0, 1] of the point of `line` nearest `p` (a dense search refined by golden section).
pub fn nearest_t(line: &[Vec<f64>; 3], p: &Vector3<f64>) -> f64 {
    let at = |t: f64| Vector3::new(polynomial(&line[0], t), polynomial(&line[1], t), polynomial(&line[2], t));
    let d = |t: f64| (at(t) - p).norm_squared();
    let n = 400;
    let k = (0..=n).min_by(|&a, &b| d(a as f64 / n as f64).total_cmp(&d(b as f64 / n as f64))).unwrap_or(0);
    let (lo, hi) = (((k as f64) - 1.0).max(0.0) / n as f64, ((k as f64) + 1.0).min(n as f64) / n as f64);
    crate::numeric::golden_section_min(d, lo, hi, 80)
}

/// The polynomial map t_i = map(t_o) of `order` from bead pairs (origin bead, insertion bead),
/// each bead's t found on its line (Example 3, Fig. 7).
pub fn fit_t_map(
    origin: &[Vec<f64>; 3],
    insertion: &[Vec<f64>; 3],
    beads: &[(Vector3<f64>, Vector3<f64>)],
    order: usize,
) -> Result<Vec<f64>> {
    let to: Vec<f64> = beads.iter().map(|(o, _)| nearest_t(origin, o)).collect();
    let ti: Vec<f64> = beads.iter().map(|(_, i)| nearest_t(insertion, i)).collect();
    polyfit(&to, &ti, order)
}
