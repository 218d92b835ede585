//! Brute-force oracle for the obstacle-set path lengths of Garner & Pandy (2000).
//!
//! Each `brute_*` function minimises the length over a *family of feasible paths* numerically,
//! from elementary geometry only: a straight piece is a Euclidean distance, a helix on a
//! cylinder of radius R turning by Δ while rising h has length √((RΔ)² + h²), a great-circle arc
//! is R·angle. No tangency formula of the paper (B.4-B.8, C.6-C.11, D.1-D.7, E.1-E.4,
//! F.8-F.15) is used: the contact points are free parameters, "does not enter the solid" holds
//! by construction (a contact point is restricted to the part of the surface visible from the
//! bounding point) or through an exact L1 penalty, and the length is minimised by Nelder-Mead
//! from a coarse grid of starts, then polished by restarts. `tests/brute_selfcheck.rs` checks
//! it against hand-derived answers and independent searches and samples its optimal paths.
//!
//! Accuracy: about 1e-13 relative where the minimum is a taut path (every contact a tangency,
//! every arc positive), which is the case wherever the paper's path is active. Where the family
//! minimum is forced to touch an obstacle at a single point against its winding sense (the
//! paper would call that obstacle inactive), the minimum is a kink of the objective and the
//! double cylinder gets only about 1e-7 there. Runtime (release, one core): sphere ~0.3 ms,
//! cylinder ~0.7 ms, double and capped cylinder ~7 ms on average (30 ms worst seen).
//!
//! Conventions (DESIGN.md, "Signed radius"): for a cylinder, r > 0 means the path winds
//! counter-clockwise seen from the cylinder frame's +z (the polar angle atan2(y, x) grows along
//! the path from its first to its last contact), r < 0 clockwise. Frames are orthonormal and
//! right-handed. A bounding point inside a solid gives NaN.
//!
//! Parametrisation tricks (so the minimiser needs no bounds):
//! - an angle restricted to the window [c − w, c + w] of a circle visible from a point is
//!   c + w·sin t, t free. The window's ends are the tangent points, where the unconstrained
//!   length is stationary (in the cross-section its first and second derivatives vanish), so
//!   the fold costs no accuracy: an error δ in the angle costs O(δ³) in length;
//! - a point of the spherical cap visible from X is R(cos α X̂ + sin α (cos φ e₁ + sin φ e₂)) with
//!   α = α_max sin t, t and φ free;
//! - a helix that may shrink to a point is written by its length ℓ = c² and elevation β, so
//!   that the length stays smooth there (√((RΔ)² + h²) has a cone point at Δ = h = 0).
#![allow(dead_code)]

use nalgebra::{Matrix3, Vector3};
use std::f64::consts::PI;

pub type V3 = Vector3<f64>;

const TAU: f64 = 2.0 * PI;

/// Weight of the exact L1 penalties (violations are measured as lengths). Cutting through a
/// solid beyond a tangent point shortens the path at third order in the overshoot while the
/// measured violation grows at first order, so any positive weight is exact near an optimum.
const PENALTY: f64 = 20.0;

fn v3(a: [f64; 3]) -> V3 {
    V3::new(a[0], a[1], a[2])
}

/// Angle between two vectors, in [0, π], from atan2 (accurate for small and large angles).
fn angle_between(a: &V3, b: &V3) -> f64 {
    a.cross(b).norm().atan2(a.dot(b))
}

/// Two unit vectors completing the unit vector `n` to an orthonormal basis.
fn perp_basis(n: &V3) -> (V3, V3) {
    let t = if n.x.abs() < 0.6 { V3::x() } else { V3::y() };
    let e1 = (t - n * n.dot(&t)).normalize();
    let e2 = n.cross(&e1);
    (e1, e2)
}

/// The window of a circle of radius `rr` (centre at the origin) visible from the 2-D point
/// (x, y): the circle point at angle θ is visible (the segment to it does not enter the open
/// disc) iff cos(θ − c) ≥ rr/ρ, by convexity. Returns (c, w), the window being [c − w, c + w],
/// or None for a point inside the disc.
fn window(rr: f64, x: f64, y: f64) -> Option<(f64, f64)> {
    let rho = x.hypot(y);
    if rho < rr * (1.0 - 1e-12) {
        return None;
    }
    Some((y.atan2(x), (rr / rho).min(1.0).acos()))
}

/// The cap of the sphere of radius `rr` at the origin visible from X: {B : B·X ≥ rr²}.
#[derive(Clone, Debug)]
struct Cap {
    dir: V3,
    e1: V3,
    e2: V3,
    alpha_max: f64,
    rr: f64,
}

impl Cap {
    fn new(rr: f64, x: &V3) -> Option<Cap> {
        let d = x.norm();
        if d < rr * (1.0 - 1e-12) {
            return None;
        }
        let dir = x / d;
        let (e1, e2) = perp_basis(&dir);
        Some(Cap { dir, e1, e2, alpha_max: (rr / d).min(1.0).acos(), rr })
    }
    /// The cap point at polar angle α_max·sin t about the cap's axis, azimuth φ.
    fn point(&self, t: f64, phi: f64) -> V3 {
        let a = self.alpha_max * t.sin();
        (self.dir * a.cos() + (self.e1 * phi.cos() + self.e2 * phi.sin()) * a.sin()) * self.rr
    }
}

// =============================================================================================
// Paths as pieces, for checking an optimum by sampling it
// =============================================================================================

