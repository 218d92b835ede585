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
//! direction to S. ψ(φ) = 0 is a path of the form above; every root is refined by a bracketed
//! secant solve (Illinois) on φ alone, the geodesic length ℓ coming out of the event location.
//!
//! Why shooting and not a discretised path: the answer is exact up to the integrator, whose
//! error is measured (the step is halved until the length changes by less than [`TOLERANCE`]),
//! the cost is a few hundred RK4 steps, and the tests hold it to an independent discretised
//! minimiser (`tests/common/brute_ellipsoid.rs`).
//!
//! Which way round: the horizon is scanned where the planes through P and S at 24 angles about
//! the line PS meet it (both meeting points: every side a path can take, evenly, however long
//! the ellipsoid), and densely about its points nearest PS; every sign change of ψ is solved
//! and the shortest path is the answer. Lengths are continuous where the shortest side changes
//! (the two sides are equally long there).
//!
//! Cases: P or S inside the solid gives `Inside` with the straight length; P or S on the surface
//! is its own tangent point (for S the end condition becomes "the geodesic passes through S");
//! PS tangent to the surface or missing it is straight. [`crate::wrap::Solve`] carries the number
//! of geodesic integrations and whether the length met the tolerance ([`TOLERANCE`] by
//! default); the shortest path found is returned with its own flag, and when no path is found
//! at all, the straight line, flagged `pierces` and not converged.

use nalgebra::Vector3;

use super::tangency::{is_inside, segment_distance_to_origin, ON_SURFACE};
use super::{Solve, Status, WrapResult};
use crate::error::{Error, Result};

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

/// The ellipsoid's shape in its own frame.
struct Shape {
    r: Vector3<f64>,
    /// (1/a², 1/b², 1/c²).
    a: Vector3<f64>,
}

impl Shape {
    /// Outward normal direction A x (not normalised).
    fn grad(&self, x: &Vector3<f64>) -> Vector3<f64> {
        self.a.component_mul(x)
    }

    /// The geodesic's acceleration at x with unit tangent velocity v: along −A x, of the size
    /// that keeps xᵀAx = 1.
    fn accel(&self, x: &Vector3<f64>, v: &Vector3<f64>) -> Vector3<f64> {
        let g = self.grad(x);
        -g * (v.dot(&self.a.component_mul(v)) / g.norm_squared())
    }

    /// x back onto the surface (radially in scaled coordinates), v back into the tangent plane
    /// with unit length.
    fn project(&self, x: &mut Vector3<f64>, v: &mut Vector3<f64>) {
        *x /= x.dot(&self.a.component_mul(x)).sqrt();
        let n = self.grad(x).normalize();
        *v = (*v - n * v.dot(&n)).normalize();
    }

    /// The step at x along v: `factor` times the radius of curvature of the normal section
    /// there, |Ax| / vᵀAv.
    fn step_length(&self, x: &Vector3<f64>, v: &Vector3<f64>, factor: f64) -> f64 {
        factor * self.grad(x).norm() / v.dot(&self.a.component_mul(v))
    }

    /// One RK4 step of length h.
    fn step(&self, x: &Vector3<f64>, v: &Vector3<f64>, h: f64) -> (Vector3<f64>, Vector3<f64>) {
        let k1v = self.accel(x, v);
        let (x2, v2) = (x + v * (h / 2.0), v + k1v * (h / 2.0));
        let k2v = self.accel(&x2, &v2);
        let (x3, v3) = (x + v2 * (h / 2.0), v + k2v * (h / 2.0));
        let k3v = self.accel(&x3, &v3);
        let (x4, v4) = (x + v3 * h, v + k3v * h);
        let k4v = self.accel(&x4, &v4);
        let mut xn = x + (v + v2 * 2.0 + v3 * 2.0 + v4) * (h / 6.0);
        let mut vn = v + (k1v + k2v * 2.0 + k3v * 2.0 + k4v) * (h / 6.0);
        self.project(&mut xn, &mut vn);
        (xn, vn)
    }
}

