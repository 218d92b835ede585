//! The geodesic shot of the ellipsoid wrap: the surface's shape and its geodesic equation
//! (RK4, projected back onto the surface every step), the start on P's horizon by one angle φ,
//! the end conditions at S and their residual ψ(φ), and the bracketed solve of ψ(φ) = 0.

use nalgebra::Vector3;

use super::ROOT;

/// A residual this small at a shot is a root as it stands: where P, the centre and S are
/// collinear the symmetric planes hold roots whose every neighbour may miss S altogether (a
/// long ellipsoid's narrow band of geodesics), so no sign change brackets them.
pub(super) const EXACT: f64 = 1e-12;

/// The ellipsoid's shape in its own frame.
pub(super) struct Shape {
    pub(super) r: Vector3<f64>,
    /// (1/a², 1/b², 1/c²).
    pub(super) a: Vector3<f64>,
}

impl Shape {
    /// Outward normal direction A x (not normalised).
    pub(super) fn grad(&self, x: &Vector3<f64>) -> Vector3<f64> {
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
    pub(super) fn project(&self, x: &mut Vector3<f64>, v: &mut Vector3<f64>) {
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
pub(super) enum Start {
    Horizon { centre: Vector3<f64>, u: Vector3<f64>, w: Vector3<f64>, radius: f64 },
    Surface { u: Vector3<f64>, w: Vector3<f64> },
}

/// Two unit vectors completing `n` (unit) to an orthonormal basis.
pub(super) fn basis(n: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    let pick = if n.x.abs() < 0.6 { Vector3::x() } else { Vector3::y() };
    let u = (pick - n * pick.dot(n)).normalize();
    (u, n.cross(&u))
}

/// The end condition a shot is measured against.
#[derive(Clone, Copy, Debug, PartialEq)]
pub(super) enum End {
    /// At the geodesic's closest approach to S, which side S lies on: defined for every φ, so
    /// it is what the horizon is scanned with; exact when S is on the surface.
    Passing,
    /// Where the geodesic reaches S's tangent plane, the angle to S: the exact condition for S
    /// off the surface, defined only for φ whose geodesic reaches that plane.
    Tangent,
}

/// One shot of the geodesic from angle φ.
#[derive(Clone, Copy, Debug)]
pub(super) struct Shot {
    /// The end condition's residual ([`Problem::residual`]): an angle, a sine or a distance over
    /// the largest radius.
    pub(super) psi: f64,
    pub(super) t1: Vector3<f64>,
    pub(super) t2: Vector3<f64>,
    pub(super) ell: f64,
}

pub(super) struct Problem {
    pub(super) shape: Shape,
    pub(super) p: Vector3<f64>,
    pub(super) s: Vector3<f64>,
    pub(super) start: Start,
    pub(super) s_on_surface: bool,
    pub(super) end: End,
    /// Longest geodesic tried.
    pub(super) max_length: f64,
    /// Whether roots must meet [`ROOT`] (the refinement) or may be approximate (the scan).
    pub(super) strict: bool,
    /// An upper bound of the shortest path's length ([`upper_bound`]).
    pub(super) bound: f64,
    /// A length scale that bounds the step (over `factor`): the geodesic's length, once a
    /// coarse solve has given it, so that halving the step refines even a geodesic shorter
    /// than one radius-of-curvature step.
    pub(super) cap: f64,
    pub(super) shots: u32,
}

impl Problem {
    pub(super) fn begin(&self, phi: f64) -> (Vector3<f64>, Vector3<f64>) {
        let (sn, c) = phi.sin_cos();
        self.begin_at(c, sn)
    }

    /// [`Problem::begin`] at the angle whose cosine and sine are `c` and `sn`.
    pub(super) fn begin_at(&self, c: f64, sn: f64) -> (Vector3<f64>, Vector3<f64>) {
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
    /// and f ≥ 0 at hi, where the step ends at `end`. First on the cubic Hermite curve through
    /// the step's two ends (RK4's own order: the dense output of the step), which costs no
    /// integration; then one true RK4 step from (x, v) to it, and, while [`Problem::strict`],
    /// safeguarded secant steps on true RK4 steps until the bracket closes to rounding (two or
    /// three steps where regula falsi from the step's ends took ten).
    fn locate(
        &self,
        x: &Vector3<f64>,
        v: &Vector3<f64>,
        hi: f64,
        end: (&Vector3<f64>, &Vector3<f64>),
        f: impl Fn(&Vector3<f64>, &Vector3<f64>) -> f64,
    ) -> (f64, Vector3<f64>, Vector3<f64>) {
        let (f0, f1) = (f(x, v), f(end.0, end.1));
        if !(hi > 0.0 && f0.is_finite() && f1.is_finite()) {
            // A step whose end is not finite (a degenerate start) ends the search where it is.
            return (hi, *end.0, *end.1);
        }
        // The Hermite curve p(σ), σ ∈ [0, 1], with p' = hi·v at both ends (unit speed).
        let curve = |sg: f64| -> (Vector3<f64>, Vector3<f64>) {
            let (s2, s3) = (sg * sg, sg * sg * sg);
            let p = x * (2.0 * s3 - 3.0 * s2 + 1.0)
                + v * (hi * (s3 - 2.0 * s2 + sg))
                + end.0 * (3.0 * s2 - 2.0 * s3)
                + end.1 * (hi * (s3 - s2));
            let d = x * (6.0 * s2 - 6.0 * sg)
                + v * (hi * (3.0 * s2 - 4.0 * sg + 1.0))
                + end.0 * (6.0 * sg - 6.0 * s2)
                + end.1 * (hi * (3.0 * s2 - 2.0 * sg));
            // dp/dτ, of unit length to the curve's order: the events' signs and roots do not
            // depend on its length, so it is left unnormalised.
            (p, d / hi)
        };
        // The scan's events at its own accuracy; the refinement's as a start for the secant.
        let width = if self.strict { 1e-12 } else { 1e-9 };
        let guess = illinois(0.0, f0, 1.0, f1, 40, width, |sg| {
            let (p, d) = curve(sg);
            f(&p, &d)
        });
        if !guess.is_finite() {
            return (hi, *end.0, *end.1); // a degenerate curve (no direction): the step's end
        }
        // The scan takes the one true step to the curve's event: its point lies on the
        // integrator's own path (the curve alone strayed from it on long ellipsoids, where a
        // step spans a turn of the geodesic, and lost roots there).
        let one_step = !self.strict;
        // Refined on the integrator itself.
        let (mut lo, mut flo, mut up, mut fup) = (0.0, f0, hi, f1);
        let mut best = (hi, *end.0, *end.1);
        let mut previous: Option<(f64, f64)> = None;
        let mut tau = (guess * hi).clamp(0.0, hi);
        for _ in 0..40 {
            let (xt, vt) = self.shape.step(x, v, tau);
            let ft = f(&xt, &vt);
            best = (tau, xt, vt);
            if ft == 0.0 || !ft.is_finite() || one_step {
                break;
            }
            if ft < 0.0 {
                (lo, flo) = (tau, ft);
            } else {
                (up, fup) = (tau, ft);
            }
            if up - lo <= 1e-15 * hi {
                break;
            }
            // The secant through the last two trials, else the chord of the bracket; inside
            // the bracket, else its middle.
            let next = match previous {
                Some((tp, fp)) if fp != ft => tau - ft * (tau - tp) / (ft - fp),
                _ => lo - flo * (up - lo) / (fup - flo),
            };
            let next = if next > lo && next < up { next } else { 0.5 * (lo + up) };
            if (next - tau).abs() <= 1e-15 * hi {
                break;
            }
            previous = Some((tau, ft));
            tau = next;
        }
        best
    }

    /// Integrates from angle φ, each step `factor` times the local radius of curvature (at most
    /// `factor` times [`Problem::cap`], and `factor` times the largest semi-axis: along a thin
    /// rim the normal section is all but flat, and a step of its radius of curvature left the
    /// ellipsoid behind), to the closest approach to S, noting on the way where
    /// S's tangent plane is reached, if it is: the shot for each [`End`] (`None` for the
    /// tangent one when the geodesic passes S without reaching that plane, or starts in front
    /// of it). Checking the closest approach in every step keeps a step from jumping over the
    /// small patch from which a point just off the surface is seen.
    pub(super) fn integrate(&mut self, phi: f64, factor: f64, stop_at_tangent: bool) -> (Option<Shot>, Option<Shot>) {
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
            let h = self.shape.step_length(&x, &v, factor).min(factor * self.cap).min(factor * self.shape.r.max());
            if !(h.is_finite() && h > 0.0) {
                break; // a degenerate direction: no geodesic to follow
            }
            let (xn, vn) = self.shape.step(&x, &v, h);
            let receding = self.passing(&xn, &vn) >= 0.0;
            let passed = approaching && receding;
            let (reach, xr, vr) =
                if passed { self.locate(&x, &v, h, (&xn, &vn), |x, v| self.passing(x, v)) } else { (h, xn, vn) };
            if tangent.is_none() && !started_in_front && self.seen(&xr) >= 0.0 {
                let (tau, xe, ve) = self.locate(&x, &v, reach, (&xr, &vr), |x, _| self.seen(x));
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
    pub(super) fn shoot(&mut self, phi: f64, factor: f64) -> Option<Shot> {
        match self.end {
            End::Passing => self.integrate(phi, factor, false).0,
            End::Tangent => self.integrate(phi, factor, true).1,
        }
    }

    pub(super) fn residual(&self, x: &Vector3<f64>, v: &Vector3<f64>, end: End) -> f64 {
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

    pub(super) fn length(&self, shot: &Shot) -> f64 {
        (shot.t1 - self.p).norm() + shot.ell + (self.s - shot.t2).norm()
    }

    /// A root of ψ in [lo, hi] (ψ of opposite signs at the ends), Illinois regula falsi: |ψ|
    /// below 1e-14, or where the bracket has closed to rounding. While [`Problem::strict`], the
    /// answer must then have |ψ| below [`ROOT`], so that a bracket closing on a jump of ψ gives
    /// `None`; the coarse scan keeps such answers as starts, which its refinement settles.
    pub(super) fn solve(&mut self, lo: (f64, Shot), hi: (f64, Shot), factor: f64) -> Option<(f64, Shot)> {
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

    /// Re-solves a root known near φ with another step factor by secant steps from φ (the
    /// first along `slope`, dψ/dφ at the root with the previous factor, where it is known):
    /// the root, its shot and the slope there; `None` where they do not settle, or where the
    /// path strays more than a thousandth of the largest radius from `near`'s (an unbracketed
    /// secant could step onto a neighbouring root). [`Problem::resolve`] then searches a bracket.
    pub(super) fn track(
        &mut self,
        phi: f64,
        slope: Option<f64>,
        factor: f64,
        near: &Shot,
    ) -> Option<(f64, Shot, Option<f64>)> {
        let first = self.shoot(phi, factor)?;
        if first.psi.abs() <= EXACT {
            return Some((phi, first, slope));
        }
        let (mut a, mut fa) = (phi, first.psi);
        let b = match slope {
            Some(m) if m.is_finite() && m != 0.0 => phi - first.psi / m,
            _ => phi + 1e-7,
        };
        let mut shot = self.shoot(b, factor)?;
        let (mut b, mut fb) = (b, shot.psi);
        for _ in 0..12 {
            if fb.abs() < 1e-14 || (b - a).abs() < 1e-15 * (1.0 + b.abs()) {
                break;
            }
            let c = b - fb * (b - a) / (fb - fa);
            if !c.is_finite() || (c - phi).abs() > 1e-2 {
                return None;
            }
            let next = self.shoot(c, factor)?;
            (a, fa) = (b, fb);
            (b, fb, shot) = (c, next.psi, next);
        }
        let r_max = self.shape.r.max();
        let strayed = (shot.t1 - near.t1).norm() > 1e-3 * r_max || (shot.t2 - near.t2).norm() > 1e-3 * r_max;
        if fb.abs() >= ROOT || strayed {
            return None;
        }
        // The last two trials' secant, where they are far enough apart to measure it.
        let slope = if (b - a).abs() > 1e-10 * (1.0 + b.abs()) && fb != fa { Some((fb - fa) / (b - a)) } else { slope };
        Some((b, shot, slope))
    }

    /// Re-solves a root found near φ with another step factor, from a small bracket about it.
    pub(super) fn resolve(&mut self, phi: f64, factor: f64) -> Option<(f64, Shot)> {
        let mut samples: Vec<(f64, Shot)> = Vec::new();
        if let Some(centre) = self.shoot(phi, factor) {
            if centre.psi.abs() <= EXACT {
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

/// A root of `g` on [a, b] (g(a) < 0 ≤ g(b), or the other way), Illinois regula falsi to a
/// bracket of `width` or `iterations` trials.
fn illinois(
    mut a: f64,
    mut ga: f64,
    mut b: f64,
    mut gb: f64,
    iterations: usize,
    width: f64,
    g: impl Fn(f64) -> f64,
) -> f64 {
    let mut side = 0;
    let mut x = b;
    for _ in 0..iterations {
        if !(gb != ga && (b - a).abs() > width) {
            break;
        }
        x = (a - ga * (b - a) / (gb - ga)).clamp(a.min(b), a.max(b));
        let gx = g(x);
        if gx == 0.0 {
            break;
        }
        if (gx < 0.0) == (ga < 0.0) {
            (a, ga) = (x, gx);
            if side == -1 {
                gb /= 2.0;
            }
            side = -1;
        } else {
            (b, gb) = (x, gx);
            if side == 1 {
                ga /= 2.0;
            }
            side = 1;
        }
    }
    x
}

/// Whether ψ changes sign between two shots through zero (for the tangent condition not across
/// ±π, where the direction points away from S).
pub(super) fn brackets(a: &Shot, b: &Shot, end: End) -> bool {
    let limit = if end == End::Tangent { std::f64::consts::FRAC_PI_2 } else { f64::INFINITY };
    (a.psi < 0.0) != (b.psi < 0.0) && a.psi.abs() < limit && b.psi.abs() < limit
}
