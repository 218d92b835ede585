//! Sphere-capped cylinder obstacle set (Appendix F): a semi-infinite cylinder (z ≤ 0) capped
//! by a sphere of the same radius centred at the origin.
//!
//! Contract: `p` and `s` in the capped cylinder's frame (origin at the sphere's centre, +z along
//! the axis towards the sphere), signed radius `r != 0`. Points come back in that frame from
//! the input P to the input S, also when the algorithm swaps them.
//!
//! The algorithm, in the readings of DESIGN.md:
//! 1. If P_z > S_z, swap P and S and negate R (Appendix F, opening). If then R < 0, mirror
//!    y → −y, which turns a clockwise problem into a counter-clockwise one, so the tree below is
//!    written once for R > 0; results are mirrored and reversed back.
//! 2. The decision tree: (F.1) both z ≥ 0 → sphere; (F.2) both z ≤ 0 → cylinder; (F.3) S
//!    outside the cylinder's volume → try the cylinder: (F.4) inactive → straight, (F.5) Q_z ≤ 0
//!    and T_z ≤ 0 → cylinder; else try the sphere (|R|): (F.6) inactive → straight, (F.7) Q_z ≥ 0
//!    and T_z ≥ 0 → sphere (printed ≤, read ≥); else the path touches both sections: Q from
//!    (F.8), θ_W from (F.9), (F.12) θ_W ≤ θ_Q → sphere, else W (F.13), Q_z (F.14), T from the
//!    sphere algorithm from W to S, ‖QW‖ (F.15).
//! 3. (F.9) is solved for every root in the bracket [θ_P, θ_S] (θ_S unwrapped in the direction
//!    of travel): its derivative vanishes at no more than two points there, which split the
//!    bracket into monotone pieces; each piece with a sign change is solved by safeguarded Newton
//!    (bisection whenever Newton leaves the piece). The path length's derivative in θ_W has the
//!    sign of (F.9), so only rising roots are minima; falling roots (longest paths) are dropped.
//!    With two minima the shorter valid path is taken (the (F.11) guess breaks a tie): the
//!    paper's "nearest the guess" can pick the longer one.
//! 4. Validation. A wrapped answer of the tree must be a valid path: no straight piece cuts the
//!    solid, the cylinder arc stays at z ≤ 0 and the sphere arc at z ≥ 0. Where it is not, or
//!    where (F.9) has no root in its bracket, the result is the shortest valid path among
//!    straight, pure cylinder, pure sphere and cylinder-then-sphere, with `fallback: true`;
//!    if none is valid the tree's answer is kept, still flagged. Every root search proves its
//!    answer (a bracket without a sign change has no root): `converged` is false only where
//!    the safeguarded Newton iteration stopped at its cap. A straight answer of the tree
//!    (F.4, F.6, or an inactive (F.1)/(F.2)) stands as (A.2) makes it, with `pierces` when it
//!    cuts the solid, except when P and S lie on either side of the seam and the line cuts the
//!    solid: then the fall-back looks for a valid wrapping path.
//!
//! P or S inside the solid (the union of the semi-infinite cylinder and the ball) gives
//! `Inside` with the straight length.

use std::f64::consts::TAU;

use nalgebra::{Vector2, Vector3};

use super::cylinder::wrap_cylinder;
use super::sphere::wrap_sphere;
use super::tangency::{is_inside, norm2, segment_distance_to_origin, tangent_from_start, tangent_length};
use super::{in_own_scale, Solve, Status, WrapResult};

/// Relative depth (in units of |R|) by which a straight piece must enter the solid to count as
/// cutting it, and by which an arc may leave its section; absorbs rounding at tangent points.
pub const CONTACT_TOLERANCE: f64 = 1e-9;
/// Iteration cap of the safeguarded root solve of (F.9), per monotone piece.
pub const MAX_ITERATIONS: u32 = 100;