/// Where a path leaves P: T₁ on P's horizon and the direction along P→T₁ (or, for P on the
/// surface, T₁ = P and a direction in its tangent plane), both by one angle φ.
enum Start {
    Horizon { centre: Vector3<f64>, u: Vector3<f64>, w: Vector3<f64>, radius: f64 },
    Surface { u: Vector3<f64>, w: Vector3<f64> },
}

/// Two unit vectors completing `n` (unit) to an orthonormal basis.
fn basis(n: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let pick = if n.x.abs() < 0.6 { Vector3::x() } else { Vector3::y() };
    let u = (pick - n * pick.dot(n)).normalize();
    (u, n.cross(&u))
}

/// The end condition a shot is measured against.
#[derive(Clone, Copy, Debug, PartialEq)]
enum End {
    /// At the geodesic's closest approach to S, which side S lies on: defined for every φ, so
    /// it is what the horizon is scanned with; exact when S is on the surface.
    Passing,
    /// Where the geodesic reaches S's tangent plane, the angle to S: the exact condition for S
    /// off the surface, defined only for φ whose geodesic reaches that plane.
    Tangent,
}

/// One shot of the geodesic from angle φ.
#[derive(Clone, Copy, Debug)]
struct Shot {
    /// The end condition's residual ([`Problem::residual`]): an angle, a sine or a distance over
    /// the largest radius.
    psi: f64,
    t1: Vector3<f64>,
    t2: Vector3<f64>,
    ell: f64,
}

struct Problem {
    shape: Shape,
    p: Vector3<f64>,
    s: Vector3<f64>,
    start: Start,
    s_on_surface: bool,
    end: End,
    /// Longest geodesic tried.
    max_length: f64,
    /// Whether roots must meet [`ROOT`] (the refinement) or may be approximate (the scan).
    strict: bool,
    /// An upper bound of the shortest path's length ([`upper_bound`]).
    bound: f64,
    /// A length scale that bounds the step (over `factor`): the geodesic's length, once a
    /// coarse solve has given it, so that halving the step refines even a geodesic shorter
    /// than one radius-of-curvature step.
    cap: f64,
    shots: u32,
}

impl Problem {
    fn begin(&self, phi: f64) -> (Vector3<f64>, Vector3<f64>) {
        let (c, sn) = (phi.cos(), phi.sin());
        match &self.start {
            Start::Horizon { centre, u, w, radius } => {
                let t1 = self.shape.r.component_mul(&(centre + (u * c + w * sn) * *radius));
                (t1, (t1 - self.p).normalize())
            }
            Start::Surface { u, w } => (self.p, u * c + w * sn),
        }
    }

    /// Negative before the geodesic's closest approach to S, ≥ 0 from it on.
    fn passing(&self, x: &Vector3<f64>, v: &Vector3<f64>) -> f64 {
        -(self.s - x).dot(v)
    }

    /// Negative while S is behind the tangent plane at x, ≥ 0 once it is in front of it.
    fn seen(&self, x: &Vector3<f64>) -> f64 {
        (self.s - x).dot(&self.shape.grad(x))
    }

    /// The step length τ ∈ (0, hi] from (x, v) at which `f` reaches 0, given f < 0 at τ = 0
    /// and f ≥ 0 at hi: Illinois regula falsi, each trial one RK4 step from (x, v).
    fn locate(
        &self,
        x: &Vector3<f64>,
        v: &Vector3<f64>,
        hi: f64,
        f: impl Fn(&Vector3<f64>, &Vector3<f64>) -> f64,
    ) -> (f64, Vector3<f64>, Vector3<f64>) {
        let (mut lo, mut hi) = (0.0, hi);
        let end = self.shape.step(x, v, hi);
        let (mut flo, mut fhi) = (f(x, v), f(&end.0, &end.1));
        let mut best = (hi, end);
        let mut side = 0;
        for _ in 0..60 {
            let tau = (lo - flo * (hi - lo) / (fhi - flo)).clamp(lo, hi);
            let (xt, vt) = self.shape.step(x, v, tau);
            let ft = f(&xt, &vt);
            best = (tau, (xt, vt));
            if ft == 0.0 || hi - lo <= 1e-15 * hi {
                break;
            }
            if ft < 0.0 {
                (lo, flo) = (tau, ft);
                if side == -1 {
                    fhi /= 2.0;
                }
                side = -1;
            } else {
                (hi, fhi) = (tau, ft);
                if side == 1 {
                    flo /= 2.0;
                }
                side = 1;
            }
        }
        (best.0, best.1 .0, best.1 .1)
    }

