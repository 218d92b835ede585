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
//! wraps is the path (the shorter if both do), else the straight line; and wherever both single
//! paths are valid (each wraps and clears the other cylinder) the shorter of them is taken,
//! whatever the rule picked (DESIGN.md). Where the cylinders' solids meet (axes nearer than the
//! sum of the radii, outside the paper's method) a coupled path stands only if no valid single
//! path is shorter. If the coupled solve does not converge, the single cylinders are tried the
//! same way and the result says `converged: false`; a solve that proves no coupled path exists
//! (a root across a fold, found again from a fresh start; parallel axes with one cross-section
//! inside the other) is a determinate answer, `converged: true`. P = S is straight with length
//! 0.
//!
//! P or S inside either cylinder gives `Inside` with the straight length.

mod solve;

use nalgebra::{Matrix3, Vector2, Vector3};

use super::cylinder::{segment_cuts_cylinder, wrap_cylinder, CylinderContacts};
use super::tangency::is_inside;
use super::{needs_own_scale, Cylinder, Solve, Status, WrapResult, SCALE_FREE};
use crate::frame::Frame;
use solve::Problem;

/// Relative residual at which the coupled solve has converged.
pub const TOLERANCE: f64 = 1e-13;
/// Iteration cap of the coupled solve.
pub const MAX_ITERATIONS: u32 = 50;
/// |cos| of the angle between the axes at or above which they count as parallel, for the solve
/// to start from the parallel case's closed form ([`Problem::common_tangent_start`]): within
/// 1.4e-6 rad, thousands of times the rounding of a chain of body and obstacle frames, and
/// little enough that its guess needs a Newton step at most.
pub(super) const PARALLEL_COS: f64 = 1.0 - 1e-12;