/// One piece of a path, in the common (or obstacle) frame.
#[derive(Clone, Debug)]
pub enum Piece {
    Segment {
        from: V3,
        to: V3,
    },
    /// Helix on the cylinder of radius `r` about the z axis of the frame (`origin`, `axes` =
    /// columns x, y, z): polar angle from `theta0` by the signed `dtheta`, height from `z0` to
    /// `z1` (frame coordinates), uniformly.
    Helix {
        origin: V3,
        axes: Matrix3<f64>,
        r: f64,
        theta0: f64,
        dtheta: f64,
        z0: f64,
        z1: f64,
    },
    /// Great-circle arc, the short way, on the sphere at the origin through `from` and `to`.
    Arc {
        from: V3,
        to: V3,
    },
}

impl Piece {
    /// Length by the elementary formula (not by sampling).
    pub fn length(&self) -> f64 {
        match self {
            Piece::Segment { from, to } => (to - from).norm(),
            Piece::Helix { r, dtheta, z0, z1, .. } => (r * dtheta).hypot(z1 - z0),
            Piece::Arc { from, to } => from.norm() * angle_between(from, to),
        }
    }
    /// The point at fraction t ∈ [0, 1] along the piece.
    pub fn point(&self, t: f64) -> V3 {
        match self {
            Piece::Segment { from, to } => from + (to - from) * t,
            Piece::Helix { origin, axes, r, theta0, dtheta, z0, z1 } => {
                let th = theta0 + dtheta * t;
                origin + axes * V3::new(r * th.cos(), r * th.sin(), z0 + (z1 - z0) * t)
            }
            Piece::Arc { from, to } => {
                let w = angle_between(from, to);
                if w < 1e-12 {
                    return from + (to - from) * t;
                }
                (from * ((1.0 - t) * w).sin() + to * (t * w).sin()) / w.sin()
            }
        }
    }
}

/// The path sampled at `n` steps per piece (first point the start of the first piece).
pub fn sample_path(pieces: &[Piece], n: usize) -> Vec<V3> {
    let mut pts = vec![pieces[0].point(0.0)];
    for pc in pieces {
        for i in 1..=n {
            pts.push(pc.point(i as f64 / n as f64));
        }
    }
    pts
}

/// Length of a polyline.
pub fn polyline_length(pts: &[V3]) -> f64 {
    pts.windows(2).map(|w| (w[1] - w[0]).norm()).sum()
}

/// How deep `x` lies inside the open ball of radius `r` at the origin (≤ 0 outside).
pub fn depth_ball(r: f64, x: &V3) -> f64 {
    r.abs() - x.norm()
}

/// How deep `x` (common frame) lies inside the infinite cylinder of radius `r` about the z axis
/// of the frame (`origin`, `axes`) (≤ 0 outside).
pub fn depth_cylinder(origin: &V3, axes: &Matrix3<f64>, r: f64, x: &V3) -> f64 {
    let y = axes.transpose() * (x - origin);
    r.abs() - y.x.hypot(y.y)
}

/// How deep `x` lies inside the sphere-capped cylinder of radius `r` (≤ 0 outside).
pub fn depth_capped(r: f64, x: &V3) -> f64 {
    let cyl = if x.z < 0.0 { r.abs() - x.x.hypot(x.y) } else { f64::NEG_INFINITY };
    cyl.max(depth_ball(r, x))
}

// =============================================================================================
// Nelder-Mead
// =============================================================================================

/// Rows of an n×n rotation: the identity for seed 0, else Gram-Schmidt on SplitMix64 vectors.
fn rotation_rows(n: usize, seed: u64) -> Vec<Vec<f64>> {
    let mut rows: Vec<Vec<f64>> = (0..n).map(|i| (0..n).map(|k| if i == k { 1.0 } else { 0.0 }).collect()).collect();
    if seed == 0 {
        return rows;
    }
    let mut state = seed.wrapping_mul(0x9E37_79B9_7F4A_7C15);
    let mut next = || {
        state = state.wrapping_add(0x9E37_79B9_7F4A_7C15);
        let mut z = state;
        z = (z ^ (z >> 30)).wrapping_mul(0xBF58_476D_1CE4_E5B9);
        z = (z ^ (z >> 27)).wrapping_mul(0x94D0_49BB_1331_11EB);
        ((z ^ (z >> 31)) >> 11) as f64 / (1u64 << 53) as f64 - 0.5
    };
    for i in 0..n {
        loop {
            let mut v: Vec<f64> = (0..n).map(|_| next()).collect();
            for r in rows.iter().take(i) {
                let d: f64 = v.iter().zip(r).map(|(a, b)| a * b).sum();
                v.iter_mut().zip(r).for_each(|(a, b)| *a -= d * b);
            }
            let norm = v.iter().map(|a| a * a).sum::<f64>().sqrt();
            if norm > 0.1 {
                rows[i] = v.iter().map(|a| a / norm).collect();
                break;
            }
        }
    }
    rows
}

/// Nelder-Mead simplex minimisation of `f` from `x0`, initial simplex `x0 + step_i e_i`, with the
/// dimension-adaptive coefficients of Gao & Han (2012). NaN counts as +∞. Stops when every
/// vertex is within `xtol` of the best in every coordinate, or the spread of the values is at
/// most `ftol`·|f_best|, or after `max_evals` evaluations. Returns (x_best, f_best, evaluations).
pub fn nelder_mead<F: FnMut(&[f64]) -> f64>(
    f: &mut F,
    x0: &[f64],
    step: &[f64],
    max_evals: usize,
    xtol: f64,
    ftol: f64,
) -> (Vec<f64>, f64, usize) {
    nelder_mead_rotated(f, x0, step, 0, max_evals, xtol, ftol)
}

