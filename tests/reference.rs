//! The f64 reference held to geometry itself: tangency, symmetry, continuity, the unrolled
//! cylinder, reductions between obstacle sets, degenerate cases and bad input.

mod common;

use common::cases::{self, Expect, Set};
use common::{frame, point, rel, rng, unit};
use musclewrap::wrap::{capped_cylinder, cylinder, sphere};
use musclewrap::{CappedCylinder, Cylinder, DoubleCylinder, Frame, ObstacleSet, Status, WrapResult};
use nalgebra::Vector3;
use rand::Rng;

fn sphere_set(r: f64) -> ObstacleSet {
    ObstacleSet::Sphere(musclewrap::Sphere::new("sphere", r, Frame::IDENTITY).unwrap())
}
fn cylinder_set(r: f64) -> ObstacleSet {
    ObstacleSet::Cylinder(Cylinder::new("cylinder", r, Frame::IDENTITY).unwrap())
}
fn capped_set(r: f64) -> ObstacleSet {
    ObstacleSet::CappedCylinder(CappedCylinder::new("capped", r, Frame::IDENTITY).unwrap())
}

fn assert_finite(w: &WrapResult, what: &str) {
    assert!(w.length.is_finite(), "{what}: length {}", w.length);
    for p in w.points() {
        assert!(p.iter().all(|c| c.is_finite()), "{what}: point {p:?}");
    }
    let sum: f64 = w.segments().iter().sum();
    assert!(rel(sum, w.length) < 1e-14, "{what}: segments sum {sum} vs length {}", w.length);
}

#[test]
fn degenerate_cases_answer_as_documented() {
    for c in cases::all() {
        let set = match c.set {
            Set::Sphere => sphere_set(c.radius),
            Set::Cylinder => cylinder_set(c.radius),
            Set::CappedCylinder => capped_set(c.radius),
        };
        let w = set.wrap(&c.p, &c.s).unwrap();
        assert_finite(&w, c.name);
        assert_eq!(w.points()[0], c.p, "{}: first point is P", c.name);
        assert_eq!(*w.points().last().unwrap(), c.s, "{}: last point is S", c.name);
        let straight = (c.s - c.p).norm();
        match c.expect {
            Expect::Inside => {
                assert_eq!(w.status, Status::Inside, "{}", c.name);
                assert!(w.pierces, "{}", c.name);
                assert!(rel(w.length, straight) < 1e-15, "{}", c.name);
            }
            Expect::Straight { pierces } => {
                assert_eq!(w.status, Status::Straight, "{}", c.name);
                assert_eq!(w.pierces, pierces, "{}", c.name);
                assert!((w.length - straight).abs() <= 1e-15 * straight.max(1.0), "{}", c.name);
            }
            Expect::Wrapped { length } => {
                assert_eq!(w.status, Status::Wrapped, "{}", c.name);
                assert!(rel(w.length, length) < 1e-13, "{}: {} vs {length}", c.name, w.length);
            }
            Expect::Onset { length } => {
                assert!(w.status != Status::Inside, "{}", c.name);
                assert!(rel(w.length, length) < 1e-12, "{}: {} vs {length}", c.name, w.length);
            }
        }
    }
}

