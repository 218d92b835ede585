//! No wrong answer leaves silently: properties every obstacle set holds on seeded random cases,
//! with the reproducers of what a black-box fuzzer found (issue 18) among them. A path is never
//! shorter than its chord; a case scaled by k gives k times the length over the whole f64
//! range; P = S is straight with length 0; contact points lie on the surface; degenerate
//! geometry answers, it does not panic.

mod common;

use common::{frame, rel, rng, unit};
use musclewrap::wrap::{Quadrant, WrapCylinder, WrapSphere};
use musclewrap::{CappedCylinder, Cylinder, DoubleCylinder, Ellipsoid, Frame, ObstacleSet, Sphere, Status};
use nalgebra::Vector3;
use rand::Rng;
use rand_chacha::ChaCha8Rng;

/// One random obstacle set of each kind, its size about `r`, placed by a random frame.
fn sets(rng: &mut ChaCha8Rng) -> Vec<ObstacleSet> {
    let r = rng.random_range(0.3..2.0);
    let sign = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
    let f = frame(rng, 1.0);
    let offset = Frame { origin: f.to_parent(&Vector3::new(3.0 * r, 0.5, 0.0)), axes: frame(rng, 1.0).axes };
    let radii = Vector3::new(r, rng.random_range(0.3..2.0), rng.random_range(0.3..3.0));
    vec![
        ObstacleSet::Sphere(Sphere::new("sphere", r, f).unwrap()),
        ObstacleSet::Cylinder(Cylinder::new("cylinder", sign * r, f).unwrap()),
        ObstacleSet::CappedCylinder(CappedCylinder::new("capped", sign * r, f).unwrap()),
        ObstacleSet::DoubleCylinder(DoubleCylinder {
            u: Cylinder::new("u", sign * r, f).unwrap(),
            v: Cylinder::new("v", -sign * 0.7 * r, offset).unwrap(),
        }),
        ObstacleSet::Ellipsoid(Ellipsoid::new("ellipsoid", radii, f).unwrap()),
        ObstacleSet::WrapSphere(WrapSphere {
            sphere: Sphere::new("wrap_sphere", r, f).unwrap(),
            quadrant: quadrant(rng),
        }),
        ObstacleSet::WrapCylinder(WrapCylinder::new("wrap_cylinder", r, 3.0 * r, quadrant(rng), f).unwrap()),
    ]
}

/// Any of OpenSim's quadrants, all among them.
fn quadrant(rng: &mut ChaCha8Rng) -> Quadrant {
    let names = ["all", "+x", "-x", "+y", "-y", "+z", "-z"];
    Quadrant::parse(names[rng.random_range(0..names.len())]).unwrap()
}

/// A point on the surface of `set` (U's for the double cylinder), to the last bit it can be.
fn on_surface(set: &ObstacleSet, rng: &mut ChaCha8Rng) -> Vector3<f64> {
    let u = unit(rng);
    match set {
        ObstacleSet::Sphere(o) => o.frame().to_parent(&(u * o.radius())),
        ObstacleSet::Cylinder(o) => {
            let d = Vector3::new(u.x, u.y, 0.0).normalize() * o.radius().abs();
            o.frame().to_parent(&Vector3::new(d.x, d.y, 2.0 * u.z))
        }
        ObstacleSet::CappedCylinder(o) => o.frame().to_parent(&(Vector3::new(u.x, u.y, u.z.abs()) * o.radius().abs())),
        ObstacleSet::DoubleCylinder(o) => {
            let d = Vector3::new(u.x, u.y, 0.0).normalize() * o.u.radius().abs();
            o.u.frame().to_parent(&Vector3::new(d.x, d.y, u.z))
        }
        ObstacleSet::Ellipsoid(o) => o.frame().to_parent(&u.component_mul(o.radii())),
        ObstacleSet::WrapSphere(o) => o.sphere.frame().to_parent(&(u * o.sphere.radius())),
        ObstacleSet::WrapCylinder(o) => {
            let d = Vector3::new(u.x, u.y, 0.0).normalize() * o.radius();
            o.frame().to_parent(&Vector3::new(d.x, d.y, u.z * o.length() / 2.0))
        }
    }
}

