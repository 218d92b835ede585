//! Ellipsoid obstacle (van der Helm et al. 1992: the thorax under the serratus anterior). No
//! closed form exists: the shortest path from P to S over the ellipsoid x²/a² + y²/b² + z²/c² = 1
//! is a straight segment P→T₁ tangent to the surface, a geodesic T₁→T₂ on it and a straight
//! segment T₂→S tangent again; it wraps when the segment PS cuts the solid.
//!
//! Contract: `p` and `s` in the ellipsoid frame (centre at the origin, semi-axes along x, y, z),
//! radii > 0 (validated by [`crate::wrap::Ellipsoid::new`]).
//!
//! # Method: geodesic shooting with a one-parameter root solve
//! Scaling by the radii maps the ellipsoid to the unit sphere and keeps straight lines straight,
//! so two things are exact: the wrapping test (the scaled segment against the unit ball) and the
//! tangent points from P, which form the *horizon* circle {t : |t| = 1, t·p' = 1} in scaled
//! coordinates. One angle φ on that circle fixes T₁ and, with it, the geodesic's start direction
//! (along P→T₁, tangent by construction). The geodesic is integrated from T₁ (RK4 on
//! x'' = −(v·Av / |Ax|²)·Ax, A = diag(1/a², 1/b², 1/c²), projected back onto the surface after
//! each step) until it first reaches S's horizon, where S's tangent plane contains S; there the
//! residual ψ(φ) is the angle, in the tangent plane, between the geodesic's direction and the
//! direction to S. ψ(φ) = 0 is a path of the form above; every root is found by a bracketed
//! secant solve (Illinois) on φ alone, the geodesic length ℓ coming out of the event location
//! (on the step's cubic Hermite curve, RK4's dense output; refined on true RK4 steps once the
//! step is refined), and followed from one step size to the next by secant steps.
//!
//! Why shooting and not a discretised path: the answer is exact up to the integrator, whose
//! error is measured (the step is halved until the length changes by less than [`TOLERANCE`]),
//! the cost is a few hundred RK4 steps, and the tests hold it to an independent discretised
//! minimiser (`tests/common/brute_ellipsoid.rs`).
//!
//! Which way round: the horizon is scanned where the planes through P and S at 24 angles about
//! the line PS meet it (both meeting points: every side a path can take, evenly, however long
//! the ellipsoid), and densely about its points nearest PS; every sign change of ψ is solved
//! and the shortest path is the answer. An angle whose T₁ already puts |PT₁| + |T₁S| past an
//! upper bound of the path is not shot (its shot would end where it starts).
//! A solve starts from nothing of another pose's: there is no warm start, so an answer never
//! depends on what was solved before it (a warm start could only shorten the refinement, a
//! third of the time; the scan, the global check that no other side is shorter, would stay). Lengths are continuous where the shortest side changes
//! (the two sides are equally long there).
//!
//! Cases: P or S inside the solid gives `Inside` with the straight length; P or S on the surface
//! is its own tangent point (for S the end condition becomes "the geodesic passes through S");
//! PS tangent to the surface or missing it is straight. [`crate::wrap::Solve`] carries the number
//! of geodesic integrations and whether the length met the tolerance ([`TOLERANCE`] by
//! default); the shortest path found is returned with its own flag, and when no path is found
//! at all, the straight line, flagged `pierces` and not converged.

mod geodesic;
mod scan;

use nalgebra::Vector3;

use super::tangency::{is_inside, segment_distance_to_origin, ON_SURFACE};
use super::{in_own_scale, Solve, Status, WrapResult};
use crate::error::{Error, Result};
use geodesic::{basis, brackets, End, Problem, Shape, Shot, Start, EXACT};
use scan::upper_bound;

/// How hard the solver works; [`Settings::default`] is what [`wrap_ellipsoid`] uses.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Settings {
    step: f64,
    tolerance: f64,
    max_refinements: usize,
}

impl Default for Settings {
    fn default() -> Settings {
        Settings { step: 0.05, tolerance: TOLERANCE, max_refinements: 6 }
    }
}