/// Random sphere cases: every wrapped path lies in the plane O, P, S, touches the sphere
/// tangentially at Q and T, and its arc is the angle between them; straight paths miss the ball.
#[test]
fn sphere_paths_are_tangent_and_planar() {
    let mut rng = rng(1);
    let mut wrapped = 0;
    for i in 0..8000 {
        let r = rng.random_range(0.2..2.0);
        let (p, s) = (point(&mut rng, 4.0), point(&mut rng, 4.0));
        let w = sphere::wrap_sphere(r, p, s);
        let case = format!("case {i}: r {r}, p {p:?}, s {s:?}");
        assert_finite(&w, &case);
        match w.status {
            Status::Inside => assert!(p.norm() < r || s.norm() < r, "{case}"),
            Status::Straight => {
                assert!(w.length == (s - p).norm(), "{case}");
                assert!(segment_distance(&p, &s) >= r * (1.0 - 1e-12), "{case}: straight path enters the ball");
            }
            Status::Wrapped => {
                wrapped += 1;
                let x = w.points();
                let (q, t) = (x[1], x[2]);
                assert!(rel(q.norm(), r) < 1e-13 && rel(t.norm(), r) < 1e-13, "{case}: contacts on the surface");
                assert!((q - p).dot(&q).abs() < 1e-12 * r * (q - p).norm().max(r), "{case}: PQ tangent");
                assert!((s - t).dot(&t).abs() < 1e-12 * r * (s - t).norm().max(r), "{case}: TS tangent");
                let n = p.cross(&s).normalize();
                assert!(q.dot(&n).abs() < 1e-12 && t.dot(&n).abs() < 1e-12, "{case}: planar");
                let angle = q.cross(&t).norm().atan2(q.dot(&t));
                assert!((w.segments()[1] - r * angle).abs() < 1e-12, "{case}: arc");
                assert!(w.length >= (s - p).norm() * (1.0 - 1e-15), "{case}: shorter than straight");
                assert!(segment_distance(&p, &s) < r * (1.0 + 1e-12), "{case}: wraps although PS misses the ball");
            }
        }
    }
    assert!(wrapped > 500, "only {wrapped} wrapped cases");
}

fn segment_distance(a: &Vector3<f64>, b: &Vector3<f64>) -> f64 {
    musclewrap::wrap::tangency::segment_distance_to_origin::<3>(a, b)
}

/// Random cylinder cases: contacts on the surface and tangent in the cross-section, the path
/// turning the way the radius's sign says, and the unrolled path a straight line (equal slope
/// in every piece, length √(L_xy² + Δz²)).
#[test]
fn cylinder_paths_are_tangent_and_unroll_to_a_straight_line() {
    let mut rng = rng(2);
    let mut wrapped = 0;
    for i in 0..4000 {
        let r: f64 = rng.random_range(0.2..2.0) * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        let (p, s) = (point(&mut rng, 4.0), point(&mut rng, 4.0));
        let w = cylinder::wrap_cylinder(r, p, s);
        let case = format!("case {i}: r {r}, p {p:?}, s {s:?}");
        assert_finite(&w, &case);
        if w.status != Status::Wrapped {
            assert!(w.length == (s - p).norm(), "{case}");
            continue;
        }
        wrapped += 1;
        let x = w.points();
        let (q, t) = (x[1], x[2]);
        assert!(rel(q.xy().norm(), r.abs()) < 1e-13 && rel(t.xy().norm(), r.abs()) < 1e-13, "{case}");
        assert!((q - p).xy().dot(&q.xy()).abs() < 1e-12 * (q - p).norm().max(1.0), "{case}: PQ tangent");
        assert!((s - t).xy().dot(&t.xy()).abs() < 1e-12 * (s - t).norm().max(1.0), "{case}: TS tangent");
        // Direction of travel at Q is along sgn(R)·e_θ.
        let e_theta = Vector3::new(-q.y, q.x, 0.0) * r.signum();
        assert!((q - p).dot(&e_theta) >= -1e-12, "{case}: turns against its radius's sign");
        // Unrolled: equal slopes, total = hypot.
        let pq = (q - p).xy().norm();
        let qt = w.segments()[1].powi(2) - (t.z - q.z).powi(2);
        let qt = qt.max(0.0).sqrt();
        let ts = (s - t).xy().norm();
        let total = pq + qt + ts;
        assert!(rel(w.length, total.hypot(s.z - p.z)) < 1e-12, "{case}: unrolled length");
        let slope = (s.z - p.z) / total;
        assert!(((q.z - p.z) - slope * pq).abs() < 1e-12 * total.max(1.0), "{case}: slope PQ");
        assert!(((s.z - t.z) - slope * ts).abs() < 1e-12 * total.max(1.0), "{case}: slope TS");
        assert!(qt <= std::f64::consts::PI * r.abs() * (1.0 + 1e-12), "{case}: wrap angle above 180°");
    }
    assert!(wrapped > 1000, "only {wrapped} wrapped cases");
}