/// A point of `set`'s surface about `d` (relative to its size) from the surface point `p`.
fn nearby_on_surface(set: &ObstacleSet, p: &Vector3<f64>, d: f64, rng: &mut ChaCha8Rng) -> Vector3<f64> {
    let mut to_surface = |f: &Frame, local: Vector3<f64>, size: Vector3<f64>, axis_free: bool| {
        let moved = local + unit(rng).component_mul(&size) * d;
        let back = if axis_free {
            let xy = Vector3::new(moved.x, moved.y, 0.0);
            xy.normalize() * size.x + Vector3::z() * moved.z
        } else {
            let scaled = moved.component_div(&size);
            (scaled / scaled.norm()).component_mul(&size)
        };
        f.to_parent(&back)
    };
    match set {
        ObstacleSet::Sphere(o) => to_surface(o.frame(), o.frame().to_local(p), Vector3::repeat(o.radius()), false),
        ObstacleSet::Cylinder(o) => {
            to_surface(o.frame(), o.frame().to_local(p), Vector3::repeat(o.radius().abs()), true)
        }
        ObstacleSet::CappedCylinder(o) => {
            let local = o.frame().to_local(p);
            to_surface(o.frame(), local, Vector3::repeat(o.radius().abs()), local.z < 0.0)
        }
        ObstacleSet::DoubleCylinder(o) => {
            to_surface(o.u.frame(), o.u.frame().to_local(p), Vector3::repeat(o.u.radius().abs()), true)
        }
        ObstacleSet::Ellipsoid(o) => to_surface(o.frame(), o.frame().to_local(p), *o.radii(), false),
        ObstacleSet::WrapSphere(o) => {
            let f = o.sphere.frame();
            to_surface(f, f.to_local(p), Vector3::repeat(o.sphere.radius()), false)
        }
        ObstacleSet::WrapCylinder(o) => to_surface(o.frame(), o.frame().to_local(p), Vector3::repeat(o.radius()), true),
    }
}

/// A point a few sizes from `set`'s centre, in any direction.
fn around(set: &ObstacleSet, rng: &mut ChaCha8Rng) -> Vector3<f64> {
    let (origin, size) = match set {
        ObstacleSet::Sphere(o) => (o.frame().origin, o.radius()),
        ObstacleSet::Cylinder(o) => (o.frame().origin, o.radius().abs()),
        ObstacleSet::CappedCylinder(o) => (o.frame().origin, o.radius().abs()),
        ObstacleSet::DoubleCylinder(o) => (o.u.frame().origin, o.u.radius().abs()),
        ObstacleSet::Ellipsoid(o) => (o.frame().origin, o.radii().max()),
        ObstacleSet::WrapSphere(o) => (o.sphere.frame().origin, o.sphere.radius()),
        ObstacleSet::WrapCylinder(o) => (o.frame().origin, o.radius()),
    };
    origin + unit(rng) * size * rng.random_range(1.05..4.0)
}

#[test]
fn no_path_is_shorter_than_its_chord() {
    let mut rng = rng(18);
    let mut counted = [0usize; 7];
    for case in 0..3000 {
        for (k, set) in sets(&mut rng).iter().enumerate() {
            // Either end, or both, on the surface to the last bit (both also a hair apart, as the
            // fuzzer found them); the rest around it.
            let (p, s) = match case % 4 {
                0 => (on_surface(set, &mut rng), around(set, &mut rng)),
                1 => (around(set, &mut rng), on_surface(set, &mut rng)),
                2 => (on_surface(set, &mut rng), on_surface(set, &mut rng)),
                _ => {
                    let p = on_surface(set, &mut rng);
                    (p, nearby_on_surface(set, &p, 10f64.powf(rng.random_range(-9.0..-3.0)), &mut rng))
                }
            };
            if k == 4 && case % 10 != 0 {
                continue; // the ellipsoid integrates geodesics: a tenth of the cases
            }
            let w = set.wrap(&p, &s).unwrap();
            // The chord of points a hair apart is known to the rounding of their coordinates.
            let chord = (s - p).norm();
            let rounding = 1e-14 * p.norm().max(s.norm()).max(1.0);
            assert!(
                w.length >= chord * (1.0 - 1e-12) - rounding,
                "{}: case {case}: length {} below the chord {chord}: p {p:?} s {s:?}",
                set.kind(),
                w.length
            );
            counted[k] += (w.status == Status::Wrapped) as usize;
        }
    }
    assert!(counted.iter().all(|&n| n > 50), "wrapped cases per set: {counted:?}");
}