/// The shortest path from `p` to `s` over a sphere-capped cylinder of signed radius `r`.
pub fn wrap_capped_cylinder(r: f64, p: Vector3<f64>, s: Vector3<f64>) -> WrapResult {
    in_own_scale(r.abs(), &p, &s, |k, p, s| capped_path(r / k, p, s))
}

/// [`wrap_capped_cylinder`] in whatever scale `r` gives.
fn capped_path(r: f64, p: Vector3<f64>, s: Vector3<f64>) -> WrapResult {
    let ra = r.abs();
    if inside_solid(&p, ra) || inside_solid(&s, ra) {
        return WrapResult::straight(p, s, Status::Inside, true);
    }
    // Appendix F, opening: the path must run from the cylinder towards the sphere.
    let swap = p.z > s.z;
    let (p0, s0, r0) = if swap { (s, p, -r) } else { (p, s, r) };
    // A mirror in y turns clockwise wrapping into counter-clockwise.
    let mirror = r0 < 0.0;
    let m = |v: &Vector3<f64>| if mirror { Vector3::new(v.x, -v.y, v.z) } else { *v };
    let result = canonical(ra, m(&p0), m(&s0)).map_points(m);
    if swap {
        result.reversed()
    } else {
        result
    }
}

/// Inside the union of the semi-infinite cylinder z ≤ 0 and the ball, beyond the tolerance.
fn inside_solid(x: &Vector3<f64>, r: f64) -> bool {
    (x.z <= 0.0 && is_inside(x.xy().norm(), r)) || is_inside(x.norm(), r)
}

/// The solved sub-problems, kept to build the fall-back candidates from.
enum Answer {
    Straight(WrapResult),
    Cylinder(WrapResult),
    Sphere(WrapResult),
    Both(WrapResult),
    /// (F.12): the root of (F.9) says the path touches only the sphere.
    SphereOnly,
    /// The paper leaves the case undefined ((F.9) has no root in its bracket).
    Undefined,
}

/// Appendix F for R > 0 and P_z ≤ S_z.
fn canonical(r: f64, p: Vector3<f64>, s: Vector3<f64>) -> WrapResult {
    // A root search that proves (F.9) has no root is a determinate answer: `converged` turns
    // false only where an iteration stopped short of its tolerance.
    let mut count = Solve { iterations: 0, converged: true };
    let answer = tree(r, &p, &s, &mut count);
    let solve = Some(count);
    let mixed = p.z < 0.0 && s.z > 0.0;
    let tree_result = match &answer {
        // A straight answer stands as (A.2) makes it, except where P and S lie on either side of
        // the seam and the line cuts the solid: the tree's infinite-cylinder and sphere tests
        // then say nothing about the capped solid, and a valid wrapping path is looked for.
        Answer::Straight(w) if !(mixed && segment_cuts_solid(&p, &s, r)) => {
            let mut w = *w;
            w.pierces = segment_cuts_solid(&p, &s, r);
            w.solve = solve;
            return w;
        }
        Answer::Straight(w) => Some(*w),
        Answer::Cylinder(w) | Answer::Sphere(w) | Answer::Both(w) if valid(&answer, r) => {
            let mut w = *w;
            w.solve = solve;
            return w;
        }
        Answer::Cylinder(w) | Answer::Sphere(w) | Answer::Both(w) => Some(*w),
        Answer::SphereOnly | Answer::Undefined => None,
    };
    // Fall-back: the shortest valid path among the candidates.
    let both = if mixed { both_sections(r, &p, &s, &mut count) } else { Answer::Undefined };
    let candidates = [
        Answer::Straight(WrapResult::straight(p, s, Status::Straight, false)),
        Answer::Cylinder(wrap_cylinder(r, p, s)),
        Answer::Sphere(wrap_sphere(r, p, s)),
        both,
    ];
    let best = candidates
        .iter()
        .filter(|c| valid(c, r))
        .filter_map(|c| match c {
            Answer::Straight(w) | Answer::Cylinder(w) | Answer::Sphere(w) | Answer::Both(w) => Some(*w),
            Answer::SphereOnly | Answer::Undefined => None,
        })
        .min_by(|a, b| a.length.total_cmp(&b.length));
    let mut w = match (best, tree_result) {
        (Some(w), _) => w,
        (None, Some(w)) => w,
        (None, None) => WrapResult::straight(p, s, Status::Straight, false),
    };
    if w.status == Status::Straight {
        w.pierces = segment_cuts_solid(&p, &s, r);
    }
    w.fallback = true;
    w.solve = Some(count);
    w
}

