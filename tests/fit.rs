//! Fits of van der Helm's forms to synthetic points from known forms with seeded Gaussian
//! noise, recovered within stated tolerances; partial data; degenerate data; and K2 table forms
//! sampled and refitted.

mod common;

use musclewrap::fit::{cylinder::fit_cylinder, ellipsoid::fit_ellipsoid, line, plane::fit_plane, sphere::fit_sphere};
use nalgebra::Vector3;
use rand::Rng;

fn gauss(rng: &mut rand_chacha::ChaCha8Rng, sigma: f64) -> Vector3<f64> {
    let mut n = || {
        let (u, v): (f64, f64) = (rng.random_range(1e-12..1.0), rng.random_range(0.0..1.0));
        (-2.0 * u.ln()).sqrt() * (std::f64::consts::TAU * v).cos()
    };
    Vector3::new(n(), n(), n()) * sigma
}

#[test]
fn a_plane_is_recovered_and_collinear_points_are_refused() {
    let mut rng = common::rng(41);
    let normal = Vector3::new(-0.71, -0.06, -0.70).normalize();
    let c = Vector3::new(114.6, -25.8, 145.4);
    let (e1, e2) = (normal.cross(&Vector3::x()).normalize(), normal.cross(&normal.cross(&Vector3::x())).normalize());
    let pts: Vec<_> = (0..80)
        .map(|_| c + e1 * rng.random_range(-20.0..20.0) + e2 * rng.random_range(-10.0..10.0) + gauss(&mut rng, 0.2))
        .collect();
    let f = fit_plane(&pts).unwrap();
    assert!(f.normal.dot(&normal).abs() > (1.0f64 - 1e-4), "{:?}", f.normal);
    assert!((f.centroid - c).dot(&normal).abs() < 0.1, "centroid off the plane: {:?}", f.centroid);
    assert!(f.residual > 0.05 && f.residual < 0.4, "ē {}", f.residual);
    let line: Vec<_> = (0..10).map(|k| c + normal * k as f64).collect();
    assert!(fit_plane(&line).unwrap_err().to_string().contains("collinear"));
    assert!(fit_plane(&pts[..2]).unwrap_err().to_string().contains("at least 3"));
    let mut bad = pts.clone();
    bad[3].y = f64::NAN;
    assert!(fit_plane(&bad).unwrap_err().to_string().contains("points[3]"));
}

fn on_sphere(rng: &mut rand_chacha::ChaCha8Rng, m: Vector3<f64>, r: f64, cap: f64) -> Vector3<f64> {
    loop {
        let u = common::unit(rng);
        if u.z > cap {
            return m + u * r;
        }
    }
}

#[test]
fn a_sphere_is_recovered_from_a_noisy_cap() {
    let mut rng = common::rng(42);
    let (m, r) = (Vector3::new(174.4, 12.7, 57.5), 26.6);
    // A cap of about 100° across, as a humeral head is digitised.
    let pts: Vec<_> = (0..60).map(|_| on_sphere(&mut rng, m, r, 0.3) + gauss(&mut rng, 0.3)).collect();
    let f = fit_sphere(&pts).unwrap();
    assert!(f.convergence.converged, "{:?}", f.convergence);
    assert!((f.centre - m).norm() < 1.0 && (f.radius - r).abs() < 0.7, "{:?} {}", f.centre, f.radius);
    let flat: Vec<_> = (0..20).map(|k| Vector3::new(k as f64, (k * k % 7) as f64, 3.0)).collect();
    assert!(fit_sphere(&flat).unwrap_err().to_string().contains("coplanar"));
}

#[test]
fn an_ellipsoid_is_recovered_from_one_side_only_with_m_x_fixed() {
    let mut rng = common::rng(43);
    // The K2 thorax (Table 2), digitised on its dorsal, cranial part only.
    let (m, a) = (Vector3::new(0.0, -296.2, 77.8), Vector3::new(153.0, 404.2, 130.0));
    let pts: Vec<_> = (0..300)
        .map(|_| loop {
            let u = common::unit(&mut rng);
            if u.z > 0.2 && u.y > 0.3 {
                break m + u.component_mul(&a) + gauss(&mut rng, 1.0);
            }
        })
        .collect();
    let f = fit_ellipsoid(&pts, true).unwrap();
    eprintln!("ellipsoid: {:?} {:?} ē {} {:?}", f.centre, f.axes, f.residual, f.convergence);
    assert!(f.convergence.converged, "{:?}", f.convergence);
    assert_eq!(f.centre.x, 0.0);
    assert!((f.centre - m).norm() < 15.0 && (f.axes - a).norm() < 25.0, "{:?} {:?}", f.centre, f.axes);
    assert!(f.residual < 1.2, "ē {}", f.residual);
    // Noise-free points on the whole surface come back to 1e-6.
    let exact: Vec<_> = (0..200).map(|_| m + common::unit(&mut rng).component_mul(&a)).collect();
    let f = fit_ellipsoid(&exact, false).unwrap();
    assert!((f.centre - m).norm() < 1e-6 && (f.axes - a).norm() < 1e-6, "{:?} {:?}", f.centre, f.axes);
}