/// `nelder_mead` with the initial simplex's edges along the rows of a pseudo-random rotation
/// drawn from `seed` (scaled by `step` coordinate-wise); seed 0 gives the axes. Restarting with
/// fresh directions is what lets a stalled simplex leave a kink (an active penalty) behind.
pub fn nelder_mead_rotated<F: FnMut(&[f64]) -> f64>(
    f: &mut F,
    x0: &[f64],
    step: &[f64],
    seed: u64,
    max_evals: usize,
    xtol: f64,
    ftol: f64,
) -> (Vec<f64>, f64, usize) {
    let n = x0.len();
    let nf = n as f64;
    let (alpha, gamma, rho, sigma) =
        if n <= 2 { (1.0, 2.0, 0.5, 0.5) } else { (1.0, 1.0 + 2.0 / nf, 0.75 - 0.5 / nf, 1.0 - 1.0 / nf) };
    let mut evals = 0usize;
    let mut eval = |x: &[f64], evals: &mut usize| -> f64 {
        *evals += 1;
        let v = f(x);
        if v.is_nan() {
            f64::INFINITY
        } else {
            v
        }
    };
    let dirs = rotation_rows(n, seed);
    let mut pts: Vec<Vec<f64>> = Vec::with_capacity(n + 1);
    pts.push(x0.to_vec());
    for d in &dirs {
        pts.push((0..n).map(|k| x0[k] + step[k] * d[k]).collect());
    }
    let mut vals: Vec<f64> = pts.iter().map(|p| eval(p, &mut evals)).collect();
    let mut cen = vec![0.0; n];
    let mut xr = vec![0.0; n];
    let mut xt = vec![0.0; n];
    loop {
        // Order the vertices by value (insertion sort: n is small, the order changes little).
        for i in 1..=n {
            let mut j = i;
            while j > 0 && vals[j] < vals[j - 1] {
                vals.swap(j, j - 1);
                pts.swap(j, j - 1);
                j -= 1;
            }
        }
        let (fb, fw) = (vals[0], vals[n]);
        let mut xspread = 0.0f64;
        for p in pts.iter().skip(1) {
            for k in 0..n {
                xspread = xspread.max((p[k] - pts[0][k]).abs());
            }
        }
        if evals >= max_evals || xspread <= xtol || (fw - fb) <= ftol * fb.abs() {
            break;
        }
        for k in 0..n {
            cen[k] = pts[..n].iter().map(|p| p[k]).sum::<f64>() / nf;
            xr[k] = cen[k] + alpha * (cen[k] - pts[n][k]);
        }
        let fr = eval(&xr, &mut evals);
        if fr < fb {
            for k in 0..n {
                xt[k] = cen[k] + gamma * (xr[k] - cen[k]);
            }
            let fe = eval(&xt, &mut evals);
            let (x, v) = if fe < fr { (&xt, fe) } else { (&xr, fr) };
            pts[n].copy_from_slice(x);
            vals[n] = v;
            continue;
        }
        if fr < vals[n - 1] {
            pts[n].copy_from_slice(&xr);
            vals[n] = fr;
            continue;
        }
        // Contraction, outside (towards xr) or inside (towards the worst vertex).
        let outside = fr < fw;
        for k in 0..n {
            let towards = if outside { xr[k] } else { pts[n][k] };
            xt[k] = cen[k] + rho * (towards - cen[k]);
        }
        let fc = eval(&xt, &mut evals);
        if (outside && fc <= fr) || (!outside && fc < fw) {
            pts[n].copy_from_slice(&xt);
            vals[n] = fc;
            continue;
        }
        // Shrink towards the best vertex.
        let best = pts[0].clone();
        for i in 1..=n {
            for (v, b) in pts[i].iter_mut().zip(&best) {
                *v = b + sigma * (*v - b);
            }
            vals[i] = eval(&pts[i], &mut evals);
        }
    }
    (pts.swap_remove(0), vals[0], evals)
}

/// Polishes a Nelder-Mead minimum: restarts from the best point with fresh simplices of size
/// `step` and `step`/20 alternately, each along new pseudo-random directions, until three
/// restarts in a row lower the value by less than 1e-13 relative (16 restarts at most).
/// Restarts undo the collapse NM suffers in flat or kinked valleys.
pub fn polish<F: FnMut(&[f64]) -> f64>(f: &mut F, x: &[f64], fx: f64, step: &[f64]) -> (Vec<f64>, f64) {
    let n = x.len();
    let (mut x, mut fx) = (x.to_vec(), fx);
    let mut stall = 0;
    for k in 0..16 {
        let scale = if k % 2 == 0 { 1.0 } else { 0.05 };
        let h: Vec<f64> = step.iter().map(|s| s * scale).collect();
        let (x1, f1, _) = nelder_mead_rotated(f, &x, &h, k as u64, 4000 * n, 1e-13, 1e-16);
        let improved = f1 < fx - 1e-13 * fx.abs();
        if f1 < fx {
            x = x1;
            fx = f1;
        }
        stall = if improved { 0 } else { stall + 1 };
        if stall >= 3 {
            break;
        }
    }
    (x, fx)
}

