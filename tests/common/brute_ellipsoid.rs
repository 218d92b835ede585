//! Brute-force oracle: shortest path between two points outside an ellipsoid.
//!
//! The solid is E = { x²/a² + y²/b² + z²/c² < 1 }.  The shortest path from P to S that
//! never enters E (a string pulled taut over a convex bone) is either the segment PS, or
//! P → T1 (straight, tangent) → surface geodesic T1 → T2 → S (straight, tangent).
//!
//! # Method (a discretised path; no geodesic ODE shooting anywhere)
//!
//! The wrapped part is a polyline of N chords whose N+1 nodes X_0..X_N all lie on the
//! surface; P is joined to X_0 and X_N to S by straight segments.  Minimising the plain sum
//! of chord lengths is ill-posed (an inscribed polygon gets shorter when its nodes bunch up,
//! so its minimum degenerates into one chord through the body), so we minimise
//!
//! ```text
//!     F(X) = |P - X_0| + sqrt(N * Σ |X_{i+1} - X_i|²) + |X_N - S|
//! ```
//!
//! By Cauchy–Schwarz sqrt(N Σ c_i²) ≥ Σ c_i with equality iff all chords are equal, so the
//! middle term is the discrete-energy form of the length: its minimisers have (nearly)
//! equal chords, and it then equals the chord sum.  The end segments must not cut through
//! the body, so X_0 is constrained to be visible from P (P·QX_0 ≥ 1, Q = diag(1/a², ...)),
//! likewise X_N from S.  At the discrete optimum the constraint is inactive: X_0 sits about
//! half a chord before the true tangent point, on the visible side (P is then nearly on the
//! extension of the first chord).  While iterating, an end node may sit on its horizon; it
//! is then handled as in projected Newton (coordinate across the horizon frozen when the
//! descent points into the hidden side, trial points projected back onto the horizon).
//! A P (or S) with |P|²_Q - 1 ≤ 1e-9 is snapped onto the surface along the normal and
//! becomes a fixed node X_0 = P (the length changes by O(1e-9^1.5)).
//!
//! # Error and extrapolation
//!
//! With h the actual rms chord of the optimum, F_N = L + C2 h² + C3 h³ + O(h⁴).  On a sphere
//! C3 = 0 (for a circle of radius R wrapped by Φ, F_N - L = -RΦα²/24 + O(α⁴), α the step
//! angle).  On a general ellipsoid the chords of the energy minimiser vary by O(h²) along
//! the path, which shifts the free end nodes by O(h) relative to half a chord, and this
//! gives a genuine h³ term (observed: differences of two-level extrapolations shrink by 8
//! per doubling; with both ends fixed they shrink by 16).  The result is therefore the
//! three-level fit of (F, h) at N/4, N/2, N in the basis {1, h², h³}, residual O(h⁴).
//!
//! # Minimiser
//!
//! Riemannian Newton on the product of surfaces: two tangent-plane coordinates per free node
//! (re-centred every iteration, radial retraction), exact Riemannian Hessian (projected
//! Euclidean Hessian + Weingarten term -(n·∇F) TᵀQT/|QX|).  The Hessian is block tridiagonal
//! (2×2 blocks) minus one rank-one term (from the square root); it is solved by block LDLᵀ +
//! Sherman–Morrison in O(N).  Globalised with Levenberg–Marquardt damping; steps are accepted
//! on a decrease of F computed from differences (accurate far below the rounding level of F,
//! which matters for tiny wraps near tangency).  Converged when the Newton decrement is below
//! 1e-14·F.
//!
//! # Global minimum
//!
//! Initial paths come from `nplanes` (default 24) half-planes bounded by the line PS and
//! rotated about it.  In each half-plane the section of E is an ellipse and the 2-D taut
//! string on that side (tangent from P, elliptic arc, tangent to S) is the initial path.  Every
//! start is minimised at N = 32; distinct local minima within 5 % of the best (at most 4) are
//! refined by doubling N (midpoint insertion) up to `n_fine`, and the smallest extrapolated
//! length wins.
//!
//! # Limitations
//!
//! Nodes are equally spaced, so the residual error grows like (κ_max h)⁴ where the path
//! crosses strongly curved regions (e.g. the rim of a flat oblate ellipsoid with radii
//! (3, 3, 0.3): ~4e-9 relative at the default N).  Cost: a few ms per call optimised, a few
//! tens of ms unoptimised; mostly the 24 coarse starts.

#![allow(dead_code)]
// `!(a < b)` is meant: a NaN must take the "not accepted" branch.
#![allow(clippy::neg_cmp_op_on_partial_ord, clippy::type_complexity)]

use std::f64::consts::PI;

pub type V3 = [f64; 3];
type M2 = [[f64; 2]; 2];
type W2 = [f64; 2];

/// Default number of chords at the finest level (levels N/4, N/2, N are extrapolated).
pub const DEFAULT_N: usize = 1024;
/// Default number of half-planes (rotated about PS) giving initial paths.
pub const DEFAULT_PLANES: usize = 24;
/// Coarse level at which all starts are minimised.
const N_COARSE: usize = 32;
/// |x|²_Q - 1 below which a point is treated as lying on the surface.
const ON_SURFACE_TOL: f64 = 1e-9;

/// Shortest length from p to s outside the ellipsoid with semi-axes radii, by a dense discretised path.
/// Returns None if p or s is strictly inside the ellipsoid (beyond 1e-12 relative).
pub fn brute_ellipsoid_length(radii: [f64; 3], p: [f64; 3], s: [f64; 3]) -> Option<f64> {
    brute_ellipsoid_length_n(radii, p, s, DEFAULT_N)
}

/// Same as [`brute_ellipsoid_length`] with the finest number of chords `n_fine`
/// (rounded up to 32·2^k, at least 128).  The refinement cost is linear in n_fine (on top of
/// a fixed cost for the coarse global search); the residual error scales like n_fine⁻⁴.
/// n_fine = 512 is about 1.5x cheaper than the default 1024 and still ~1e-9 accurate on
/// moderate shapes.
pub fn brute_ellipsoid_length_n(radii: [f64; 3], p: [f64; 3], s: [f64; 3], n_fine: usize) -> Option<f64> {
    brute_ellipsoid_detail(radii, p, s, n_fine, DEFAULT_PLANES).map(|d| d.length)
}

/// Full result, for diagnostics.
#[derive(Clone, Debug)]
pub struct BruteDetail {
    /// Extrapolated shortest length.
    pub length: f64,
    /// True if the segment PS does not enter E (length = |PS|).
    pub straight: bool,
    /// For the winning candidate: (N chords, discrete minimum F_N, rms chord h) per level.
    pub levels: Vec<(usize, f64, f64)>,
    /// Surface nodes X_0..X_N of the winning candidate at the finest level.
    pub nodes: Vec<V3>,
    /// Extrapolated lengths of all refined candidates (distinct local minima).
    pub candidates: Vec<f64>,
    /// P and S as used (snapped onto the surface if they were within tolerance of it).
    pub p_used: V3,
    pub s_used: V3,
    pub p_fixed: bool,
    pub s_fixed: bool,
    /// Visibility margins P·QX_0 - 1 and S·QX_N - 1 of the final end nodes (0 = on the
    /// horizon, i.e. the constraint is active; NaN for a fixed end).
    pub end_margin: [f64; 2],
}

// ---------------------------------------------------------------------------------------
// small vector helpers

#[inline]
fn add(a: V3, b: V3) -> V3 {
    [a[0] + b[0], a[1] + b[1], a[2] + b[2]]
}
#[inline]
fn sub(a: V3, b: V3) -> V3 {
    [a[0] - b[0], a[1] - b[1], a[2] - b[2]]
}
#[inline]
fn scl(a: V3, k: f64) -> V3 {
    [a[0] * k, a[1] * k, a[2] * k]
}
#[inline]
fn dot(a: V3, b: V3) -> f64 {
    a[0] * b[0] + a[1] * b[1] + a[2] * b[2]
}
#[inline]
fn norm(a: V3) -> f64 {
    dot(a, a).sqrt()
}
#[inline]
fn cross(a: V3, b: V3) -> V3 {
    [a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]]
}
#[inline]
fn unit(a: V3) -> V3 {
    scl(a, 1.0 / norm(a))
}