/// The fuzzer's sphere case: P and S on the surface to the last bit, 1.12e-6 apart, whose
/// length came out 1.9 % below the chord; and the capped cylinder's, a sphere arc below its
/// chord.
#[test]
fn paths_between_points_on_the_surface_are_not_short() {
    let sphere = ObstacleSet::Sphere(Sphere::new("s", 1.0, Frame::IDENTITY).unwrap());
    let p = Vector3::new(0.9193794230632827, 0.39337193144379984, 0.0);
    let s = Vector3::new(0.919378982498766, 0.3933729611190042, 0.0);
    let w = sphere.wrap(&p, &s).unwrap();
    assert!(w.length >= (s - p).norm(), "{} vs the chord {}", w.length, (s - p).norm());
    assert!((w.points()[1] - p).norm() < 1e-15, "P on the surface is its own tangent point: {w:?}");
}

#[test]
fn a_scaled_case_gives_the_scaled_length() {
    let mut rng = rng(181);
    for case in 0..40 {
        for set in sets(&mut rng) {
            if matches!(set, ObstacleSet::Ellipsoid(_)) && case % 4 != 0 {
                continue;
            }
            let (p, s) = (around(&set, &mut rng), around(&set, &mut rng));
            let w1 = set.wrap(&p, &s).unwrap();
            for k in [1e-200, 3.7e-150, 1e-100, 1e-10, 7.0, 1e10, 1e100, 3.7e150, 1e200] {
                let scaled = scale_set(&set, k);
                let w = scaled.wrap(&(p * k), &(s * k)).unwrap();
                assert_eq!(w.status, w1.status, "{} case {case} at scale {k:e}", set.kind());
                assert!(
                    rel(w.length, k * w1.length) < 1e-12,
                    "{} case {case} at scale {k:e}: {} vs {}",
                    set.kind(),
                    w.length,
                    k * w1.length
                );
            }
        }
    }
}

/// `set` scaled by `k` about the origin of the case frame.
fn scale_set(set: &ObstacleSet, k: f64) -> ObstacleSet {
    let f = |f: &Frame| Frame { origin: f.origin * k, axes: f.axes };
    let c = |c: &Cylinder| Cylinder::new("c", c.radius() * k, f(c.frame())).unwrap();
    match set {
        ObstacleSet::Sphere(o) => ObstacleSet::Sphere(Sphere::new("s", o.radius() * k, f(o.frame())).unwrap()),
        ObstacleSet::Cylinder(o) => ObstacleSet::Cylinder(c(o)),
        ObstacleSet::CappedCylinder(o) => {
            ObstacleSet::CappedCylinder(CappedCylinder::new("c", o.radius() * k, f(o.frame())).unwrap())
        }
        ObstacleSet::DoubleCylinder(o) => ObstacleSet::DoubleCylinder(DoubleCylinder { u: c(&o.u), v: c(&o.v) }),
        ObstacleSet::Ellipsoid(o) => ObstacleSet::Ellipsoid(Ellipsoid::new("e", o.radii() * k, f(o.frame())).unwrap()),
        ObstacleSet::WrapSphere(o) => ObstacleSet::WrapSphere(WrapSphere {
            sphere: Sphere::new("s", o.sphere.radius() * k, f(o.sphere.frame())).unwrap(),
            quadrant: o.quadrant,
        }),
        ObstacleSet::WrapCylinder(o) => ObstacleSet::WrapCylinder(
            WrapCylinder::new("c", o.radius() * k, o.length() * k, o.quadrant(), f(o.frame())).unwrap(),
        ),
    }
}

#[test]
fn p_equal_to_s_is_straight_with_length_zero() {
    let mut rng = rng(182);
    for case in 0..200 {
        for set in sets(&mut rng) {
            let p = around(&set, &mut rng);
            let w = set.wrap(&p, &p).unwrap();
            if w.status == Status::Inside {
                continue;
            }
            assert_eq!((w.status, w.length), (Status::Straight, 0.0), "{} case {case}: {w:?}", set.kind());
            assert!(w.solve.is_none_or(|s| s.converged), "{} case {case}: a determinate answer", set.kind());
        }
    }
}

/// P, O and S all but collinear (within 1e-13 rad): the sphere's plane of (C.3) is ill-defined
/// there, and its contact points came off the sphere by up to 1.75e-5 R.
#[test]
fn near_collinear_sphere_contacts_lie_on_the_sphere() {
    let mut rng = rng(183);
    let mut worst: f64 = 0.0;
    for _ in 0..2000 {
        let r = rng.random_range(0.3..2.0);
        let d = unit(&mut rng);
        let tilt = unit(&mut rng) * 10f64.powf(rng.random_range(-14.0..-9.0));
        let (p, s) = (d * r * rng.random_range(1.5..4.0), -(d + tilt) * r * rng.random_range(1.5..4.0));
        let w = ObstacleSet::Sphere(Sphere::new("s", r, Frame::IDENTITY).unwrap()).wrap(&p, &s).unwrap();
        assert_eq!(w.status, Status::Wrapped);
        for x in &w.points()[1..3] {
            worst = worst.max((x.norm() - r).abs() / r);
        }
    }
    assert!(worst <= 1e-9, "a contact point {worst:e} of R off the sphere");
}