/// Swapping P and S and negating R (both radii for the double cylinder, with U and V swapped)
/// is the same path walked backwards: same length, same status.
#[test]
fn swapping_p_and_s_with_the_radius_negated_keeps_the_length() {
    let mut rng = rng(3);
    for i in 0..3000 {
        let r: f64 = rng.random_range(0.2..2.0) * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        let (p, s) = (point(&mut rng, 4.0), point(&mut rng, 4.0));
        let case = format!("case {i}: r {r}, p {p:?}, s {s:?}");
        let pairs = [
            (sphere_set(r.abs()), sphere_set(r.abs())),
            (cylinder_set(r), cylinder_set(-r)),
            (capped_set(r), capped_set(-r)),
        ];
        for (a, b) in pairs {
            let (f, g) = (a.wrap(&p, &s).unwrap(), b.wrap(&s, &p).unwrap());
            assert_eq!(f.status, g.status, "{} {case}", a.kind());
            assert!(rel(f.length, g.length) < 1e-12, "{} {case}: {} vs {}", a.kind(), f.length, g.length);
        }
        let (u, v) = separated_pair(&mut rng);
        let flip = |c: &Cylinder| Cylinder::new("c", -c.radius(), *c.frame()).unwrap();
        let fwd = ObstacleSet::DoubleCylinder(DoubleCylinder { u, v });
        let back = ObstacleSet::DoubleCylinder(DoubleCylinder { u: flip(&v), v: flip(&u) });
        let (f, g) = (fwd.wrap(&p, &s).unwrap(), back.wrap(&s, &p).unwrap());
        if f.solve.unwrap().converged && g.solve.unwrap().converged {
            assert_eq!(f.status, g.status, "double {case}");
            assert!(rel(f.length, g.length) < 1e-10, "double {case}: {} vs {}", f.length, g.length);
        }
    }
}

/// Two cylinders that do not interfere where a path can contact them (the paper's condition
/// for the double cylinder): U on the z axis, V's axis within 0.3 rad of z, 3 to 4 away in x.
fn separated_pair(rng: &mut rand_chacha::ChaCha8Rng) -> (Cylinder, Cylinder) {
    let sign = |rng: &mut rand_chacha::ChaCha8Rng| if rng.random_bool(0.5) { 1.0 } else { -1.0 };
    let ru = rng.random_range(0.3..0.8) * sign(rng);
    let rv = rng.random_range(0.3..0.8) * sign(rng);
    let tilt = nalgebra::Rotation3::from_axis_angle(
        &nalgebra::Unit::new_normalize(Vector3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), 0.0)),
        rng.random_range(0.0..0.3),
    );
    let spin = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), rng.random_range(0.0..std::f64::consts::TAU));
    let fv = Frame {
        origin: Vector3::new(rng.random_range(3.0..4.0), rng.random_range(-0.5..0.5), rng.random_range(-0.5..0.5)),
        axes: (tilt * spin).into_inner(),
    };
    (Cylinder::new("u", ru, Frame::IDENTITY).unwrap(), Cylinder::new("v", rv, fv).unwrap())
}

fn random_cylinder(rng: &mut rand_chacha::ChaCha8Rng) -> Cylinder {
    let r = rng.random_range(0.3..1.2) * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
    Cylinder::new("c", r, frame(rng, 2.0)).unwrap()
}