/// Orthonormal basis (t1, t2) of the plane orthogonal to the unit vector n.
fn tangent_basis(n: V3) -> (V3, V3) {
    let (x, y, z) = (n[0].abs(), n[1].abs(), n[2].abs());
    let a = if x <= y && x <= z {
        [1.0, 0.0, 0.0]
    } else if y <= z {
        [0.0, 1.0, 0.0]
    } else {
        [0.0, 0.0, 1.0]
    };
    let t1 = unit(cross(n, a));
    let t2 = cross(n, t1);
    (t1, t2)
}

// ---------------------------------------------------------------------------------------
// problem data

struct Prob {
    /// q_i = 1 / radius_i²
    q: V3,
    rmin: f64,
    p: V3,
    s: V3,
    p_fixed: bool,
    s_fixed: bool,
}

impl Prob {
    #[inline]
    fn qdot(&self, a: V3, b: V3) -> f64 {
        self.q[0] * a[0] * b[0] + self.q[1] * a[1] * b[1] + self.q[2] * a[2] * b[2]
    }
    #[inline]
    fn qx(&self, x: V3) -> V3 {
        [self.q[0] * x[0], self.q[1] * x[1], self.q[2] * x[2]]
    }
    /// Radial retraction onto the surface.
    #[inline]
    fn project(&self, x: V3) -> V3 {
        scl(x, 1.0 / self.qdot(x, x).sqrt())
    }
    /// Is the segment from the surface point x to `from` outside the open solid?
    /// For x on the surface, (from - x)·Qx = from·Qx - 1, so the visible region is the
    /// half-space on the outer side of the polar plane of `from`.
    fn visible(&self, from: V3, x: V3) -> bool {
        self.qdot(from, x) - 1.0 >= -1e-12
    }
    /// If the surface point x is not visible from `from`, move it onto the horizon
    /// {from·Qx = 1} ∩ surface (Gauss–Newton with minimal-norm steps in the span of the
    /// two constraint normals; quadratically convergent, the two sets meet transversally).
    fn clamp_visible(&self, from: V3, x: V3) -> V3 {
        if self.qdot(from, x) >= 1.0 {
            return x;
        }
        let m = self.qx(from);
        let mut y = x;
        for _ in 0..20 {
            let r1 = self.qdot(y, y) - 1.0;
            let r2 = dot(m, y) - 1.0;
            if r1.abs() < 1e-15 && r2.abs() < 1e-15 {
                break;
            }
            let gq = self.qx(y);
            // d = a·Qy + b·m with 2 Qy·d = -r1, m·d = -r2
            let (a11, a12, a22) = (2.0 * dot(gq, gq), 2.0 * dot(gq, m), dot(m, m));
            let (a21, det) = (dot(gq, m), 2.0 * dot(gq, gq) * dot(m, m) - 2.0 * dot(gq, m) * dot(gq, m));
            let a = (-r1 * a22 + r2 * a12) / det;
            let b = (-r2 * a11 + r1 * a21) / det;
            y = add(y, add(scl(gq, a), scl(m, b)));
        }
        let y = self.project(y);
        if self.qdot(from, y) >= 1.0 - 1e-13 {
            y
        } else {
            x
        }
    }
    /// F(y) - F(x), computed from differences so that it stays accurate when the change is
    /// far below the rounding level of F itself (needed for tiny wraps near tangency).
    fn eval_delta(&self, x: &[V3], y: &[V3]) -> f64 {
        let n = x.len() - 1;
        let (mut e, mut de) = (0.0, 0.0);
        for i in 0..n {
            let a = sub(x[i + 1], x[i]);
            let b = sub(y[i + 1], y[i]);
            e += dot(a, a);
            de += dot(sub(b, a), add(b, a));
        }
        let s0 = (n as f64 * e).sqrt();
        let s1 = (n as f64 * (e + de)).sqrt();
        let mut df = n as f64 * de / (s0 + s1);
        // |y - t| - |x - t| = (y - x)·(y + x - 2t) / (|y - t| + |x - t|)
        let dd = |xa: V3, ya: V3, t: V3| {
            dot(sub(ya, xa), sub(add(ya, xa), scl(t, 2.0))) / (norm(sub(ya, t)) + norm(sub(xa, t)))
        };
        if !self.p_fixed {
            df += dd(x[0], y[0], self.p);
        }
        if !self.s_fixed {
            df += dd(x[n], y[n], self.s);
        }
        df
    }
    fn valid(&self, x: &[V3]) -> bool {
        let n = x.len() - 1;
        (self.p_fixed || self.visible(self.p, x[0])) && (self.s_fixed || self.visible(self.s, x[n]))
    }
    /// Objective F and energy E = Σ|ΔX|².
    fn eval(&self, x: &[V3]) -> (f64, f64) {
        let n = x.len() - 1;
        let mut e = 0.0;
        for i in 0..n {
            let d = sub(x[i + 1], x[i]);
            e += dot(d, d);
        }
        let mut f = (n as f64 * e).sqrt();
        if !self.p_fixed {
            f += norm(sub(x[0], self.p));
        }
        if !self.s_fixed {
            f += norm(sub(x[n], self.s));
        }
        (f, e)
    }
}

/// Snap a point within tolerance onto the surface along the (approximate) normal.
fn snap_to_surface(q: V3, x: V3) -> V3 {
    let g = q[0] * x[0] * x[0] + q[1] * x[1] * x[1] + q[2] * x[2] * x[2] - 1.0;
    let n = [q[0] * x[0], q[1] * x[1], q[2] * x[2]];
    // one Newton step of g along ∇g = 2 Q x (residual O(g²)), then exact radial fix-up
    let y = sub(x, scl(n, g / (2.0 * dot(n, n))));
    let l = (q[0] * y[0] * y[0] + q[1] * y[1] * y[1] + q[2] * y[2] * y[2]).sqrt();
    scl(y, 1.0 / l)
}

// ---------------------------------------------------------------------------------------
// 2x2 and block-tridiagonal linear algebra

#[inline]
fn m2_mul(a: &M2, b: &M2) -> M2 {
    [
        [a[0][0] * b[0][0] + a[0][1] * b[1][0], a[0][0] * b[0][1] + a[0][1] * b[1][1]],
        [a[1][0] * b[0][0] + a[1][1] * b[1][0], a[1][0] * b[0][1] + a[1][1] * b[1][1]],
    ]
}
#[inline]
fn m2_tmul(a: &M2, b: &M2) -> M2 {
    // aᵀ b
    [
        [a[0][0] * b[0][0] + a[1][0] * b[1][0], a[0][0] * b[0][1] + a[1][0] * b[1][1]],
        [a[0][1] * b[0][0] + a[1][1] * b[1][0], a[0][1] * b[0][1] + a[1][1] * b[1][1]],
    ]
}
#[inline]
fn m2_vec(a: &M2, v: W2) -> W2 {
    [a[0][0] * v[0] + a[0][1] * v[1], a[1][0] * v[0] + a[1][1] * v[1]]
}
#[inline]
fn m2_tvec(a: &M2, v: W2) -> W2 {
    [a[0][0] * v[0] + a[1][0] * v[1], a[0][1] * v[0] + a[1][1] * v[1]]
}
/// Inverse of a symmetric 2x2 matrix, None unless positive definite.
fn m2_inv_pd(a: &M2) -> Option<M2> {
    let o = 0.5 * (a[0][1] + a[1][0]);
    let det = a[0][0] * a[1][1] - o * o;
    if !(a[0][0] > 0.0 && det > 0.0 && det.is_finite()) {
        return None;
    }
    Some([[a[1][1] / det, -o / det], [-o / det, a[0][0] / det]])
}

/// Block LDLᵀ of a symmetric block-tridiagonal matrix: diagonal blocks d[j] + shift·I,
/// upper blocks b[j] = H_{j,j+1}.  None unless positive definite.
struct BlockFact {
    sinv: Vec<M2>,
    c: Vec<M2>,
}

