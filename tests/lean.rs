//! The lean CPU path (`musclewrap::lean`), which the Evaluator takes on the CPU for lines over
//! one sphere or cylinder, held to the f64 reference line by line over whole sweeps: the K2
//! shoulder, the test arm and the benchmark's synthetic hinges. Tolerance: 1e-12 of the length
//! (the two compute the same closed form in a different order); status and flags equal except
//! within 1e-9 of a wrap onset, where the lengths agree anyway.

mod common;

use common::{run_all, Run};
use musclewrap::eval::{evaluate_cpu, DeviceChoice};
use musclewrap::model::{file, Model};

/// Returns (evaluations compared, wrapped among them).
fn compare(m: &Model, grid: &[&str]) -> (usize, usize) {
    let Run { lengths, status, flags, poses, .. } = run_all(m, DeviceChoice::Cpu, grid, 97, &[]);
    let lines = m.lines();
    let n_poses = poses.len() / m.coordinates.len().max(1);
    let reference = evaluate_cpu(m, &lines, &poses, n_poses, &[]);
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