    /// Integrates from angle φ, each step `factor` times the local radius of curvature (at most
    /// `factor` times [`Problem::cap`]), to the closest approach to S, noting on the way where
    /// S's tangent plane is reached, if it is: the shot for each [`End`] (`None` for the
    /// tangent one when the geodesic passes S without reaching that plane, or starts in front
    /// of it). Checking the closest approach in every step keeps a step from jumping over the
    /// small patch from which a point just off the surface is seen.
    fn integrate(&mut self, phi: f64, factor: f64, stop_at_tangent: bool) -> (Option<Shot>, Option<Shot>) {
        self.shots += 1;
        let (t1, mut v) = self.begin(phi);
        let mut x = t1;
        let started_in_front = self.seen(&x) >= 0.0;
        let shot = |p: &Problem, x: &Vector3<f64>, v: &Vector3<f64>, ell: f64, end: End| Shot {
            psi: p.residual(x, v, end),
            t1,
            t2: *x,
            ell,
        };
        // Whether the geodesic is heading towards S: a closest approach is where it stops; a
        // geodesic that starts away from S (round the rim of a flat one) may turn towards it.
        let mut approaching = self.passing(&x, &v) < 0.0;
        let mut tangent = None;
        let mut s = 0.0;
        // A path through x is at least |Px| + |xS| long: past the bound it can only be longer
        // than the one already known to exist.
        while s < self.max_length && (x - self.p).norm() + (self.s - x).norm() <= self.bound {
            let h = self.shape.step_length(&x, &v, factor).min(factor * self.cap);
            let (xn, vn) = self.shape.step(&x, &v, h);
            let receding = self.passing(&xn, &vn) >= 0.0;
            let passed = approaching && receding;
            let (reach, xr, vr) = if passed { self.locate(&x, &v, h, |x, v| self.passing(x, v)) } else { (h, xn, vn) };
            if tangent.is_none() && !started_in_front && self.seen(&xr) >= 0.0 {
                let (tau, xe, ve) = self.locate(&x, &v, reach, |x, _| self.seen(x));
                tangent = Some(shot(self, &xe, &ve, s + tau, End::Tangent));
                if stop_at_tangent {
                    return (None, tangent);
                }
            }
            if passed {
                return (Some(shot(self, &xr, &vr, s + reach, End::Passing)), tangent);
            }
            approaching = !receding;
            (x, v) = (xn, vn);
            s += h;
        }
        (None, tangent)
    }

    /// [`Problem::integrate`] for the end condition in use.
    fn shoot(&mut self, phi: f64, factor: f64) -> Option<Shot> {
        match self.end {
            End::Passing => self.integrate(phi, factor, false).0,
            End::Tangent => self.integrate(phi, factor, true).1,
        }
    }

    fn residual(&self, x: &Vector3<f64>, v: &Vector3<f64>, end: End) -> f64 {
        let n = self.shape.grad(x).normalize();
        let b = n.cross(v);
        let d = self.s - x;
        match end {
            // S on the surface: its signed distance from the geodesic; off it: the sine of the
            // angle at which it is seen across the geodesic.
            End::Passing if self.s_on_surface => d.dot(&b) / self.shape.r.max(),
            End::Passing => d.dot(&b) / d.norm(),
            End::Tangent => d.dot(&b).atan2(d.dot(v)),
        }
    }

    fn length(&self, shot: &Shot) -> f64 {
        (shot.t1 - self.p).norm() + shot.ell + (self.s - shot.t2).norm()
    }