/// At the 0° end of the wrapping rule the path leaves the obstacle smoothly: find the onset by
/// bisection along a line of S positions and compare lengths just either side. (At 180° the
/// path jumps by design; those transitions are counted, not tested for continuity.)
#[test]
fn length_is_continuous_at_wrap_onset() {
    let mut rng = rng(4);
    let mut onsets = [0usize; 3];
    for i in 0..3000 {
        let kind = i % 3;
        let r: f64 = rng.random_range(0.3..1.5) * if kind == 0 || rng.random_bool(0.5) { 1.0 } else { -1.0 };
        let set = [sphere_set(r.abs()), cylinder_set(r), capped_set(r)][kind];
        let p = point(&mut rng, 4.0);
        let (s0, s1) = (point(&mut rng, 4.0), point(&mut rng, 4.0));
        let at = |t: f64| set.wrap(&p, &(s0 + (s1 - s0) * t)).unwrap();
        let (a, b) = (at(0.0), at(1.0));
        if a.status == Status::Inside
            || b.status == Status::Inside
            || (a.status == Status::Wrapped) == (b.status == Status::Wrapped)
        {
            continue;
        }
        let (mut lo, mut hi) = (0.0, 1.0);
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            let m = at(mid);
            if m.status == Status::Inside {
                break;
            }
            if (m.status == Status::Wrapped) == (a.status == Status::Wrapped) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let (x, y) = (at(lo), at(hi));
        if x.status == Status::Inside || y.status == Status::Inside || x.fallback || y.fallback {
            continue;
        }
        let w = if x.status == Status::Wrapped { &x } else { &y };
        let arcs: f64 = w.segments().iter().skip(1).take(w.segments().len() - 2).sum();
        let gap = (x.length - y.length).abs();
        let step = (s1 - s0).norm() * (hi - lo);
        if arcs < 1e-4 {
            onsets[kind] += 1;
            assert!(
                gap <= 2.0 * step + 1e-12,
                "{} case {i}: length jumps by {gap} at onset (p {p:?}, s {:?})",
                set.kind(),
                s0 + (s1 - s0) * lo
            );
        }
    }
    assert!(onsets.iter().all(|&n| n >= 20), "onsets tested per set (sphere, cylinder, capped): {onsets:?}");
}

/// A second cylinder far out of the path's way, on the side that keeps it inactive, leaves the
/// double cylinder equal to the single cylinder U.
#[test]
fn double_cylinder_reduces_to_a_single_cylinder_when_one_is_out_of_the_way() {
    let mut rng = rng(5);
    let mut compared = 0;
    for i in 0..500 {
        let u = random_cylinder(&mut rng);
        let (p, s) = (point(&mut rng, 4.0), point(&mut rng, 4.0));
        let single = ObstacleSet::Cylinder(u).wrap(&p, &s).unwrap();
        if single.status != Status::Wrapped {
            continue;
        }
        // V: 1000 away along its own −y, x axis chosen so that S has the smallest V-frame x
        // of P, S and all of U. Seen from V's +z everything then lies counter-clockwise of S,
        // so V (radius > 0) is inactive for any path that arrives at S from the scene.
        // x is kept perpendicular to U's axis, so all of U lies at V-frame x ≥ x(c) − |R_U|.
        let (c, zu) = (u.frame().origin, u.frame().axes.column(2).into_owned());
        let ex = (p - s).normalize() + (c - s).normalize();
        let ex = (ex - zu * ex.dot(&zu)).normalize();
        if (c - s).dot(&ex) <= u.radius().abs() * 1.01 || (p - s).dot(&ex) <= 0.0 {
            continue;
        }
        let ey = {
            let a = unit(&mut rng);
            (a - ex * a.dot(&ex)).normalize()
        };
        let far = Frame { origin: s - ey * 1e3, axes: nalgebra::Matrix3::from_columns(&[ex, ey, ex.cross(&ey)]) };
        let v = Cylinder::new("v", 0.5, far).unwrap();
        if ObstacleSet::Cylinder(v).wrap(&p, &s).unwrap().status == Status::Wrapped {
            continue;
        }
        let double = ObstacleSet::DoubleCylinder(DoubleCylinder { u, v }).wrap(&p, &s).unwrap();
        let case = format!("case {i}: p {p:?}, s {s:?}, u {u:?}, v {v:?}");
        assert_eq!(double.active, Some([true, false]), "{case}");
        assert!(rel(double.length, single.length) < 1e-13, "{case}");
        compared += 1;
    }
    assert!(compared > 100, "compared {compared}");
}

