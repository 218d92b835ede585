//! The lean CPU path (`musclewrap::evaluate::cpu::kernels`), which the Evaluator takes on the CPU for lines over
//! one sphere or cylinder, held to the f64 reference line by line over whole sweeps: the K2
//! shoulder, the test arm and the benchmark's synthetic hinges. Tolerance: 1e-12 of the length
//! (the two compute the same closed form in a different order); status and flags equal except
//! within 1e-9 of a wrap onset, where the lengths agree anyway.

mod common;

use common::{run_all, Run};
use musclewrap::evaluate::cpu::evaluate_reference;
use musclewrap::evaluate::DeviceChoice;
use musclewrap::model::{file, Model};

/// Returns (evaluations compared, wrapped among them).
fn compare(m: &Model, grid: &[&str]) -> (usize, usize) {
    let Run { lengths, status, flags, poses, .. } = run_all(m, DeviceChoice::Cpu, grid, 97, &[]);
    let lines = m.lines();
    let n_poses = poses.len() / m.coordinates.len().max(1);
    let reference = evaluate_reference(m, &lines, &poses, n_poses, &[]);
    let mut wrapped = 0;
    for i in 0..lengths.len() {
        let (a, b) = (lengths[i], reference.lengths[i]);
        assert!(a.is_finite(), "{}: eval {i} is {a}", m.name);
        let err = (a - b).abs();
        if (status[i], flags[i]) != (reference.status[i], reference.flags[i]) {
            // Only a wrap onset, where straight and wrapped agree: never `inside`, never a flag.
            let onset = flags[i] == reference.flags[i] && status[i] != 2 && reference.status[i] != 2;
            assert!(
                onset && err < 1e-9 * b.max(1.0),
                "{}: eval {i} status/flags ({}, {}) vs ({}, {}), {a} vs {b}",
                m.name,
                status[i],
                flags[i],
                reference.status[i],
                reference.flags[i]
            );
            continue;
        }
        assert!(err <= 1e-12 * b.max(1.0), "{}: eval {i} (line {}): {a} vs {b}", m.name, i % lines.len());
        wrapped += (status[i] == 1) as usize;
    }
    (lengths.len(), wrapped)
}

#[test]
fn the_lean_path_matches_the_reference_over_the_k2_sweep() {
    let m = file::k2_shoulder().unwrap();
    let (n, wrapped) = compare(&m, &["gh_elevation=5:120:1", "gh_axial_rotation=-60:30:15"]);
    eprintln!("K2: {n} evaluations, {wrapped} wrapped");
    assert!(wrapped > n / 20);
}

#[test]
fn the_lean_path_matches_the_reference_on_the_arm_and_the_synthetic_hinges() {
    let arm = file::from_str(include_str!("data/arm.toml"), "arm.toml").unwrap();
    compare(&arm, &["elbow_flexion=0:140:0.5", "elevation=10:90:20"]);
    for kind in ["straight", "sphere", "cylinder"] {
        let m = musclewrap::bench::synthetic_model(kind, 64).unwrap();
        let (n, wrapped) = compare(&m, &["q=-180:180:0.5"]);
        eprintln!("{kind}: {n} evaluations, {wrapped} wrapped");
        if kind != "straight" {
            assert!(wrapped > n / 10 && wrapped < n, "{kind}: {wrapped} of {n}");
        }
    }
}

/// Lines of one group (same bodies, same obstacle) with other lines between them in the model's
/// order, a sphere's, a double cylinder's (which the reference takes) and one with a piece
/// between two bodies: their kernel entries follow each other but their lines do not, and each
/// answer must land on its own line.
#[test]
fn the_lean_path_puts_interleaved_lines_where_they_belong() {
    let m = common::hinge_model(
        "interleaved",
        150.0,
        r#"
[[obstacle]]
name = "drum"
body = "upper"
type = "cylinder"
radius = 0.02
[[obstacle]]
name = "ball"
body = "upper"
type = "sphere"
radius = 0.02
[[obstacle]]
name = "pair"
type = "double_cylinder"
u = { body = "upper", radius = 0.015, frame = { origin = [0.0, 0.03, 0.0] } }
v = { body = "lower", radius = 0.015, frame = { origin = [0.0, -0.03, 0.0] } }
[[muscle]]
name = "drum_a"
origin = { body = "upper", point = [0.05, 0.08, -0.03] }
insertion = { body = "lower", point = [0.04, -0.09, 0.03] }
path = [ { obstacle = "drum" } ]
[[muscle]]
name = "ball_a"
origin = { body = "upper", point = [0.03, 0.07, 0.01] }
insertion = { body = "lower", point = [0.02, -0.08, -0.02] }
path = [ { obstacle = "ball" } ]
[[muscle]]
name = "drum_b"
origin = { body = "upper", point = [-0.04, 0.09, -0.01] }
insertion = { body = "lower", point = [-0.03, -0.07, 0.02] }
path = [ { obstacle = "drum" } ]
[[muscle]]
name = "pair_a"
origin = { body = "upper", point = [0.05, 0.08, -0.03] }
insertion = { body = "lower", point = [0.04, -0.09, 0.03] }
path = [ { obstacle = "pair" } ]
[[muscle]]
name = "drum_c"
origin = { body = "upper", point = [0.06, 0.1, 0.02] }
insertion = { body = "lower", point = [0.05, -0.1, -0.03] }
path = [ { obstacle = "drum" } ]
[[muscle]]
name = "drum_via"
origin = { body = "upper", point = [0.05, 0.06, 0.0] }
insertion = { body = "lower", point = [0.03, -0.12, 0.0] }
path = [ { via = [0.03, 0.05, 0.0], body = "lower" }, { obstacle = "drum" } ]
[[muscle]]
name = "drum_d"
origin = { body = "upper", point = [0.02, 0.1, 0.04] }
insertion = { body = "lower", point = [0.06, -0.06, -0.04] }
path = [ { obstacle = "drum" } ]
"#,
    );
    let (n, wrapped) = compare(&m, &["q=-150:150:1"]);
    eprintln!("interleaved: {n} evaluations, {wrapped} wrapped");
    assert!(wrapped > n / 10, "{wrapped} of {n} wrapped");
}