    /// A root of ψ in [lo, hi] (ψ of opposite signs at the ends), Illinois regula falsi: |ψ|
    /// below 1e-14, or where the bracket has closed to rounding. While [`Problem::strict`], the
    /// answer must then have |ψ| below [`ROOT`], so that a bracket closing on a jump of ψ gives
    /// `None`; the coarse scan keeps such answers as starts, which its refinement settles.
    fn solve(&mut self, lo: (f64, Shot), hi: (f64, Shot), factor: f64) -> Option<(f64, Shot)> {
        // (φ, shot, the secant's weight: ψ, halved by the Illinois rule while the end is kept).
        let (mut lo, mut hi) = ((lo.0, lo.1, lo.1.psi), (hi.0, hi.1, hi.1.psi));
        let mut side = 0;
        for _ in 0..80 {
            let phi = (lo.0 * hi.2 - hi.0 * lo.2) / (hi.2 - lo.2);
            let phi =
                if phi.is_finite() && phi > lo.0.min(hi.0) && phi < lo.0.max(hi.0) { phi } else { 0.5 * (lo.0 + hi.0) };
            let shot = self.shoot(phi, factor)?;
            if shot.psi.abs() < 1e-14 {
                return Some((phi, shot));
            }
            if (hi.0 - lo.0).abs() < 1e-15 * (1.0 + phi.abs()) {
                return (!self.strict || shot.psi.abs() < ROOT).then_some((phi, shot));
            }
            if (shot.psi < 0.0) == (lo.1.psi < 0.0) {
                lo = (phi, shot, shot.psi);
                if side == -1 {
                    hi.2 /= 2.0;
                }
                side = -1;
            } else {
                hi = (phi, shot, shot.psi);
                if side == 1 {
                    lo.2 /= 2.0;
                }
                side = 1;
            }
        }
        let best = if lo.1.psi.abs() < hi.1.psi.abs() { lo } else { hi };
        (!self.strict || best.1.psi.abs() < ROOT).then_some((best.0, best.1))
    }

    /// Re-solves a root found near φ with another step factor, from a small bracket about it.
    fn resolve(&mut self, phi: f64, factor: f64) -> Option<(f64, Shot)> {
        let mut samples: Vec<(f64, Shot)> = Vec::new();
        if let Some(centre) = self.shoot(phi, factor) {
            if centre.psi == 0.0 {
                return Some((phi, centre));
            }
            samples.push((phi, centre));
        }
        let mut d = 1e-7;
        while d < 0.2 {
            for x in [phi - d, phi + d] {
                if let Some(shot) = self.shoot(x, factor) {
                    samples.push((x, shot));
                }
            }
            samples.sort_by(|a, b| a.0.total_cmp(&b.0));
            let nearest = samples
                .windows(2)
                .filter(|w| brackets(&w[0].1, &w[1].1, self.end))
                .min_by(|a, b| (a[0].0 + a[1].0 - 2.0 * phi).abs().total_cmp(&(b[0].0 + b[1].0 - 2.0 * phi).abs()))
                .map(|w| (w[0], w[1]));
            if let Some((lo, hi)) = nearest {
                return self.solve(lo, hi, factor);
            }
            d *= 4.0;
        }
        None
    }
}

impl Problem {
    /// Angles of the horizon where it meets the planes through P and S, at `planes` angles
    /// about the line PS, both meeting points of each: the taut string in every such plane
    /// starts there, so this samples every side the path can take evenly however long the
    /// ellipsoid is. For P on the surface, 2 × `planes` directions evenly.
    fn plane_angles(&self, planes: usize) -> Vec<f64> {
        let Start::Horizon { centre, u, w, radius } = &self.start else {
            // P on the surface: its directions, evenly.
            return (0..2 * planes).map(|k| std::f64::consts::PI * k as f64 / planes as f64).collect();
        };
        let axis = (self.s - self.p).normalize();
        let (e1, e2) = basis(&axis);
        let ps = self.p.component_div(&self.shape.r);
        let mut out = Vec::new();
        for k in 0..planes {
            let theta = std::f64::consts::PI * k as f64 / planes as f64;
            // The plane's normal, and in scaled coordinates (m·x = (m∘r)·x').
            let m = (e1 * theta.cos() + e2 * theta.sin()).component_mul(&self.shape.r);
            // A cos φ + B sin φ = C on the horizon circle.
            let (a, b, c) = (radius * m.dot(u), radius * m.dot(w), m.dot(&(ps - centre)));
            let amp = a.hypot(b);
            if amp > 0.0 && c.abs() <= amp {
                let (mid, half) = (b.atan2(a), (c / amp).acos());
                out.extend([mid + half, mid - half].map(|x| x.rem_euclid(std::f64::consts::TAU)));
            }
        }
        out
    }

