//! Double cylinder obstacle set (Appendix E): the path wraps cylinder U, crosses to cylinder V
//! and wraps it, with no bounding-fixed via point in between.
//!
//! Contract: `p` and `s` and both cylinders' frames in one common frame; signed radii. Points
//! come back in that frame, in the order P, Q, G, H, T, S.
//!
//! The solve. Appendix E guesses H, applies the single cylinder algorithm to U from P to h
//! (E.1) to get Q and G, then to V from g (E.2) to S to get H and T, and asks that the computed
//! H match the guess. H lies on V's surface, so we unknown it by its two surface coordinates
//! (θ_H, z_H) and solve the two matching equations (the turn Δθ_H as 2|R_V| tan(Δθ_H/2), the
//! arc length to second order, and Δz_H) with Newton's method and a backtracking line search; a
//! step that fails falls back to the paper's own fixed-point step (the computed H as the next
//! guess). A step turns H about V's axis from where it is, and each pass carries the swept
//! angles on from the pass it steps from (the first, from the closed-form start below, where
//! there is one), so that the equations stay continuous across the fold 0 ≡ 2π of a swept
//! angle (near it: far from it a negative angle makes the arc negative, and the z of (D.4),
//! (D.5) has a pole where the whole cross-section length vanishes): where the coupled path
//! does not exist, the solve meets a root with a swept angle outside [0, 2π) in a few steps
//! instead of stalling at the fold, and such a root counts as no solution. The
//! Jacobian is analytic: the chain H → h (E.1) → T on U (B.7, D.5) → g (E.2) → Q on V (B.6,
//! D.4), each link differentiated in closed form below (`tangent_gradients`), so that a step
//! costs one pass rather than three; where a link degenerates (a point on a surface, a zero
//! length) it is taken by forward differences instead. The third matching equation of the
//! paper, the radial one, holds identically because the computed H is always on V's surface.
//! The start: where the axes are parallel (to within 1.4e-6 rad) and the cross-sections apart,
//! the problem is planar and its root is in closed form (`common_tangent_start`), so the solve
//! only confirms it (with no step where the axes are exactly parallel); elsewhere it starts
//! from H where the single cylinder V is met from where the single cylinder U, from P towards
//! S, leaves.
//! Convergence: residual below [`TOLERANCE`]·(scale of the problem), or 1e3 times that where neither a Newton step nor a
//! backtracked one lowers it and the Newton step itself is as small (the rounding floor of an
//! ill-conditioned root), at most [`MAX_ITERATIONS`] steps in all.
//!
//! Then the wrapping conditions (E.3), (E.4): U inactive → the single cylinder V from P to S;
//! V inactive → the single cylinder U; that single cylinder inactive too → the straight line.
//! Where both pairs are inactive the paper's rule applies to each: whichever single cylinder
//! wraps is the path (the shorter if both do), else the straight line. If the coupled solve
//! does not converge, the same is done and the result says `converged: false`.
//!
//! P or S inside either cylinder gives `Inside` with the straight length.

use std::f64::consts::TAU;

use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};

use super::cylinder::{contacts_from_tangents, segment_cuts_cylinder, wrap_cylinder, CylinderContacts};
use super::tangency::is_inside;
use super::tangency::{rotate, swept_angle, tangent_from_start, tangent_length, tangent_to_end, turn_angle};
use super::{Cylinder, Solve, Status, WrapResult};

/// Relative residual at which the coupled solve has converged.
pub const TOLERANCE: f64 = 1e-13;
/// Iteration cap of the coupled solve.
pub const MAX_ITERATIONS: u32 = 50;
/// |cos| of the angle between the axes at or above which they count as parallel, for the solve
/// to start from the parallel case's closed form ([`Problem::common_tangent_start`]): within
/// 1.4e-6 rad, thousands of times the rounding of a chain of body and obstacle frames, and
/// little enough that its guess needs a Newton step at most.
const PARALLEL_COS: f64 = 1.0 - 1e-12;

