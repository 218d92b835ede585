//! The Levenberg-Marquardt iteration of van der Helm's Appendix C, (C6), shared by the
//! nonlinear fits: step θ ← θ − f (V'' + α diag V'')⁻¹ V', with the Marquardt parameter α from
//! 0.01, ×4 after a failed step and /8 after a good one, and the 'turbo' factor f, ×2 for each
//! good step (a line search along successful directions), back to 1 after a failure. V'' is the
//! Gauss-Newton approximation JᵀJ/N; the Jacobian of the residuals by forward differences.

use nalgebra::{DMatrix, DVector};

use super::Convergence;

/// Iteration cap.
pub const MAX_ITERATIONS: u32 = 500;
/// Relative change of the criterion below which the fit has converged.
pub const TOLERANCE: f64 = 1e-14;

/// Whether the iteration stopped at a stationary point: the gradient of V small against √V (the
/// data are scaled to unit size by every caller) and the Marquardt parameter not blown up.
fn stationary(grad: &DVector<f64>, v: f64, alpha: f64) -> bool {
    grad.norm() <= 1e-2 * v.sqrt() + 1e-10 && alpha < 1e8
}

/// Minimises V(θ) = (1/N) Σ ½ eᵢ(θ)² from `theta`. `residuals(θ, out)` fills eᵢ and returns
/// false when θ is not admissible (the step is then treated as failed). `steps` are the forward
/// difference steps per parameter.
pub fn minimise(
    mut theta: DVector<f64>,
    steps: &[f64],
    n: usize,
    mut residuals: impl FnMut(&DVector<f64>, &mut DVector<f64>) -> bool,
) -> (DVector<f64>, Convergence) {
    let p = theta.len();
    let mut e = DVector::zeros(n);
    let criterion = |e: &DVector<f64>| 0.5 * e.norm_squared() / n as f64;
    if !residuals(&theta, &mut e) {
        return (theta, Convergence { iterations: 0, converged: false });
    }
    let mut v = criterion(&e);
    let (mut alpha, mut f) = (0.01, 1.0);
    let mut trial = DVector::zeros(n);
    let mut fails = 0;
    for it in 1..=MAX_ITERATIONS {
        let mut jac = DMatrix::zeros(n, p);
        for k in 0..p {
            let mut t = theta.clone();
            t[k] += steps[k];
            if !residuals(&t, &mut trial) {
                t[k] = theta[k] - steps[k];
                residuals(&t, &mut trial);
                jac.set_column(k, &((&e - &trial) / steps[k]));
            } else {
                jac.set_column(k, &((&trial - &e) / steps[k]));
            }
        }
        let grad = jac.transpose() * &e / n as f64;
        let hess = jac.transpose() * &jac / n as f64;
        loop {
            let mut h = hess.clone();
            for k in 0..p {
                h[(k, k)] += alpha * hess[(k, k)].max(1e-300);
            }
            let Some(delta) = h.lu().solve(&grad) else {
                alpha *= 4.0;
                fails += 1;
                if fails > 60 {
                    return (theta, Convergence { iterations: it, converged: false });
                }
                continue;
            };
            let candidate = &theta - &delta * f;
            if residuals(&candidate, &mut trial) && criterion(&trial) < v {
                let vn = criterion(&trial);
                let done = (v - vn) <= TOLERANCE * v.max(1e-300);
                theta = candidate;
                std::mem::swap(&mut e, &mut trial);
                v = vn;
                alpha /= 8.0;
                f *= 2.0;
                fails = 0;
                if done {
                    return (theta, Convergence { iterations: it, converged: stationary(&grad, v, alpha) });
                }
                break;
            }
            // A failed step: back off the turbo first, then raise the Marquardt parameter.
            if f > 1.0 {
                f = 1.0;
            } else {
                alpha *= 4.0;
            }
            fails += 1;
            if fails > 60 || v == 0.0 {
                // No decrease possible any more: converged only if the gradient says so.
                return (theta, Convergence { iterations: it, converged: v == 0.0 || stationary(&grad, v, 0.0) });
            }
        }
    }
    (theta, Convergence { iterations: MAX_ITERATIONS, converged: false })
}