    /// Angles to scan densely about: where T₁ comes nearest the segment PS (each local minimum
    /// over a fine grid of the horizon, refined by golden section), or for P on the surface the
    /// direction towards S. For the sphere and at the onset of wrapping these are the answer;
    /// on a long ellipsoid T₁ moves far along it for a small change of φ, and only these find
    /// the narrow band of φ whose geodesics pass near S.
    fn seeds(&self) -> Vec<f64> {
        let tau = std::f64::consts::TAU;
        match &self.start {
            Start::Surface { u, w } => {
                let d = self.s - self.p;
                vec![d.dot(w).atan2(d.dot(u))]
            }
            Start::Horizon { .. } => {
                let dist = |phi: f64| {
                    let t1 = self.begin(phi).0;
                    segment_distance_to_origin::<3>(&(self.p - t1), &(self.s - t1))
                };
                const GRID: usize = 256;
                let d: Vec<f64> = (0..GRID).map(|k| dist(tau * k as f64 / GRID as f64)).collect();
                let mut seeds = Vec::new();
                for k in 0..GRID {
                    let (before, after) = (d[(k + GRID - 1) % GRID], d[(k + 1) % GRID]);
                    if d[k] <= before && d[k] < after {
                        // Golden section on [φ_{k-1}, φ_{k+1}].
                        let (a, b) = (tau * (k as f64 - 1.0) / GRID as f64, tau * (k as f64 + 1.0) / GRID as f64);
                        seeds.push(crate::numeric::golden_section_min(dist, a, b, 60).rem_euclid(tau));
                    }
                }
                seeds
            }
        }
    }
}

/// An upper bound of the shortest path's length: the path over the unit sphere in scaled
/// coordinates (Appendix C's closed form) mapped back, which lies on or outside the ellipsoid,
/// its arc measured by 64 chords, with 1% to spare.
fn upper_bound(radii: &Vector3<f64>, p: &Vector3<f64>, s: &Vector3<f64>) -> f64 {
    let w = super::sphere::wrap_sphere(1.0, p.component_div(radii), s.component_div(radii));
    let pts = w.points();
    let mut length = 0.0;
    if let [_, q, t, _] = pts {
        let angle = q.cross(t).norm().atan2(q.dot(t));
        let axis = q.cross(t);
        // The unit vector completing Q towards T in their plane (any, for a half turn).
        let e = if axis.norm() > 0.0 { axis.normalize().cross(q) } else { basis(q).0 };
        let mut prev = radii.component_mul(q);
        for k in 1..=64 {
            let a = angle * k as f64 / 64.0;
            let x = radii.component_mul(&(q * a.cos() + e * a.sin()));
            length += (x - prev).norm();
            prev = x;
        }
        length += (radii.component_mul(q) - p).norm() + (s - radii.component_mul(t)).norm();
    } else {
        length = (s - p).norm();
    }
    1.01 * length
}

/// A root of the end condition being refined: its angle, the angle of the passing condition's
/// root it came from (for S off the surface, found from that one), and its shot.
#[derive(Clone, Copy, Debug)]
struct Root {
    phi: f64,
    passing: Option<f64>,
    shot: Shot,
}