/// The rigid map between the two cylinder frames: (E.1) h = V + Mᵀ H and (E.2) g = U + M G.
struct Coupling {
    /// Rotation taking U-frame coordinates to V-frame coordinates (the paper's M).
    m: Matrix3<f64>,
    /// Origin of U in the V frame (the paper's U).
    u_in_v: Vector3<f64>,
    /// Origin of V in the U frame (the paper's V).
    v_in_u: Vector3<f64>,
}

impl Coupling {
    fn new(u: &Cylinder, v: &Cylinder) -> Coupling {
        let (fu, fv) = (u.frame(), v.frame());
        Coupling { m: fv.axes.tr_mul(&fu.axes), u_in_v: fv.to_local(&fu.origin), v_in_u: fu.to_local(&fv.origin) }
    }
    /// (E.1)
    fn h_in_u(&self, h: &Vector3<f64>) -> Vector3<f64> {
        self.v_in_u + self.m.tr_mul(h)
    }
    /// (E.2)
    fn g_in_v(&self, g: &Vector3<f64>) -> Vector3<f64> {
        self.u_in_v + self.m * g
    }
}

/// One pass of steps 2-3 of Appendix E from a guess of H on V.
struct Pass {
    /// The guess H on V (V frame) and its image h in the U frame (E.1).
    guess: Vector3<f64>,
    h: Vector3<f64>,
    u: CylinderContacts,
    /// T mapped into the V frame (E.2).
    g: Vector3<f64>,
    v: CylinderContacts,
    residual: Vector2<f64>,
}

/// The tangent points that move from pass to pass, T on U and Q on V, with their swept angles:
/// what a pass near them carries its angles on from.
#[derive(Clone, Copy)]
struct Carried {
    t_u: Vector2<f64>,
    swept_u: f64,
    q_v: Vector2<f64>,
    swept_v: f64,
}

impl Pass {
    fn carried(&self) -> Carried {
        Carried { t_u: self.u.t.xy(), swept_u: self.u.swept, q_v: self.v.q.xy(), swept_v: self.v.swept }
    }
}