fn block_factor(d: &[M2], b: &[M2], shift: f64) -> Option<BlockFact> {
    let m = d.len();
    let mut sinv: Vec<M2> = Vec::with_capacity(m);
    let mut c: Vec<M2> = Vec::with_capacity(m);
    for j in 0..m {
        let mut s = d[j];
        s[0][0] += shift;
        s[1][1] += shift;
        if j > 0 {
            let t = m2_tmul(&b[j - 1], &c[j - 1]);
            for r in 0..2 {
                for k in 0..2 {
                    s[r][k] -= t[r][k];
                }
            }
        }
        let si = m2_inv_pd(&s)?;
        if j + 1 < m {
            c.push(m2_mul(&si, &b[j]));
        }
        sinv.push(si);
    }
    Some(BlockFact { sinv, c })
}

fn block_solve(f: &BlockFact, r: &[W2]) -> Vec<W2> {
    let m = r.len();
    let mut z = r.to_vec();
    for j in 1..m {
        let t = m2_tvec(&f.c[j - 1], z[j - 1]);
        z[j] = [z[j][0] - t[0], z[j][1] - t[1]];
    }
    let mut x = vec![[0.0; 2]; m];
    x[m - 1] = m2_vec(&f.sinv[m - 1], z[m - 1]);
    for j in (0..m - 1).rev() {
        let a = m2_vec(&f.sinv[j], z[j]);
        let b = m2_vec(&f.c[j], x[j + 1]);
        x[j] = [a[0] - b[0], a[1] - b[1]];
    }
    x
}

fn wdot(a: &[W2], b: &[W2]) -> f64 {
    a.iter().zip(b).map(|(x, y)| x[0] * y[0] + x[1] * y[1]).sum()
}

// ---------------------------------------------------------------------------------------
// the minimiser

/// Minimise F over the free nodes of x (in place).  Returns the converged F, or None if the
/// iteration failed (the candidate is then discarded).
fn minimise(prob: &Prob, x: &mut Vec<V3>) -> Option<f64> {
    let n = x.len() - 1;
    let nf = n as f64;
    let k0 = if prob.p_fixed { 1 } else { 0 };
    let k1 = if prob.s_fixed { n - 1 } else { n };
    if k1 < k0 {
        return None;
    }
    let m = k1 + 1 - k0;
    let (mut f, mut e) = prob.eval(x);
    let mut mu = 0.0f64;
    let max_step = 0.25 * prob.rmin;

    let mut tb: Vec<(V3, V3)> = vec![([0.0; 3], [0.0; 3]); m];
    let mut g: Vec<W2> = vec![[0.0; 2]; m];
    let mut v: Vec<W2> = vec![[0.0; 2]; m];
    let mut dg: Vec<M2> = vec![[[0.0; 2]; 2]; m];
    let mut bo: Vec<M2> = vec![[[0.0; 2]; 2]; m.saturating_sub(1)];
    let mut frozen: Vec<bool> = vec![false; m];

    for _iter in 0..400 {
        let sl = (nf * e).sqrt();
        let w = nf / sl;
        let rs = 1.0 / sl.sqrt();
        // gradient and Hessian blocks in local tangent coordinates
        for j in 0..m {
            let k = k0 + j;
            let xk = x[k];
            let qx = prob.qx(xk);
            let qn = norm(qx);
            let nrm = scl(qx, 1.0 / qn);
            // at a free end lying on its horizon, use t2 = direction of increasing visibility
            let horizon_of = if k == 0 && !prob.p_fixed {
                Some(prob.p)
            } else if k == n && !prob.s_fixed {
                Some(prob.s)
            } else {
                None
            };
            let mut on_horizon = false;
            let (t1, t2) = match horizon_of {
                Some(from) if prob.qdot(from, xk) - 1.0 <= 1e-10 => {
                    let mq = prob.qx(from);
                    let mt = sub(mq, scl(nrm, dot(mq, nrm)));
                    on_horizon = true;
                    let t2 = unit(mt);
                    (cross(t2, nrm), t2)
                }
                _ => tangent_basis(nrm),
            };
            tb[j] = (t1, t2);
            let mut gs = [0.0; 3];
            let mut nb = 0.0;
            if k > 0 {
                gs = add(gs, scl(sub(xk, x[k - 1]), w));
                nb += 1.0;
            }
            if k < n {
                gs = add(gs, scl(sub(xk, x[k + 1]), w));
                nb += 1.0;
            }
            let mut gf = gs;
            let mut h: M2 = [[nb * w, 0.0], [0.0, nb * w]];
            let end_term = |target: V3, gf: &mut V3, h: &mut M2| {
                let d = sub(xk, target);
                let dl = norm(d);
                let u = scl(d, 1.0 / dl);
                *gf = add(*gf, u);
                let a = [dot(t1, u), dot(t2, u)];
                h[0][0] += (1.0 - a[0] * a[0]) / dl;
                h[0][1] += -a[0] * a[1] / dl;
                h[1][0] += -a[0] * a[1] / dl;
                h[1][1] += (1.0 - a[1] * a[1]) / dl;
            };
            if k == 0 && !prob.p_fixed {
                end_term(prob.p, &mut gf, &mut h);
            }
            if k == n && !prob.s_fixed {
                end_term(prob.s, &mut gf, &mut h);
            }
            // Weingarten term: -(n·∇F) * (Tᵀ Q T)/|Qx|
            let lam = dot(nrm, gf) / qn;
            let k00 = prob.qdot(t1, t1);
            let k01 = prob.qdot(t1, t2);
            let k11 = prob.qdot(t2, t2);
            h[0][0] -= lam * k00;
            h[0][1] -= lam * k01;
            h[1][0] -= lam * k01;
            h[1][1] -= lam * k11;
            dg[j] = h;
            g[j] = [dot(t1, gf), dot(t2, gf)];
            v[j] = [dot(t1, gs) * rs, dot(t2, gs) * rs];
            // projected Newton (Bertsekas): on the horizon with descent pointing into the
            // hidden side, freeze the coordinate across the horizon
            frozen[j] = on_horizon && g[j][1] > 0.0;
        }
        for j in 0..m.saturating_sub(1) {
            let (a1, a2) = tb[j];
            let (b1, b2) = tb[j + 1];
            bo[j] = [[-w * dot(a1, b1), -w * dot(a1, b2)], [-w * dot(a2, b1), -w * dot(a2, b2)]];
        }
        for j in [0, m - 1] {
            if frozen[j] {
                g[j][1] = 0.0;
                v[j][1] = 0.0;
                dg[j] = [[dg[j][0][0], 0.0], [0.0, w]];
                if j + 1 < m {
                    bo[j][1] = [0.0, 0.0];
                }
                if j > 0 {
                    bo[j - 1][0][1] = 0.0;
                    bo[j - 1][1][1] = 0.0;
                }
            }
        }
        let neg_g: Vec<W2> = g.iter().map(|a| [-a[0], -a[1]]).collect();

        // Levenberg–Marquardt loop: find a step that decreases F
        let mut tries = 0;
        loop {
            tries += 1;
            if mu > 1e12 || tries > 200 {
                return None;
            }
            let bump = |mu: f64| if mu == 0.0 { 1e-6 } else { mu * 4.0 };
            let fact = match block_factor(&dg, &bo, mu * w) {
                Some(f) => f,
                None => {
                    mu = bump(mu);
                    continue;
                }
            };
            // (A - v vᵀ) δ = -g  by Sherman–Morrison
            let y = block_solve(&fact, &neg_g);
            let z = block_solve(&fact, &v);
            let vz = wdot(&v, &z);
            if !(1.0 - vz > 1e-13) {
                mu = bump(mu);
                continue;
            }
            let coef = wdot(&v, &y) / (1.0 - vz);
            let delta: Vec<W2> = y.iter().zip(&z).map(|(a, b)| [a[0] + coef * b[0], a[1] + coef * b[1]]).collect();
            let gd = wdot(&g, &delta);
            let dd = wdot(&delta, &delta);
            let pred = -0.5 * gd + 0.5 * mu * w * dd;
            let big = delta.iter().any(|d| !(d[0] * d[0] + d[1] * d[1] <= max_step * max_step));
            if big {
                mu = bump(mu);
                continue;
            }
            let mut xt = x.clone();
            for j in 0..m {
                let (t1, t2) = tb[j];
                let k = k0 + j;
                xt[k] = prob.project(add(x[k], add(scl(t1, delta[j][0]), scl(t2, delta[j][1]))));
            }
            // keep the end segments outside the solid (projected step)
            if !prob.p_fixed {
                xt[0] = prob.clamp_visible(prob.p, xt[0]);
            }
            if !prob.s_fixed {
                xt[n] = prob.clamp_visible(prob.s, xt[n]);
            }
            let ok = prob.valid(&xt);
            let df = prob.eval_delta(x, &xt);
            let converged = mu <= 1e-6 && pred <= 1e-14 * f.abs().max(1e-300);
            if converged {
                if ok && df <= 0.0 {
                    *x = xt;
                    return Some(prob.eval(x).0);
                }
                return Some(f);
            }
            if ok && df < 0.0 {
                let ratio = -df / pred;
                *x = xt;
                let fe = prob.eval(x);
                f = fe.0;
                e = fe.1;
                if ratio > 0.75 {
                    mu /= 4.0;
                    if mu < 1e-9 {
                        mu = 0.0;
                    }
                } else if ratio < 0.25 {
                    mu = (mu * 2.0).max(1e-6);
                }
                break;
            }
            mu = bump(mu);
        }
    }
    None
}