/// Multi-start minimisation: a short Nelder-Mead run (60 evaluations per dimension) from every
/// start screens them; the best third (at least 4) run on to a loose minimum; then `polish` of
/// up to `keep` of the best end points (within 1e-6 relative of the best). Polishing only lowers
/// a value and a loose end is within ~1e-9 of the bottom of its basin, so an end whose loose
/// value is not below the best polished value, or below `bound`, is skipped. Returns the best
/// (x, f); if nothing got below `bound`, f is `bound` and x the best loose end.
pub fn minimize_multistart<F: FnMut(&[f64]) -> f64>(
    f: &mut F,
    starts: &[Vec<f64>],
    step: &[f64],
    keep: usize,
    bound: f64,
) -> (Vec<f64>, f64) {
    let n = step.len();
    let by_value =
        |a: &(f64, Vec<f64>), b: &(f64, Vec<f64>)| a.0.partial_cmp(&b.0).unwrap_or(std::cmp::Ordering::Equal);
    let mut screened: Vec<(f64, Vec<f64>)> = starts
        .iter()
        .map(|x0| {
            let (x, fx, _) = nelder_mead(f, x0, step, 60 * n, 1e-5, 1e-10);
            (fx, x)
        })
        .collect();
    screened.sort_by(by_value);
    screened.truncate((starts.len() / 3).max(4));
    let mut ends: Vec<(f64, Vec<f64>)> = screened
        .iter()
        .map(|(_, x0)| {
            let (x, fx, _) = nelder_mead(f, x0, step, 400 * n, 1e-5, 1e-10);
            (fx, x)
        })
        .collect();
    ends.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap_or(std::cmp::Ordering::Equal));
    let f0 = ends[0].0;
    let (mut best_x, mut best_f) = (ends[0].1.clone(), bound);
    for (fx, x) in ends.iter().take(keep) {
        if *fx > f0 + 1e-6 * f0.abs() {
            break;
        }
        if *fx >= best_f {
            continue;
        }
        let (x1, f1) = polish(f, x, *fx, step);
        if f1 < best_f {
            best_x = x1;
            best_f = f1;
        }
    }
    (best_x, best_f)
}

// =============================================================================================
// Sphere
// =============================================================================================

/// True if the closed segment PS stays out of the open ball of radius `rr` at the origin.
fn segment_misses_ball(p: &V3, s: &V3, rr: f64) -> bool {
    let d = s - p;
    let dd = d.norm_squared();
    let t = if dd > 0.0 { (-p.dot(&d) / dd).clamp(0.0, 1.0) } else { 0.0 };
    (p + d * t).norm_squared() >= rr * rr
}

/// Sphere (radius r > 0, centre the origin): the length of the shortest path from P to S that
/// does not enter the open ball. If the segment PS misses the ball this is |PS|. Otherwise the
/// family is P → A → great-circle arc (the short way, angle in [0, π]) → B → S, with A in the
/// cap visible from P (A·P ≥ r², so PA stays outside by convexity) and B in the cap visible
/// from S; its 4 parameters (two cap points) are minimised over. Not assumed: that the path
/// lies in the plane O, P, S (for P, O, S collinear the minimum is reached on a whole circle
/// of planes; the length is still unique).
pub fn brute_sphere(r: f64, p: [f64; 3], s: [f64; 3]) -> f64 {
    match Sphere::new(r, p, s) {
        Some(sp) => sp.solve().1,
        None => f64::NAN,
    }
}

/// The sphere family of `brute_sphere`.
pub struct Sphere {
    pub rr: f64,
    pub p: V3,
    pub s: V3,
    cp: Cap,
    cs: Cap,
}

impl Sphere {
    pub fn new(r: f64, p: [f64; 3], s: [f64; 3]) -> Option<Sphere> {
        let rr = r.abs();
        let (p, s) = (v3(p), v3(s));
        let cp = Cap::new(rr, &p)?;
        let cs = Cap::new(rr, &s)?;
        Some(Sphere { rr, p, s, cp, cs })
    }

    /// Member x = (t_A, φ_A, t_B, φ_B): A = cap_P(t_A, φ_A), B = cap_S(t_B, φ_B).
    pub fn pieces(&self, x: &[f64]) -> Vec<Piece> {
        let a = self.cp.point(x[0], x[1]);
        let b = self.cs.point(x[2], x[3]);
        vec![
            Piece::Segment { from: self.p, to: a },
            Piece::Arc { from: a, to: b },
            Piece::Segment { from: b, to: self.s },
        ]
    }

    pub fn objective(&self, x: &[f64]) -> f64 {
        let a = self.cp.point(x[0], x[1]);
        let b = self.cs.point(x[2], x[3]);
        (self.p - a).norm() + self.rr * angle_between(&a, &b) + (self.s - b).norm()
    }

    /// The shortest path (as pieces) and its length.
    pub fn solve(&self) -> (Vec<Piece>, f64) {
        if segment_misses_ball(&self.p, &self.s, self.rr) {
            return (vec![Piece::Segment { from: self.p, to: self.s }], (self.s - self.p).norm());
        }
        let mut starts = Vec::new();
        for i in 0..4 {
            for j in 0..4 {
                starts.push(vec![1.0, i as f64 * PI / 2.0, 1.0, j as f64 * PI / 2.0]);
            }
        }
        let mut f = |x: &[f64]| self.objective(x);
        let (x, len) = minimize_multistart(&mut f, &starts, &[0.4, 0.6, 0.4, 0.6], 3, f64::INFINITY);
        (self.pieces(&x), len)
    }
}

// =============================================================================================
// Single cylinder
// =============================================================================================

