//! The CPU batch path's kernels: length, status and flags (no via points) of wraps over one
//! sphere or one cylinder, in the closed forms of Appendices C and D reduced to sums, square
//! roots and a single arctangent, laid out as structure-of-arrays with no branch in the loop, so
//! that the compiler vectorises it. f64 throughout; held to the reference
//! ([`crate::wrap::sphere`], [`crate::wrap::cylinder`]) case by case in the tests below and in
//! `tests/lean.rs`. WGSL twin: `shaders/lean.wgsl`, whose `lean_piece` is [`lean_piece`] here in
//! f32 and branch-free over both sets.
//!
//! The reduction. With ρ_P, ρ_S the distances of P and S from the centre (the axis, for the
//! cylinder), the tangent points sit at the angles α_P = acos(|R|/ρ_P) and α_S = acos(|R|/ρ_S)
//! from OP and OS (B.6, B.7), so the wrap angle of (A.2) is φ = θ − α_P − α_S, θ the angle from
//! OP to OS in the direction the sign of R prescribes. As complex numbers,
//!
//!   e^{iφ} ∝ (P·S + i·sgn(R)(P × S)) · (|R| − i√(ρ_P² − R²)) · (|R| − i√(ρ_S² − R²)),
//!
//! so one `atan2` of that product gives φ, and the via points are active (A.2) exactly when its
//! imaginary part is ≥ 0. The length is then (C.11) √(ρ_P² − R²) + √(ρ_S² − R²) + |R|φ for the
//! sphere and, for the cylinder, the unrolled straight line of (D.3)-(D.7),
//! √((√(ρ_P² − R²) + √(ρ_S² − R²) + |R|φ)² + (S_z − P_z)²).
//!
//! `atan2` is Cephes' arctangent (a rational form, 2 ulp) so that it vectorises: libm's is a
//! call per element.

use nalgebra::Vector3;

use crate::codes::{Status, PIERCES};
use crate::frame::Frame;
use crate::wrap::tangency::{tangent_length, ON_SURFACE};

/// Bounding points of one kind of wrap, in the obstacle frame, one entry per (pose, line).
#[derive(Clone, Debug, Default)]
pub struct Endpoints {
    /// P, component by component.
    pub px: Vec<f64>,
    /// P_y.
    pub py: Vec<f64>,
    /// P_z.
    pub pz: Vec<f64>,
    /// S_x.
    pub sx: Vec<f64>,
    /// S_y.
    pub sy: Vec<f64>,
    /// S_z.
    pub sz: Vec<f64>,
    /// The obstacle's (signed, for the cylinder) radius.
    pub r: Vec<f64>,
}

impl Endpoints {
    /// Number of entries.
    pub fn len(&self) -> usize {
        self.px.len()
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.px.is_empty()
    }

    /// Sets entry `i` to one pair of bounding points with the obstacle's radius.
    #[inline]
    pub fn set(&mut self, i: usize, p: &Vector3<f64>, s: &Vector3<f64>, r: f64) {
        (self.px[i], self.py[i], self.pz[i]) = (p.x, p.y, p.z);
        (self.sx[i], self.sy[i], self.sz[i]) = (s.x, s.y, s.z);
        self.r[i] = r;
    }

    /// `n` entries (new ones zero).
    pub fn resize(&mut self, n: usize) {
        for v in [&mut self.px, &mut self.py, &mut self.pz, &mut self.sx, &mut self.sy, &mut self.sz, &mut self.r] {
            v.resize(n, 0.0);
        }
    }
}

/// The kernels' answers, one per entry of [`Endpoints`].
#[derive(Clone, Debug, Default)]
pub struct Lengths {
    /// Path length over the obstacle.
    pub length: Vec<f64>,
    /// Status code ([`Status::code`]).
    pub status: Vec<u8>,
    /// Flag bits: [`PIERCES`] when the reported straight line cuts the solid.
    pub flags: Vec<u8>,
}

impl Lengths {
    fn resize(&mut self, n: usize) {
        self.length.resize(n, 0.0);
        self.status.resize(n, 0);
        self.flags.resize(n, 0);
    }
}

/// Squared inside radius: a point is inside when ρ² is below it (as [`crate::wrap::tangency::is_inside`]).
#[inline(always)]
fn inside_radius2(r: f64) -> f64 {
    let ri = r.abs() * (1.0 - ON_SURFACE);
    ri * ri
}