/// The decision tree (F.1)-(F.7), (F.12).
fn tree(r: f64, p: &Vector3<f64>, s: &Vector3<f64>, solve: &mut Solve) -> Answer {
    let sphere = |w: WrapResult| if w.status == Status::Wrapped { Answer::Sphere(w) } else { Answer::Straight(w) };
    let cylinder = |w: WrapResult| if w.status == Status::Wrapped { Answer::Cylinder(w) } else { Answer::Straight(w) };
    if p.z >= 0.0 && s.z >= 0.0 {
        return sphere(wrap_sphere(r, *p, *s)); // (F.1)
    }
    if p.z <= 0.0 && s.z <= 0.0 {
        return cylinder(wrap_cylinder(r, *p, *s)); // (F.2)
    }
    // Now P_z < 0 < S_z.
    if s.xy().norm_squared() >= r * r {
        // (F.3): S outside the cylinder's volume.
        let c = wrap_cylinder(r, *p, *s);
        if c.status != Status::Wrapped {
            return Answer::Straight(c); // (F.4)
        }
        let pts = c.points();
        if pts[1].z <= 0.0 && pts[2].z <= 0.0 {
            return Answer::Cylinder(c); // (F.5)
        }
    }
    let sp = wrap_sphere(r, *p, *s);
    if sp.status != Status::Wrapped {
        return Answer::Straight(sp); // (F.6)
    }
    let pts = sp.points();
    if pts[1].z >= 0.0 && pts[2].z >= 0.0 {
        return Answer::Sphere(sp); // (F.7), read ≥
    }
    match both_sections(r, p, s, solve) {
        Answer::SphereOnly => Answer::Sphere(sp), // (F.12)
        other => other,
    }
}

/// (F.8)-(F.15): the path over the cylinder, then the seam point W, then the sphere.
fn both_sections(r: f64, p: &Vector3<f64>, s: &Vector3<f64>, solve: &mut Solve) -> Answer {
    let Some(q2) = tangent_from_start(p.xy(), r) else {
        return Answer::Undefined;
    };
    // (F.10), unwrapped in the direction of travel (counter-clockwise).
    let theta_p = p.y.atan2(p.x);
    let theta_q = theta_p + angle_ccw(p.xy(), q2);
    let theta_s = theta_p + angle_ccw(p.xy(), s.xy());
    let rho_s = s.xy().norm();
    let pq_xy = tangent_length(p.xy().norm_squared(), r);
    // (F.9) with R > 0 and its derivative in θ_W.
    let f = |w: f64| -p.z * rho_s * (w - theta_s).sin() + s.z * r * (w - theta_q) + s.z * pq_xy;
    let df = |w: f64| -p.z * rho_s * (w - theta_s).cos() + s.z * r;
    // (F.11): the guess, and the bracket [θ_P, θ_S] it lies in.
    let guess = theta_p - (theta_s - theta_p) * p.z / (s.z - p.z);
    // The length's derivative in θ_W has the sign of (F.9), so its minima are the roots where
    // (F.9) rises; a falling root is a longest path and is never taken.
    let minima: Vec<f64> = roots_in_bracket(&f, &df, theta_p, theta_s, theta_s, p.z, rho_s, s.z * r, solve)
        .into_iter()
        .flatten()
        .filter(|&w| df(w) >= 0.0)
        .collect();
    if minima.is_empty() {
        return Answer::Undefined;
    }
    // (F.12a): a minimum before Q means the path touches only the sphere.
    let paths: Vec<WrapResult> =
        minima.iter().filter(|&&w| w > theta_q).filter_map(|&w| seam_path(r, p, s, q2, theta_q, pq_xy, w)).collect();
    if paths.is_empty() {
        return if minima.iter().all(|&w| w <= theta_q) { Answer::SphereOnly } else { Answer::Undefined };
    }
    // With two minima, the shorter valid path; the guess of (F.11) breaks a tie.
    let valid_paths: Vec<WrapResult> = paths.iter().copied().filter(|w| valid(&Answer::Both(*w), r)).collect();
    let pool = if valid_paths.is_empty() { paths } else { valid_paths };
    let best = pool
        .into_iter()
        .min_by(|a, b| {
            let key = |w: &WrapResult| (w.length, (w.points()[2].y.atan2(w.points()[2].x) - guess).abs());
            key(a).partial_cmp(&key(b)).unwrap_or(std::cmp::Ordering::Equal)
        })
        .expect("at least one path");
    Answer::Both(best)
}