/// P, the centre and S collinear along a frame axis: it panicked (12 of 150,000 fuzzed
/// ellipsoid cases) or came back straight, piercing, not converged. Every meridian plane holds
/// a candidate; the shortest is taken.
#[test]
fn collinear_ellipsoid_cases_wrap_round_the_narrowest_side() {
    // The axis across which the shortest path runs; where every side ties, the sphere's rule
    // (the plane through PS and z, or x when z lies along PS).
    // Where the sides tie exactly, every plane through PS is a root and the refinement may
    // drift along them: held to 1e-3 of the size there, 1e-6 elsewhere.
    for (radii, p, s, (across, within)) in [
        (Vector3::new(1.0, 1.0, 9.38), Vector3::new(0.0, 0.0, 469.0), Vector3::new(0.0, 0.0, -469.0), (1, 1e-3)),
        (Vector3::new(1.0, 2.0, 9.38), Vector3::new(0.0, 0.0, 469.0), Vector3::new(0.0, 0.0, -469.0), (1, 1e-6)),
        (Vector3::new(3.0, 1.0, 2.0), Vector3::new(0.0, 0.0, 5.0), Vector3::new(0.0, 0.0, -5.0), (0, 1e-6)),
        (Vector3::new(2.0, 3.0, 1.0), Vector3::new(6.0, 0.0, 0.0), Vector3::new(-6.0, 0.0, 0.0), (1, 1e-6)),
        (Vector3::new(1.5, 1.5, 1.5), Vector3::new(0.0, 4.0, 0.0), Vector3::new(0.0, -4.0, 0.0), (0, 1e-3)),
        // A long one, P far along its axis: only the symmetric planes' geodesics reach S.
        (Vector3::new(2.322, 0.3866, 8.803), Vector3::new(0.0, 0.0, 319.98), Vector3::new(0.0, 0.0, -170.9), (0, 1e-6)),
    ] {
        let e = ObstacleSet::Ellipsoid(Ellipsoid::new("e", radii, Frame::IDENTITY).unwrap());
        let w = e.wrap(&p, &s).unwrap();
        assert_eq!(w.status, Status::Wrapped, "{radii:?}: {w:?}");
        assert!(w.solve.unwrap().converged, "{radii:?}");
        for t in &w.points()[1..3] {
            assert!(t[across].abs() < within * radii.max(), "{radii:?}: contact {t:?} off the plane");
        }
        // The same answer every time (no dependence on what ran before).
        assert_eq!(e.wrap(&p, &s).unwrap(), w, "{radii:?}");
        let ball = ObstacleSet::Sphere(Sphere::new("b", radii.max(), Frame::IDENTITY).unwrap()).wrap(&p, &s).unwrap();
        assert!(w.length <= ball.length * (1.0 + 1e-9), "{radii:?}: {} vs {}", w.length, ball.length);
    }
}

/// Ellipsoid paths are never longer than the path round the circumscribed ball, which is a
/// path past the ellipsoid (7 fuzzed results were, by up to 4.9e-4).
#[test]
fn ellipsoid_paths_are_no_longer_than_round_the_circumscribed_ball() {
    let mut rng = rng(184);
    for case in 0..300 {
        let radii = Vector3::new(rng.random_range(0.2..3.0), rng.random_range(0.2..3.0), rng.random_range(0.2..3.0));
        let e = ObstacleSet::Ellipsoid(Ellipsoid::new("e", radii, Frame::IDENTITY).unwrap());
        let (p, s) = (unit(&mut rng) * rng.random_range(1.0..4.0) * radii.max(), unit(&mut rng) * 3.0 * radii.max());
        let w = e.wrap(&p, &s).unwrap();
        if w.status != Status::Wrapped || !w.solve.unwrap().converged {
            continue;
        }
        let ball = ObstacleSet::Sphere(Sphere::new("b", radii.max(), Frame::IDENTITY).unwrap()).wrap(&p, &s).unwrap();
        assert!(w.length <= ball.length * (1.0 + 1e-9), "case {case} {radii:?}: {} vs {}", w.length, ball.length);
    }
}

