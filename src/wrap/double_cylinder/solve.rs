//! The coupled solve of Appendix E: from a guess of H on V, one pass of steps 2-3 gives the
//! computed H, and Newton's method (with an analytic Jacobian, a backtracking line search and
//! the paper's fixed-point step as its fall-back) drives the two to meet. The module doc of
//! [`super`] says how.

use std::f64::consts::TAU;

use nalgebra::{Matrix2, Vector2, Vector3};

use super::{Carried, Coupling, Pass, MAX_ITERATIONS, PARALLEL_COS, TOLERANCE};
use crate::wrap::cylinder::{contacts_from_tangents, CylinderContacts};
use crate::wrap::tangency::{rotate, swept_angle, tangent_from_start, tangent_length, tangent_to_end, turn_angle};
use crate::wrap::Solve;

/// Gradients of a tangent point's angle γ and of its z with respect to the end point it is
/// drawn from, `moving`, for the single cylinder of signed radius `r` whose other end point,
/// `fixed`, stays put; `own` is the tangent length from `moving` (|PQ| or |TS|) and `total` the
/// path's length in the cross-section. `None` where they do not exist (`moving` on the
/// surface, a zero total). `side` is +1 for Q, drawn from P at γ_Q = β_P + sgn(r)·acos(|r|/ρ_P)
/// (B.6), and −1 for T, drawn from S at γ_T = β_S − sgn(r)·acos(|r|/ρ_S) (B.7), β the angle of
/// the end point; either way the point's z is (D.4, D.5) z = moving_z + (fixed_z − moving_z)·own
/// / total, total = |PQ| + |r|·swept + |TS| and swept = sgn(r)(γ_T − γ_Q). The point moves by
/// (−y, x)·dγ in the cross-section.
pub(super) fn tangent_gradients(
    r: f64,
    side: f64,
    moving: &Vector3<f64>,
    fixed: &Vector3<f64>,
    own: f64,
    total: f64,
) -> Option<(Vector3<f64>, Vector3<f64>)> {
    if own <= 0.0 || total <= 0.0 {
        return None;
    }
    let (i_own, i_rho2, i_total) = (1.0 / own, 1.0 / moving.xy().norm_squared(), 1.0 / total);
    let m = moving;
    let gamma = Vector3::new((-m.y + side * r * m.x * i_own) * i_rho2, (m.x + side * r * m.y * i_own) * i_rho2, 0.0);
    let own_ = Vector3::new(m.x * i_own, m.y * i_own, 0.0);
    let total_ = own_ - gamma * (side * r);
    let dz = fixed.z - m.z;
    let z = Vector3::z() * (1.0 - own * i_total) + own_ * (dz * i_total) - total_ * (dz * own * i_total * i_total);
    Some((gamma, z))
}

pub(super) struct Problem<'a> {
    ru: f64,
    rv: f64,
    p_u: Vector3<f64>,
    s_v: Vector3<f64>,
    /// (D.1) from P on U and (D.2) to S on V, the same in every pass.
    q_u: Vector2<f64>,
    t_v: Vector2<f64>,
    coupling: &'a Coupling,
}

impl<'a> Problem<'a> {
    /// `None` when P is inside U or S inside V.
    pub(super) fn new(
        ru: f64,
        rv: f64,
        p_u: Vector3<f64>,
        s_v: Vector3<f64>,
        coupling: &'a Coupling,
    ) -> Option<Problem<'a>> {
        let (q_u, t_v) = (tangent_from_start(p_u.xy(), ru)?, tangent_to_end(s_v.xy(), rv)?);
        Some(Problem { ru, rv, p_u, s_v, q_u, t_v, coupling })
    }
}

/// The point of V's surface a step (dθ, dz) from `h`: turned about the axis by dθ and moved
/// along it by dz. Not scaled back onto the surface: the rounding of a rotation moves it off by
/// about an ulp, so a solve's few dozen steps leave it within 1e-14 of |R_V|, and the pass only
/// maps it through (E.1) and compares it with the computed H.
pub(super) fn step_on_v(h: &Vector3<f64>, step: &Vector2<f64>) -> Vector3<f64> {
    let turned = rotate(h.xy(), step.x);
    Vector3::new(turned.x, turned.y, h.z + step.y)
}

