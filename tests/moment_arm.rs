//! Moment arms: the analytic form against hand-computed ones for a hinge, and against central
//! finite differences away from wrap onset.

mod common;

use musclewrap::evaluate::moment_arm::{moment_arms, moment_arms_fd};
use musclewrap::kinematics::body_frames;
use musclewrap::model::{file, Model};

fn pulley_hinge(obstacle: &str, radius: f64, z: f64) -> Model {
    common::hinge_model(
        "hinge",
        180.0,
        &format!(
            r#"
[[obstacle]]
name = "pulley"
body = "upper"
type = "cylinder"
radius = {radius}
[[muscle]]
name = "m"
origin = {{ body = "upper", point = [0.0, 0.3, {z}] }}
insertion = {{ body = "lower", point = [0.04, -0.25, 0.0] }}
path = [{obstacle}]
"#
        ),
    )
}

#[test]
fn a_straight_line_over_a_hinge_has_the_hand_computed_moment_arm() {
    let m = pulley_hinge("", 0.02, 0.05);
    let line = &m.lines()[0];
    let (p, s) = (nalgebra::Vector3::new(0.0, 0.3, 0.05), nalgebra::Vector3::new(0.04, -0.25, 0.0));
    for deg in [-150.0f64, -60.0, 0.0, 30.0, 90.0, 170.0] {
        let q = [deg.to_radians()];
        let r = moment_arms(&m, line, &q, &body_frames(&m, &q), &[0])[0];
        // L² = |P|² + |S|² − 2 P·R(q)S with R about z, so dL/dq = −P·R'(q)S / L.
        let (c, sn) = (q[0].cos(), q[0].sin());
        let rs = nalgebra::Vector3::new(c * s.x - sn * s.y, sn * s.x + c * s.y, s.z);
        let drs = nalgebra::Vector3::new(-sn * s.x - c * s.y, c * s.x - sn * s.y, 0.0);
        let length = (rs - p).norm();
        let expect = p.dot(&drs) / length; // r = −dL/dq
        assert!((r - expect).abs() < 1e-14, "{deg}°: {r} vs {expect}");
    }
}

#[test]
fn a_cylinder_on_the_hinge_axis_gives_a_moment_arm_of_minus_its_signed_radius() {
    for radius in [0.02, -0.03] {
        // In the plane of the cross-section the path's length grows by |R| per radian; out of
        // it (origin 0.05 off the plane), by |R|·L_xy/L.
        let m = pulley_hinge(r#"{ obstacle = "pulley" }"#, radius, 0.0);
        let line = &m.lines()[0];
        let mut wrapped = 0;
        for k in 0..360 {
            let q = [(k as f64 - 180.0).to_radians()];
            let f = body_frames(&m, &q);
            let r = moment_arms(&m, line, &q, &f, &[0])[0];
            let status = musclewrap::evaluate::evaluate_line(&m, line, &q, &f).status;
            if status == musclewrap::Status::Wrapped {
                wrapped += 1;
                // Turning S the way the path winds lengthens the arc by |R| per radian.
                assert!((r + radius).abs() < 1e-12, "q {}: r {r} for R {radius}", k as f64 - 180.0);
            }
        }
        assert!(wrapped > 30, "R {radius}: wrapped at {wrapped} poses");
    }
}

#[test]
fn analytic_moment_arms_equal_central_differences_away_from_onset() {
    let m = file::from_str(include_str!("data/arm.toml"), "arm.toml").unwrap();
    let coords: Vec<usize> = (0..m.coordinates.len()).collect();
    let mut compared = 0;
    for line in m.lines() {
        for k in 0..=28 {
            let mut q = m.default_pose();
            q[0] = (5.0 * k as f64).to_radians();
            let f = body_frames(&m, &q);
            let h = 1e-5;
            let status = |d: f64| {
                let mut x = q.clone();
                x[0] += d;
                musclewrap::evaluate::evaluate_line(&m, &line, &x, &body_frames(&m, &x)).status
            };
            if status(-h) != status(h) || status(-1e-3) != status(1e-3) {
                continue; // wrap onset
            }
            let a = moment_arms(&m, &line, &q, &f, &coords);
            let fd = moment_arms_fd(&m, &line, &q, &coords, h);
            // A conditional via point switching within h makes L jump: the two steps disagree.
            let fd10 = moment_arms_fd(&m, &line, &q, &coords, 10.0 * h);
            if fd.iter().zip(&fd10).any(|(x, y)| (x - y).abs() > 1e-5) {
                continue;
            }
            for (x, y) in a.iter().zip(&fd) {
                assert!((x - y).abs() < 1e-7, "line {} at {}°: analytic {x} vs fd {y}", line.muscle, 5 * k);
                compared += 1;
            }
        }
    }
    assert!(compared > 400, "{compared}");
}

/// The illustrative elbow's triceps long head wraps a double cylinder whose cylinders sit on the
/// humerus and the forearm: the segment GH carries their relative motion. Analytic against
/// central differences over the flexion range, away from onset.
#[test]
fn a_double_cylinder_on_two_bodies_has_analytic_moment_arms_equal_to_differences() {
    let m = file::garner_elbow().unwrap();
    let c = m.coordinate("elbow_flexion").unwrap();
    let line = m.lines().into_iter().find(|l| m.muscles[l.muscle].name == "triceps_long").unwrap();
    let mut compared = 0;
    for k in 0..=140 {
        let mut q = m.default_pose();
        q[c] = (k as f64).to_radians();
        let f = body_frames(&m, &q);
        let fd = moment_arms_fd(&m, &line, &q, &[c], 1e-6)[0];
        let fd10 = moment_arms_fd(&m, &line, &q, &[c], 1e-5)[0];
        if (fd - fd10).abs() > 1e-6 {
            continue; // onset
        }
        let a = moment_arms(&m, &line, &q, &f, &[c])[0];
        assert!((a - fd).abs() < 1e-7, "{k}°: analytic {a} vs fd {fd}");
        compared += 1;
    }
    assert!(compared > 120, "{compared}");
}