impl Settings {
    /// `step`: the first integration step, as a fraction of the local radius of curvature
    /// along the geodesic, in (0, 0.5] (the scan of the horizon takes 4 times it).
    /// `tolerance`: the length tolerance relative to the largest radius, > 0: the step is
    /// halved until the length's error, estimated as a fifteenth of its change from one step
    /// size to the next (RK4 is fourth order), is below it. `max_refinements`: the most
    /// halvings, at most 12; with 0 the first step's answer is returned, reported not
    /// converged.
    pub fn new(step: f64, tolerance: f64, max_refinements: usize) -> Result<Settings> {
        if !(step.is_finite() && step > 0.0 && step <= 0.5) {
            return Err(Error::invalid("settings.step", step, "must lie in (0, 0.5]"));
        }
        if !(tolerance.is_finite() && tolerance > 0.0) {
            return Err(Error::invalid("settings.tolerance", tolerance, "must be a positive number"));
        }
        if max_refinements > 12 {
            return Err(Error::invalid("settings.max_refinements", max_refinements, "must be at most 12"));
        }
        Ok(Settings { step, tolerance, max_refinements })
    }
}

/// The default length tolerance of [`Settings`], relative to the largest radius.
pub const TOLERANCE: f64 = 1e-10;

/// The largest residual accepted as a root where φ can no longer be refined (ψ is an angle, a
/// sine, or a distance over the largest radius).
const ROOT: f64 = 1e-6;

/// The most roots refined to the fine step, the shortest at the coarse one first.
const MAX_REFINED: usize = 4;

/// Planes through P and S in the scan of the horizon (over half a turn; each meets it twice).
const SCAN: usize = 24;

/// The shortest path from `p` to `s` over the ellipsoid with semi-axes `radii` centred at the
/// origin, with the default [`Settings`].
pub fn wrap_ellipsoid(radii: Vector3<f64>, p: Vector3<f64>, s: Vector3<f64>) -> WrapResult {
    wrap_ellipsoid_with(radii, p, s, &Settings::default())
}

/// [`wrap_ellipsoid`] with the given settings, solved in the ellipsoid's own scale (its
/// largest semi-axis 1) where its numbers would leave the f64 range.
pub fn wrap_ellipsoid_with(radii: Vector3<f64>, p: Vector3<f64>, s: Vector3<f64>, settings: &Settings) -> WrapResult {
    let k = radii.max();
    in_own_scale(k, &p, &s, |d, p, s| ellipsoid_path(radii / d, p, s, settings))
}

/// [`wrap_ellipsoid_with`] in whatever scale `radii` give.
fn ellipsoid_path(radii: Vector3<f64>, p: Vector3<f64>, s: Vector3<f64>, settings: &Settings) -> WrapResult {
    let (ps, ss) = (p.component_div(&radii), s.component_div(&radii));
    if is_inside(ps.norm(), 1.0) || is_inside(ss.norm(), 1.0) {
        return WrapResult::straight(p, s, Status::Inside, true);
    }
    // The wrapping test, exact in scaled coordinates: does the segment enter the unit ball?
    if !is_inside(segment_distance_to_origin::<3>(&ps, &ss), 1.0) {
        return WrapResult::straight(p, s, Status::Straight, false);
    }
    let on_surface = |x: &Vector3<f64>| x.norm_squared() - 1.0 <= 4.0 * ON_SURFACE;
    let (p_on, s_on) = (on_surface(&ps), on_surface(&ss));
    if s_on && !p_on {
        // Walk it from S: the end condition is simpler from a point off the surface.
        return ellipsoid_path(radii, s, p, settings).reversed();
    }
    let mut problem = Problem::new(radii, p, s, p_on, s_on);
    // Steps of `step` (a twentieth by default) of the local radius of curvature, then halved
    // until the length settles; the scan takes four times the first step.
    let roots = problem.coarse_roots(4.0 * settings.step);
    let roots = problem.near_shortest(roots);
    let best = problem.refine(roots, settings);
    let iterations = problem.shots;
    let Some((shot, mut converged)) = best else {
        let mut r = WrapResult::straight(p, s, Status::Straight, true);
        r.solve = Some(Solve { iterations, converged: false });
        return r;
    };
    let mut r = WrapResult::wrapped(&[p, shot.t1, shot.t2, s], &[(shot.t1 - p).norm(), shot.ell, (s - shot.t2).norm()]);
    // The path round the circumscribed ball passes the ellipsoid: a path longer than it is not
    // the shortest, whatever its refinement said (the scan missed a side).
    let ball = super::sphere::wrap_sphere(radii.max(), p, s);
    if ball.status != Status::Inside && r.length > ball.length * (1.0 + 1e-9) {
        converged = false;
    }
    r.solve = Some(Solve { iterations, converged });
    r
}