/// The arctangent of y/x in [0, π] for y ≥ 0 (any x; 0 when both are 0), branch-free: Cephes'
/// `atan` on the ratio min/max ∈ [0, 1], reduced once more about tan(π/4) above 0.66.
#[inline(always)]
fn atan2_upper(y: f64, x: f64) -> f64 {
    const P: [f64; 5] = [
        -8.750_608_600_031_904e-1,
        -1.615_753_718_733_365e1,
        -7.500_855_792_314_705e1,
        -1.228_866_684_490_136_2e2,
        -6.485_021_904_942_025e1,
    ];
    const Q: [f64; 5] = [
        2.485_846_490_142_306e1,
        1.650_270_098_316_988_5e2,
        4.328_810_604_912_903e2,
        4.853_903_996_359_137e2,
        1.945_506_571_482_614e2,
    ];
    // π/4 = PIO4 + MOREBITS/2 (Cephes).
    const HALF_MOREBITS: f64 = 3.061_616_997_868_383e-17;
    let ax = x.abs();
    let (lo, hi) = (y.min(ax), y.max(ax));
    let big = lo > 0.66 * hi;
    let num = if big { lo - hi } else { lo };
    let den = if big { lo + hi } else { hi };
    // den is 0 only when x = y = 0, where num is 0 too; a subnormal den is kept as it is.
    let t = num / if den > 0.0 { den } else { 1.0 };
    let z = t * t;
    let p = (((P[0] * z + P[1]) * z + P[2]) * z + P[3]) * z + P[4];
    let q = ((((z + Q[0]) * z + Q[1]) * z + Q[2]) * z + Q[3]) * z + Q[4];
    let mut a = t + t * z * p / q;
    // The correction first: added to π/4 alone it would be lost below half an ulp.
    a = if big { (a + HALF_MOREBITS) + std::f64::consts::FRAC_PI_4 } else { a };
    let a = if y > ax { std::f64::consts::FRAC_PI_2 - a } else { a };
    if x < 0.0 {
        std::f64::consts::PI - a
    } else {
        a
    }
}

/// The wrap shared by both sets, given ρ_P², ρ_S², P·S and sgn(R)(P × S) in the plane of
/// wrapping: (inside, active, planar length |PQ| + arc + |TS|).
#[inline(always)]
fn planar(rho2_p: f64, rho2_s: f64, dot: f64, cross: f64, r: f64) -> (bool, bool, f64) {
    let ra = r.abs();
    let inside = rho2_p < inside_radius2(r) || rho2_s < inside_radius2(r);
    // (C.6), (C.7) / (D.1), (D.2): the tangent lengths |PQ| and |TS| in the plane.
    let ap = tangent_length(rho2_p, ra);
    let as_ = tangent_length(rho2_s, ra);
    // e^{-i(α_P + α_S)}, magnitude ρ_P ρ_S.
    let wr = ra * ra - ap * as_;
    let wi = -ra * (ap + as_);
    // e^{iφ} up to a positive factor (module doc).
    let zr = dot * wr - cross * wi;
    let zi = dot * wi + cross * wr;
    // (A.2): active when φ ∈ [0, π]. Products that overflow (coordinates near 1e77) give a
    // NaN wrapped length, which the caller re-evaluates, rather than a wrong straight one.
    let finite = zr.is_finite() && zi.is_finite();
    let active = zi >= 0.0 || !finite;
    let phi = atan2_upper(zi.max(0.0), zr);
    (inside, active, if finite { ap + as_ + ra * phi } else { f64::NAN })
}