/// Insert surface midpoints: N chords -> 2N chords.
fn refine(prob: &Prob, x: &[V3]) -> Vec<V3> {
    let mut y = Vec::with_capacity(2 * x.len() - 1);
    for i in 0..x.len() - 1 {
        y.push(x[i]);
        y.push(prob.project(scl(add(x[i], x[i + 1]), 0.5)));
    }
    y.push(x[x.len() - 1]);
    y
}

fn rms_chord(x: &[V3]) -> f64 {
    let n = x.len() - 1;
    let mut e = 0.0;
    for i in 0..n {
        let d = sub(x[i + 1], x[i]);
        e += dot(d, d);
    }
    (e / n as f64).sqrt()
}

/// Three-level extrapolation F = F∞ + C2 h² + C3 h³ (levels (n, F, h), any order).
/// The h³ term is present whenever the curvature varies along the path (see module doc).
pub fn richardson3(a: (usize, f64, f64), b: (usize, f64, f64), c: (usize, f64, f64)) -> f64 {
    let hs = a.2.min(b.2).min(c.2);
    // rows [1, t², t³ | F] with t = h / h_min (well scaled)
    let mut m = [[0.0f64; 4]; 3];
    for (r, l) in [a, b, c].iter().enumerate() {
        let t = l.2 / hs;
        m[r] = [1.0, t * t, t * t * t, l.1];
    }
    // subtract the first row to eliminate F∞, then solve the 2x2 for C2, C3
    let r1 = [m[1][1] - m[0][1], m[1][2] - m[0][2], m[1][3] - m[0][3]];
    let r2 = [m[2][1] - m[0][1], m[2][2] - m[0][2], m[2][3] - m[0][3]];
    let det = r1[0] * r2[1] - r1[1] * r2[0];
    if det.abs() <= 1e-300 {
        return richardson(b, c);
    }
    let c2 = (r1[2] * r2[1] - r1[1] * r2[2]) / det;
    let c3 = (r1[0] * r2[2] - r1[2] * r2[0]) / det;
    m[0][3] - c2 * m[0][1] - c3 * m[0][2]
}

/// Richardson extrapolation F = F∞ + C h² from two levels (n, F, h).
pub fn richardson(a: (usize, f64, f64), b: (usize, f64, f64)) -> f64 {
    let (h1, h2) = (a.2 * a.2, b.2 * b.2);
    if (h1 - h2).abs() <= 1e-300 {
        return b.1;
    }
    (h1 * b.1 - h2 * a.1) / (h1 - h2)
}

// ---------------------------------------------------------------------------------------
// initial paths from plane sections

/// Initial path in the half-plane {P + u e + t vdir, t ≥ 0}: the 2-D taut string around the
/// elliptic section of E on that side, sampled with n chords of equal length.
fn initial_path(prob: &Prob, vdir: V3, n: usize) -> Option<Vec<V3>> {
    let p = prob.p;
    let ps = sub(prob.s, p);
    let len = norm(ps);
    let e = scl(ps, 1.0 / len);
    // section: [u t] M [u t]ᵀ + 2 b·[u t] + c0 = 0
    let m00 = prob.qdot(e, e);
    let m01 = prob.qdot(e, vdir);
    let m11 = prob.qdot(vdir, vdir);
    let b0 = prob.qdot(e, p);
    let b1 = prob.qdot(vdir, p);
    let c0 = prob.qdot(p, p) - 1.0;
    let det = m00 * m11 - m01 * m01;
    let z0 = [-(m11 * b0 - m01 * b1) / det, -(m00 * b1 - m01 * b0) / det];
    let q0 = c0 + b0 * z0[0] + b1 * z0[1];
    if !(q0 < 0.0) {
        return None;
    }
    let ang = 0.5 * (2.0 * m01).atan2(m00 - m11);
    let r1 = [ang.cos(), ang.sin()];
    let r2 = [-ang.sin(), ang.cos()];
    let rq = |r: W2| m00 * r[0] * r[0] + 2.0 * m01 * r[0] * r[1] + m11 * r[1] * r[1];
    let rho1 = (-q0 / rq(r1)).sqrt();
    let rho2 = (-q0 / rq(r2)).sqrt();
    let zf = |th: f64| -> W2 {
        let (c, s) = (th.cos() * rho1, th.sin() * rho2);
        [z0[0] + c * r1[0] + s * r2[0], z0[1] + c * r1[1] + s * r2[1]]
    };
    // in normalised coordinates the section is the unit circle
    let to_w = |z: W2| -> W2 {
        let d = [z[0] - z0[0], z[1] - z0[1]];
        [(r1[0] * d[0] + r1[1] * d[1]) / rho1, (r2[0] * d[0] + r2[1] * d[1]) / rho2]
    };
    let tangent_theta = |zp: W2, fixed: bool| -> f64 {
        let wp = to_w(zp);
        let r = (wp[0] * wp[0] + wp[1] * wp[1]).sqrt();
        let base = wp[1].atan2(wp[0]);
        let a = if fixed || r <= 1.0 { 0.0 } else { (1.0 / r).acos() };
        let (ta, tb) = (base + a, base - a);
        if zf(ta)[1] >= zf(tb)[1] {
            ta
        } else {
            tb
        }
    };
    let th_p = tangent_theta([0.0, 0.0], prob.p_fixed);
    let th_s = tangent_theta([len, 0.0], prob.s_fixed);
    let dplus = (th_s - th_p).rem_euclid(2.0 * PI);
    let dminus = dplus - 2.0 * PI;
    let min_t = |d: f64| (1..64).map(|i| zf(th_p + d * i as f64 / 64.0)[1]).fold(f64::INFINITY, f64::min);
    let dth = if min_t(dplus) >= min_t(dminus) { dplus } else { dminus };
    let to3 = |z: W2| add(p, add(scl(e, z[0]), scl(vdir, z[1])));
    // dense sampling, then equal arc length
    let k = 64 * n;
    let mut cum = Vec::with_capacity(k + 1);
    cum.push(0.0);
    let mut prev = to3(zf(th_p));
    for i in 1..=k {
        let y = to3(zf(th_p + dth * i as f64 / k as f64));
        let l = cum[i - 1] + norm(sub(y, prev));
        cum.push(l);
        prev = y;
    }
    let total = cum[k];
    let mut x = Vec::with_capacity(n + 1);
    let mut i = 0;
    for j in 0..=n {
        let target = total * j as f64 / n as f64;
        while i + 1 < k && cum[i + 1] < target {
            i += 1;
        }
        let frac = if cum[i + 1] > cum[i] { ((target - cum[i]) / (cum[i + 1] - cum[i])).clamp(0.0, 1.0) } else { 0.0 };
        let th = th_p + dth * (i as f64 + frac) / k as f64;
        x.push(prob.project(to3(zf(th))));
    }
    if prob.p_fixed {
        x[0] = prob.p;
    }
    if prob.s_fixed {
        x[n] = prob.s;
    }
    Some(x)
}