impl Problem {
    /// The problem of P and S off the surface (or on it, `p_on`, `s_on`), scaled by `radii`.
    fn new(radii: Vector3<f64>, p: Vector3<f64>, s: Vector3<f64>, p_on: bool, s_on: bool) -> Problem {
        let shape = Shape { r: radii, a: radii.map(|r| 1.0 / (r * r)) };
        let start = if p_on {
            let (u, w) = basis(&shape.grad(&p).normalize());
            Start::Surface { u, w }
        } else {
            let ps = p.component_div(&radii);
            let n = ps.norm_squared();
            let (u, w) = basis(&(ps / n.sqrt()));
            Start::Horizon { centre: ps / n, u, w, radius: (1.0 - 1.0 / n).max(0.0).sqrt() }
        };
        Problem {
            shape,
            p,
            s,
            start,
            s_on_surface: s_on,
            end: End::Passing,
            max_length: 4.0 * radii.max(),
            strict: false,
            bound: upper_bound(&radii, &p, &s),
            cap: f64::INFINITY,
            shots: 0,
        }
    }

    /// Every root at the `coarse` step, from sign changes of either end condition over the
    /// scan of the horizon: where the planes through P and S at even angles about PS meet it,
    /// and densely about the points nearest PS (exact for the sphere and at the onset of
    /// wrapping, where the band of φ that wraps at all is narrow). An even scan in φ as well
    /// found nothing more in the stress runs.
    fn coarse_roots(&mut self, coarse: f64) -> Vec<Root> {
        let (s, s_on, r_max) = (self.s, self.s_on_surface, self.shape.r.max());
        let mut phis: Vec<f64> = self.plane_angles(SCAN);
        for phi0 in self.seeds() {
            for d in [0.0, 1e-5, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.2] {
                phis.extend([phi0 + d, phi0 - d].map(|x| x.rem_euclid(std::f64::consts::TAU)));
            }
        }
        phis.sort_by(f64::total_cmp);
        phis.dedup();
        let n = phis.len();
        // Only the angles from which a path within the bound can start are shot.
        let keep = self.admissible(&phis, self.bound);
        let scan: Vec<(Option<Shot>, Option<Shot>)> = phis
            .iter()
            .zip(&keep)
            .map(|(&phi, &k)| if k { self.integrate(phi, coarse, false) } else { (None, None) })
            .collect();
        let mut roots: Vec<Root> = Vec::new();
        for (&phi, (passing, tangent)) in phis.iter().zip(&scan) {
            // Roots as they stand ([`EXACT`]): the end condition's own residual is zero there.
            let own = if s_on { passing } else { tangent };
            if let Some(shot) = own.filter(|shot| shot.psi.abs() <= EXACT) {
                roots.push(Root { phi, passing: s_on.then_some(phi), shot, slope: None });
            }
        }
        for k in 0..n {
            let (a, b) = (scan[k], scan[(k + 1) % n]);
            let hi_phi = if k + 1 == n { phis[0] + std::f64::consts::TAU } else { phis[k + 1] };
            // The tangent condition's own sign changes (S off the surface).
            if let (Some(ta), Some(tb)) = (a.1, b.1) {
                self.end = End::Tangent;
                if !s_on && brackets(&ta, &tb, End::Tangent) {
                    if let Some((phi, shot)) = self.solve((phis[k], ta), (hi_phi, tb), coarse) {
                        roots.push(Root { phi, passing: None, shot, slope: None });
                    }
                }
            }
            // The passing condition's: exact for S on the surface, else a start for the tangent
            // one near it (a point just off the surface is seen from a patch of geodesics too
            // small for the scan).
            let (Some(pa), Some(pb)) = (a.0, b.0) else { continue };
            if !brackets(&pa, &pb, End::Passing) {
                continue;
            }
            self.end = End::Passing;
            let Some((phi_p, shot)) = self.solve((phis[k], pa), (hi_phi, pb), coarse) else { continue };
            if s_on {
                if (shot.t2 - s).norm() <= 1e-3 * r_max {
                    roots.push(Root { phi: phi_p, passing: Some(phi_p), shot, slope: None });
                } // else: passed S far from it, round the other side
                continue;
            }
            self.end = End::Tangent;
            if let Some((phi, shot)) = self.resolve(phi_p, coarse) {
                roots.push(Root { phi, passing: Some(phi_p), shot, slope: None });
            }
        }
        roots
    }