/// (F.13)-(F.15) and the sphere step from W, for a root θ_W of (F.9).
fn seam_path(
    r: f64,
    p: &Vector3<f64>,
    s: &Vector3<f64>,
    q2: Vector2<f64>,
    theta_q: f64,
    pq_xy: f64,
    theta_w: f64,
) -> Option<WrapResult> {
    // (F.13)
    let w = Vector3::new(r * theta_w.cos(), r * theta_w.sin(), 0.0);
    let arc = r * (theta_w - theta_q);
    // (F.14), with W_z = 0.
    let qz = arc * p.z / (arc + pq_xy);
    let q = Vector3::new(q2.x, q2.y, qz);
    // T from the sphere algorithm with W and S as bounding points.
    let sp = wrap_sphere(r, w, *s);
    if sp.status != Status::Wrapped {
        return None;
    }
    let t = sp.points()[2];
    let seg_pq = norm2(pq_xy, qz - p.z);
    let seg_qw = norm2(arc, qz); // (F.15) as DESIGN.md reads it: W_z − Q_z = −Q_z.
    Some(WrapResult::wrapped(&[*p, q, w, t, *s], &[seg_pq, seg_qw, sp.segments()[1], sp.segments()[2]]))
}

/// Counter-clockwise angle from direction `a` to direction `b`, in [0, 2π).
fn angle_ccw(a: Vector2<f64>, b: Vector2<f64>) -> f64 {
    let x = (a.x * b.y - a.y * b.x).atan2(a.dot(&b));
    if x < 0.0 {
        x + TAU
    } else {
        x
    }
}

/// All roots of `f` in [lo, hi]. `f(θ) = −P_z ρ_S sin(θ − θ_S) + c·θ + const` has f'(θ) = 0
/// where cos(θ − θ_S) = −c / (−P_z ρ_S); those points (at most two in a bracket shorter than
/// 2π) split it into monotone pieces, each solved by safeguarded Newton.
#[allow(clippy::too_many_arguments)]
fn roots_in_bracket(
    f: &impl Fn(f64) -> f64,
    df: &impl Fn(f64) -> f64,
    lo: f64,
    hi: f64,
    theta_s: f64,
    pz: f64,
    rho_s: f64,
    c: f64,
    solve: &mut Solve,
) -> [Option<f64>; 3] {
    let mut cuts = [lo, hi, hi, hi];
    let mut n = 1;
    let amp = -pz * rho_s;
    if amp > 0.0 && (c / amp).abs() <= 1.0 {
        let a = (-c / amp).acos();
        for d in [-a, a - TAU] {
            let x = theta_s + d;
            if x > lo && x < hi {
                cuts[n] = x;
                n += 1;
            }
        }
    }
    cuts[n] = hi;
    cuts[1..=n].sort_by(f64::total_cmp);
    let mut roots = [None; 3];
    for k in 0..n {
        roots[k] = monotone_root(f, df, cuts[k], cuts[k + 1], solve);
    }
    roots
}

