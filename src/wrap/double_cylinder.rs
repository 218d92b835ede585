//! Double cylinder obstacle set (Appendix E): the path wraps cylinder U, crosses to cylinder V
//! and wraps it, with no bounding-fixed via point in between.
//!
//! Contract: `p` and `s` and both cylinders' frames in one common frame; signed radii. Points
//! come back in that frame, in the order P, Q, G, H, T, S.
//!
//! The solve. Appendix E guesses H, applies the single cylinder algorithm to U from P to h
//! (E.1) to get Q and G, then to V from g (E.2) to S to get H and T, and asks that the computed
//! H match the guess. H lies on V's surface, so we unknown it by its two surface coordinates
//! (θ_H, z_H) and solve the two matching equations (arc length |R_V|·Δθ_H and Δz_H) with
//! Newton's method, a forward-difference Jacobian and a backtracking line search; a step that
//! fails falls back to the paper's own fixed-point step (the computed H as the next guess). The
//! third matching equation of the paper, the radial one, holds identically because the
//! computed H is always on V's surface. Convergence: residual below
//! [`TOLERANCE`]·(scale of the problem), at most [`MAX_ITERATIONS`] steps.
//!
//! Then the wrapping conditions (E.3), (E.4): U inactive → the single cylinder V from P to S;
//! V inactive → the single cylinder U; that single cylinder inactive too → the straight line.
//! Where both pairs are inactive the paper's rule applies to each: whichever single cylinder
//! wraps is the path (the shorter if both do), else the straight line. If the coupled solve
//! does not converge, the same is done and the result says `converged: false`.
//!
//! P or S inside either cylinder gives `Inside` with the straight length.

use nalgebra::{Matrix2, Matrix3, Vector2, Vector3};

use super::cylinder::{cylinder_contacts, segment_cuts_cylinder, wrap_cylinder, CylinderContacts};
use super::tangency::is_inside;
use super::{Cylinder, Solve, Status, WrapResult};

/// Relative residual at which the coupled solve has converged.
pub const TOLERANCE: f64 = 1e-13;
/// Iteration cap of the coupled solve.
pub const MAX_ITERATIONS: u32 = 50;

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

/// One pass of steps 2-3 of Appendix E from a guess of H = (θ_H, z_H) on V.
struct Pass {
    u: CylinderContacts,
    v: CylinderContacts,
    residual: Vector2<f64>,
}

struct Problem<'a> {
    ru: f64,
    rv: f64,
    p_u: Vector3<f64>,
    s_v: Vector3<f64>,
    coupling: &'a Coupling,
}

impl Problem<'_> {
    fn point_on_v(&self, x: &Vector2<f64>) -> Vector3<f64> {
        let r = self.rv.abs();
        Vector3::new(r * x.x.cos(), r * x.x.sin(), x.y)
    }

    fn pass(&self, x: &Vector2<f64>) -> Option<Pass> {
        let h = self.coupling.h_in_u(&self.point_on_v(x));
        let u = cylinder_contacts(self.ru, &self.p_u, &h)?;
        let g = self.coupling.g_in_v(&u.t);
        let v = cylinder_contacts(self.rv, &g, &self.s_v)?;
        let dtheta = wrap_pi(v.q.y.atan2(v.q.x) - x.x);
        let residual = Vector2::new(self.rv.abs() * dtheta, v.q.z - x.y);
        Some(Pass { u, v, residual })
    }

    /// Newton on the two H-matching equations; returns the last pass and the solve record.
    fn solve(&self, start: Vector2<f64>, scale: f64) -> (Option<Pass>, Solve) {
        let tol = TOLERANCE * scale;
        let r = self.rv.abs();
        let mut x = start;
        let Some(mut pass) = self.pass(&x) else {
            return (None, Solve { iterations: 0, converged: false });
        };
        for it in 1..=MAX_ITERATIONS {
            if pass.residual.norm() <= tol {
                return (Some(pass), Solve { iterations: it - 1, converged: true });
            }
            let step = self.newton_step(&x, &pass, scale);
            let mut accepted = None;
            if let Some(dx) = step {
                let mut lambda = 1.0;
                for _ in 0..12 {
                    let xn = x + dx * lambda;
                    if let Some(pn) = self.pass(&xn) {
                        if pn.residual.norm() < pass.residual.norm() {
                            accepted = Some((xn, pn));
                            break;
                        }
                    }
                    lambda *= 0.5;
                }
            }
            // The paper's fixed-point step: the computed H becomes the next guess.
            let (xn, pn) = match accepted {
                Some(a) => a,
                None => {
                    let xn = Vector2::new(pass.v.q.y.atan2(pass.v.q.x), pass.v.q.z);
                    match self.pass(&xn) {
                        Some(pn) => (xn, pn),
                        None => return (Some(pass), Solve { iterations: it, converged: false }),
                    }
                }
            };
            let moved = ((xn.x - x.x) * r).hypot(xn.y - x.y);
            x = xn;
            pass = pn;
            // Stagnation at the rounding floor counts as converged when the residual is tiny.
            if moved <= 4.0 * f64::EPSILON * scale && pass.residual.norm() <= 1e3 * tol {
                return (Some(pass), Solve { iterations: it, converged: true });
            }
        }
        let converged = pass.residual.norm() <= tol;
        (Some(pass), Solve { iterations: MAX_ITERATIONS, converged })
    }

    fn newton_step(&self, x: &Vector2<f64>, pass: &Pass, scale: f64) -> Option<Vector2<f64>> {
        let steps = [1e-7, 1e-7 * scale];
        let mut jac = Matrix2::zeros();
        for k in 0..2 {
            let mut xp = *x;
            xp[k] += steps[k];
            let (col, h) = match self.pass(&xp) {
                Some(pp) => (pp.residual - pass.residual, steps[k]),
                None => {
                    xp[k] = x[k] - steps[k];
                    (pass.residual - self.pass(&xp)?.residual, steps[k])
                }
            };
            jac.set_column(k, &(col / h));
        }
        let dx = jac.lu().solve(&(-pass.residual))?;
        dx.iter().all(|c| c.is_finite()).then_some(dx)
    }
}