    /// For each angle of `phis`, whether a path no longer than `bound` can leave the horizon
    /// there: a path through T₁ is at least |PT₁| + |T₁S| long (a shot from an angle past the
    /// bound ends where it starts, [`Problem::integrate`], so leaving it out changes nothing).
    fn admissible(&self, phis: &[f64], bound: f64) -> Vec<bool> {
        phis.iter()
            .map(|&phi| {
                let t1 = self.begin(phi).0;
                (t1 - self.p).norm() + (self.s - t1).norm() <= bound
            })
            .collect()
    }

    /// The roots worth refining. The same path is often found twice (from both end conditions,
    /// or neighbouring brackets): one copy each, the shortest first, and only those within 3 %
    /// of the shortest (the coarse step's error on a long geodesic), at most [`MAX_REFINED`].
    fn near_shortest(&self, mut roots: Vec<Root>) -> Vec<Root> {
        let r_max = self.shape.r.max();
        roots.sort_by(|a, b| self.length(&a.shot).total_cmp(&self.length(&b.shot)));
        let mut distinct: Vec<Root> = Vec::new();
        for r in roots {
            let same = |d: &Root| {
                (d.shot.t1 - r.shot.t1).norm() < 1e-6 * r_max && (d.shot.t2 - r.shot.t2).norm() < 1e-6 * r_max
            };
            if !distinct.iter().any(same) {
                distinct.push(r);
            }
        }
        let shortest = distinct.first().map_or(f64::INFINITY, |r| self.length(&r.shot));
        distinct.retain(|r| self.length(&r.shot) <= shortest * (1.0 + 0.03));
        // Ties with the shortest (to rounding) in the order of the tie-breaking rule, so that
        // the one it prefers is among those refined.
        let tied = distinct.iter().take_while(|r| self.length(&r.shot) <= shortest * (1.0 + 1e-9)).count();
        distinct[..tied].sort_by(|a, b| self.off_rule_plane(&a.shot).total_cmp(&self.off_rule_plane(&b.shot)));
        distinct.truncate(MAX_REFINED);
        distinct
    }

    /// How far a shot's contact points lie off the plane through P, S and the frame's z axis
    /// (its x axis where z lies along PS), over the largest radius.
    fn off_rule_plane(&self, shot: &Shot) -> f64 {
        let n = self.rule_normal();
        ((shot.t1 - self.p).dot(&n).abs() + (shot.t2 - self.p).dot(&n).abs()) / self.shape.r.max()
    }