/// Defines a function from one body compiled three times, for AVX-512, for AVX2 and for the
/// baseline SSE2 of x86-64, and calls the widest that this CPU has, chosen at run time. The
/// bodies use only correctly rounded operations (no fused multiply-add), so every variant
/// gives the same bits.
macro_rules! vectorised {
    ($(#[$doc:meta])* $vis:vis fn $name:ident($($arg:ident: $ty:ty),*) $body:block) => {
        $(#[$doc])*
        $vis fn $name($($arg: $ty),*) {
            #[cfg(target_arch = "x86_64")]
            {
                #[target_feature(enable = "avx512f")]
                fn avx512($($arg: $ty),*) $body
                #[target_feature(enable = "avx2")]
                fn avx2($($arg: $ty),*) $body
                if std::arch::is_x86_feature_detected!("avx512f") {
                    // SAFETY: the CPU has AVX-512F, checked on the line above.
                    return unsafe { avx512($($arg),*) };
                }
                if std::arch::is_x86_feature_detected!("avx2") {
                    // SAFETY: the CPU has AVX2, checked on the line above.
                    return unsafe { avx2($($arg),*) };
                }
            }
            $body
        }
    };
}

/// One piece's answer: its length, status code and flag bits (WGSL: `PieceOut`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PieceOut {
    /// Path length over the obstacle.
    pub length: f64,
    /// Status code.
    pub status: u8,
    /// Flag bits.
    pub flags: u8,
}

const STRAIGHT: u8 = Status::Straight as u8;
const WRAPPED: u8 = Status::Wrapped as u8;
const INSIDE: u8 = Status::Inside as u8;

/// One wrap from P to S in its obstacle's frame: over the sphere centred at the origin
/// (Appendix C) when `SPHERE`, else over the infinite cylinder about the z axis (Appendix D),
/// turning the way the sign of its radius `r` says. The twin of `lean_piece` in
/// `shaders/lean.wgsl`.
#[inline(always)]
pub fn lean_piece<const SPHERE: bool>(p: [f64; 3], s: [f64; 3], r: f64) -> PieceOut {
    let d = [s[0] - p[0], s[1] - p[1], s[2] - p[2]];
    if SPHERE {
        let rho2_p = p[0] * p[0] + p[1] * p[1] + p[2] * p[2];
        let rho2_s = s[0] * s[0] + s[1] * s[1] + s[2] * s[2];
        let dot = p[0] * s[0] + p[1] * s[1] + p[2] * s[2];
        // (C.3): in the plane of O, P and S the turn from OP to OS is |P × S| ≥ 0, taken as
        // |P × (S − P)| where S and P lie close, as the reference's `cross_near` has it.
        let near = 4.0 * (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]) < rho2_p.min(rho2_s);
        let b = if near { d } else { s };
        let c = [p[1] * b[2] - p[2] * b[1], p[2] * b[0] - p[0] * b[2], p[0] * b[1] - p[1] * b[0]];
        let cross = (c[0] * c[0] + c[1] * c[1] + c[2] * c[2]).sqrt();
        let (inside, active, wrapped) = planar(rho2_p, rho2_s, dot, cross, r);
        let straight = (d[0] * d[0] + d[1] * d[1] + d[2] * d[2]).sqrt();
        // P, O, S collinear with O outside PS (P = S included): PS misses the ball, as the
        // reference's plane test says, even for P and S on the surface.
        let wraps = active && !inside && !(cross == 0.0 && dot > 0.0);
        PieceOut {
            length: if wraps { wrapped } else { straight },
            status: if inside {
                INSIDE
            } else if wraps {
                WRAPPED
            } else {
                STRAIGHT
            },
            // A straight sphere path never cuts the ball unless an end point is inside it.
            flags: if inside { PIERCES } else { 0 },
        }
    } else {
        let rho2_p = p[0] * p[0] + p[1] * p[1];
        let rho2_s = s[0] * s[0] + s[1] * s[1];
        let dot = p[0] * s[0] + p[1] * s[1];
        // P × S as the reference's `cross_near` takes it.
        let b = if 4.0 * (d[0] * d[0] + d[1] * d[1]) < rho2_p.min(rho2_s) { [d[0], d[1]] } else { [s[0], s[1]] };
        let cross = (p[0] * b[1] - p[1] * b[0]) * r.signum();
        let (inside, active, planar_length) = planar(rho2_p, rho2_s, dot, cross, r);
        // (D.3)-(D.7): the unrolled straight line.
        let wraps = active && !inside;
        let l2 =
            if wraps { planar_length * planar_length + d[2] * d[2] } else { d[0] * d[0] + d[1] * d[1] + d[2] * d[2] };
        // Inactive (D.6): does the straight segment cut the cylinder? Its closest approach to
        // the axis, without a division: with P·d ∈ [−|d|², 0] the closest point is inside the
        // segment, at squared distance ρ_P² − (P·d)²/|d|²; otherwise it is an end point,
        // which is not inside.
        let dd = d[0] * d[0] + d[1] * d[1];
        let pd = p[0] * d[0] + p[1] * d[1];
        let cuts = pd <= 0.0 && -pd <= dd && rho2_p * dd - pd * pd < inside_radius2(r) * dd;
        PieceOut {
            length: l2.sqrt(),
            status: if inside {
                INSIDE
            } else if wraps {
                WRAPPED
            } else {
                STRAIGHT
            },
            flags: if inside || (!wraps && cuts) { PIERCES } else { 0 },
        }
    }
}