impl Problem<'_> {
    /// The guess of H the solve starts from, with the swept angles its first pass carries on
    /// where they are known: the closed form where the axes are parallel, else the general start.
    pub(super) fn start(&self, s_u: &Vector3<f64>, p_v: &Vector3<f64>) -> Option<(Vector3<f64>, Option<Carried>)> {
        match self.common_tangent_start(s_u) {
            Some((h, carried)) => Some((h, Some(carried))),
            None => Some((self.general_start(s_u, p_v)?, None)),
        }
    }

    /// The general start: H where the single cylinder V is met from where the single cylinder
    /// U, from P towards S (`s_u`), leaves (its T mapped by (E.2)), else from P (`p_v`) itself;
    /// with (D.1) from P on U and (D.2) to S on V the problem's own.
    fn general_start(&self, s_u: &Vector3<f64>, p_v: &Vector3<f64>) -> Option<Vector3<f64>> {
        let t_u = tangent_to_end(s_u.xy(), self.ru)?;
        let exit = contacts_from_tangents(self.ru, &self.p_u, s_u, self.q_u, t_u, swept_angle(self.q_u, t_u, self.ru));
        let meet = |from: &Vector3<f64>| {
            let q = tangent_from_start(from.xy(), self.rv)?;
            Some(contacts_from_tangents(self.rv, from, &self.s_v, q, self.t_v, swept_angle(q, self.t_v, self.rv)).q)
        };
        meet(&self.coupling.g_in_v(&exit.t)).or_else(|| meet(p_v))
    }

    /// The start where the axes are parallel: then the problem is planar (a geodesic of two
    /// developable surfaces) and this is its root, to rounding where they are exactly parallel
    /// and off by about their angle (at most 1.4e-6 rad) times the path's length otherwise. In
    /// U's cross-section the segment GH is the common tangent of the two circles that the signed
    /// radii orient (leaving U at G and meeting V at H with direction d, both radius vectors are
    /// R·(d_y, −d_x), with V's R as U's +z sees it: of the other sign where V's axis points the
    /// other way), and z runs linearly in the unrolled length, as (D.4), (D.5) make it on each
    /// cylinder. `None` where the axes are not parallel ([`PARALLEL_COS`]) or the cross-sections
    /// overlap. With the guess come its swept angles, for the first pass to carry on.
    fn common_tangent_start(&self, s_u: &Vector3<f64>) -> Option<(Vector3<f64>, Carried)> {
        let c = self.coupling;
        let axis_z = c.m[(2, 2)];
        if axis_z.abs() < PARALLEL_COS {
            return None;
        }
        let rv = self.rv * axis_z.signum();
        let e = c.v_in_u.xy();
        let dist = e.norm();
        // Overlapping cross-sections (cylinders that interfere, outside the method) keep the
        // general start.
        if dist <= self.ru.abs() + self.rv.abs() {
            return None;
        }
        // d leans from the line of centres by the angle whose sine is (R_U − R_V)/|e|, below 1
        // in size since the cross-sections are apart.
        let sin = (self.ru - rv) / dist;
        let cos = (1.0 - sin * sin).sqrt();
        let e_hat = e / dist;
        let d = e_hat * cos + Vector2::new(-e_hat.y, e_hat.x) * sin;
        let n = Vector2::new(d.y, -d.x);
        let (g, h) = (n * self.ru, e + n * rv);
        // The unrolled lengths: |PQ|, the arc Q → G on U, |GH|, the arc H → T on V, |TS|, with
        // H's place in V's cross-section, which its z does not change.
        let h_v = c.g_in_v(&Vector3::new(h.x, h.y, 0.0));
        let pq = tangent_length(self.p_u.xy().norm_squared(), self.ru);
        let ts = tangent_length(self.s_v.xy().norm_squared(), self.rv);
        let (swept_u, swept_v) = (swept_angle(self.q_u, g, self.ru), swept_angle(h_v.xy(), self.t_v, self.rv));
        let to_h = pq + self.ru.abs() * swept_u + (h - g).norm();
        // Not 0: |GH| > 0 where the cross-sections are apart.
        let total = to_h + self.rv.abs() * swept_v + ts;
        let z = self.p_u.z + (s_u.z - self.p_u.z) * to_h / total;
        // (E.2) for H at that z, put back on V's surface against the rounding of the frames.
        let guess = h_v + c.m.column(2) * z;
        let rho = guess.xy().norm();
        (rho > 0.0).then(|| {
            let on = guess.xy() * (self.rv.abs() / rho);
            (Vector3::new(on.x, on.y, guess.z), Carried { t_u: g, swept_u, q_v: h_v.xy(), swept_v })
        })
    }

    /// One pass from the guess `guess` on V. Each swept angle is read in [0, 2π), or, given the
    /// angles of the iterate this guess steps from or of the closed-form start (`near`), as
    /// that angle plus the turn since: so the equations stay continuous where a swept angle
    /// crosses 0 ≡ 2π, and a root across that fold shows as an angle outside [0, 2π) instead
    /// of as a jump that stalls the solve.
    pub(super) fn pass(&self, guess: Vector3<f64>, near: Option<Carried>) -> Option<Pass> {
        let h = self.coupling.h_in_u(&guess);
        // (D.2) to h on U, with (D.1) from P kept; (D.1) from g on V, with (D.2) to S kept.
        // From `near`, a swept angle is its angle plus the turn of the point that moved.
        let t_u = tangent_to_end(h.xy(), self.ru)?;
        let swept_u = match near {
            Some(n) => n.swept_u + self.ru.signum() * turn_angle(n.t_u, t_u),
            None => swept_angle(self.q_u, t_u, self.ru),
        };
        let u = contacts_from_tangents(self.ru, &self.p_u, &h, self.q_u, t_u, swept_u);
        let g = self.coupling.g_in_v(&u.t);
        let q_v = tangent_from_start(g.xy(), self.rv)?;
        let swept_v = match near {
            Some(n) => n.swept_v - self.rv.signum() * turn_angle(n.q_v, q_v),
            None => swept_angle(q_v, self.t_v, self.rv),
        };
        let v = contacts_from_tangents(self.rv, &g, &self.s_v, q_v, self.t_v, swept_v);
        // The turn Δ from the guess H to the computed H as 2|R|·tan(Δ/2) = 2|R|·(H × Q)/(R² + H·Q):
        // |R|·Δ to second order at the root, monotonic on (−π, π), and no arctangent.
        let r2 = self.rv * self.rv;
        let half = (guess.x * v.q.y - guess.y * v.q.x) / (r2 + guess.x * v.q.x + guess.y * v.q.y);
        let residual = Vector2::new(2.0 * self.rv.abs() * half, v.q.z - guess.z);
        Some(Pass { guess, h, u, g, v, residual })
    }

    /// The residual's Jacobian in (θ_H, z_H) by the chain rule through the pass; `None` where a
    /// link has no derivative.
    pub(super) fn jacobian(&self, pass: &Pass) -> Option<Matrix2<f64>> {
        let r = self.rv.abs();
        // dH/dθ_H and dH/dz_H on V's surface.
        let moves = [Vector3::new(-pass.guess.y, pass.guess.x, 0.0), Vector3::z()];
        let total = |c: &CylinderContacts| c.lengths_xy.iter().sum::<f64>();
        // T on U drawn from h towards P; Q on V drawn from g towards S.
        let (t_angle, t_z) =
            tangent_gradients(self.ru, -1.0, &pass.h, &self.p_u, pass.u.lengths_xy[2], total(&pass.u))?;
        let (q_angle, q_z) = tangent_gradients(self.rv, 1.0, &pass.g, &self.s_v, pass.v.lengths_xy[0], total(&pass.v))?;
        let mut jac = Matrix2::zeros();
        for (k, dguess) in moves.iter().enumerate() {
            let dh = self.coupling.m.tr_mul(dguess);
            let dgamma_t = t_angle.dot(&dh);
            let dt = Vector3::new(-pass.u.t.y * dgamma_t, pass.u.t.x * dgamma_t, t_z.dot(&dh));
            let dg = self.coupling.m * dt;
            let (dgamma, dqz) = (q_angle.dot(&dg), q_z.dot(&dg));
            // d(2|R| tan(Δ/2)) = |R| (1 + tan²(Δ/2)) dΔ.
            let t = pass.residual.x / (2.0 * r);
            jac[(0, k)] = r * (1.0 + t * t) * (dgamma - if k == 0 { 1.0 } else { 0.0 });
            jac[(1, k)] = dqz - if k == 1 { 1.0 } else { 0.0 };
        }
        Some(jac)
    }

    /// Newton on the two H-matching equations; returns the last pass and the solve record. A
    /// root across the fold of a swept angle (outside [0, 2π): a path that would wind back
    /// past its own tangent point) is no path over both cylinders, and counts as no solution.
    /// The start may lie across such a fold from the root, so a solve that converges there
    /// starts once more from where it ended, with its angles read afresh in [0, 2π), on what
    /// is left of the [`MAX_ITERATIONS`] steps. Such a root's result says `converged: false`,
    /// like any without a coupled path, also where a swept angle has just passed 0 (a cylinder
    /// inactive by a hair), which a solve from a start on the other side of the fold reads as
    /// inactive at nearly 2π and calls converged.
    pub(super) fn solve(&self, (start, near): (Vector3<f64>, Option<Carried>), scale: f64) -> (Option<Pass>, Solve) {
        let across = |p: &Pass| ![p.u.swept, p.v.swept].iter().all(|a| (0.0..TAU).contains(a));
        let (mut pass, mut solve) = self.newton(start, near, scale, MAX_ITERATIONS);
        if let Some(end) = pass.as_ref().filter(|p| solve.converged && across(p)) {
            let first = solve.iterations;
            (pass, solve) = self.newton(end.guess, None, scale, MAX_ITERATIONS - first);
            solve.iterations += first;
        }
        // A root across a fold, found again from a fresh start, proves that no coupled path
        // exists: a determinate answer (converged) with no pass.
        match pass {
            Some(p) if across(&p) => (None, solve),
            other => (other, solve),
        }
    }

    #[inline(always)]
    fn newton(&self, start: Vector3<f64>, near: Option<Carried>, scale: f64, max_steps: u32) -> (Option<Pass>, Solve) {
        let tol = TOLERANCE * scale;
        let Some(mut pass) = self.pass(start, near) else {
            return (None, Solve { iterations: 0, converged: false });
        };
        for it in 1..=max_steps {
            if pass.residual.norm() <= tol {
                return (Some(pass), Solve { iterations: it - 1, converged: true });
            }
            let step = self.newton_step(&pass, scale);
            let mut accepted = None;
            if let Some(dx) = step {
                let mut lambda = 1.0;
                for _ in 0..12 {
                    if let Some(pn) = self.pass(step_on_v(&pass.guess, &(dx * lambda)), Some(pass.carried())) {
                        if pn.residual.norm() < pass.residual.norm() {
                            accepted = Some(pn);
                            break;
                        }
                    }
                    lambda *= 0.5;
                }
            }
            // At the rounding floor of an ill-conditioned root no step lowers the residual:
            // converged when it is tiny and so is the step Newton asks for (H known to 1e3 of
            // the tolerance), where the fixed-point step would throw the solve far away again.
            let small = |dx: &Vector2<f64>| (dx.x * self.rv).hypot(dx.y) <= 1e3 * tol;
            if accepted.is_none() && pass.residual.norm() <= 1e3 * tol && step.as_ref().is_some_and(small) {
                return (Some(pass), Solve { iterations: it - 1, converged: true });
            }
            // The paper's fixed-point step: the computed H becomes the next guess.
            let pn = match accepted {
                Some(a) => a,
                None => match self.pass(pass.v.q, Some(pass.carried())) {
                    Some(pn) => pn,
                    None => return (Some(pass), Solve { iterations: it, converged: false }),
                },
            };
            let moved = (pn.guess - pass.guess).norm();
            pass = pn;
            // Stagnation at the rounding floor counts as converged when the residual is tiny.
            if moved <= 4.0 * f64::EPSILON * scale && pass.residual.norm() <= 1e3 * tol {
                return (Some(pass), Solve { iterations: it, converged: true });
            }
        }
        let converged = pass.residual.norm() <= tol;
        (Some(pass), Solve { iterations: max_steps, converged })
    }

    /// The Newton step (dθ_H, dz_H).
    fn newton_step(&self, pass: &Pass, scale: f64) -> Option<Vector2<f64>> {
        let jac = match self.jacobian(pass) {
            Some(j) => j,
            None => self.forward_differences(pass, scale)?,
        };
        // Cramer's rule: the 2 × 2 system J dx = −residual.
        let det = jac.determinant();
        let r = &pass.residual;
        let dx = Vector2::new(jac[(0, 1)] * r.y - jac[(1, 1)] * r.x, jac[(1, 0)] * r.x - jac[(0, 0)] * r.y) / det;
        (det != 0.0 && dx.iter().all(|c| c.is_finite())).then_some(dx)
    }

    /// The Jacobian by forward differences (a backward one where the forward pass fails).
    fn forward_differences(&self, pass: &Pass, scale: f64) -> Option<Matrix2<f64>> {
        let steps = [1e-7, 1e-7 * scale];
        let mut jac = Matrix2::zeros();
        for k in 0..2 {
            let mut step = Vector2::zeros();
            step[k] = steps[k];
            let col = match self.pass(step_on_v(&pass.guess, &step), Some(pass.carried())) {
                Some(pp) => pp.residual - pass.residual,
                None => pass.residual - self.pass(step_on_v(&pass.guess, &-step), Some(pass.carried()))?.residual,
            };
            jac.set_column(k, &(col / steps[k]));
        }
        Some(jac)
    }
}