#[test]
fn a_cylinder_is_recovered_whatever_its_axis() {
    let mut rng = common::rng(44);
    for d in [Vector3::new(-0.10, 0.98, -0.15), Vector3::new(1.0, 0.0, 0.0), Vector3::new(0.0, 0.3, -1.0)] {
        let d = d.normalize();
        let (x0, r) = (Vector3::new(138.7, 349.8, 0.0), 10.7);
        let e1 = d.cross(&Vector3::new(0.3, 0.5, 0.7)).normalize();
        let e2 = d.cross(&e1);
        let pts: Vec<_> = (0..120)
            .map(|_| {
                let (s, phi) = (rng.random_range(-40.0..40.0), rng.random_range(0.0..std::f64::consts::TAU));
                x0 + d * s + (e1 * phi.cos() + e2 * phi.sin()) * r + gauss(&mut rng, 0.1)
            })
            .collect();
        let f = fit_cylinder(&pts).unwrap();
        assert!(f.direction.dot(&d).abs() > 1.0 - 1e-4, "{:?} vs {d:?}", f.direction);
        assert!((f.radius - r).abs() < 0.1, "r {}", f.radius);
        assert!((f.origin - x0).cross(&d).norm() < 0.2, "axis off: {:?}", f.origin);
        assert!(f.direction.z >= 0.0);
    }
}

#[test]
fn k2_table_forms_sampled_and_refitted_give_back_the_table() {
    // Table 4 m_trap_i, a line of order 1: sampled evenly in t, chord-length t is t itself.
    let c = [vec![104.1, 58.3], vec![13.2, 46.1], vec![162.5, -67.4]];
    let pts: Vec<_> = (0..=20)
        .map(|k| {
            let t = k as f64 / 20.0;
            Vector3::new(c[0][0] + c[0][1] * t, c[1][0] + c[1][1] * t, c[2][0] + c[2][1] * t)
        })
        .collect();
    let f = line::fit_line(&pts, 1).unwrap();
    for (fitted, table) in f.coefficients.iter().zip(&c) {
        for (a, b) in fitted.iter().zip(table) {
            assert!((a - b).abs() < 1e-9, "{:?}", f.coefficients);
        }
    }
    // Table 4 art_gh_sc, a sphere: m = (187.3, 14.9, 57.6), r = 32.0.
    let mut rng = common::rng(45);
    let m = Vector3::new(187.3, 14.9, 57.6);
    let pts: Vec<_> = (0..50).map(|_| on_sphere(&mut rng, m, 32.0, -0.2)).collect();
    let f = fit_sphere(&pts).unwrap();
    assert!((f.centre - m).norm() < 1e-6 && (f.radius - 32.0).abs() < 1e-6);
}

#[test]
fn a_t_map_is_recovered_from_bead_pairs() {
    let origin = [vec![0.0, 100.0], vec![0.0, 10.0], vec![0.0, 0.0]];
    let insertion = [vec![50.0, 0.0, 20.0], vec![200.0, 30.0], vec![10.0, 0.0]];
    let at = |l: &[Vec<f64>; 3], t: f64| {
        Vector3::new(
            musclewrap::model::polynomial(&l[0], t),
            musclewrap::model::polynomial(&l[1], t),
            musclewrap::model::polynomial(&l[2], t),
        )
    };
    let map = |t: f64| 0.1 + 0.8 * t;
    let beads: Vec<_> = (0..9)
        .map(|k| {
            let t = 0.05 + 0.1 * k as f64;
            (at(&origin, t), at(&insertion, map(t)))
        })
        .collect();
    let m = line::fit_t_map(&origin, &insertion, &beads, 1).unwrap();
    assert!((m[0] - 0.1).abs() < 1e-6 && (m[1] - 0.8).abs() < 1e-6, "{m:?}");
}