/// Angle folded into (−π, π].
fn wrap_pi(a: f64) -> f64 {
    let t = a.rem_euclid(std::f64::consts::TAU);
    if t > std::f64::consts::PI {
        t - std::f64::consts::TAU
    } else {
        t
    }
}

/// The shortest path from `p` to `s` over cylinders U then V (all in one common frame).
pub fn wrap_double_cylinder(u: &Cylinder, v: &Cylinder, p: &Vector3<f64>, s: &Vector3<f64>) -> WrapResult {
    let (fu, fv) = (u.frame(), v.frame());
    let (ru, rv) = (u.radius(), v.radius());
    let (p_u, s_u, p_v, s_v) = (fu.to_local(p), fu.to_local(s), fv.to_local(p), fv.to_local(s));
    let inside = |x: &Vector3<f64>, r: f64| is_inside(x.xy().norm(), r);
    let cuts = segment_cuts_cylinder(ru, &p_u, &s_u) || segment_cuts_cylinder(rv, &p_v, &s_v);
    if inside(&p_u, ru) || inside(&s_u, ru) || inside(&p_v, rv) || inside(&s_v, rv) {
        let mut w = WrapResult::straight(*p, *s, Status::Inside, true);
        w.solve = Some(Solve { iterations: 0, converged: true });
        w.active = Some([false, false]);
        return w;
    }
    let coupling = Coupling::new(u, v);
    let problem = Problem { ru, rv, p_u, s_v, coupling: &coupling };
    let scale = ru.abs() + rv.abs() + p_u.xy().norm() + s_v.xy().norm() + coupling.v_in_u.norm();
    // Initial guess: H where the single cylinder V, seen from P, would be met first.
    let start = match cylinder_contacts(rv, &p_v, &s_v) {
        Some(c) => Vector2::new(c.q.y.atan2(c.q.x), c.q.z),
        None => Vector2::new(0.0, 0.0),
    };
    let (pass, solve) = problem.solve(start, scale);

    let single_v = || wrap_cylinder(rv, p_v, s_v).map_points(|x| fv.to_parent(x));
    let single_u = || wrap_cylinder(ru, p_u, s_u).map_points(|x| fu.to_parent(x));
    let mut result = match pass.filter(|_| solve.converged) {
        Some(pass) if pass.u.active() && pass.v.active() => {
            let pu = pass.u.path(&p_u, &problem.coupling.h_in_u(&pass.v.q));
            let pv = pass.v.path(&problem.coupling.g_in_v(&pass.u.t), &s_v);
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
            let candidates = [(try_v, single_v(), [false, true]), (try_u, single_u(), [true, false])];
            let best = candidates
                .into_iter()
                .filter(|(tried, w, _)| *tried && w.status == Status::Wrapped)
                .min_by(|a, b| a.1.length.total_cmp(&b.1.length));
            match best {
                Some((_, mut w, active)) => {
                    w.active = Some(active);
                    w
                }
                None => {
                    let mut w = WrapResult::straight(*p, *s, Status::Straight, cuts);
                    w.active = Some([false, false]);
                    w
                }
            }
        }
    };
    result.solve = Some(solve);
    result
}