impl Problem {
    /// Moves `root` to the root at step `factor`: from its own angle, or, for a tangent root
    /// that came from the passing condition (S just off the surface, whose patch of geodesics
    /// is too narrow to find from afar), by following the passing root first. False when it
    /// is lost.
    fn follow(&mut self, root: &mut Root, factor: f64) -> bool {
        self.end = if self.s_on_surface { End::Passing } else { End::Tangent };
        if let Some((phi, shot)) = self.resolve(root.phi, factor) {
            (root.phi, root.shot) = (phi, shot);
            return true;
        }
        let Some(phi_p) = root.passing.filter(|_| !self.s_on_surface) else { return false };
        self.end = End::Passing;
        let Some((phi_p, _)) = self.resolve(phi_p, factor) else { return false };
        self.end = End::Tangent;
        let Some((phi, shot)) = self.resolve(phi_p, factor) else { return false };
        *root = Root { phi, passing: Some(phi_p), shot };
        true
    }
}

/// Whether ψ changes sign between two shots through zero (for the tangent condition not across
/// ±π, where the direction points away from S).
fn brackets(a: &Shot, b: &Shot, end: End) -> bool {
    let limit = if end == End::Tangent { std::f64::consts::FRAC_PI_2 } else { f64::INFINITY };
    (a.psi < 0.0) != (b.psi < 0.0) && a.psi.abs() < limit && b.psi.abs() < limit
}

/// The shortest path from `p` to `s` over the ellipsoid with semi-axes `radii` centred at the
/// origin, with the default [`Settings`].
pub fn wrap_ellipsoid(radii: Vector3<f64>, p: Vector3<f64>, s: Vector3<f64>) -> WrapResult {
    wrap_ellipsoid_with(radii, p, s, &Settings::default())
}