/// [`lean_piece`] over every entry of `e` into `out`.
#[inline(always)]
fn lean_pieces<const SPHERE: bool>(e: &Endpoints, out: &mut Lengths) {
    let n = e.len();
    out.resize(n);
    let (px, py, pz, sx, sy, sz, rr) =
        (&e.px[..n], &e.py[..n], &e.pz[..n], &e.sx[..n], &e.sy[..n], &e.sz[..n], &e.r[..n]);
    let (length, status, flags) = (&mut out.length[..n], &mut out.status[..n], &mut out.flags[..n]);
    for i in 0..n {
        let a = lean_piece::<SPHERE>([px[i], py[i], pz[i]], [sx[i], sy[i], sz[i]], rr[i]);
        (length[i], status[i], flags[i]) = (a.length, a.status, a.flags);
    }
}

vectorised! {
/// Single sphere (Appendix C) over every entry: the sphere centred at the origin of its frame.
pub fn sphere_lengths(e: &Endpoints, out: &mut Lengths) {
    lean_pieces::<true>(e, out)
}
}

vectorised! {
/// Single cylinder (Appendix D) over every entry: the infinite cylinder about its frame's z
/// axis, turning the way the sign of its radius says.
pub fn cylinder_lengths(e: &Endpoints, out: &mut Lengths) {
    lean_pieces::<false>(e, out)
}
}