/// Infinite cylinder, axis z, radius |r|, winding sense sgn(r). The family: P → A (a point of
/// the cylinder visible from P: its angle in P's window, A_z free) → helix from A to B turning
/// by Δ ∈ [0, 2π) in the prescribed sense → B (visible from S, B_z free) → S. Length
/// |PA| + √((|r|Δ)² + (B_z − A_z)²) + |BS|, minimised over (θ_A, A_z, θ_B, B_z) with
/// Δ = sgn(r)(θ_B − θ_A) mod 2π; both visibility conditions hold by construction.
///
/// Where the two windows overlap, Δ jumps from 0 to 2π as B passes A, and a minimum at Δ = 0
/// sits on that cliff, where Nelder-Mead crawls; so the zero-arc sub-family P → A → S (A in
/// both windows, 2 parameters) is minimised first and only main-family end points below it are
/// polished. (Its closure, a vertical stretch on the surface, is never shorter: unroll it.)
///
/// This is the family minimum, *not* the shortest path: where the segment PS misses the
/// cylinder, the family minimum is larger than |PS|.
pub fn brute_cylinder(r: f64, p: [f64; 3], s: [f64; 3]) -> f64 {
    match Cylinder::new(r, p, s) {
        Some(cy) => cy.solve().1,
        None => f64::NAN,
    }
}

/// Whether some point of the cylinder (axis z, radius |r|) is visible from both P and S, i.e.
/// whether the single-contact path P → A → S belongs to the `brute_cylinder` family. Where it
/// does not, the family minimum is the tangent path in the prescribed sense (the unrolled
/// tangent-arc-tangent path); where it does, the single-contact path may be shorter, even
/// where the prescribed-sense wrap is under 180°.
pub fn cylinder_windows_overlap(r: f64, p: [f64; 3], s: [f64; 3]) -> bool {
    Cylinder::new(r, p, s).is_some_and(|c| c.overlap().is_some())
}

/// The single-cylinder family of `brute_cylinder`.
pub struct Cylinder {
    pub rr: f64,
    pub sg: f64,
    pub p: V3,
    pub s: V3,
    cp: f64,
    wp: f64,
    cs: f64,
    ws: f64,
}

impl Cylinder {
    pub fn new(r: f64, p: [f64; 3], s: [f64; 3]) -> Option<Cylinder> {
        let rr = r.abs();
        let (p, s) = (v3(p), v3(s));
        let (cp, wp) = window(rr, p.x, p.y)?;
        let (cs, ws) = window(rr, s.x, s.y)?;
        Some(Cylinder { rr, sg: if r < 0.0 { -1.0 } else { 1.0 }, p, s, cp, wp, cs, ws })
    }

    fn on(&self, th: f64, z: f64) -> V3 {
        V3::new(self.rr * th.cos(), self.rr * th.sin(), z)
    }

    /// Main-family member x = (t_A, A_z, t_B, B_z): (θ_A, θ_B, Δ).
    fn angles(&self, x: &[f64]) -> (f64, f64, f64) {
        let ta = self.cp + self.wp * x[0].sin();
        let tb = self.cs + self.ws * x[2].sin();
        (ta, tb, (self.sg * (tb - ta)).rem_euclid(TAU))
    }

    pub fn objective(&self, x: &[f64]) -> f64 {
        let (ta, tb, d) = self.angles(x);
        (self.p - self.on(ta, x[1])).norm() + (self.rr * d).hypot(x[3] - x[1]) + (self.s - self.on(tb, x[3])).norm()
    }

    pub fn pieces(&self, x: &[f64]) -> Vec<Piece> {
        let (ta, tb, d) = self.angles(x);
        let (a, b) = (self.on(ta, x[1]), self.on(tb, x[3]));
        vec![
            Piece::Segment { from: self.p, to: a },
            Piece::Helix {
                origin: V3::zeros(),
                axes: Matrix3::identity(),
                r: self.rr,
                theta0: ta,
                dtheta: self.sg * d,
                z0: x[1],
                z1: x[3],
            },
            Piece::Segment { from: b, to: self.s },
        ]
    }

    /// The overlap [c − w, c + w] of the two windows, if any (at most one interval: each window
    /// is shorter than π).
    fn overlap(&self) -> Option<(f64, f64)> {
        let delta = (self.cs - self.cp + PI).rem_euclid(TAU) - PI;
        let (lo, hi) = ((-self.wp).max(delta - self.ws), self.wp.min(delta + self.ws));
        (lo <= hi).then_some((self.cp + 0.5 * (lo + hi), 0.5 * (hi - lo)))
    }

    /// The family minimum (as pieces) and its length.
    pub fn solve(&self) -> (Vec<Piece>, f64) {
        let (p, s) = (self.p, self.s);
        let zscale = (s.z - p.z).abs().max(self.rr);
        let mut zero_arc: Option<(Vec<Piece>, f64)> = None;
        if let Some((c, w)) = self.overlap() {
            let at = |x: &[f64]| self.on(c + w * x[0].sin(), x[1]);
            let mut g = |x: &[f64]| {
                let a = at(x);
                (p - a).norm() + (s - a).norm()
            };
            let starts: Vec<Vec<f64>> = [-1.0, 0.0, 1.0].iter().map(|&t| vec![t, 0.5 * (p.z + s.z)]).collect();
            let (x, len) = minimize_multistart(&mut g, &starts, &[0.5, 0.2 * zscale], 2, f64::INFINITY);
            let a = at(&x);
            zero_arc = Some((vec![Piece::Segment { from: p, to: a }, Piece::Segment { from: a, to: s }], len));
        }
        let mut starts = Vec::new();
        for &ta in &[-1.2, 0.0, 1.2] {
            for &tb in &[-1.2, 0.0, 1.2] {
                starts.push(vec![ta, p.z + (s.z - p.z) / 3.0, tb, p.z + 2.0 * (s.z - p.z) / 3.0]);
            }
        }
        let step = [0.5, 0.2 * zscale, 0.5, 0.2 * zscale];
        let bound = zero_arc.as_ref().map_or(f64::INFINITY, |z| z.1);
        let mut f = |x: &[f64]| self.objective(x);
        let (x, len) = minimize_multistart(&mut f, &starts, &step, 3, bound);
        match zero_arc {
            Some(z) if z.1 <= len => z,
            _ => (self.pieces(&x), len),
        }
    }
}

