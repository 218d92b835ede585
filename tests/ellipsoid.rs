//! The ellipsoid (`musclewrap::wrap::ellipsoid`), held to independent checks: the sphere's
//! closed form, the cylinder's as the ellipsoid grows long, a dense discretised minimiser written
//! without the solver's method (`common/brute_ellipsoid.rs`), continuity at the onset of
//! wrapping, the degenerate cases and convergence as the integration step shrinks.

#[path = "common/brute_ellipsoid.rs"]
mod brute_ellipsoid;

use brute_ellipsoid::brute_ellipsoid_length;
use musclewrap::wrap::cylinder::wrap_cylinder;
use musclewrap::wrap::ellipsoid::{wrap_ellipsoid, wrap_ellipsoid_with, Settings, TOLERANCE};
use musclewrap::wrap::sphere::wrap_sphere;
use musclewrap::wrap::tangency::segment_distance_to_origin;
use musclewrap::{Ellipsoid, Frame, ObstacleSet, Status};
use nalgebra::Vector3;
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

fn unit(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    loop {
        let v = Vector3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0));
        if v.norm() > 0.1 && v.norm() < 1.0 {
            return v.normalize();
        }
    }
}

/// Whether the segment PS enters the solid (the wrapping test, done here by scaling).
fn cuts(radii: &Vector3<f64>, p: &Vector3<f64>, s: &Vector3<f64>) -> bool {
    segment_distance_to_origin::<3>(&p.component_div(radii), &s.component_div(radii)) < 1.0 - 1e-9
}

/// P and S outside the ellipsoid, at 1.1-3 times its size in random directions, such that PS
/// cuts it.
fn wrapping_case(rng: &mut ChaCha8Rng, radii: &Vector3<f64>) -> (Vector3<f64>, Vector3<f64>) {
    loop {
        let p = unit(rng).component_mul(radii) * rng.random_range(1.1..3.0);
        let s = unit(rng).component_mul(radii) * rng.random_range(1.1..3.0);
        if cuts(radii, &p, &s) {
            return (p, s);
        }
    }
}