/// Random double-cylinder cases where both cylinders are active: every contact on its surface,
/// every straight piece tangent, and no kink at any contact (the path is a geodesic there).
#[test]
fn double_cylinder_paths_are_tangent_and_smooth_at_every_contact() {
    let mut rng = rng(6);
    let mut checked = 0;
    let mut not_converged = 0;
    for i in 0..6000 {
        let (u, v) = separated_pair(&mut rng);
        let p = Vector3::new(rng.random_range(-4.0..-1.0), rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0));
        let s = v.frame().origin
            + Vector3::new(rng.random_range(1.0..4.0), rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0));
        let w = ObstacleSet::DoubleCylinder(DoubleCylinder { u, v }).wrap(&p, &s).unwrap();
        let case = format!("case {i}: p {p:?}, s {s:?}, u {u:?}, v {v:?}");
        assert_finite(&w, &case);
        let solve = w.solve.unwrap();
        if !solve.converged {
            not_converged += 1;
            continue;
        }
        if w.active != Some([true, true]) {
            continue;
        }
        checked += 1;
        let x: Vec<_> = w.points().to_vec();
        let (fu, fv) = (u.frame(), v.frame());
        let (q, g) = (fu.to_local(&x[1]), fu.to_local(&x[2]));
        let (h, t) = (fv.to_local(&x[3]), fv.to_local(&x[4]));
        for (pt, r) in [(q, u.radius()), (g, u.radius()), (h, v.radius()), (t, v.radius())] {
            assert!(rel(pt.xy().norm(), r.abs()) < 1e-12, "{case}: contact off its surface");
        }
        // Smoothness: the unit direction arriving at each contact equals the one leaving it.
        let helix_dir = |a: Vector3<f64>, b: Vector3<f64>, r: f64, at_end: bool| {
            let c = if at_end { b } else { a };
            let e = Vector3::new(-c.y, c.x, 0.0).normalize() * r.signum();
            let len = ((a.xy().norm() * angle_between(a, b)).powi(2) + (b.z - a.z).powi(2)).sqrt();
            (e * (a.xy().norm() * angle_between(a, b)) + Vector3::z() * (b.z - a.z)) / len
        };
        let dir = |a: &Vector3<f64>, b: &Vector3<f64>| (b - a).normalize();
        let tol = 1e-7;
        let at_q = fu.axes.transpose() * dir(&x[0], &x[1]);
        let hu = helix_dir(q, g, u.radius(), false);
        if (x[2] - x[1]).norm() > 1e-6 {
            assert!((at_q - hu).norm() < tol, "{case}: kink at Q {:?} vs {:?}", at_q, hu);
            assert!(
                (fu.axes.transpose() * dir(&x[2], &x[3]) - helix_dir(q, g, u.radius(), true)).norm() < tol,
                "{case}: kink at G"
            );
        }
        if (x[4] - x[3]).norm() > 1e-6 {
            assert!(
                (fv.axes.transpose() * dir(&x[2], &x[3]) - helix_dir(h, t, v.radius(), false)).norm() < tol,
                "{case}: kink at H"
            );
            assert!(
                (fv.axes.transpose() * dir(&x[4], &x[5]) - helix_dir(h, t, v.radius(), true)).norm() < tol,
                "{case}: kink at T"
            );
        }
    }
    assert!(checked > 200, "checked {checked}, not converged {not_converged}");
    assert!(not_converged * 100 < checked, "not converged {not_converged} of {checked}");
}

fn angle_between(a: Vector3<f64>, b: Vector3<f64>) -> f64 {
    let (a, b) = (a.xy(), b.xy());
    (a.x * b.y - a.y * b.x).abs().atan2(a.dot(&b))
}