// ---------------------------------------------------------------------------------------
// driver

/// Full computation.  `n_fine` is rounded up to 32·2^k (≥ 128); `nplanes` half-planes give
/// initial paths.  Panics (loudly) if no candidate path converges, which has not been seen.
pub fn brute_ellipsoid_detail(
    radii: [f64; 3],
    p: [f64; 3],
    s: [f64; 3],
    n_fine: usize,
    nplanes: usize,
) -> Option<BruteDetail> {
    assert!(radii.iter().all(|r| *r > 0.0 && r.is_finite()), "radii must be positive");
    assert!(p.iter().chain(s.iter()).all(|c| c.is_finite()), "points must be finite");
    let q = [1.0 / (radii[0] * radii[0]), 1.0 / (radii[1] * radii[1]), 1.0 / (radii[2] * radii[2])];
    let lev = |x: V3| q[0] * x[0] * x[0] + q[1] * x[1] * x[1] + q[2] * x[2] * x[2] - 1.0;
    let (gp, gs) = (lev(p), lev(s));
    if gp < -1e-12 || gs < -1e-12 {
        return None;
    }
    let straight_len = norm(sub(s, p));
    let p_fixed = gp <= ON_SURFACE_TOL;
    let s_fixed = gs <= ON_SURFACE_TOL;
    let pu = if p_fixed { snap_to_surface(q, p) } else { p };
    let su = if s_fixed { snap_to_surface(q, s) } else { s };

    // does the segment enter the open solid?  min over t∈[0,1] of |P + t(S-P)|²_Q
    let d = sub(su, pu);
    let qd = |a: V3, b: V3| q[0] * a[0] * b[0] + q[1] * a[1] * b[1] + q[2] * a[2] * b[2];
    let (aa, bb, cc) = (qd(d, d), qd(pu, d), qd(pu, pu));
    let t = if aa > 0.0 { (-bb / aa).clamp(0.0, 1.0) } else { 0.0 };
    let qmin = cc + 2.0 * bb * t + aa * t * t;
    let straight_detail = |len: f64| BruteDetail {
        length: len,
        straight: true,
        levels: vec![],
        nodes: vec![],
        candidates: vec![],
        p_used: pu,
        s_used: su,
        p_fixed,
        s_fixed,
        end_margin: [f64::NAN; 2],
    };
    if qmin >= 1.0 - 1e-12 || norm(d) == 0.0 {
        return Some(straight_detail(straight_len));
    }

    let prob = Prob { q, rmin: radii.iter().cloned().fold(f64::INFINITY, f64::min), p: pu, s: su, p_fixed, s_fixed };
    let mut n_top = 128;
    while n_top < n_fine {
        n_top *= 2;
    }

    // coarse minimisation from every half-plane
    let e = unit(d);
    let (f1, f2) = tangent_basis(e);
    let mut coarse: Vec<(f64, Vec<V3>)> = Vec::new();
    for j in 0..nplanes {
        let beta = 2.0 * PI * j as f64 / nplanes as f64;
        let vdir = add(scl(f1, beta.cos()), scl(f2, beta.sin()));
        if let Some(mut x) = initial_path(&prob, vdir, N_COARSE) {
            if let Some(fv) = minimise(&prob, &mut x) {
                if prob.valid(&x) {
                    coarse.push((fv, x));
                }
            }
        }
    }
    assert!(!coarse.is_empty(), "brute_ellipsoid: no coarse candidate converged");
    coarse.sort_by(|a, b| a.0.partial_cmp(&b.0).unwrap());
    // deduplicate local minima and keep the promising ones
    let best = coarse[0].0;
    let scale = radii.iter().cloned().fold(0.0, f64::max);
    let mut kept: Vec<(f64, Vec<V3>)> = Vec::new();
    for (fv, x) in coarse {
        if fv > best * 1.05 || kept.len() >= 4 {
            continue;
        }
        let dup = kept.iter().any(|(fk, xk)| {
            (fk - fv).abs() <= 1e-7 * fv && xk.iter().zip(&x).all(|(a, b)| norm(sub(*a, *b)) <= 1e-3 * scale)
        });
        if !dup {
            kept.push((fv, x));
        }
    }

    // refine each candidate by doubling, extrapolate
    let mut results: Vec<(f64, Vec<(usize, f64, f64)>, Vec<V3>)> = Vec::new();
    for (fv, mut x) in kept {
        let mut levels = vec![(N_COARSE, fv, rms_chord(&x))];
        let mut n = N_COARSE;
        let mut ok = true;
        while n < n_top {
            x = refine(&prob, &x);
            n *= 2;
            match minimise(&prob, &mut x) {
                Some(fv) if prob.valid(&x) => levels.push((n, fv, rms_chord(&x))),
                _ => {
                    ok = false;
                    break;
                }
            }
        }
        if ok {
            let l = levels.len();
            let ext = richardson3(levels[l - 3], levels[l - 2], levels[l - 1]);
            results.push((ext, levels, x));
        }
    }
    assert!(!results.is_empty(), "brute_ellipsoid: no candidate survived refinement");
    let candidates: Vec<f64> = results.iter().map(|r| r.0).collect();
    let (length, levels, nodes) = results.into_iter().min_by(|a, b| a.0.partial_cmp(&b.0).unwrap()).unwrap();
    let nn = nodes.len() - 1;
    let end_margin = [
        if p_fixed { f64::NAN } else { prob.qdot(pu, nodes[0]) - 1.0 },
        if s_fixed { f64::NAN } else { prob.qdot(su, nodes[nn]) - 1.0 },
    ];
    Some(BruteDetail {
        length,
        straight: false,
        levels,
        nodes,
        candidates,
        p_used: pu,
        s_used: su,
        p_fixed,
        s_fixed,
        end_margin,
    })
}

// =======================================================================================
// tests

#[cfg(test)]
mod tests {
    use super::*;
    use std::time::Instant;

    /// Tiny xorshift64* generator.
    struct Rng(u64);
    impl Rng {
        fn next_u64(&mut self) -> u64 {
            self.0 ^= self.0 >> 12;
            self.0 ^= self.0 << 25;
            self.0 ^= self.0 >> 27;
            self.0.wrapping_mul(0x2545F4914F6CDD1D)
        }
        fn uniform(&mut self) -> f64 {
            (self.next_u64() >> 11) as f64 / (1u64 << 53) as f64
        }
        fn range(&mut self, a: f64, b: f64) -> f64 {
            a + (b - a) * self.uniform()
        }
        fn unit_vec(&mut self) -> V3 {
            loop {
                let v = [self.range(-1.0, 1.0), self.range(-1.0, 1.0), self.range(-1.0, 1.0)];
                let l = norm(v);
                if l > 0.1 && l <= 1.0 {
                    return scl(v, 1.0 / l);
                }
            }
        }
        /// random unit vector orthogonal to the unit vector u
        fn perp(&mut self, u: V3) -> V3 {
            loop {
                let v = self.unit_vec();
                let w = sub(v, scl(u, dot(u, v)));
                if norm(w) > 0.1 {
                    return unit(w);
                }
            }
        }
    }

    fn angle(a: V3, b: V3) -> f64 {
        norm(cross(a, b)).atan2(dot(a, b))
    }

    /// Closed form for a sphere of radius r.
    fn sphere_ref(r: f64, p: V3, s: V3) -> f64 {
        let (rp, rs) = (norm(p), norm(s));
        let phi = angle(p, s) - (r / rp).min(1.0).acos() - (r / rs).min(1.0).acos();
        if phi > 0.0 {
            (rp * rp - r * r).max(0.0).sqrt() + (rs * rs - r * r).max(0.0).sqrt() + r * phi
        } else {
            norm(sub(p, s))
        }
    }