// =============================================================================================
// Double cylinder
// =============================================================================================

/// Two infinite cylinders U and V in a common frame (`*_axes` are the cylinder frame's x, y, z
/// unit vectors in common coordinates; the axis is the frame's z through `*_origin`); P and S in
/// the common frame. The family: P → Q (on U, visible from P with respect to U) → helix on U in
/// sgn(r_u)'s sense about U's +z → G → straight G → H entering neither cylinder → H (on V) →
/// helix on V in sgn(r_v)'s sense about V's +z → T (visible from S with respect to V) → S. Both
/// cylinders are contacted; either arc may be zero. Eight parameters (see
/// `DoubleCylinder::member`); the two conditions on GH (in U's cross-section (H − G)·G ≥ 0, in
/// V's (G − H)·H ≥ 0) carry an exact L1 penalty.
///
/// Not enforced (the paper assumes the cylinders do not interfere where the path touches them):
/// that PQ and the U-helix stay out of V, and the V-helix and TS out of U. The cylinders should
/// not intersect. Where the minimum has a zero arc (one cylinder touched at a single point),
/// expect about 1e-7 relative accuracy only (see the module documentation).
#[allow(clippy::too_many_arguments)]
pub fn brute_double_cylinder(
    u_origin: [f64; 3],
    u_axes: [[f64; 3]; 3],
    r_u: f64,
    v_origin: [f64; 3],
    v_axes: [[f64; 3]; 3],
    r_v: f64,
    p: [f64; 3],
    s: [f64; 3],
) -> f64 {
    match DoubleCylinder::new(u_origin, u_axes, r_u, v_origin, v_axes, r_v, p, s) {
        Some(dc) => dc.solve().1,
        None => f64::NAN,
    }
}

/// The double-cylinder family of `brute_double_cylinder`.
pub struct DoubleCylinder {
    pub ou: V3,
    pub ov: V3,
    pub mu: Matrix3<f64>,
    pub mv: Matrix3<f64>,
    pub ru: f64,
    pub rv: f64,
    pub su: f64,
    pub sv: f64,
    pub p: V3,
    pub s: V3,
    pu: V3,
    svv: V3,
    cp: f64,
    wp: f64,
    cs: f64,
    ws: f64,
}

/// A double-cylinder member: via points (common frame), the pieces' lengths (PQ, QG, GH, HT,
/// TS), the GH violations (lengths, ≥ 0) and the path as pieces.
#[derive(Clone, Debug)]
pub struct DoublePath {
    pub q: V3,
    pub g: V3,
    pub h: V3,
    pub t: V3,
    pub lengths: [f64; 5],
    pub viol: [f64; 2],
    pub pieces: Vec<Piece>,
}

impl DoubleCylinder {
    #[allow(clippy::too_many_arguments)]
    pub fn new(
        u_origin: [f64; 3],
        u_axes: [[f64; 3]; 3],
        r_u: f64,
        v_origin: [f64; 3],
        v_axes: [[f64; 3]; 3],
        r_v: f64,
        p: [f64; 3],
        s: [f64; 3],
    ) -> Option<DoubleCylinder> {
        let (ou, ov) = (v3(u_origin), v3(v_origin));
        let mu = Matrix3::from_columns(&[v3(u_axes[0]), v3(u_axes[1]), v3(u_axes[2])]);
        let mv = Matrix3::from_columns(&[v3(v_axes[0]), v3(v_axes[1]), v3(v_axes[2])]);
        let (p, s) = (v3(p), v3(s));
        let pu = mu.transpose() * (p - ou);
        let svv = mv.transpose() * (s - ov);
        let (ru, rv) = (r_u.abs(), r_v.abs());
        let (cp, wp) = window(ru, pu.x, pu.y)?;
        let (cs, ws) = window(rv, svv.x, svv.y)?;
        let (su, sv) = (if r_u < 0.0 { -1.0 } else { 1.0 }, if r_v < 0.0 { -1.0 } else { 1.0 });
        Some(DoubleCylinder { ou, ov, mu, mv, ru, rv, su, sv, p, s, pu, svv, cp, wp, cs, ws })
    }