/// Where both single-cylinder paths are valid (each wraps and clears the other cylinder), the
/// double cylinder takes the shorter (DESIGN.md): held-out cases had it take the longer, 64 %
/// and 13 % too long. Over random pairs, whenever the answer is one cylinder alone and both
/// single paths are valid, it is the shorter of them.
#[test]
fn the_double_cylinder_takes_the_shorter_of_two_valid_single_paths() {
    use musclewrap::wrap::cylinder::{segment_cuts_cylinder, wrap_cylinder};
    let mut rng = rng(185);
    let (mut both_valid, mut single) = (0, 0);
    for case in 0..20_000 {
        // U at the origin, V of either sense two to five radii away, its axis anywhere.
        let r = rng.random_range(0.3..1.5);
        let sign = |rng: &mut ChaCha8Rng| if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        let u = Cylinder::new("u", sign(&mut rng) * r, Frame::IDENTITY).unwrap();
        let at = unit(&mut rng) * r * rng.random_range(2.0..5.0);
        let v = Cylinder::new(
            "v",
            sign(&mut rng) * r * rng.random_range(0.3..1.5),
            Frame { origin: at, axes: frame(&mut rng, 1.0).axes },
        )
        .unwrap();
        let set = ObstacleSet::DoubleCylinder(DoubleCylinder { u, v });
        let dc = DoubleCylinder { u, v };
        let p = unit(&mut rng) * r * rng.random_range(1.2..4.0);
        let s = at + unit(&mut rng) * r * rng.random_range(1.2..4.0);
        let w = set.wrap(&p, &s).unwrap();
        let Some(active) = w.active else { continue };
        if w.status != Status::Wrapped || active == [true, true] {
            continue;
        }
        single += 1;
        let path = |c: &Cylinder| {
            let f = c.frame();
            wrap_cylinder(c.radius(), f.to_local(&p), f.to_local(&s)).map_points(|x| f.to_parent(x))
        };
        let clears = |w: &musclewrap::WrapResult, c: &Cylinder| {
            let x = w.points();
            let f = c.frame();
            w.status == Status::Wrapped
                && !segment_cuts_cylinder(c.radius(), &f.to_local(&x[0]), &f.to_local(&x[1]))
                && !segment_cuts_cylinder(c.radius(), &f.to_local(&x[2]), &f.to_local(&x[3]))
        };
        let (wu, wv) = (path(&dc.u), path(&dc.v));
        if clears(&wu, &dc.v) && clears(&wv, &dc.u) {
            both_valid += 1;
            let shorter = wu.length.min(wv.length);
            assert!(
                rel(w.length, shorter) < 1e-12,
                "case {case}: {} where the shorter valid path is {shorter}",
                w.length
            );
        }
    }
    assert!(both_valid > 20, "{both_valid} of {single} single-cylinder answers had two valid paths");
}

/// Coaxial cylinders (one cross-section inside the other): no path wraps both, a determinate
/// answer (40 % of coaxial pairs came back `converged: false` after no iteration).
#[test]
fn nested_cylinders_give_a_determinate_single_cylinder_answer() {
    let mut rng = rng(186);
    for case in 0..500 {
        let f = frame(&mut rng, 1.0);
        let (ru, rv) = (rng.random_range(0.3..1.0), rng.random_range(0.3..1.0));
        let sign = if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        let axes = if rng.random_bool(0.5) {
            f.axes
        } else {
            f.axes * nalgebra::Matrix3::from_diagonal(&Vector3::new(1.0, -1.0, -1.0))
        };
        let v_frame = Frame { origin: f.to_parent(&Vector3::new(0.0, 0.0, rng.random_range(-1.0..1.0))), axes };
        let set = ObstacleSet::DoubleCylinder(DoubleCylinder {
            u: Cylinder::new("u", sign * ru, f).unwrap(),
            v: Cylinder::new("v", rv, v_frame).unwrap(),
        });
        let (p, s) = (f.to_parent(&(unit(&mut rng) * 3.0)), f.to_parent(&(unit(&mut rng) * 3.0)));
        let w = set.wrap(&p, &s).unwrap();
        if w.status == Status::Inside {
            continue;
        }
        assert!(w.solve.unwrap().converged, "case {case}: {w:?}");
        assert_ne!(w.active, Some([true, true]), "case {case}");
    }
}