    /// Unrolled infinite cylinder x²+y² = 1 (short way round).
    fn cylinder_ref(p: V3, s: V3) -> f64 {
        let (pp, sp) = ([p[0], p[1], 0.0], [s[0], s[1], 0.0]);
        let (rp, rs) = (norm(pp), norm(sp));
        let phi = angle(pp, sp) - (1.0 / rp).acos() - (1.0 / rs).acos();
        assert!(phi > 0.0);
        let l = (rp * rp - 1.0).sqrt() + (rs * rs - 1.0).sqrt() + phi;
        (l * l + (s[2] - p[2]) * (s[2] - p[2])).sqrt()
    }

    /// 2-D taut string around the ellipse x²/A² + y²/B² = 1 on one side (sigma = ±1) of
    /// the line PS; tangents in closed form, arc length by composite Simpson.
    fn ellipse2d_side(a: f64, b: f64, p: [f64; 2], s: [f64; 2], sigma: f64) -> f64 {
        let side = |z: [f64; 2]| (s[0] - p[0]) * (z[1] - p[1]) - (s[1] - p[1]) * (z[0] - p[0]);
        let pt = |th: f64| [a * th.cos(), b * th.sin()];
        let tang = |z: [f64; 2]| -> f64 {
            let w = [z[0] / a, z[1] / b];
            let r = (w[0] * w[0] + w[1] * w[1]).sqrt();
            let base = w[1].atan2(w[0]);
            let al = if r <= 1.0 + 1e-15 { 0.0 } else { (1.0 / r).acos() };
            if sigma * side(pt(base + al)) >= sigma * side(pt(base - al)) {
                base + al
            } else {
                base - al
            }
        };
        let (tp, ts) = (tang(p), tang(s));
        let dplus = (ts - tp).rem_euclid(2.0 * PI);
        let dminus = dplus - 2.0 * PI;
        let min_side =
            |d: f64| (1..200).map(|i| sigma * side(pt(tp + d * i as f64 / 200.0))).fold(f64::INFINITY, f64::min);
        let d = if min_side(dplus) >= min_side(dminus) { dplus } else { dminus };
        let f = |th: f64| (a * a * th.sin() * th.sin() + b * b * th.cos() * th.cos()).sqrt();
        let m = 20000;
        let hh = d / m as f64;
        let mut acc = f(tp) + f(tp + d);
        for i in 1..m {
            acc += f(tp + hh * i as f64) * if i % 2 == 1 { 4.0 } else { 2.0 };
        }
        let arc = (acc * hh / 3.0).abs();
        let dist = |u: [f64; 2], v: [f64; 2]| ((u[0] - v[0]).powi(2) + (u[1] - v[1]).powi(2)).sqrt();
        dist(p, pt(tp)) + arc + dist(pt(ts), s)
    }

    fn ellipse2d(a: f64, b: f64, p: [f64; 2], s: [f64; 2]) -> f64 {
        ellipse2d_side(a, b, p, s, 1.0).min(ellipse2d_side(a, b, p, s, -1.0))
    }

    fn rel(a: f64, b: f64) -> f64 {
        (a - b).abs() / b.abs()
    }

    // ---- 1. sphere against the closed form -------------------------------------------

    #[test]
    fn sphere_closed_form() {
        let mut rng = Rng(0x9E3779B97F4A7C15);
        let mut worst: [f64; 5] = [0.0; 5];
        let names = ["general", "phi slightly > 0", "nearly collinear", "P on/near surface", "straight (phi<0)"];
        let mut count = [0usize; 5];
        let t0 = Instant::now();
        let mut calls = 0;
        for case in 0..70 {
            let r = rng.range(0.5, 2.0);
            let up = rng.unit_vec();
            let rp = r * rng.range(1.05, 4.0);
            let rs = r * rng.range(1.05, 4.0);
            let kind = case % 5;
            let (p, s) = match kind {
                0 => (scl(up, rp), scl(rng.unit_vec(), rs)),
                1 => {
                    let phi = 10f64.powf(rng.range(-6.0, -2.0));
                    let th = (r / rp).acos() + (r / rs).acos() + phi;
                    let w = rng.perp(up);
                    (scl(up, rp), scl(add(scl(up, th.cos()), scl(w, th.sin())), rs))
                }
                2 => {
                    let th = PI - 10f64.powf(rng.range(-9.0, -3.0));
                    let w = rng.perp(up);
                    (scl(up, rp), scl(add(scl(up, th.cos()), scl(w, th.sin())), rs))
                }
                3 => {
                    // P exactly on the surface or at heights 1e-12 .. 1e-3 above it
                    let hts = [0.0, 1e-12, 1e-10, 1e-8, 1e-6, 1e-5, 1e-4, 1e-3];
                    let h = hts[(case / 5) % hts.len()];
                    let th = rng.range(1.2, 3.0);
                    let w = rng.perp(up);
                    (scl(up, r * (1.0 + h)), scl(add(scl(up, th.cos()), scl(w, th.sin())), rs))
                }
                _ => {
                    let th = ((r / rp).acos() + (r / rs).acos()) * rng.range(0.3, 0.999);
                    let w = rng.perp(up);
                    (scl(up, rp), scl(add(scl(up, th.cos()), scl(w, th.sin())), rs))
                }
            };
            let want = sphere_ref(r, p, s);
            let got = brute_ellipsoid_length([r, r, r], p, s).unwrap();
            calls += 1;
            let err = rel(got, want);
            println!("sphere {:2} [{}] R={:.3} len={:.12} ref={:.12} rel={:.2e}", case, names[kind], r, got, want, err);
            worst[kind] = worst[kind].max(err);
            count[kind] += 1;
            assert!(err < 1e-8, "sphere case {} rel err {:e}", case, err);
        }
        let dt = t0.elapsed().as_secs_f64() / calls as f64;
        for k in 0..5 {
            println!("sphere worst rel err [{}] over {} cases: {:.2e}", names[k], count[k], worst[k]);
        }
        println!("sphere: mean time per call {:.2} ms", dt * 1e3);
    }

    // ---- 2. long prolate ellipsoid vs. cylinder ---------------------------------------

    #[test]
    fn prolate_vs_cylinder() {
        let mut rng = Rng(12345);
        // exact: P, S in the equatorial plane z = 0 (the equator is a circle of radius 1)
        for &c in &[20.0, 50.0] {
            for _ in 0..3 {
                let a1 = rng.range(0.0, 2.0 * PI);
                let a2 = a1 + PI + rng.range(-0.5, 0.5);
                let (r1, r2) = (rng.range(1.5, 4.0), rng.range(1.5, 4.0));
                let p = [r1 * a1.cos(), r1 * a1.sin(), 0.0];
                let s = [r2 * a2.cos(), r2 * a2.sin(), 0.0];
                let got = brute_ellipsoid_length([1.0, 1.0, c], p, s).unwrap();
                let want = cylinder_ref(p, s);
                println!("prolate c={} z=0: len={:.12} cyl={:.12} rel={:.2e}", c, got, want, rel(got, want));
                assert!(rel(got, want) < 1e-8);
            }
        }
        // P, S near the plane y = 0 on opposite sides, |z| < 2: compare with unrolled cylinder
        let mut worst_small = 0.0f64;
        for &c in &[20.0, 50.0, 1000.0] {
            for i in 0..6 {
                let zmax = if i < 3 { 0.05 } else { 2.0 };
                let p = [rng.range(1.5, 4.0), rng.range(-0.02, 0.02), rng.range(-zmax, zmax)];
                let s = [-rng.range(1.5, 4.0), rng.range(-0.02, 0.02), rng.range(-zmax, zmax)];
                let got = brute_ellipsoid_length([1.0, 1.0, c], p, s).unwrap();
                let want = cylinder_ref(p, s);
                let d = (got - want) / want;
                println!(
                    "prolate c={:6} zP={:+.3} zS={:+.3}: len={:.12} cyl={:.12} (len-cyl)/cyl={:+.2e}",
                    c, p[2], s[2], got, want, d
                );
                if c >= 50.0 && zmax < 1.0 {
                    worst_small = worst_small.max(d.abs());
                }
                // ends curve inwards: the ellipsoid path must be a bit shorter, never longer
                assert!(d < 1e-9 && d > -1e-2, "prolate deviates too much: {}", d);
            }
        }
        println!("prolate: worst |rel diff| vs cylinder for c>=50, |z|<0.05: {:.2e}", worst_small);
    }