    /// The member with parameters x = (t_Q, Q_z, c_U, b_U, c_V, b_V, t_T, T_z), heights in each
    /// cylinder's own frame. θ_Q = c_P + w_P sin t_Q. The U-helix has length ℓ_U = c_U² and
    /// elevation β_U = (π/2) sin b_U: it turns Δ_U = ℓ_U cos β_U / |r_u| ≥ 0 in sgn(r_u)'s sense
    /// and rises ℓ_U sin β_U, and G is its end. Likewise T from (t_T, T_z), and H = T moved back
    /// along the V-helix (c_V, b_V). Δ > 2π can occur but never wins (the same end points with
    /// Δ − 2π are shorter).
    pub fn member(&self, x: &[f64], with_pieces: bool) -> DoublePath {
        let (ru, rv) = (self.ru, self.rv);
        let tq = self.cp + self.wp * x[0].sin();
        let (lu, bu) = (x[2] * x[2], 0.5 * PI * x[3].sin());
        let du = self.su * lu * bu.cos() / ru;
        let q = V3::new(ru * tq.cos(), ru * tq.sin(), x[1]);
        let zg = x[1] + lu * bu.sin();
        let g = V3::new(ru * (tq + du).cos(), ru * (tq + du).sin(), zg);
        let tt = self.cs + self.ws * x[6].sin();
        let (lv, bv) = (x[4] * x[4], 0.5 * PI * x[5].sin());
        let dv = self.sv * lv * bv.cos() / rv;
        let t = V3::new(rv * tt.cos(), rv * tt.sin(), x[7]);
        let zh = x[7] - lv * bv.sin();
        let h = V3::new(rv * (tt - dv).cos(), rv * (tt - dv).sin(), zh);
        let g_c = self.ou + self.mu * g;
        let h_c = self.ov + self.mv * h;
        let h_in_u = self.mu.transpose() * (h_c - self.ou);
        let g_in_v = self.mv.transpose() * (g_c - self.ov);
        let viol_u = (-((h_in_u.x - g.x) * g.x + (h_in_u.y - g.y) * g.y) / ru).max(0.0);
        let viol_v = (-((g_in_v.x - h.x) * h.x + (g_in_v.y - h.y) * h.y) / rv).max(0.0);
        let (q_c, t_c) = (self.ou + self.mu * q, self.ov + self.mv * t);
        let pieces = if with_pieces {
            vec![
                Piece::Segment { from: self.p, to: q_c },
                Piece::Helix { origin: self.ou, axes: self.mu, r: ru, theta0: tq, dtheta: du, z0: x[1], z1: zg },
                Piece::Segment { from: g_c, to: h_c },
                Piece::Helix { origin: self.ov, axes: self.mv, r: rv, theta0: tt - dv, dtheta: dv, z0: zh, z1: x[7] },
                Piece::Segment { from: t_c, to: self.s },
            ]
        } else {
            Vec::new()
        };
        DoublePath {
            q: q_c,
            g: g_c,
            h: h_c,
            t: t_c,
            lengths: [(self.pu - q).norm(), lu, (g_c - h_c).norm(), lv, (self.svv - t).norm()],
            viol: [viol_u, viol_v],
            pieces,
        }
    }

    /// Penalised length of the member x.
    pub fn objective(&self, x: &[f64]) -> f64 {
        let m = self.member(x, false);
        m.lengths.iter().sum::<f64>() + PENALTY * (m.viol[0] + m.viol[1])
    }

    /// The family minimum (as a member) and its length.
    pub fn solve(&self) -> (DoublePath, f64) {
        // Initial heights: the closest points of the two axes (for nearly parallel axes, the
        // feet of the mid-point of PS on each axis).
        let (au, av) = (self.mu.column(2).into_owned(), self.mv.column(2).into_owned());
        let w0 = self.ou - self.ov;
        let b = au.dot(&av);
        let den = 1.0 - b * b;
        let (zu, zv) = if den > 1e-6 {
            let (d, e) = (au.dot(&w0), av.dot(&w0));
            ((b * e - d) / den, (e - b * d) / den)
        } else {
            let m = 0.5 * (self.p + self.s);
            (au.dot(&(m - self.ou)), av.dot(&(m - self.ov)))
        };
        // Arcs of 0 (a single contact point), short, medium and long on each cylinder.
        let mut starts = Vec::new();
        for &du in &[0.0, 0.5, 2.5, 4.5] {
            for &dv in &[0.0, 0.5, 2.5, 4.5] {
                let (cu, cv) = ((self.ru * du).sqrt(), (self.rv * dv).sqrt());
                starts.push(vec![0.0, 0.5 * (self.pu.z + zu), cu, 0.0, cv, 0.0, 0.0, 0.5 * (zv + self.svv.z)]);
            }
        }
        let scale = (self.p - self.s).norm().max(self.ru).max(self.rv);
        let (hu, hv) = (0.3 * self.ru.sqrt(), 0.3 * self.rv.sqrt());
        let step = [0.5, 0.2 * scale, hu, 0.5, hv, 0.5, 0.5, 0.2 * scale];
        let mut f = |x: &[f64]| self.objective(x);
        let (x, len) = minimize_multistart(&mut f, &starts, &step, 3, f64::INFINITY);
        (self.member(&x, true), len)
    }
}

// =============================================================================================
// Sphere-capped cylinder
// =============================================================================================

/// Penetration of the part of segment BS below z = 0 into the cylinder {x² + y² < rr², z ≤ 0}:
/// rr minus the least distance of that part from the axis, or 0.
fn below_seam_penetration(b: &V3, s: &V3, rr: f64) -> f64 {
    if s.z >= 0.0 && b.z >= 0.0 {
        return 0.0;
    }
    let (lo, hi) =
        if s.z < 0.0 { (if b.z > 0.0 { b.z / (b.z - s.z) } else { 0.0 }, 1.0) } else { (0.0, b.z / (b.z - s.z)) };
    let (c0, c1) = (b + (s - b) * lo, b + (s - b) * hi);
    let (dx, dy) = (c1.x - c0.x, c1.y - c0.y);
    let dd = dx * dx + dy * dy;
    let t = if dd > 0.0 { (-(c0.x * dx + c0.y * dy) / dd).clamp(0.0, 1.0) } else { 0.0 };
    (rr - (c0.x + t * dx).hypot(c0.y + t * dy)).max(0.0)
}

/// Sphere-capped cylinder: the solid is {x² + y² ≤ r², z ≤ 0} ∪ {|x| ≤ |r|}. The family of paths
/// contacting both sections (requires P_z ≤ 0): P → A on the cylinder part (angle in P's window;
/// PA lies in z ≤ 0, where the ball is inside the cylinder, so it stays out of the solid) →
/// helix in sgn(r)'s sense up to the seam point W (W_z = 0) → great-circle arc on the sphere
/// (the short way) from W to B → B → S, with B in the cap visible from S (so BS misses the
/// ball). Penalised exactly: B_z < 0 (the arc would run inside the cylinder part) and, for
/// S_z < 0, BS entering the cylinder part. Five parameters (see `CappedCylinder::path`).
///
/// A path with A = W (zero helix) or B = W (zero arc) belongs to the family, so where the
/// shortest path touches only one section the family minimum has a kink at the seam and is
/// longer than that path.
pub fn brute_capped_cylinder(r: f64, p: [f64; 3], s: [f64; 3]) -> f64 {
    match CappedCylinder::new(r, p, s) {
        Some(cc) => cc.solve().1,
        None => f64::NAN,
    }
}