    /// Each root refined, the step halved until its length settles, with at least
    /// 1/(2·step) steps along the geodesic; the shortest path that comes of them, and whether
    /// it converged.
    fn refine(&mut self, roots: Vec<Root>, settings: &Settings) -> Option<(Shot, bool)> {
        let (s, s_on, r_max) = (self.s, self.s_on_surface, self.shape.r.max());
        let mut best: Option<(Shot, bool)> = None;
        self.strict = true;
        for mut root in roots {
            // (A geodesic under a thousandth of the largest radius is exact to rounding in one
            // RK4 step.) Shots near the root are no longer than it by much.
            self.cap = (2.0 * root.shot.ell).max(1e-3 * r_max);
            self.max_length = 2.0 * root.shot.ell + 0.1 * r_max;
            let mut factor = settings.step;
            if !self.follow(&mut root, factor) {
                continue;
            }
            let mut converged = false;
            for _ in 0..settings.max_refinements {
                let length = self.length(&root.shot);
                factor /= 2.0;
                if !self.follow(&mut root, factor) {
                    break;
                }
                // RK4: the error of the finer length is about a fifteenth of the change.
                if (self.length(&root.shot) - length).abs() <= 15.0 * settings.tolerance * r_max {
                    converged = true;
                    break;
                }
            }
            if s_on && (root.shot.t2 - s).norm() > 1e-6 * r_max {
                continue; // passed S on a far side: not a path through it
            }
            let length = self.length(&root.shot);
            // The shortest wins, with its own flag. Where two tie (P, the centre and S
            // collinear put a candidate in every plane through them, alike by symmetry), the
            // one nearer the plane through PS and the frame's z axis (its x axis when z lies
            // along PS), as the sphere's collinear rule has it: the same answer whatever the
            // order the roots came in.
            let better = match &best {
                None => true,
                Some((b, _)) => {
                    let (lb, tie) = (self.length(b), 1e-9 * self.length(b));
                    length < lb - tie
                        || (length <= lb + tie && self.off_rule_plane(&root.shot) < self.off_rule_plane(b))
                }
            };
            if better {
                best = Some((root.shot, converged));
            }
        }
        best
    }

    /// Moves `root` to the root at step `factor`: from its own angle, or, for a tangent root
    /// that came from the passing condition (S just off the surface, whose patch of geodesics
    /// is too narrow to find from afar), by following the passing root first. False when it
    /// is lost.
    fn follow(&mut self, root: &mut Root, factor: f64) -> bool {
        self.end = if self.s_on_surface { End::Passing } else { End::Tangent };
        if let Some((phi, shot, slope)) = self.track(root.phi, root.slope, factor, &root.shot) {
            (root.phi, root.shot, root.slope) = (phi, shot, slope);
            return true;
        }
        if let Some((phi, shot)) = self.resolve(root.phi, factor) {
            (root.phi, root.shot, root.slope) = (phi, shot, None);
            return true;
        }
        let Some(phi_p) = root.passing.filter(|_| !self.s_on_surface) else { return false };
        self.end = End::Passing;
        let Some((phi_p, _)) = self.resolve(phi_p, factor) else { return false };
        self.end = End::Tangent;
        let Some((phi, shot)) = self.resolve(phi_p, factor) else { return false };
        *root = Root { phi, passing: Some(phi_p), shot, slope: None };
        true
    }
}

/// A root of the end condition being refined: its angle, the angle of the passing condition's
/// root it came from (for S off the surface, found from that one), and its shot.
#[derive(Clone, Copy, Debug)]
struct Root {
    phi: f64,
    passing: Option<f64>,
    shot: Shot,
    /// dψ/dφ at the root, once a refinement has measured it.
    slope: Option<f64>,
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wrap::sphere::wrap_sphere;

    #[test]
    fn a_sphere_shaped_ellipsoid_gives_the_sphere() {
        let r = 1.3;
        for (p, s) in [
            (Vector3::new(-3.0, 0.4, 0.2), Vector3::new(2.5, -0.3, 0.6)),
            (Vector3::new(0.1, 2.0, -0.2), Vector3::new(0.2, -2.2, 0.3)),
            (Vector3::new(-1.5, 1.0, 0.1), Vector3::new(1.6, 0.9, -0.1)),
        ] {
            let e = wrap_ellipsoid(Vector3::repeat(r), p, s);
            let w = wrap_sphere(r, p, s);
            assert_eq!(e.status, w.status);
            assert!(e.solve.unwrap().converged);
            assert!((e.length - w.length).abs() < 1e-9, "{} vs {}", e.length, w.length);
        }
    }
}