/// The root of a monotone `f` on [a, b], if `f` changes sign there: Newton steps, replaced by
/// bisection whenever they leave the shrinking bracket.
fn monotone_root(f: &impl Fn(f64) -> f64, df: &impl Fn(f64) -> f64, a: f64, b: f64, solve: &mut Solve) -> Option<f64> {
    let (mut a, mut b) = (a, b);
    let (fa, fb) = (f(a), f(b));
    if fa == 0.0 {
        return Some(a);
    }
    if fb == 0.0 {
        return Some(b);
    }
    if fa.signum() == fb.signum() {
        return None;
    }
    let rising = fb > 0.0;
    let mut x = 0.5 * (a + b);
    for _ in 0..MAX_ITERATIONS {
        solve.iterations += 1;
        let fx = f(x);
        if fx == 0.0 {
            return Some(x);
        }
        if (fx > 0.0) == rising {
            b = x;
        } else {
            a = x;
        }
        let d = df(x);
        let newton = x - fx / d;
        let next = if d != 0.0 && newton > a && newton < b { newton } else { 0.5 * (a + b) };
        if (next - x).abs() <= 4.0 * f64::EPSILON * x.abs().max(1.0) || b - a <= 4.0 * f64::EPSILON * x.abs().max(1.0) {
            return Some(next);
        }
        x = next;
    }
    solve.converged = false; // the iteration cap, short of the tolerance
    Some(x)
}

/// Whether a candidate path is a valid path over the solid (module docs, step 4).
fn valid(answer: &Answer, r: f64) -> bool {
    let eps = CONTACT_TOLERANCE * r;
    match answer {
        Answer::SphereOnly | Answer::Undefined => false,
        Answer::Straight(w) => !segment_cuts_solid(&w.points()[0], &w.points()[1], r),
        Answer::Cylinder(w) | Answer::Sphere(w) if w.status != Status::Wrapped => false,
        Answer::Cylinder(w) => {
            let x = w.points();
            x[1].z <= eps
                && x[2].z <= eps
                && !segment_cuts_solid(&x[0], &x[1], r)
                && !segment_cuts_solid(&x[2], &x[3], r)
        }
        Answer::Sphere(w) => {
            let x = w.points();
            x[1].z >= -eps
                && x[2].z >= -eps
                && !segment_cuts_solid(&x[0], &x[1], r)
                && !segment_cuts_solid(&x[2], &x[3], r)
        }
        Answer::Both(w) => {
            let x = w.points();
            x[3].z >= -eps && !segment_cuts_solid(&x[0], &x[1], r) && !segment_cuts_solid(&x[3], &x[4], r)
        }
    }
}

/// True when the segment from `a` to `b` passes through the solid deeper than the contact
/// tolerance: the part at z ≤ 0 against the cylinder, the part at z ≥ 0 against the ball
/// (below the seam the ball lies inside the cylinder).
pub fn segment_cuts_solid(a: &Vector3<f64>, b: &Vector3<f64>, r: f64) -> bool {
    let limit = r.abs() * (1.0 - CONTACT_TOLERANCE);
    // Split the segment at z = 0.
    let (lower, upper) = split_at_seam(a, b);
    let cuts_lower = lower.is_some_and(|(x, y)| segment_distance_to_origin::<2>(&x.xy(), &y.xy()) < limit);
    let cuts_upper = upper.is_some_and(|(x, y)| segment_distance_to_origin::<3>(&x, &y) < limit);
    cuts_lower || cuts_upper
}

type Piece = Option<(Vector3<f64>, Vector3<f64>)>;

fn split_at_seam(a: &Vector3<f64>, b: &Vector3<f64>) -> (Piece, Piece) {
    match (a.z <= 0.0, b.z <= 0.0) {
        (true, true) => (Some((*a, *b)), None),
        (false, false) => (None, Some((*a, *b))),
        _ => {
            let t = a.z / (a.z - b.z);
            let m = a + (b - a) * t;
            if a.z <= 0.0 {
                (Some((*a, m)), Some((m, *b)))
            } else {
                (Some((m, *b)), Some((*a, m)))
            }
        }
    }
}