/// Where the capped cylinder's path touches one section only it is exactly the sphere's or the
/// cylinder's path; where it touches both, it is tangent and smooth at Q, W and T.
#[test]
fn capped_cylinder_agrees_with_its_sections_and_is_smooth_at_the_seam() {
    let mut rng = rng(7);
    let mut seen = [0usize; 3];
    for i in 0..6000 {
        let r = rng.random_range(0.3..1.5) * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        let (p, s) = (point(&mut rng, 4.0), point(&mut rng, 4.0));
        let w = capped_cylinder::wrap_capped_cylinder(r, p, s);
        let case = format!("case {i}: r {r}, p {p:?}, s {s:?}");
        assert_finite(&w, &case);
        if w.status != Status::Wrapped || w.fallback {
            continue;
        }
        let x = w.points();
        if x.len() == 4 {
            let (q, t) = (x[1], x[2]);
            if q.z >= 0.0
                && t.z >= 0.0
                && q.norm() > 0.0
                && rel(q.norm(), r.abs()) < 1e-12
                && rel(t.norm(), r.abs()) < 1e-12
            {
                let sp = sphere::wrap_sphere(r.abs(), p, s);
                assert!(rel(sp.length, w.length) < 1e-14, "{case}");
                seen[0] += 1;
            } else {
                let cy = cylinder::wrap_cylinder(r, p, s);
                assert!(rel(cy.length, w.length) < 1e-14, "{case}");
                assert!(q.z <= 1e-9 && t.z <= 1e-9, "{case}: cylinder arc above the seam");
                seen[1] += 1;
            }
        } else {
            assert_eq!(x.len(), 5, "{case}");
            seen[2] += 1;
            // Listed from the input P: reversed when Appendix F swapped P and S.
            let (q, wp, t) = if x[1].z <= x[3].z { (x[1], x[2], x[3]) } else { (x[3], x[2], x[1]) };
            let r = if x[1].z <= x[3].z { r } else { -r };
            assert!(wp.z == 0.0 && rel(wp.norm(), r.abs()) < 1e-13, "{case}: W on the seam");
            assert!(q.z <= 0.0 && rel(q.xy().norm(), r.abs()) < 1e-13, "{case}: Q on the cylinder");
            assert!(t.z >= -1e-12 && rel(t.norm(), r.abs()) < 1e-12, "{case}: T on the sphere");
            // Smooth at W: the helix direction equals the great circle's direction.
            let dtheta = angle_between(q, wp);
            let e = Vector3::new(-wp.y, wp.x, 0.0).normalize() * r.signum();
            let helix = (e * (r.abs() * dtheta) + Vector3::z() * (0.0 - q.z)).normalize();
            let circle = {
                let n = wp.cross(&t);
                if n.norm() < 1e-9 {
                    continue;
                }
                n.cross(&wp).normalize()
            };
            assert!((helix - circle).norm() < 1e-7, "{case}: kink at W: {helix:?} vs {circle:?}");
        }
    }
    assert!(seen.iter().all(|&n| n > 25), "sphere-only, cylinder-only, both: {seen:?}");
}

/// The shortest path's length is 1-Lipschitz in its end point within one winding: as S moves
/// across the seam the capped cylinder's length moves no faster than S, except at the 180°
/// flips of (A.2).
#[test]
fn capped_cylinder_is_continuous_across_the_seam() {
    let mut rng = rng(8);
    let mut steps = 0;
    let mut switches = 0;
    for i in 0..200 {
        let r = rng.random_range(0.5..1.5) * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        let p = Vector3::new(rng.random_range(-4.0..4.0), rng.random_range(-4.0..4.0), rng.random_range(-4.0..-1.0));
        let phi = rng.random_range(0.0..std::f64::consts::TAU);
        let rho = rng.random_range(0.2..3.0);
        let n = 2000;
        let mut prev: Option<(Vector3<f64>, WrapResult)> = None;
        for k in 0..=n {
            let z = -2.0 + 4.0 * k as f64 / n as f64;
            let s = Vector3::new(rho * phi.cos(), rho * phi.sin(), z);
            let w = capped_cylinder::wrap_capped_cylinder(r, p, s);
            if w.status == Status::Inside {
                prev = None;
                continue;
            }
            if let Some((s0, w0)) = prev {
                let flip = (w0.status == Status::Wrapped) != (w.status == Status::Wrapped);
                // The sphere steps go the short way whatever the sign of R: where the sphere-only
                // path turns against it, the tree switches direction and the length jumps.
                let switch = against(&w, r) != against(&w0, r);
                if switch {
                    switches += 1;
                }
                if !flip && !switch && !w.fallback && !w0.fallback {
                    steps += 1;
                    let d = (w.length - w0.length).abs();
                    assert!(
                        d <= (s - s0).norm() * (1.0 + 1e-6) + 1e-12,
                        "case {i} step {k}: length moves {d} for a step of {} (p {p:?}, s {s:?}, r {r})",
                        (s - s0).norm()
                    );
                }
            }
            prev = Some((s, w));
        }
    }
    assert!(steps > 100_000, "steps {steps}");
    assert!(switches * 100 < steps, "direction switches {switches} of {steps} steps");
}