/// `musclewrap fit`: the printed TOML snippet pastes into a model file that then loads.
#[test]
fn the_fit_cli_prints_a_snippet_that_pastes_into_a_model() {
    let mut rng = common::rng(46);
    let dir = std::env::temp_dir().join(format!("musclewrap-fit-{}", std::process::id()));
    std::fs::create_dir_all(&dir).unwrap();
    let arm = include_str!("data/arm.toml");
    let cases: Vec<(&str, Vec<Vector3<f64>>)> = vec![
        ("sphere", (0..40).map(|_| on_sphere(&mut rng, Vector3::new(0.01, -0.3, 0.0), 0.02, -0.5)).collect()),
        (
            "cylinder",
            (0..40)
                .map(|k| {
                    let p = k as f64 * 0.7;
                    Vector3::new(0.02 * p.cos(), 0.02 * p.sin() - 0.3, 0.001 * k as f64)
                })
                .collect(),
        ),
        ("ellipsoid", (0..60).map(|_| common::unit(&mut rng).component_mul(&Vector3::new(0.05, 0.1, 0.04))).collect()),
    ];
    for (form, pts) in cases {
        let csv: String = std::iter::once("x,y,z\n".to_string())
            .chain(pts.iter().map(|p| format!("{},{},{}\n", p.x, p.y, p.z)))
            .collect();
        let path = dir.join(format!("{form}.csv"));
        std::fs::write(&path, csv).unwrap();
        let o = std::process::Command::new(env!("CARGO_BIN_EXE_musclewrap"))
            .args(["fit", form])
            .arg(&path)
            .output()
            .unwrap();
        assert!(o.status.success(), "{form}: {}", String::from_utf8_lossy(&o.stderr));
        let report = String::from_utf8(o.stdout).unwrap();
        assert!(report.contains("mean residual e"), "{report}");
        let snippet = report
            .split("# TOML")
            .nth(1)
            .unwrap()
            .split_once('\n')
            .unwrap()
            .1
            .replace("BODY", "humerus")
            .replace(&format!("name = \"{form}\""), &format!("name = \"fitted_{form}\""));
        let model = format!("{arm}\n{snippet}");
        musclewrap::model::file::from_str(&model, "pasted.toml").unwrap_or_else(|e| panic!("{form}: {e}\n{snippet}"));
    }
    let bad = dir.join("bad.csv");
    std::fs::write(&bad, "1,2,3\n4,5\n").unwrap();
    let o =
        std::process::Command::new(env!("CARGO_BIN_EXE_musclewrap")).args(["fit", "plane"]).arg(&bad).output().unwrap();
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("line 2"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Review cases: the tables' normal orientation, a short arc of a cylinder, a lateral patch of
/// the thorax with m_x held at 0, and data that cannot determine the form.
#[test]
fn fits_from_hard_data_are_right_or_refused() {
    let mut rng = common::rng(47);
    // Table 3 lig_con_cl: n = (0.17, −0.99, 0.01), c = (126.7, 52.3, 79.0); n·c < 0 as in (A1).
    let n = Vector3::new(0.17, -0.99, 0.01).normalize();
    let c = Vector3::new(126.7, 52.3, 79.0);
    let (e1, e2) = (n.cross(&Vector3::z()).normalize(), n.cross(&n.cross(&Vector3::z())).normalize());
    let pts: Vec<_> =
        (0..30).map(|_| c + e1 * rng.random_range(-3.0..3.0) + e2 * rng.random_range(-2.0..2.0)).collect();
    let f = fit_plane(&pts).unwrap();
    assert!((f.normal - n).norm() < 1e-6, "{:?}", f.normal);
    // A 15 mm patch over 90° of a radius-20 cylinder: the axis is the smallest spread direction.
    let d = Vector3::new(0.0, 1.0, 0.2).normalize();
    let (u, w) = (d.cross(&Vector3::x()).normalize(), d.cross(&d.cross(&Vector3::x())).normalize());
    let pts: Vec<_> = (0..100)
        .map(|_| {
            let (s, phi) = (rng.random_range(0.0..15.0), rng.random_range(0.0..std::f64::consts::FRAC_PI_2));
            d * s + (u * phi.cos() + w * phi.sin()) * 20.0 + gauss(&mut rng, 0.02)
        })
        .collect();
    let f = fit_cylinder(&pts).unwrap();
    assert!(f.direction.dot(&d).abs() > 0.999 && (f.radius - 20.0).abs() < 0.5, "{:?} {}", f.direction, f.radius);
    // The K2 thorax's lateral side only, m_x held at 0.
    let (m, a) = (Vector3::new(0.0, -296.2, 77.8), Vector3::new(153.0, 404.2, 130.0));
    let pts: Vec<_> = (0..80)
        .map(|_| loop {
            let v = common::unit(&mut rng);
            if v.x > 0.86 {
                break m + v.component_mul(&a) + gauss(&mut rng, 0.5);
            }
        })
        .collect();
    let f = fit_ellipsoid(&pts, true).unwrap();
    assert!(
        !f.convergence.converged || (f.axes - a).norm() < 60.0,
        "reported converged far off: {:?} {:?}",
        f.axes,
        f.convergence
    );
    // Too few distinct points.
    let dup = vec![
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(1.0, 0.0, 0.0),
        Vector3::new(2.0, 0.0, 0.0),
        Vector3::new(2.0, 0.0, 0.0),
    ];
    assert!(line::fit_line(&dup, 3).unwrap_err().to_string().contains("distinct"));
    assert!(fit_sphere(&[Vector3::repeat(1.0); 6]).unwrap_err().to_string().contains("coincide"));
}
