//! The reference against an independent numerical shortest path (tests/common/brute.rs: a
//! Nelder-Mead search over every feasible path of the prescribed winding, built from elementary
//! geometry only), on seeded random cases that wrap.

mod common;

use common::brute;
use common::{point, rel, rng};
use musclewrap::wrap::{capped_cylinder, cylinder, sphere};
use musclewrap::{Cylinder, DoubleCylinder, Frame, ObstacleSet, Status};
use nalgebra::Vector3;
use rand::Rng;

fn a(v: &Vector3<f64>) -> [f64; 3] {
    [v.x, v.y, v.z]
}

#[test]
fn sphere_agrees_with_the_brute_force_shortest_path() {
    let mut rng = rng(31);
    let (mut compared, mut worst) = (0, 0.0f64);
    while compared < 200 {
        let r = rng.random_range(0.3..2.0);
        let (p, s) = (point(&mut rng, 4.0), point(&mut rng, 4.0));
        let w = sphere::wrap_sphere(r, p, s);
        if w.status != Status::Wrapped {
            continue;
        }
        let b = brute::brute_sphere(r, a(&p), a(&s));
        let e = rel(w.length, b);
        assert!(e < 1e-8, "r {r}, p {p:?}, s {s:?}: reference {} vs brute {b}", w.length);
        worst = worst.max(e);
        compared += 1;
    }
    eprintln!("sphere: {compared} wrapping cases, worst relative difference {worst:.1e}");
}

#[test]
fn cylinder_agrees_with_the_brute_force_shortest_path() {
    let mut rng = rng(32);
    let (mut compared, mut worst) = (0, 0.0f64);
    while compared < 200 {
        let r: f64 = rng.random_range(0.3..2.0) * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        let (p, s) = (point(&mut rng, 4.0), point(&mut rng, 4.0));
        let w = cylinder::wrap_cylinder(r, p, s);
        // Where the arcs visible from P and S overlap, a kinked single-contact path is shorter
        // than any path of the prescribed winding (brute.rs, module docs): not comparable.
        if w.status != Status::Wrapped || brute::cylinder_windows_overlap(r, a(&p), a(&s)) {
            continue;
        }
        let b = brute::brute_cylinder(r, a(&p), a(&s));
        let e = rel(w.length, b);
        assert!(e < 1e-8, "r {r}, p {p:?}, s {s:?}: reference {} vs brute {b}", w.length);
        worst = worst.max(e);
        compared += 1;
    }
    eprintln!("cylinder: {compared} wrapping cases, worst relative difference {worst:.1e}");
}

/// Draws double cylinders, V's frame turned by `axes`, with P before U and S beyond V, and holds
/// each path that wraps both to the brute force (within 1e-6): until 60 are compared, of at
/// most 5000 drawn. Returns how many were compared and the most Newton steps any of them took.
fn double_cylinders_agree_with_the_brute_force(
    seed: u64,
    axes: impl Fn(&mut rand_chacha::ChaCha8Rng) -> nalgebra::Matrix3<f64>,
) -> (usize, u32) {
    let mut rng = rng(seed);
    let (mut compared, mut tried, mut worst, mut steps) = (0, 0, 0.0f64, 0);
    while compared < 60 && tried < 5000 {
        tried += 1;
        let sign = |rng: &mut rand_chacha::ChaCha8Rng| if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        let (ru, rv) = (rng.random_range(0.3..0.8) * sign(&mut rng), rng.random_range(0.3..0.8) * sign(&mut rng));
        let turned = axes(&mut rng);
        let fv = Frame {
            origin: Vector3::new(rng.random_range(3.0..4.0), rng.random_range(-0.5..0.5), rng.random_range(-0.5..0.5)),
            axes: turned,
        };
        let (u, v) = (Cylinder::new("u", ru, Frame::IDENTITY).unwrap(), Cylinder::new("v", rv, fv).unwrap());
        let p = Vector3::new(rng.random_range(-4.0..-1.0), rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0));
        let s = fv.origin
            + Vector3::new(rng.random_range(1.0..4.0), rng.random_range(-2.0..2.0), rng.random_range(-2.0..2.0));
        let w = ObstacleSet::DoubleCylinder(DoubleCylinder { u, v }).wrap(&p, &s).unwrap();
        if w.active != Some([true, true]) || !w.solve.unwrap().converged {
            continue;
        }
        let columns = |f: &Frame| [0, 1, 2].map(|k| a(&f.axes.column(k).into_owned()));
        let dc = brute::DoubleCylinder::new(
            [0.0; 3],
            columns(&Frame::IDENTITY),
            ru,
            a(&fv.origin),
            columns(&fv),
            rv,
            a(&p),
            a(&s),
        )
        .unwrap();
        let (path, b) = dc.solve();
        // Zero arcs make a single-point touch that ignores that cylinder's winding (brute.rs).
        if path.lengths[1] < 1e-6 || path.lengths[3] < 1e-6 {
            continue;
        }
        let e = rel(w.length, b);
        assert!(e < 1e-6, "p {p:?}, s {s:?}, u {u:?}, v {v:?}: reference {} vs brute {b}", w.length);
        worst = worst.max(e);
        steps = steps.max(w.solve.unwrap().iterations);
        compared += 1;
    }
    eprintln!("double cylinder: {compared} wrapping cases of {tried} drawn, worst relative difference {worst:.1e}, at most {steps} Newton steps");
    (compared, steps)
}