    // ---- 3. convergence in N and Richardson ------------------------------------------

    #[test]
    fn convergence_richardson() {
        let cases: [([f64; 3], V3, V3); 4] = [
            ([1.53, 4.04, 1.30], [2.5, -3.0, 1.0], [-2.0, 3.5, -0.8]),
            ([1.53, 4.04, 1.30], [0.3, 5.0, 0.7], [0.2, -4.6, -0.6]),
            ([1.0, 2.0, 3.0], [2.0, 1.5, -3.0], [-1.8, -1.0, 3.2]),
            ([1.0, 2.0, 3.0], [0.5, 0.5, 3.0], [-0.4, -0.6, -3.0]),
        ];
        for (radii, p, s) in cases.iter() {
            let d = brute_ellipsoid_detail(*radii, *p, *s, 4096, DEFAULT_PLANES).unwrap();
            println!(
                "radii {:?} P {:?} S {:?}  candidates {:?} end margins {:?}",
                radii, p, s, d.candidates, d.end_margin
            );
            let lv = &d.levels;
            for i in 0..lv.len() {
                let e2 = if i > 0 { format!("{:.13}", richardson(lv[i - 1], lv[i])) } else { "-".repeat(15) };
                let e3 =
                    if i > 1 { format!("{:.13}", richardson3(lv[i - 2], lv[i - 1], lv[i])) } else { "-".repeat(15) };
                println!(
                    "  N={:5} h={:.3e} F_N={:.13}  2-level(N/2,N)={}  3-level(N/4,N/2,N)={}",
                    lv[i].0, lv[i].2, lv[i].1, e2, e3
                );
            }
            let l = lv.len(); // levels N = 32, 64, ..., 4096
            let best = richardson3(lv[l - 3], lv[l - 2], lv[l - 1]); // (1024, 2048, 4096)
            let prev = richardson3(lv[l - 4], lv[l - 3], lv[l - 2]); // (512, 1024, 2048)
            let dflt = richardson3(lv[l - 5], lv[l - 4], lv[l - 3]); // (256, 512, 1024) = default
            let half = richardson3(lv[l - 6], lv[l - 5], lv[l - 4]); // (128, 256, 512) = n_fine 512
            let two = richardson(lv[l - 4], lv[l - 3]); // two-level (512, 1024)
            println!(
                "  vs best: default 3-level(256,512,1024) rel {:.2e}; (512,1024,2048) rel {:.2e}; n_fine=512 rel {:.2e}; 2-level(512,1024) rel {:.2e}",
                rel(dflt, best), rel(prev, best), rel(half, best), rel(two, best)
            );
            assert!(rel(prev, best) < 1e-11);
            assert!(rel(dflt, best) < 1e-10);
            assert!(rel(half, best) < 1e-9);
        }
    }

    // ---- 4. straight, tangent and on-surface cases -------------------------------------

    #[test]
    fn straight_tangent_surface() {
        let radii = [1.53, 4.04, 1.30];
        // misses: exactly |PS|
        let p = [3.0, 0.0, 2.0];
        let s = [-3.0, 1.0, 2.0];
        let got = brute_ellipsoid_length(radii, p, s).unwrap();
        println!("miss: {} vs {}", got, norm(sub(p, s)));
        assert_eq!(got, norm(sub(p, s)));
        // exactly tangent segment (touches (0, b, 0))
        let p = [-3.0, 4.04, 0.0];
        let s = [2.0, 4.04, 0.0];
        let got = brute_ellipsoid_length(radii, p, s).unwrap();
        println!("tangent: {} vs {}", got, norm(sub(p, s)));
        assert_eq!(got, norm(sub(p, s)));
        // sphere tangent
        let got = brute_ellipsoid_length([1.0; 3], [-2.0, 1.0, 0.0], [2.0, 1.0, 0.0]).unwrap();
        assert_eq!(got, 4.0);
        // segment just dipping in by 1e-8: length barely above |PS|, matches the sphere formula
        let yy = 1.0 - 1e-8;
        let (p, s) = ([-2.0, yy, 0.0], [2.0, yy, 0.0]);
        let got = brute_ellipsoid_length([1.0; 3], p, s).unwrap();
        let want = sphere_ref(1.0, p, s);
        println!(
            "near tangent sphere: {:.15} ref {:.15} |PS| {} rel {:.2e}",
            got,
            want,
            norm(sub(p, s)),
            rel(got, want)
        );
        assert!(rel(got, want) < 1e-12);
        // dip sweep: segment at depth δ below the top of a sphere / of a principal section
        let mut worst_dip = 0.0f64;
        for &dl in &[1e-13, 1e-11, 1e-9, 1e-7, 1e-5, 1e-3, 1e-2, 1e-1] {
            let yy = 1.0 - dl;
            let (p, s) = ([-2.0, yy, 0.3 * dl], [1.7, yy, -0.2 * dl]);
            let got = brute_ellipsoid_length([1.0; 3], p, s).unwrap();
            let want = sphere_ref(1.0, p, s);
            let zz = 1.30 * (1.0 - dl);
            let (p3, s3) = ([-3.0, 0.0, zz], [2.5, 0.0, zz]);
            let got3 = brute_ellipsoid_length(radii, p3, s3).unwrap();
            let want3 = ellipse2d(1.53, 1.30, [p3[0], p3[2]], [s3[0], s3[2]]);
            println!(
                "dip {:.0e}: sphere len-|PS|={:.3e} rel err {:.2e};  (1.53,4.04,1.30) len-|PS|={:.3e} rel err {:.2e}",
                dl,
                got - norm(sub(p, s)),
                rel(got, want),
                got3 - norm(sub(p3, s3)),
                rel(got3, want3)
            );
            worst_dip = worst_dip.max(rel(got, want)).max(rel(got3, want3));
        }
        println!("dip sweep worst rel err {:.2e}", worst_dip);
        assert!(worst_dip < 1e-9);
        // P on the surface, S visible along the tangent plane: straight
        let x0 = snap_to_surface([1.0 / (1.53 * 1.53), 1.0 / (4.04 * 4.04), 1.0 / 1.69], [0.9, 2.0, 0.6]);
        let n = unit([x0[0] / (1.53 * 1.53), x0[1] / (4.04 * 4.04), x0[2] / 1.69]);
        let (t1, _) = tangent_basis(n);
        let s = add(x0, scl(t1, 3.0));
        let got = brute_ellipsoid_length(radii, x0, s).unwrap();
        println!("P on surface, S in tangent plane: {} vs {}", got, norm(sub(x0, s)));
        assert_eq!(got, norm(sub(x0, s)));
        // P on surface, wraps: compare to 2-D reference in the principal plane y = 0
        let th: f64 = 0.4;
        let p = [1.53 * th.cos(), 0.0, 1.30 * th.sin()];
        let s = [-2.6, 0.0, -0.5];
        let got = brute_ellipsoid_length(radii, p, s).unwrap();
        let want = ellipse2d(1.53, 1.30, [p[0], p[2]], [s[0], s[2]]);
        println!("P on surface (y=0 plane): len={:.13} ref={:.13} rel {:.2e}", got, want, rel(got, want));
        assert!(rel(got, want) < 1e-9);
        // both on the surface
        let s = [1.53 * (2.9f64).cos(), 0.0, 1.30 * (2.9f64).sin()];
        let p2 = [1.53 * (-0.3f64).cos(), 0.0, 1.30 * (-0.3f64).sin()];
        let got = brute_ellipsoid_length(radii, p2, s).unwrap();
        let want = ellipse2d(1.53, 1.30, [p2[0], p2[2]], [s[0], s[2]]);
        println!("P,S on surface (y=0 plane): len={:.13} ref={:.13} rel {:.2e}", got, want, rel(got, want));
        assert!(rel(got, want) < 1e-9);
        // strictly inside -> None
        assert!(brute_ellipsoid_length(radii, [0.1, 0.1, 0.1], [5.0, 0.0, 0.0]).is_none());
        assert!(brute_ellipsoid_length(radii, [5.0, 0.0, 0.0], [0.0, 4.04 * (1.0 - 1e-10), 0.0]).is_none());
    }