fn arr(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

#[test]
fn equal_radii_reproduce_the_sphere() {
    let mut g = rng(1);
    let mut worst: f64 = 0.0;
    for _ in 0..100 {
        let r = g.random_range(0.5..2.0);
        let (p, s) = wrapping_case(&mut g, &Vector3::repeat(r));
        let e = wrap_ellipsoid(Vector3::repeat(r), p, s);
        let w = wrap_sphere(r, p, s);
        assert_eq!(e.status, w.status);
        assert!(e.solve.unwrap().converged, "{p:?} {s:?}");
        let err = (e.length - w.length).abs() / w.length;
        assert!(err < 1e-9, "{p:?} {s:?}: {} vs {}", e.length, w.length);
        // The contact points too.
        for k in 1..3 {
            assert!((e.points()[k] - w.points()[k]).norm() < 1e-6 * r, "contact {k}");
        }
        worst = worst.max(err);
    }
    eprintln!("sphere: worst relative length difference {worst:.2e} over 100 wrapping cases");
}

#[test]
fn a_long_prolate_ellipsoid_approaches_the_cylinder() {
    // P and S near the middle of an ellipsoid 1000 times longer than wide, on either side of
    // the long axis and of the plane through it, including nearly coplanar with it: the
    // cylinder's shortest side (either sign of its radius).
    let mut g = rng(2);
    let radii = Vector3::new(1.0, 1.0, 1000.0);
    let mut worst: f64 = 0.0;
    for k in 0..40 {
        let angle = |g: &mut ChaCha8Rng| g.random_range(-0.3..0.3) * if k % 4 == 0 { 1e-3 } else { 1.0 };
        let (ap, as_) = (std::f64::consts::PI + angle(&mut g), angle(&mut g));
        let (rp, rs) = (g.random_range(1.2..3.0), g.random_range(1.2..3.0));
        let p = Vector3::new(rp * ap.cos(), rp * ap.sin(), g.random_range(-1.0..1.0));
        let s = Vector3::new(rs * as_.cos(), rs * as_.sin(), g.random_range(-1.0..1.0));
        let e = wrap_ellipsoid(radii, p, s);
        let c = [wrap_cylinder(1.0, p, s), wrap_cylinder(-1.0, p, s)]
            .into_iter()
            .filter(|w| w.status == Status::Wrapped)
            .map(|w| w.length)
            .fold(f64::INFINITY, f64::min);
        assert_eq!(e.status, Status::Wrapped, "case {k}: {p:?} {s:?} {:?}", e.solve);
        let err = (e.length - c).abs() / c;
        assert!(err < 1e-6, "case {k}: {} vs the cylinder's {c}", e.length);
        worst = worst.max(err);
    }
    eprintln!("prolate 1:1:1000 against the cylinder: worst relative difference {worst:.2e}");
}

/// Against the dense brute force on seeded random shapes and points, K2's thorax proportions
/// among them.
#[test]
fn random_cases_agree_with_the_dense_brute_force() {
    let mut g = rng(3);
    let mut worst: f64 = 0.0;
    let mut iterations = Vec::new();
    for k in 0..40 {
        let radii = if k % 4 == 0 {
            Vector3::new(153.0, 404.2, 130.0) / 100.0
        } else {
            Vector3::new(g.random_range(0.5..2.5), g.random_range(0.5..2.5), g.random_range(0.5..2.5))
        };
        let (p, s) = wrapping_case(&mut g, &radii);
        let e = wrap_ellipsoid(radii, p, s);
        let b = brute_ellipsoid_length(arr(&radii), arr(&p), arr(&s)).expect("outside");
        let err = (e.length - b).abs() / b;
        assert!(e.solve.unwrap().converged, "case {k} did not converge");
        assert!(err < 1e-6, "case {k}: radii {radii:?} p {p:?} s {s:?}: {} vs the brute force's {b}", e.length);
        worst = worst.max(err);
        iterations.push(e.solve.unwrap().iterations);
    }
    iterations.sort();
    eprintln!(
        "brute force: worst relative difference {worst:.2e} over 40 cases; geodesic integrations median {}, max {}",
        iterations[20], iterations[39]
    );
}

#[test]
fn the_length_is_continuous_at_the_onset_of_wrapping() {
    let mut g = rng(4);
    let radii = Vector3::new(1.53, 4.04, 1.3);
    let mut worst: f64 = 0.0;
    let mut onsets = 0;
    for _ in 0..30 {
        // S slides along a line from a wrapping position to one where PS clears the solid.
        let (p, s_in) = wrapping_case(&mut g, &radii);
        let away = (s_in - p).cross(&unit(&mut g)).normalize() * 10.0;
        let (mut lo, mut hi) = (0.0, 1.0);
        if cuts(&radii, &p, &(s_in + away)) {
            continue;
        }
        for _ in 0..60 {
            let mid = 0.5 * (lo + hi);
            if cuts(&radii, &p, &(s_in + away * mid)) {
                lo = mid;
            } else {
                hi = mid;
            }
        }
        let before = wrap_ellipsoid(radii, p, s_in + away * (lo - 1e-7));
        let after = wrap_ellipsoid(radii, p, s_in + away * (hi + 1e-7));
        assert_eq!(before.status, Status::Wrapped);
        assert_eq!(after.status, Status::Straight);
        let jump = (before.length - after.length).abs();
        // S moved by 2e-6 in all: the length may change by that much, no more.
        assert!(jump < 3e-6, "jump {jump:e} at onset");
        // Just inside the onset the wrapped path is the straight one to first order.
        let s_before = s_in + away * (lo - 1e-7);
        assert!(
            before.length - (s_before - p).norm() < 1e-8,
            "{} vs straight {}",
            before.length,
            (s_before - p).norm()
        );
        worst = worst.max(jump);
        onsets += 1;
    }
    assert!(onsets >= 15, "only {onsets} onsets found");
    eprintln!("onset: {onsets} onsets, worst length change {worst:.2e} across a 2e-6 move of S");
}

#[test]
fn points_inside_on_the_surface_and_tangent_lines() {
    let radii = Vector3::new(1.0, 2.0, 1.5);
    let outside = Vector3::new(-2.5, 0.3, 0.2);
    let far = Vector3::new(2.4, -0.5, 0.1);
    // Inside: straight, flagged.
    for (p, s) in [(Vector3::new(0.1, 0.2, 0.0), far), (outside, Vector3::new(0.0, -1.9, 0.0))] {
        let w = wrap_ellipsoid(radii, p, s);
        assert_eq!(w.status, Status::Inside);
        assert!(w.pierces);
        assert!((w.length - (s - p).norm()).abs() < 1e-15);
    }
    // PS tangent to the surface (touching it at (1, 0, 0)) and missing it: straight, exact.
    let (p, s) = (Vector3::new(1.0, -3.0, 0.0), Vector3::new(1.0, 3.0, 0.0));
    for (p, s) in [(p, s), (p + Vector3::x() * 0.1, s + Vector3::x() * 0.1)] {
        let w = wrap_ellipsoid(radii, p, s);
        assert_eq!(w.status, Status::Straight);
        assert!(!w.pierces);
        assert_eq!(w.length, (s - p).norm());
    }
    // P, S or both on the surface: that point is its own contact; against the brute force.
    let on_p = Vector3::new(-1.0, 0.0, 0.0);
    let on_s = Vector3::new(0.6, 0.0, 1.5 * (1.0f64 - 0.36).sqrt());
    for (p, s) in [(on_p, far), (outside, on_s), (on_p, on_s), (on_s, on_p)] {
        let w = wrap_ellipsoid(radii, p, s);
        let b = brute_ellipsoid_length(arr(&radii), arr(&p), arr(&s)).unwrap();
        assert_eq!(w.status, Status::Wrapped, "{p:?} {s:?}");
        assert!(w.solve.unwrap().converged);
        assert!((w.length - b).abs() < 1e-6 * b, "{p:?} {s:?}: {} vs {b}", w.length);
        assert!((w.points()[0] - p).norm() < 1e-12 && (w.points()[3] - s).norm() < 1e-12);
    }
    assert!((wrap_ellipsoid(radii, on_p, far).points()[1] - on_p).norm() < 1e-9);
}

#[test]
fn reversing_the_path_and_moving_the_frame_change_nothing() {
    let mut g = rng(5);
    let radii = Vector3::new(1.2, 0.7, 2.0);
    let frame = Frame::from_z("frame", Vector3::new(0.3, -0.2, 5.0), Vector3::new(0.2, 0.5, 1.0).normalize()).unwrap();
    let set = ObstacleSet::Ellipsoid(Ellipsoid::new("e", radii, frame).unwrap());
    for _ in 0..10 {
        let (p, s) = wrapping_case(&mut g, &radii);
        let a = wrap_ellipsoid(radii, p, s);
        let b = wrap_ellipsoid(radii, s, p);
        assert!(
            (a.length - b.length).abs() < 1e-9 * a.length,
            "{p:?} {s:?}: {} {:?} reversed {} {:?}",
            a.length,
            a.solve,
            b.length,
            b.solve
        );
        let moved = set.wrap(&frame.to_parent(&p), &frame.to_parent(&s)).unwrap();
        assert!((moved.length - a.length).abs() < 1e-9 * a.length);
        // Tangency at both contacts: the straight pieces lie in the tangent planes.
        let grad = |x: &Vector3<f64>| x.component_div(&radii.component_mul(&radii)).normalize();
        let pts = a.points();
        assert!((pts[1] - pts[0]).normalize().dot(&grad(&pts[1])).abs() < 1e-8);
        assert!((pts[3] - pts[2]).normalize().dot(&grad(&pts[2])).abs() < 1e-8);
    }
}

#[test]
fn bad_settings_are_errors_that_name_the_field() {
    for (step, tol, n, field) in [
        (0.0, 1e-10, 3, "settings.step"),
        (0.05, 0.0, 3, "settings.tolerance"),
        (0.05, 1e-10, 40, "settings.max_refinements"),
        (f64::NAN, 1e-10, 3, "settings.step"),
    ] {
        let e = Settings::new(step, tol, n).unwrap_err().to_string();
        assert!(e.contains(field), "{e}");
    }
}

#[test]
fn bad_radii_are_errors_that_name_the_field() {
    for radii in [Vector3::new(0.0, 1.0, 1.0), Vector3::new(1.0, -2.0, 1.0), Vector3::new(1.0, 1.0, f64::NAN)] {
        let e = Ellipsoid::new("thorax", radii, Frame::IDENTITY).unwrap_err().to_string();
        assert!(e.contains("thorax.radii["), "{e}");
    }
}

/// The length as the first step shrinks, with no further refinement: the differences fall by
/// about 16 per halving (RK4) until they reach rounding.
#[test]
fn the_length_converges_as_the_step_shrinks() {
    let radii = Vector3::new(1.53, 4.04, 1.3);
    for (p, s) in [
        (Vector3::new(2.5, -3.0, 1.0), Vector3::new(-2.0, 3.5, -0.8)),
        (Vector3::new(-2.0, 0.5, 1.5), Vector3::new(2.2, 1.0, -1.2)),
    ] {
        let exact = wrap_ellipsoid(radii, p, s);
        let b = brute_ellipsoid_length(arr(&radii), arr(&p), arr(&s)).unwrap();
        eprintln!("p {p:?} s {s:?}: default {:.13} ({:?}), brute force {b:.13}", exact.length, exact.solve.unwrap());
        let mut previous: Option<f64> = None;
        for step in [0.1, 0.05, 0.025, 0.0125] {
            let w = wrap_ellipsoid_with(radii, p, s, &Settings::new(step, TOLERANCE, 0).unwrap());
            let err = (w.length - b).abs();
            eprintln!("  step {step:<6} length {:.13}  |L - brute| {err:.2e}", w.length);
            if let Some(prev) = previous {
                assert!(err < prev / 8.0 || err < 1e-9, "step {step}: {err:e} after {prev:e}");
            }
            previous = Some(err);
        }
    }
}