#[test]
fn double_cylinder_agrees_with_the_brute_force_shortest_path() {
    // V's axis leans up to 0.3 rad about a random direction across U's.
    let (compared, _) = double_cylinders_agree_with_the_brute_force(33, |rng| {
        let across = Vector3::new(rng.random_range(-1.0..1.0), rng.random_range(-1.0..1.0), 0.0);
        nalgebra::Rotation3::from_axis_angle(&nalgebra::Unit::new_normalize(across), rng.random_range(0.0..0.3))
            .into_inner()
    });
    assert!(compared >= 40, "only {compared} comparable cases");
}

/// Parallel axes, and anti-parallel ones (V's radius then turns the other way seen from U's
/// +z), make the problem planar: the solve starts at the closed-form root and takes no Newton
/// step, and the path is the brute force's.
#[test]
fn double_cylinder_with_parallel_axes_starts_at_its_root() {
    for (seed, flip) in [(35, 0.0), (36, std::f64::consts::PI)] {
        let (compared, steps) = double_cylinders_agree_with_the_brute_force(seed, |rng| {
            let turn = nalgebra::Rotation3::from_axis_angle(&Vector3::z_axis(), rng.random_range(-3.1..3.1));
            (turn * nalgebra::Rotation3::from_axis_angle(&Vector3::x_axis(), flip)).into_inner()
        });
        assert!(compared >= 40, "only {compared} comparable cases (V's axis turned {flip} about x)");
        assert_eq!(steps, 0, "a solve with V's axis turned {flip} about x took {steps} Newton steps");
    }
}

/// The capped cylinder's (F.9) path is a smooth path over both sections; where the brute force
/// finds its minimum at the same seam point it must have the same length, and the brute force
/// is never longer than it.
#[test]
fn capped_cylinder_agrees_with_the_brute_force_where_both_find_the_same_path() {
    let mut rng = rng(34);
    let (mut compared, mut other_route, mut tried, mut worst) = (0, 0, 0, 0.0f64);
    while compared < 40 && tried < 20_000 {
        tried += 1;
        let r: f64 = rng.random_range(0.5..1.5) * if rng.random_bool(0.5) { 1.0 } else { -1.0 };
        let p = Vector3::new(rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0), rng.random_range(-3.0..-0.2));
        let s = Vector3::new(rng.random_range(-3.0..3.0), rng.random_range(-3.0..3.0), rng.random_range(0.2..3.0));
        let w = capped_cylinder::wrap_capped_cylinder(r, p, s);
        if w.status != Status::Wrapped || w.fallback || w.points().len() != 5 {
            continue;
        }
        let Some(cc) = brute::CappedCylinder::new(r, a(&p), a(&s)) else { continue };
        let (path, b) = cc.solve();
        assert!(
            b <= w.length * (1.0 + 1e-7),
            "p {p:?}, s {s:?}, r {r}: brute {b} longer than the reference {}",
            w.length
        );
        let same_seam_point = (path.w - w.points()[2]).norm() < 1e-3 * r.abs();
        if !same_seam_point || path.lengths[1] < 1e-6 || path.lengths[2] < 1e-6 {
            other_route += 1;
            continue;
        }
        let e = rel(w.length, b);
        assert!(e < 1e-6, "p {p:?}, s {s:?}, r {r}: reference {} vs brute {b}", w.length);
        worst = worst.max(e);
        compared += 1;
    }
    eprintln!("capped cylinder: {compared} same-path cases, {other_route} where the brute force found another route, worst relative difference {worst:.1e}");
    assert!(compared >= 20, "only {compared} comparable cases");
}