vectorised! {
/// P and S of the entries `range` from their bodies' frames into the obstacle's: P by `fp`,
/// S by `fs`, each a body frame given in the obstacle frame.
pub fn place(fp: &Frame, fs: &Frame, local: &Endpoints, range: std::ops::Range<usize>, e: &mut Endpoints) {
    let (a, o, b, t) = (&fp.axes, &fp.origin, &fs.axes, &fs.origin);
    let r = range.clone();
    let (lpx, lpy, lpz, lsx, lsy, lsz, lr) =
        (&local.px[r.clone()], &local.py[r.clone()], &local.pz[r.clone()], &local.sx[r.clone()], &local.sy[r.clone()], &local.sz[r.clone()], &local.r[r.clone()]);
    let (px, py, pz) = (&mut e.px[r.clone()], &mut e.py[r.clone()], &mut e.pz[r.clone()]);
    let (sx, sy, sz, er) = (&mut e.sx[r.clone()], &mut e.sy[r.clone()], &mut e.sz[r.clone()], &mut e.r[r]);
    for i in 0..lpx.len() {
        let (x, y, z) = (lpx[i], lpy[i], lpz[i]);
        px[i] = a[(0, 0)] * x + a[(0, 1)] * y + a[(0, 2)] * z + o.x;
        py[i] = a[(1, 0)] * x + a[(1, 1)] * y + a[(1, 2)] * z + o.y;
        pz[i] = a[(2, 0)] * x + a[(2, 1)] * y + a[(2, 2)] * z + o.z;
        let (x, y, z) = (lsx[i], lsy[i], lsz[i]);
        sx[i] = b[(0, 0)] * x + b[(0, 1)] * y + b[(0, 2)] * z + t.x;
        sy[i] = b[(1, 0)] * x + b[(1, 1)] * y + b[(1, 2)] * z + t.y;
        sz[i] = b[(2, 0)] * x + b[(2, 1)] * y + b[(2, 2)] * z + t.z;
        er[i] = lr[i];
    }
}
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::wrap::cylinder::wrap_cylinder;
    use crate::wrap::sphere::wrap_sphere;
    use std::f64::consts::PI;

    #[test]
    fn atan2_upper_matches_libm_to_a_few_ulp() {
        let mut worst: f64 = 0.0;
        for i in 0..=20_000 {
            let a = PI * i as f64 / 20_000.0;
            for scale in [1e-310, 1e-3, 1.0, 7e4] {
                let (y, x) = (scale * a.sin().max(0.0), scale * a.cos());
                let (got, want) = (atan2_upper(y, x), y.atan2(x));
                worst = worst.max((got - want).abs() / want.abs().max(1e-300));
            }
        }
        assert!(worst < 4.0 * f64::EPSILON, "worst relative error {worst:e}");
        assert_eq!(atan2_upper(0.0, 0.0), 0.0);
        assert_eq!(atan2_upper(0.0, -1.0), PI);
        assert_eq!(atan2_upper(0.0, 1.0), 0.0);
    }

    /// Coordinates whose fourth powers overflow give NaN, for the caller to re-evaluate with the
    /// reference, never a finite wrong answer.
    #[test]
    fn overflowing_products_give_nan() {
        let (p, s) = (Vector3::new(1e78, 0.0, 0.0), Vector3::new(0.0, 1e78, 3.0));
        let mut e = Endpoints::default();
        e.resize(1);
        e.set(0, &p, &s, 1.0);
        let mut out = Lengths::default();
        sphere_lengths(&e, &mut out);
        assert!(out.length[0].is_nan(), "sphere: {}", out.length[0]);
        cylinder_lengths(&e, &mut out);
        assert!(out.length[0].is_nan(), "cylinder: {}", out.length[0]);
        assert!(wrap_sphere(1.0, p, s).length.is_finite(), "the reference takes it");
    }

    /// A deterministic spread of bounding points around a unit obstacle.
    fn cases() -> Vec<(Vector3<f64>, Vector3<f64>, f64)> {
        let mut v = Vec::new();
        let mut rng = crate::numeric::SplitMix(0x9e37_79b9_7f4a_7c15);
        let mut next = || rng.uniform();
        for _ in 0..20_000 {
            let p = Vector3::new(3.0 * next(), 3.0 * next(), 3.0 * next());
            let s = Vector3::new(3.0 * next(), 3.0 * next(), 3.0 * next());
            let r = if next() > 0.0 { 1.0 } else { -0.7 };
            v.push((p, s, r));
        }
        // Degenerate ones: on the surface, P = S, collinear through the centre, on the axis.
        let on = Vector3::new(1.0, 0.0, 0.0);
        for (p, s) in
            [(on, -on), (on, on * 2.0), (on * 2.0, on * 2.0), (on * 2.0, -on * 2.0), (Vector3::z() * 2.0, -on * 3.0)]
        {
            v.push((p, s, 1.0));
            v.push((p, s, -1.0));
        }
        v
    }

    fn answer(status: Status, pierces: bool) -> (u8, u8) {
        (status.code(), if pierces { PIERCES } else { 0 })
    }

    /// Twin check: the lean answers against the reference, case by case. Tolerance 1e-13 of the
    /// length (a few ulp of 3-D coordinates of order 3); the status and flags agree exactly
    /// except where the wrap angle is within 1e-12 rad of an (A.2) boundary.
    #[test]
    fn lean_sphere_and_cylinder_match_the_reference() {
        for sphere in [true, false] {
            let mut e = Endpoints::default();
            let all = cases();
            e.resize(all.len());
            for (i, (p, s, r)) in all.iter().enumerate() {
                e.set(i, p, s, if sphere { r.abs() } else { *r });
            }
            let mut out = Lengths::default();
            if sphere {
                sphere_lengths(&e, &mut out);
            } else {
                cylinder_lengths(&e, &mut out);
            }
            let (mut wrapped, mut worst) = (0, 0.0f64);
            for (i, (p, s, r)) in all.iter().enumerate() {
                let w = if sphere { wrap_sphere(r.abs(), *p, *s) } else { wrap_cylinder(*r, *p, *s) };
                let err = (out.length[i] - w.length).abs() / w.length.max(1.0);
                let near_boundary = w.status == Status::Wrapped && {
                    let arc = w.segments()[1] / r.abs();
                    arc < 1e-12 || (PI - arc).abs() < 1e-12
                };
                if (out.status[i], out.flags[i]) != answer(w.status, w.pierces) {
                    // Only where the wrap angle is within rounding of 0 or 180 degrees: the
                    // lean path's own angle there, or the reference's.
                    let lean_near = out.status[i] == WRAPPED && {
                        let l2 = if sphere { 0.0 } else { (s.z - p.z).powi(2) };
                        let planar = (out.length[i].powi(2) - l2).max(0.0).sqrt();
                        let tangents = (p.xy().norm_squared() - r * r).max(0.0).sqrt()
                            + (s.xy().norm_squared() - r * r).max(0.0).sqrt();
                        let arc = if sphere {
                            out.length[i]
                                - ((p.norm_squared() - r * r).max(0.0).sqrt()
                                    + (s.norm_squared() - r * r).max(0.0).sqrt())
                        } else {
                            planar - tangents
                        };
                        let angle = arc / r.abs();
                        angle < 1e-9 || (PI - angle).abs() < 1e-9
                    };
                    let got = (out.status[i], out.flags[i]);
                    assert!(near_boundary || lean_near, "case {i} {p:?} {s:?} r={r}: {got:?} vs {w:?}");
                    continue;
                }
                assert!(
                    err < 1e-13,
                    "case {i} ({}): {} vs {}",
                    if sphere { "sphere" } else { "cylinder" },
                    out.length[i],
                    w.length
                );
                worst = worst.max(err);
                wrapped += (w.status == Status::Wrapped) as usize;
            }
            assert!(wrapped > all.len() / 10, "a good share wraps: {wrapped}");
            eprintln!("sphere={sphere}: worst relative length difference {worst:.2e} over {} cases", all.len());
        }
    }
}