/// Gradients of a tangent point's angle γ and of its z with respect to the end point it is
/// drawn from, `moving`, for the single cylinder of signed radius `r` whose other end point,
/// `fixed`, stays put; `own` is the tangent length from `moving` (|PQ| or |TS|) and `total` the
/// path's length in the cross-section. `None` where they do not exist (`moving` on the
/// surface, a zero total). `side` is +1 for Q, drawn from P at γ_Q = β_P + sgn(r)·acos(|r|/ρ_P)
/// (B.6), and −1 for T, drawn from S at γ_T = β_S − sgn(r)·acos(|r|/ρ_S) (B.7), β the angle of
/// the end point; either way the point's z is (D.4, D.5) z = moving_z + (fixed_z − moving_z)·own
/// / total, total = |PQ| + |r|·swept + |TS| and swept = sgn(r)(γ_T − γ_Q). The point moves by
/// (−y, x)·dγ in the cross-section.
fn tangent_gradients(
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

struct Problem<'a> {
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
    fn new(ru: f64, rv: f64, p_u: Vector3<f64>, s_v: Vector3<f64>, coupling: &'a Coupling) -> Option<Problem<'a>> {
        let (q_u, t_v) = (tangent_from_start(p_u.xy(), ru)?, tangent_to_end(s_v.xy(), rv)?);
        Some(Problem { ru, rv, p_u, s_v, q_u, t_v, coupling })
    }
}

/// The point of V's surface a step (dθ, dz) from `h`: turned about the axis by dθ and moved
/// along it by dz. Not scaled back onto the surface: the rounding of a rotation moves it off by
/// about an ulp, so a solve's few dozen steps leave it within 1e-14 of |R_V|, and the pass only
/// maps it through (E.1) and compares it with the computed H.
fn step_on_v(h: &Vector3<f64>, step: &Vector2<f64>) -> Vector3<f64> {
    let turned = rotate(h.xy(), step.x);
    Vector3::new(turned.x, turned.y, h.z + step.y)
}

impl Problem<'_> {
    /// The guess of H the solve starts from, with the swept angles its first pass carries on
    /// where they are known: the closed form where the axes are parallel, else the general start.
    fn start(&self, s_u: &Vector3<f64>, p_v: &Vector3<f64>) -> Option<(Vector3<f64>, Option<Carried>)> {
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
    fn pass(&self, guess: Vector3<f64>, near: Option<Carried>) -> Option<Pass> {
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
    fn jacobian(&self, pass: &Pass) -> Option<Matrix2<f64>> {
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
    fn solve(&self, (start, near): (Vector3<f64>, Option<Carried>), scale: f64) -> (Option<Pass>, Solve) {
        let across = |p: &Pass| ![p.u.swept, p.v.swept].iter().all(|a| (0.0..TAU).contains(a));
        let (mut pass, mut solve) = self.newton(start, near, scale, MAX_ITERATIONS);
        if let Some(end) = pass.as_ref().filter(|p| solve.converged && across(p)) {
            let first = solve.iterations;
            (pass, solve) = self.newton(end.guess, None, scale, MAX_ITERATIONS - first);
            solve.iterations += first;
        }
        if pass.as_ref().is_some_and(across) {
            solve.converged = false;
        }
        (pass, solve)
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

/// The shortest path from `p` to `s` over cylinders U then V (all in one common frame).
pub fn wrap_double_cylinder(u: &Cylinder, v: &Cylinder, p: &Vector3<f64>, s: &Vector3<f64>) -> WrapResult {
    let (fu, fv) = (u.frame(), v.frame());
    let (ru, rv) = (u.radius(), v.radius());
    let (p_u, s_u, p_v, s_v) = (fu.to_local(p), fu.to_local(s), fv.to_local(p), fv.to_local(s));
    let inside = |x: &Vector3<f64>, r: f64| is_inside(x.xy().norm(), r);
    let cuts = || segment_cuts_cylinder(ru, &p_u, &s_u) || segment_cuts_cylinder(rv, &p_v, &s_v);
    if inside(&p_u, ru) || inside(&s_u, ru) || inside(&p_v, rv) || inside(&s_v, rv) {
        let mut w = WrapResult::straight(*p, *s, Status::Inside, true);
        w.solve = Some(Solve { iterations: 0, converged: true });
        w.active = Some([false, false]);
        return w;
    }
    let coupling = Coupling::new(u, v);
    let scale = ru.abs() + rv.abs() + p_u.xy().norm() + s_v.xy().norm() + coupling.v_in_u.norm();
    // P and S are outside both cylinders (above), so the problem and its start exist.
    let problem = Problem::new(ru, rv, p_u, s_v, &coupling);
    let (pass, solve) = match problem.as_ref().and_then(|pr| Some((pr, pr.start(&s_u, &p_v)?))) {
        Some((problem, start)) => problem.solve(start, scale),
        None => (None, Solve { iterations: 0, converged: false }),
    };

    let single_v = || wrap_cylinder(rv, p_v, s_v).map_points(|x| fv.to_parent(x));
    let single_u = || wrap_cylinder(ru, p_u, s_u).map_points(|x| fu.to_parent(x));
    let mut result = match pass.filter(|_| solve.converged) {
        Some(pass) if pass.u.active() && pass.v.active() => {
            let pu = pass.u.path(&p_u, &coupling.h_in_u(&pass.v.q));
            let pv = pass.v.path(&coupling.g_in_v(&pass.u.t), &s_v);
            let mut r = WrapResult::wrapped(
                &[
                    *p,
                    fu.to_parent(&pass.u.q),
                    fu.to_parent(&pass.u.t),
                    fv.to_parent(&pass.v.q),
                    fv.to_parent(&pass.v.t),
                    *s,
                ],
                &[pu.segments()[0], pu.segments()[1], pu.segments()[2], pv.segments()[1], pv.segments()[2]],
            );
            r.active = Some([true, true]);
            r
        }
        // (E.3), (E.4): one pair inactive → the other cylinder alone; both inactive, or no
        // coupled solution → whichever single cylinder wraps (the shorter if both do).
        other => {
            let (try_u, try_v) = match &other {
                Some(pass) => (!pass.v.active(), !pass.u.active()),
                None => (true, true),
            };
            // Each single cylinder is solved only where it is tried.
            let candidates = [(try_v.then(single_v), [false, true]), (try_u.then(single_u), [true, false])];
            let best = candidates
                .into_iter()
                .filter_map(|(w, active)| w.filter(|w| w.status == Status::Wrapped).map(|w| (w, active)))
                .min_by(|a, b| a.0.length.total_cmp(&b.0.length));
            match best {
                Some((mut w, active)) => {
                    w.active = Some(active);
                    w
                }
                None => {
                    let mut w = WrapResult::straight(*p, *s, Status::Straight, cuts());
                    w.active = Some([false, false]);
                    w
                }
            }
        }
    };
    result.solve = Some(solve);
    result
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::Frame;
    use nalgebra::{Rotation3, Unit};

    /// Where no coupled path exists because a swept angle would have to pass its fold (0 ≡ 2π),
    /// the solve says so within a few steps: it used to creep along the fold until its
    /// iteration cap. Over random pairs of cylinders three radii apart, every solve that finds
    /// no coupled path ends within 20 steps, and such cases do occur.
    #[test]
    fn a_root_across_a_fold_ends_the_solve_quickly() {
        let mut rng = crate::numeric::SplitMix(0x9e37_79b9_7f4a_7c15);
        let mut next = || rng.uniform();
        let (mut across, mut slowest) = (0, 0);
        for _ in 0..8000 {
            let tilt =
                Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::new(next(), next(), 1.0)), next().abs());
            let fu = Frame { origin: Vector3::zeros(), axes: Matrix3::identity() };
            let fv = Frame { origin: Vector3::new(3.0, 0.0, 0.0), axes: tilt.into_inner() };
            let (u, v) = (Cylinder::new("u", 0.8, fu).unwrap(), Cylinder::new("v", 0.8, fv).unwrap());
            let p = Vector3::new(-2.75 + 1.25 * next(), 1.5 * next(), 2.0 * next());
            let s = Vector3::new(5.75 + 1.25 * next(), 1.5 * next(), 2.0 * next());
            let solve = wrap_double_cylinder(&u, &v, &p, &s).solve.unwrap();
            if !solve.converged {
                across += 1;
                slowest = slowest.max(solve.iterations);
            }
        }
        assert!(across >= 5, "only {across} cases without a coupled path");
        assert!(slowest <= 20, "a solve without a coupled path took {slowest} steps");
        eprintln!("{across} of 8000 cases without a coupled path, the slowest ended in {slowest} steps");
    }

    /// A root where the residual stops falling at about 1e-12 of the problem's size, above the
    /// 1e-13 tolerance (one of 100,000 random cases three radii apart): the solve counts that
    /// rounding floor as converged, where it used to take the fixed-point step far from the
    /// root and end unconverged after 50 steps, on the single cylinder V.
    #[test]
    fn a_root_at_its_rounding_floor_counts_as_converged() {
        let fu = Frame { origin: Vector3::zeros(), axes: Matrix3::identity() };
        let axes = Matrix3::from_column_slice(&[
            0.7073691426992476,
            0.6347735015629419,
            0.3109525649845223,
            -0.5411786493551831,
            0.7693521698242305,
            -0.3394450003591868,
            -0.4547027220492873,
            0.07183202976577016,
            0.8877418510246649,
        ]);
        let fv = Frame { origin: Vector3::new(2.5602250166960276, -0.6542804868484273, -0.8789513968969063), axes };
        let (u, v) =
            (Cylinder::new("u", 0.9374955639576343, fu).unwrap(), Cylinder::new("v", -0.8538432097092239, fv).unwrap());
        let p = Vector3::new(-2.320438170634079, -1.7492972230179298, -0.08155115807899094);
        let s = Vector3::new(4.090199266410155, -1.0476900665661484, 1.04290727544738);
        let w = wrap_double_cylinder(&u, &v, &p, &s);
        assert!(w.solve.unwrap().converged, "{:?}", w.solve);
        assert_eq!(w.active, Some([true, true]));
        // The length the solve found before the fold handling, 31 steps then.
        assert!((w.length - 7.588891531751159).abs() < 1e-9 * w.length, "{}", w.length);
    }

    /// The analytic Jacobian against central differences of the pass, at random guesses H over
    /// random pairs of cylinders (both signs of radius): within 1e-6 relative (the extrapolated
    /// differences are good to about 1e-9 here).
    #[test]
    fn analytic_jacobian_matches_central_differences() {
        let mut rng = crate::numeric::SplitMix(0x2545_f491_4f6c_dd1d);
        let mut next = || rng.uniform();
        let (mut checked, mut worst) = (0, 0.0f64);
        for _ in 0..400 {
            let tilt =
                Rotation3::from_axis_angle(&Unit::new_normalize(Vector3::new(next(), next(), 1.0)), 0.5 * next());
            let fu = Frame { origin: Vector3::zeros(), axes: Matrix3::identity() };
            let fv = Frame { origin: Vector3::new(3.0 + next(), next(), next()), axes: tilt.into_inner() };
            let (ru, rv) = ((1.0 + 0.5 * next()) * next().signum(), (1.0 + 0.5 * next()) * next().signum());
            let (u, v) = (Cylinder::new("u", ru, fu).unwrap(), Cylinder::new("v", rv, fv).unwrap());
            let coupling = Coupling::new(&u, &v);
            let p = Vector3::new(-3.0 + next(), 2.0 * next(), 2.0 * next());
            let s = fv.origin + Vector3::new(3.0 + next(), 2.0 * next(), 2.0 * next());
            let Some(problem) = Problem::new(ru, rv, fu.to_local(&p), fv.to_local(&s), &coupling) else { continue };
            let guess = Vector2::new(3.0 * next(), next());
            let on_v = |x: Vector2<f64>| Vector3::new(rv.abs() * x.x.cos(), rv.abs() * x.x.sin(), x.y);
            let Some(pass) = problem.pass(on_v(guess), None) else { continue };
            let Some(jac) = problem.jacobian(&pass) else { continue };
            // Beyond |Δ| = 168° 2|R| tan(Δ/2) is too steep for differences to check it.
            if pass.residual[0].abs() > 20.0 * rv.abs() {
                continue;
            }
            // Central differences at h and h/2, Richardson-extrapolated: O(h⁴).
            let mut fd = Matrix2::zeros();
            let mut ok = true;
            for k in 0..2 {
                let central = |h: f64| {
                    let (mut a, mut b) = (guess, guess);
                    a[k] += h;
                    b[k] -= h;
                    let (a, b) =
                        (problem.pass(on_v(a), Some(pass.carried()))?, problem.pass(on_v(b), Some(pass.carried()))?);
                    Some((a.residual - b.residual) / (2.0 * h))
                };
                match (central(1e-4), central(5e-5)) {
                    (Some(d1), Some(d2)) => fd.set_column(k, &((4.0 * d2 - d1) / 3.0)),
                    _ => ok = false,
                }
            }
            // Skip guesses next to a fold of a swept angle (0, 2π).
            if !ok || (fd - jac).norm() > 0.5 * fd.norm() {
                let near_fold =
                    [pass.u.swept, pass.v.swept].iter().any(|a| *a < 1e-3 || *a > std::f64::consts::TAU - 1e-3);
                assert!(near_fold || !ok, "Jacobian {jac} vs differences {fd} at {guess:?}");
                continue;
            }
            let err = (fd - jac).norm() / fd.norm().max(1e-12);
            assert!(err < 1e-6, "Jacobian {jac} vs differences {fd} at {guess:?}: {err:e}");
            worst = worst.max(err);
            checked += 1;
        }
        assert!(checked > 300, "checked {checked}");
        eprintln!("analytic Jacobian: {checked} guesses, worst relative difference {worst:.1e}");
    }
}