/// [`wrap_ellipsoid`] with the given settings.
pub fn wrap_ellipsoid_with(radii: Vector3<f64>, p: Vector3<f64>, s: Vector3<f64>, settings: &Settings) -> WrapResult {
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
        return wrap_ellipsoid_with(radii, s, p, settings).reversed();
    }
    let shape = Shape { r: radii, a: radii.map(|r| 1.0 / (r * r)) };
    let start = if p_on {
        let (u, w) = basis(&shape.grad(&p).normalize());
        Start::Surface { u, w }
    } else {
        let n = ps.norm_squared();
        let (u, w) = basis(&(ps / n.sqrt()));
        Start::Horizon { centre: ps / n, u, w, radius: (1.0 - 1.0 / n).max(0.0).sqrt() }
    };
    let r_max = radii.max();
    let mut problem = Problem {
        shape,
        p,
        s,
        start,
        s_on_surface: s_on,
        end: End::Passing,
        max_length: 4.0 * r_max,
        strict: false,
        bound: upper_bound(&radii, &p, &s),
        cap: f64::INFINITY,
        shots: 0,
    };
    // Steps of `step` (a twentieth by default) of the local radius of curvature, then halved
    // until the length settles.
    let h0 = settings.step;
    // Scan the horizon with a coarse step for brackets of ψ = 0: where the planes through P and
    // S at even angles about PS meet it, and densely about the points nearest PS (exact for
    // the sphere and at the onset of wrapping, where the band of φ that wraps at all is
    // narrow). An even scan in φ as well found nothing more in the stress runs.
    let coarse = 4.0 * h0;
    let mut phis: Vec<f64> = problem.plane_angles(SCAN);
    for phi0 in problem.seeds() {
        for d in [0.0, 1e-5, 1e-4, 3e-4, 1e-3, 3e-3, 1e-2, 3e-2, 0.1, 0.2] {
            phis.extend([phi0 + d, phi0 - d].map(|x| x.rem_euclid(std::f64::consts::TAU)));
        }
    }
    phis.sort_by(f64::total_cmp);
    phis.dedup();
    let scan: Vec<(Option<Shot>, Option<Shot>)> =
        phis.iter().map(|&phi| problem.integrate(phi, coarse, false)).collect();
    // Every root at the coarse step, from sign changes of either end condition; only those
    // near the shortest are refined.
    let n = phis.len();
    let mut roots: Vec<Root> = Vec::new();
    for k in 0..n {
        let (a, b) = (scan[k], scan[(k + 1) % n]);
        let hi_phi = if k + 1 == n { phis[0] + std::f64::consts::TAU } else { phis[k + 1] };
        // The tangent condition's own sign changes (S off the surface).
        if let (Some(ta), Some(tb)) = (a.1, b.1) {
            problem.end = End::Tangent;
            if !s_on && brackets(&ta, &tb, End::Tangent) {
                if let Some((phi, shot)) = problem.solve((phis[k], ta), (hi_phi, tb), coarse) {
                    roots.push(Root { phi, passing: None, shot });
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
        problem.end = End::Passing;
        let Some((phi_p, shot)) = problem.solve((phis[k], pa), (hi_phi, pb), coarse) else { continue };
        if s_on {
            if (shot.t2 - s).norm() <= 1e-3 * r_max {
                roots.push(Root { phi: phi_p, passing: Some(phi_p), shot });
            } // else: passed S far from it, round the other side
            continue;
        }
        problem.end = End::Tangent;
        if let Some((phi, shot)) = problem.resolve(phi_p, coarse) {
            roots.push(Root { phi, passing: Some(phi_p), shot });
        }
    }
    // The same path is often found twice (from both end conditions, or neighbouring brackets):
    // one copy each, the shortest first, and only those within 3 % of the shortest (the coarse
    // step's error on a long geodesic), at most MAX_REFINED.
    roots.sort_by(|a, b| problem.length(&a.shot).total_cmp(&problem.length(&b.shot)));
    let mut distinct: Vec<Root> = Vec::new();
    for r in roots {
        let same =
            |d: &Root| (d.shot.t1 - r.shot.t1).norm() < 1e-6 * r_max && (d.shot.t2 - r.shot.t2).norm() < 1e-6 * r_max;
        if !distinct.iter().any(same) {
            distinct.push(r);
        }
    }
    let shortest = distinct.first().map_or(f64::INFINITY, |r| problem.length(&r.shot));
    distinct.retain(|r| problem.length(&r.shot) <= shortest * (1.0 + 0.03));
    distinct.truncate(MAX_REFINED);
    let mut best: Option<(Shot, bool)> = None;
    problem.strict = true;
    for mut root in distinct {
        // Refine: halve the step until the length settles, with at least 1/(2·step) steps
        // along the geodesic.
        // (A geodesic under a thousandth of the largest radius is exact to rounding in one
        // RK4 step.) Shots near the root are no longer than it by much.
        problem.cap = (2.0 * root.shot.ell).max(1e-3 * r_max);
        problem.max_length = 2.0 * root.shot.ell + 0.1 * r_max;
        let mut factor = h0;
        if !problem.follow(&mut root, factor) {
            continue;
        }
        let mut converged = false;
        for _ in 0..settings.max_refinements {
            let length = problem.length(&root.shot);
            factor /= 2.0;
            if !problem.follow(&mut root, factor) {
                break;
            }
            // RK4: the error of the finer length is about a fifteenth of the change.
            if (problem.length(&root.shot) - length).abs() <= 15.0 * settings.tolerance * r_max {
                converged = true;
                break;
            }
        }
        if s_on && (root.shot.t2 - s).norm() > 1e-6 * r_max {
            continue; // passed S on a far side: not a path through it
        }
        let length = problem.length(&root.shot);
        // The shortest wins, with its own flag.
        if best.as_ref().is_none_or(|(b, _)| length < problem.length(b)) {
            best = Some((root.shot, converged));
        }
    }
    let iterations = problem.shots;
    let Some((shot, converged)) = best else {
        let mut r = WrapResult::straight(p, s, Status::Straight, true);
        r.solve = Some(Solve { iterations, converged: false });
        return r;
    };
    let mut r = WrapResult::wrapped(&[p, shot.t1, shot.t2, s], &[(shot.t1 - p).norm(), shot.ell, (s - shot.t2).norm()]);
    r.solve = Some(Solve { iterations, converged });
    r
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