/// The rigid map between the two cylinder frames: (E.1) h = V + Mᵀ H and (E.2) g = U + M G.
pub(super) struct Coupling {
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
pub(super) struct Pass {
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
pub(super) struct Carried {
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

/// Whether the two infinite cylinders' solids meet: their axes nearer than the sum of the radii.
fn interfere(c: &Coupling, ru: f64, rv: f64) -> bool {
    // V's axis in U's frame: through `v_in_u` along the third column of Mᵀ.
    let dir = c.m.row(2).transpose();
    let across = Vector3::z().cross(&dir);
    let distance = match across.norm() {
        n if n > 1e-12 => (c.v_in_u.dot(&across) / n).abs(),
        _ => c.v_in_u.xy().norm(), // parallel axes: in the cross-section
    };
    distance < ru.abs() + rv.abs()
}

/// The shortest path from `p` to `s` over cylinders U then V (all in one common frame).
pub fn wrap_double_cylinder(u: &Cylinder, v: &Cylinder, p: &Vector3<f64>, s: &Vector3<f64>) -> WrapResult {
    // In the cylinders' own scale (the larger radius 1, the frames' origins with the points)
    // where the problem leaves the range the sets compute in as they are.
    let k = u.radius().abs().max(v.radius().abs());
    let origins = u.frame().origin.amax().max(v.frame().origin.amax());
    if !needs_own_scale(k, p, s) && origins <= SCALE_FREE {
        return double_cylinder_path(u, v, p, s);
    }
    let own = |c: &Cylinder| Cylinder {
        radius: c.radius() / k,
        frame: Frame { origin: c.frame().origin / k, axes: c.frame().axes },
    };
    double_cylinder_path(&own(u), &own(v), &(p / k), &(s / k)).scaled_back(k, p, s)
}

/// [`wrap_double_cylinder`] in whatever scale the cylinders give.
fn double_cylinder_path(u: &Cylinder, v: &Cylinder, p: &Vector3<f64>, s: &Vector3<f64>) -> WrapResult {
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
    if p == s {
        let mut w = WrapResult::straight(*p, *s, Status::Straight, false);
        w.solve = Some(Solve { iterations: 0, converged: true });
        w.active = Some([false, false]);
        return w;
    }
    let coupling = Coupling::new(u, v);
    let scale = ru.abs() + rv.abs() + p_u.xy().norm() + s_v.xy().norm() + coupling.v_in_u.norm();
    // Parallel axes with one cross-section inside the other (coaxial cylinders among them): no
    // path leaves U and meets V outside U, or the other way round, so none wraps both.
    let nested = coupling.m[(2, 2)].abs() >= PARALLEL_COS
        && coupling.v_in_u.xy().norm() + ru.abs().min(rv.abs()) <= ru.abs().max(rv.abs()) * (1.0 + 1e-12);
    // P and S are outside both cylinders (above), so the problem and its start exist.
    let problem = Problem::new(ru, rv, p_u, s_v, &coupling).filter(|_| !nested);
    let (pass, solve) = match problem.as_ref().and_then(|pr| Some((pr, pr.start(&s_u, &p_v)?))) {
        Some((problem, start)) => problem.solve(start, scale),
        None => (None, Solve { iterations: 0, converged: nested }),
    };

    let single_v = || wrap_cylinder(rv, p_v, s_v).map_points(|x| fv.to_parent(x));
    let single_u = || wrap_cylinder(ru, p_u, s_u).map_points(|x| fu.to_parent(x));
    let pass = pass.filter(|_| solve.converged);
    let coupled = pass.as_ref().filter(|pass| pass.u.active() && pass.v.active()).map(|pass| {
        let pu = pass.u.path(&p_u, &coupling.h_in_u(&pass.v.q));
        let pv = pass.v.path(&coupling.g_in_v(&pass.u.t), &s_v);
        let points = [
            *p,
            fu.to_parent(&pass.u.q),
            fu.to_parent(&pass.u.t),
            fv.to_parent(&pass.v.q),
            fv.to_parent(&pass.v.t),
            *s,
        ];
        let segments = [pu.segments()[0], pu.segments()[1], pu.segments()[2], pv.segments()[1], pv.segments()[2]];
        let mut r = WrapResult::wrapped(&points, &segments);
        r.active = Some([true, true]);
        r
    });
    // Cylinders whose solids meet (axes nearer than the radii's sum) are outside the paper's
    // method: there a coupled root may wind round both although a single cylinder's path is
    // valid and shorter, and the shortest valid path is taken.
    let mut result = match coupled {
        Some(c) if !interfere(&coupling, ru, rv) => c,
        coupled => {
            // (E.3), (E.4): one pair inactive → the other cylinder alone; both inactive, or no
            // coupled solution → whichever single cylinder wraps (the shorter if both do).
            let (rule_u, rule_v) = match (&coupled, &pass) {
                (Some(_), _) => (false, false),
                (None, Some(pass)) => (!pass.v.active(), !pass.u.active()),
                (None, None) => (true, true),
            };
            let (w_u, w_v) = (single_u(), single_v());
            let clears = |w: &WrapResult, c: &Cylinder| {
                let f = c.frame();
                let x = w.points();
                !segment_cuts_cylinder(c.radius(), &f.to_local(&x[0]), &f.to_local(&x[1]))
                    && !segment_cuts_cylinder(c.radius(), &f.to_local(&x[2]), &f.to_local(&x[3]))
            };
            let wraps = |w: &WrapResult| w.status == Status::Wrapped;
            let valid_u = wraps(&w_u) && clears(&w_u, v);
            let valid_v = wraps(&w_v) && clears(&w_v, u);
            // Where both single paths are valid (each wraps and clears the other cylinder), the
            // shorter of them whatever the rule picked (DESIGN.md); beside a coupled path of
            // meeting cylinders, any valid one.
            let (try_u, try_v) = match coupled {
                Some(_) => (valid_u, valid_v),
                None if valid_u && valid_v => (true, true),
                None => (rule_u, rule_v),
            };
            let candidates = [(try_v, w_v, [false, true]), (try_u, w_u, [true, false])];
            let single = candidates
                .into_iter()
                .filter(|(tried, w, _)| *tried && wraps(w))
                .min_by(|a, b| a.1.length.total_cmp(&b.1.length))
                .map(|(_, mut w, active)| {
                    w.active = Some(active);
                    w
                });
            match (single, coupled) {
                (Some(w), Some(c)) => {
                    if w.length < c.length {
                        w
                    } else {
                        c
                    }
                }
                (Some(w), None) => w,
                (None, Some(c)) => c,
                (None, None) => {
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
    use nalgebra::Matrix2;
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
            let w = wrap_double_cylinder(&u, &v, &p, &s);
            let solve = w.solve.unwrap();
            // No coupled path, found by a solve: a determinate answer.
            if w.active != Some([true, true]) && solve.iterations > 0 && w.status != Status::Inside {
                assert!(solve.converged, "{p:?} {s:?}: {w:?}");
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