/// Whether a wrapped capped-cylinder path turns about the axis against the sign of `r`
/// (listed from P, so the sense is measured from the first contact to the last).
fn against(w: &WrapResult, r: f64) -> bool {
    if w.status != Status::Wrapped {
        return false;
    }
    let x = w.points();
    let (a, b) = (x[1].xy(), x[x.len() - 2].xy());
    r.signum() * (a.x * b.y - a.y * b.x) < -1e-12
}

#[test]
fn bad_input_is_rejected_with_the_field_named() {
    let msg = |e: musclewrap::Error| e.to_string();
    assert!(msg(musclewrap::Sphere::new("sphere", 0.0, Frame::IDENTITY).unwrap_err()).contains("sphere.radius = 0"));
    assert!(msg(musclewrap::Sphere::new("sphere", -1.0, Frame::IDENTITY).unwrap_err()).contains("sphere.radius = -1"));
    assert!(msg(Cylinder::new("cyl", f64::NAN, Frame::IDENTITY).unwrap_err()).contains("cyl.radius = NaN"));
    assert!(msg(CappedCylinder::new("cap", f64::INFINITY, Frame::IDENTITY).unwrap_err()).contains("cap.radius = inf"));
    let set = cylinder_set(1.0);
    let e = set.wrap(&Vector3::new(f64::NAN, 0.0, 0.0), &Vector3::new(1.0, 2.0, 3.0)).unwrap_err();
    assert!(msg(e).contains("p[0] = NaN"));
    let e = set.wrap(&Vector3::new(2.0, 0.0, 0.0), &Vector3::new(1.0, f64::NEG_INFINITY, 3.0)).unwrap_err();
    assert!(msg(e).contains("s[1] = -inf"));
    let e = Frame::from_x_z("f", Vector3::zeros(), Vector3::new(1.0, 0.01, 0.0), Vector3::z()).unwrap_err();
    assert!(msg(e).contains("f.x"), "not unit");
    let e =
        Frame::from_x_z("f", Vector3::zeros(), Vector3::new(1.0, 0.0, 0.0), Vector3::new(0.01, 0.0, 1.0).normalize())
            .unwrap_err();
    assert!(msg(e).contains("perpendicular"));
    // Within 1e-6 of orthonormal is re-orthonormalised.
    let f = Frame::from_x_z("f", Vector3::zeros(), Vector3::new(1.0, 1e-7, 0.0), Vector3::z()).unwrap();
    assert!((f.axes.transpose() * f.axes - nalgebra::Matrix3::identity()).norm() < 1e-15);
}

/// Cases a review found: (F.9) with two roots in one piece (a sign error in the critical points
/// once made these straight), a root that is a longest path, and a straight (F.6) answer that
/// cut the cylinder section. Lengths from a dense search over θ_W done independently.
#[test]
fn capped_cylinder_review_cases_wrap_their_shortest_path() {
    let cases = [
        (
            Vector3::new(0.35802170964998137, 2.75054489400749, -1.1145794316057422),
            Vector3::new(1.476713930417466, -3.7566907036873305, 1.239430552106299),
            7.976296,
        ),
        (
            Vector3::new(0.9297425689868719, -2.824780827272857, -3.9099888119499946),
            Vector3::new(-2.8610262555166583, 2.0936292404073233, 3.462562574073464),
            10.48259,
        ),
    ];
    for (p, s, length) in cases {
        let w = capped_cylinder::wrap_capped_cylinder(1.0, p, s);
        assert_eq!(w.status, Status::Wrapped, "p {p:?} s {s:?}: {w:?}");
        assert!((w.length - length).abs() < 1e-5, "p {p:?} s {s:?}: {} vs {length}", w.length);
    }
}