/// The capped-cylinder family of `brute_capped_cylinder`.
pub struct CappedCylinder {
    pub rr: f64,
    pub sg: f64,
    pub p: V3,
    pub s: V3,
    cp: f64,
    wp: f64,
    cap: Cap,
}

/// A capped-cylinder member: via points, lengths (PA, AW, WB, BS), the penalised violations
/// (B below the seam, BS inside the cylinder part) and the path as pieces.
#[derive(Clone, Debug)]
pub struct CappedPath {
    pub a: V3,
    pub w: V3,
    pub b: V3,
    pub lengths: [f64; 4],
    pub viol: [f64; 2],
    pub pieces: Vec<Piece>,
}

impl CappedCylinder {
    pub fn new(r: f64, p: [f64; 3], s: [f64; 3]) -> Option<CappedCylinder> {
        let rr = r.abs();
        let (p, s) = (v3(p), v3(s));
        if p.z > 0.0 || (s.z < 0.0 && s.x.hypot(s.y) < rr * (1.0 - 1e-12)) {
            return None;
        }
        let (cp, wp) = window(rr, p.x, p.y)?;
        let cap = Cap::new(rr, &s)?;
        Some(CappedCylinder { rr, sg: if r < 0.0 { -1.0 } else { 1.0 }, p, s, cp, wp, cap })
    }

    /// Member x = (t_A, c, b, t_B, φ_B): θ_A = c_P + w_P sin t_A; the helix has length ℓ = c² and
    /// elevation β = (π/4)(1 + sin b) ∈ [0, π/2], so it turns Δ = ℓ cos β / |r| in sgn(r)'s sense
    /// and A_z = −ℓ sin β; B = cap_S(t_B, φ_B).
    ///
    /// With x = (t_A, c, b) only, the member of the sub-family B = W (no arc: the path leaves
    /// the body at the seam), where W's visibility from S (W·S ≥ r²) and, for S_z < 0, WS missing
    /// the cylinder part are penalised. It is solved on its own because the arc length
    /// |r|·angle(W, B) has a cone point at B = W, a kink Nelder-Mead converges to slowly; that
    /// is where the shortest path would rather leave the cylinder below the seam.
    pub fn path(&self, x: &[f64], with_pieces: bool) -> CappedPath {
        let rr = self.rr;
        let ta = self.cp + self.wp * x[0].sin();
        let l = x[1] * x[1];
        let beta = 0.25 * PI * (1.0 + x[2].sin());
        let dth = self.sg * l * beta.cos() / rr;
        let za = -l * beta.sin();
        let a = V3::new(rr * ta.cos(), rr * ta.sin(), za);
        let w = V3::new(rr * (ta + dth).cos(), rr * (ta + dth).sin(), 0.0);
        let seam_exit = x.len() == 3;
        let b = if seam_exit { w } else { self.cap.point(x[3], x[4]) };
        let viol = if seam_exit {
            [((rr * rr - w.dot(&self.s)) / rr).max(0.0), below_seam_penetration(&w, &self.s, rr)]
        } else {
            [(-b.z).max(0.0), below_seam_penetration(&b, &self.s, rr)]
        };
        let pieces = if with_pieces {
            vec![
                Piece::Segment { from: self.p, to: a },
                Piece::Helix {
                    origin: V3::zeros(),
                    axes: Matrix3::identity(),
                    r: rr,
                    theta0: ta,
                    dtheta: dth,
                    z0: za,
                    z1: 0.0,
                },
                Piece::Arc { from: w, to: b },
                Piece::Segment { from: b, to: self.s },
            ]
        } else {
            Vec::new()
        };
        CappedPath {
            a,
            w,
            b,
            lengths: [(self.p - a).norm(), l, rr * angle_between(&w, &b), (self.s - b).norm()],
            viol,
            pieces,
        }
    }

    /// Penalised length of member x.
    pub fn objective(&self, x: &[f64]) -> f64 {
        let m = self.path(x, false);
        m.lengths.iter().sum::<f64>() + PENALTY * (m.viol[0] + m.viol[1])
    }

    /// The family minimum (as a member) and its length: the better of the whole family and
    /// its sub-family B = W.
    pub fn solve(&self) -> (CappedPath, f64) {
        let rr = self.rr;
        let (mut starts, mut exit_starts) = (Vec::new(), Vec::new());
        for &d in &[0.3, 1.5, 3.0, 4.5] {
            let c = (rr * d + 0.5 * (-self.p.z)).sqrt();
            exit_starts.push(vec![0.0, c, 0.0]);
            for k in 0..4 {
                starts.push(vec![0.0, c, 0.0, 1.0, k as f64 * PI / 2.0]);
            }
        }
        let step = [0.5, 0.3 * rr.sqrt(), 0.5, 0.4, 0.6];
        let mut f = |x: &[f64]| self.objective(x);
        let (x, len) = minimize_multistart(&mut f, &starts, &step, 3, f64::INFINITY);
        let (xe, len_e) = minimize_multistart(&mut f, &exit_starts, &step[..3], 2, len);
        if len_e < len {
            (self.path(&xe, true), len_e)
        } else {
            (self.path(&x, true), len)
        }
    }
}