    // ---- 5. the result is a local minimum ---------------------------------------------

    #[test]
    fn local_minimum() {
        let cases: [([f64; 3], V3, V3); 3] = [
            ([1.53, 4.04, 1.30], [2.5, -3.0, 1.0], [-2.0, 3.5, -0.8]),
            ([1.0, 2.0, 3.0], [2.0, 1.5, -3.0], [-1.8, -1.0, 3.2]),
            ([1.0, 1.0, 20.0], [3.0, 0.01, 0.5], [-2.0, -0.01, 1.0]),
        ];
        let mut rng = Rng(777);
        for (radii, p, s) in cases.iter() {
            let d = brute_ellipsoid_detail(*radii, *p, *s, 512, DEFAULT_PLANES).unwrap();
            let q = [1.0 / (radii[0] * radii[0]), 1.0 / (radii[1] * radii[1]), 1.0 / (radii[2] * radii[2])];
            let prob = Prob { q, rmin: 1.0, p: d.p_used, s: d.s_used, p_fixed: d.p_fixed, s_fixed: d.s_fixed };
            let x = d.nodes.clone();
            let n = x.len() - 1;
            let (f0, _) = prob.eval(&x);
            let chord_len = |y: &[V3]| -> f64 {
                let mut l = norm(sub(y[0], prob.p)) + norm(sub(y[n], prob.s));
                for i in 0..n {
                    l += norm(sub(y[i + 1], y[i]));
                }
                l
            };
            let l0 = chord_len(&x);
            let mut min_df = f64::INFINITY;
            let mut min_dl = f64::INFINITY;
            for trial in 0..400 {
                let eps = [1e-2, 1e-3, 1e-4, 1e-5][trial % 4];
                let mut y = x.clone();
                let sideways = trial % 2 == 1;
                // smooth bump over a random window, or random independent node kicks
                let (c, wdt) = (rng.range(0.0, n as f64), rng.range(3.0, n as f64 / 2.0));
                let sgn = if rng.uniform() < 0.5 { -1.0 } else { 1.0 };
                for k in 0..=n {
                    let nrm = unit(prob.qx(x[k]));
                    let disp = if sideways {
                        // perpendicular to the path, along the surface
                        let tan = unit(sub(x[(k + 1).min(n)], x[k.saturating_sub(1)]));
                        let side = unit(cross(nrm, tan));
                        let bump = (-((k as f64 - c) / wdt).powi(2)).exp();
                        scl(side, sgn * eps * bump)
                    } else {
                        let (t1, t2) = tangent_basis(nrm);
                        add(scl(t1, eps * rng.range(-1.0, 1.0)), scl(t2, eps * rng.range(-1.0, 1.0)))
                    };
                    y[k] = prob.project(add(x[k], disp));
                }
                if prob.p_fixed {
                    y[0] = x[0];
                }
                if prob.s_fixed {
                    y[n] = x[n];
                }
                if !prob.valid(&y) {
                    continue;
                }
                let (f1, _) = prob.eval(&y);
                min_df = min_df.min((f1 - f0) / eps / eps);
                assert!(f1 >= f0 - 1e-13 * f0, "objective decreased by perturbation: {} -> {}", f0, f1);
                if sideways {
                    let l1 = chord_len(&y);
                    min_dl = min_dl.min((l1 - l0) / eps / eps);
                    assert!(l1 >= l0 - 1e-13 * l0, "polyline shortened sideways: {} -> {}", l0, l1);
                }
            }
            println!(
                "local min {:?}: F={:.12} min (F'-F)/eps^2 = {:.3e}, sideways min (L'-L)/eps^2 = {:.3e}",
                radii, f0, min_df, min_dl
            );
        }
    }

    // ---- 6. principal sections (non-sphere closed-form-ish references) --------------

    #[test]
    fn principal_plane_2d() {
        let mut worst = 0.0f64;
        // Each principal plane: the ellipsoid, the plane (an embedding of its 2-D points), the
        // in-plane semi-axes, and cases in that plane.
        type Embed = fn([f64; 2]) -> [f64; 3];
        let planes: [([f64; 3], &str, Embed, (f64, f64), Vec<([f64; 2], [f64; 2])>); 2] = [
            // (1,2,3): plane z=0 (perpendicular to the longest axis), in-plane semi-axes (1,2)
            (
                [1.0, 2.0, 3.0],
                "z=0",
                |q| [q[0], q[1], 0.0],
                (1.0, 2.0),
                vec![
                    ([2.5, 0.3], [-3.0, -0.4]),
                    ([1.2, 2.5], [-0.5, -3.1]),
                    ([3.0, 0.0], [-3.0, 0.0]),
                    ([1.1, -0.2], [-1.5, 1.0]),
                ],
            ),
            // (1.53, 4.04, 1.30): plane y=0 (perpendicular to the longest axis), semi-axes (1.53, 1.30)
            (
                [1.53, 4.04, 1.30],
                "y=0",
                |q| [q[0], 0.0, q[1]],
                (1.53, 1.30),
                vec![([3.0, 0.4], [-2.2, -0.9]), ([0.2, 2.0], [0.3, -1.9]), ([1.6, 0.1], [-1.8, 0.2])],
            ),
        ];
        for (radii, plane, embed, (a, b), cases2) in planes.iter() {
            for (p2, s2) in cases2 {
                let got = brute_ellipsoid_length(*radii, embed(*p2), embed(*s2)).unwrap();
                let want = ellipse2d(*a, *b, *p2, *s2);
                println!(
                    "{radii:?} {plane} plane {p2:?}->{s2:?}: len={got:.13} ref={want:.13} rel {:.2e}",
                    rel(got, want)
                );
                worst = worst.max(rel(got, want));
            }
        }
        // P just above the surface (heights 1e-11 .. 1e-3) in the y = 0 plane
        for &h in &[1e-11, 1e-9, 1e-8, 1e-7, 1e-6, 1e-5, 1e-4, 1e-3] {
            let th: f64 = 0.4;
            let n = unit([th.cos() / 1.53, 0.0, th.sin() / 1.30]);
            let x0 = [1.53 * th.cos(), 0.0, 1.30 * th.sin()];
            let p = add(x0, scl(n, h));
            let s = [-2.6, 0.0, -0.5];
            let got = brute_ellipsoid_length([1.53, 4.04, 1.30], p, s).unwrap();
            let want = ellipse2d(1.53, 1.30, [p[0], p[2]], [s[0], s[2]]);
            println!("height {:.0e}: len={:.13} ref={:.13} rel {:.2e}", h, got, want, rel(got, want));
            worst = worst.max(rel(got, want));
        }
        println!("principal-plane worst rel err {:.2e}", worst);
        assert!(worst < 1e-8);
    }

    // ---- 7. symmetries: reversal, scaling, axis permutation ---------------------------

    #[test]
    fn symmetries() {
        let mut rng = Rng(4242);
        let mut worst = 0.0f64;
        for _ in 0..6 {
            let radii = [rng.range(0.7, 2.0), rng.range(0.7, 4.0), rng.range(0.7, 2.0)];
            let p = scl(rng.unit_vec(), rng.range(4.2, 6.0));
            let s = scl(rng.unit_vec(), rng.range(4.2, 6.0));
            let l = brute_ellipsoid_length(radii, p, s).unwrap();
            let lr = brute_ellipsoid_length(radii, s, p).unwrap();
            let k = 1.7;
            let ls = brute_ellipsoid_length(scl(radii, k), scl(p, k), scl(s, k)).unwrap() / k;
            let lp =
                brute_ellipsoid_length([radii[2], radii[0], radii[1]], [p[2], p[0], p[1]], [s[2], s[0], s[1]]).unwrap();
            println!(
                "sym: {:.13} rev {:.2e} scale {:.2e} perm {:.2e} |PS|={:.4}",
                l,
                rel(lr, l),
                rel(ls, l),
                rel(lp, l),
                norm(sub(p, s))
            );
            worst = worst.max(rel(lr, l)).max(rel(ls, l)).max(rel(lp, l));
        }
        println!("symmetries worst rel {:.2e}", worst);
        assert!(worst < 1e-9);
    }
}
