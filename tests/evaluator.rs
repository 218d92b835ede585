//! The Evaluator: GPU lines held to the CPU reference across whole sweeps, CPU-only lines merged
//! in order, chunked runs equal to unchunked ones.

mod common;

use common::{run_all, Run};
use musclewrap::evaluate::cpu::{evaluate_reference, CpuPlan};
use musclewrap::evaluate::plan::Plan;
use musclewrap::evaluate::{DeviceChoice, Evaluator};
use musclewrap::model::{file, Model};
use musclewrap::poses::{parse_grid_arg, Grid, PoseSource};

const ARM: &str = include_str!("data/arm.toml");

fn all_moments(m: &Model) -> Vec<usize> {
    (0..m.coordinates.len()).collect()
}

#[test]
fn gpu_and_cpu_lines_merge_in_order_and_match_the_reference() {
    let Some(_ctx) = common::gpu_or_skip("gpu_and_cpu_lines_merge_in_order_and_match_the_reference") else { return };
    let m = file::from_str(ARM, "arm.toml").unwrap();
    let grid = ["elbow_flexion=0:140:0.5", "elevation=10:90:20"];
    let Run { lengths: gl, status: gs, poses, arms, on_gpu, chunks, .. } =
        run_all(&m, DeviceChoice::Gpu, &grid, 100, &all_moments(&m));
    // The extensor (one cylinder) runs on the GPU; the flexor lines (a conditional via point) on the CPU.
    assert_eq!(on_gpu, [true, false, false, false, false]);
    assert!(chunks > 2, "several chunks, {chunks}");
    let n_poses = poses.len() / m.coordinates.len();
    let moments: Vec<usize> = (0..m.coordinates.len()).collect();
    let nm = moments.len();
    let reference = evaluate_reference(&m, &m.lines(), &poses, n_poses, &moments);
    let mut wrapped = 0;
    let mut worst_arm = 0.0f64;
    for (i, (&l, &s)) in gl.iter().zip(&gs).enumerate() {
        let (r, rs) = (reference.lengths[i], reference.status[i]);
        if on_gpu[i % 5] {
            assert!((l - r).abs() <= (1e-5 * r).max(1e-6 * 0.4), "eval {i}: {l} vs {r}");
            if s != rs {
                // Only at the wrap onset, where the lengths agree anyway.
                assert!((l - r).abs() < 1e-6, "status flip away from onset at eval {i}");
                continue;
            }
            // Moment arms in f32: within 1e-5 of the model's scale (0.4 m) of the reference.
            for k in 0..nm {
                let (a, b) = (arms[i * nm + k], reference.moment_arms[i * nm + k]);
                assert!((a - b).abs() < 1e-5 * 0.4, "eval {i} coordinate {k}: {a} vs {b}");
                worst_arm = worst_arm.max((a - b).abs());
            }
            wrapped += (s == 1) as usize;
        } else {
            assert_eq!((l, s), (r, rs), "CPU lines are the reference itself");
            assert_eq!(arms[i * nm..(i + 1) * nm], reference.moment_arms[i * nm..(i + 1) * nm]);
        }
    }
    eprintln!("worst GPU moment arm error {worst_arm:.2e} m");
    assert!(wrapped > 0 && wrapped < n_poses, "the extensor wraps over part of the sweep: {wrapped} of {n_poses}");
}

#[test]
fn a_chunked_cpu_run_equals_one_batch() {
    let m = file::from_str(ARM, "arm.toml").unwrap();
    let grid = ["elbow_flexion=0:140:1"];
    let Run { lengths: a, status: sa, flags: fa, poses, chunks, .. } =
        run_all(&m, DeviceChoice::Cpu, &grid, 7, &all_moments(&m));
    assert!(chunks >= 20);
    let whole = run_all(&m, DeviceChoice::Cpu, &grid, 1 << 20, &all_moments(&m));
    assert_eq!(whole.chunks, 1);
    assert_eq!(whole.poses, poses);
    assert_eq!((a, sa, fa), (whole.lengths, whole.status, whole.flags));
}

/// Without moment arms the GPU lines take the lean kernel (lengths and status only).
#[test]
fn the_gpu_runs_without_moment_arms() {
    if common::gpu_or_skip("the_gpu_runs_without_moment_arms").is_none() {
        return;
    }
    let m = file::from_str(ARM, "arm.toml").unwrap();
    let mut ev = Evaluator::new(&m, m.lines(), DeviceChoice::Gpu, 16, &[]).unwrap();
    assert_eq!(ev.gpu_kernel(), Some("lean"));
    let mut source = PoseSource::Grid(Grid::new(&m, vec![parse_grid_arg(&m, "elbow_flexion=0:140:1").unwrap()]));
    let mut lengths = Vec::new();
    let mut poses = Vec::new();
    ev.run(&mut source, 16, |c| {
        assert!(c.batch.moment_arms.is_empty());
        lengths.extend(c.batch.lengths);
        poses.extend_from_slice(c.poses);
        Ok(())
    })
    .unwrap();
    assert_eq!(ev.gpu_fallbacks(), 0, "every GPU length is the kernel's own");
    let reference = evaluate_reference(&m, &m.lines(), &poses, 141, &[]);
    for (a, b) in lengths.iter().zip(&reference.lengths) {
        assert!((a - b).abs() <= (1e-5 * b).max(1e-6 * 0.4), "{a} vs {b}");
    }
}

/// A model none of whose lines has a GPU kernel runs with `--device gpu` all the same, on either
/// kernel (with and without moment arms): every line on the CPU reference, the GPU's chunks
/// empty.
#[test]
fn the_gpu_path_runs_a_model_with_no_gpu_line() {
    if common::gpu_or_skip("the_gpu_path_runs_a_model_with_no_gpu_line").is_none() {
        return;
    }
    let m = musclewrap::bench::synthetic_model("double_cylinder", 3).unwrap();
    for moments in [&[][..], &[0][..]] {
        let Run { lengths, arms, poses, on_gpu, .. } = run_all(&m, DeviceChoice::Gpu, &["q=-90:90:5"], 16, moments);
        assert!(on_gpu.iter().all(|&g| !g));
        let reference = evaluate_reference(&m, &m.lines(), &poses, poses.len(), moments);
        assert_eq!((lengths, arms), (reference.lengths, reference.moment_arms));
    }
}

/// Lines on the lean CPU path whose attachments are so far out (1e78) that the lean closed
/// forms' products overflow to NaN are evaluated again by the reference: every answer of the
/// run is finite and theirs the reference's own, with or without moment arms, beside a line
/// the lean path answers itself.
#[test]
fn lean_lines_that_overflow_take_the_reference_answer() {
    let mut m = common::hinge_model(
        "far",
        90.0,
        r#"
[[obstacle]]
name = "ball"
body = "upper"
type = "sphere"
radius = 1.0
[[obstacle]]
name = "drum"
body = "upper"
type = "cylinder"
radius = 1.0
[[muscle]]
name = "far_ball"
origin = { body = "upper", point = [1e30, 0.0, 0.0] }
insertion = { body = "lower", point = [0.0, 1e30, 3.0] }
path = [ { obstacle = "ball" } ]
[[muscle]]
name = "far_drum"
origin = { body = "upper", point = [1e30, 0.0, 0.0] }
insertion = { body = "lower", point = [0.0, 1e30, 3.0] }
path = [ { obstacle = "drum" } ]
[[muscle]]
name = "far_via_drum"
origin = { body = "upper", point = [1e30, 0.0, 0.0] }
insertion = { body = "lower", point = [0.0, 1e30, 3.0] }
path = [ { via = [1e30, 1e30, 1.0], body = "lower" }, { obstacle = "drum" } ]
[[muscle]]
name = "near_drum"
origin = { body = "upper", point = [2.0, 0.0, 0.0] }
insertion = { body = "lower", point = [0.0, 2.0, 0.5] }
path = [ { obstacle = "drum" } ]
"#,
    );
    // Past what a model file may hold (1e50 of its unit): moved there in memory, as a program
    // building its own model could.
    let far = |x: &mut nalgebra::Vector3<f64>| x.iter_mut().filter(|c| c.abs() == 1e30).for_each(|c| *c *= 1e48);
    for muscle in &mut m.muscles {
        for a in [&mut muscle.origin, &mut muscle.insertion] {
            if let musclewrap::model::Attachment::Point { point, .. } = a {
                far(point);
            }
        }
        for e in &mut muscle.path {
            if let musclewrap::model::PathElement::Via { point, .. } = e {
                far(point);
            }
        }
    }
    // Every line takes the lean path: the far ones are one wrap plus fixed pieces, or have a
    // piece between the two bodies before the wrap.
    let all: Vec<usize> = (0..m.lines().len()).collect();
    let plan = Plan::all(&m, &m.lines()).expect("every line has a closed form");
    assert_eq!(CpuPlan::new(&plan).lines().collect::<Vec<_>>(), all);
    for moments in [vec![], all_moments(&m)] {
        let run = run_all(&m, DeviceChoice::Cpu, &["q=-60:60:10"], 4, &moments);
        let n_poses = run.poses.len() / m.coordinates.len();
        let reference = evaluate_reference(&m, &m.lines(), &run.poses, n_poses, &moments);
        assert!(run.lengths.iter().all(|l| l.is_finite()), "{:?}", run.lengths);
        assert_eq!((&run.status, &run.flags), (&reference.status, &reference.flags));
        assert_eq!(run.arms, reference.moment_arms);
        for (i, (&l, &r)) in run.lengths.iter().zip(&reference.lengths).enumerate() {
            // The far lines are the reference's answers; the near one is the lean path's own.
            let tolerance = if i % 4 == 3 { 1e-13 * r } else { 0.0 };
            assert!((l - r).abs() <= tolerance, "evaluation {i}: {l} against the reference's {r}");
        }
    }
}

/// Poses held in memory (the Python module's): every value checked with its row and column
/// named, degrees and radians alike; a run gathered whole by `collect` is the same whatever
/// its chunks, and the same as the grid it came from.
#[test]
fn poses_in_memory_collect_whole_and_name_their_bad_values() {
    use musclewrap::poses::ArrayRows;
    let m = file::k2_shoulder().unwrap();
    let th = m.coordinate("th_elevation").unwrap();
    let axis = parse_grid_arg(&m, "th_elevation=5:120:5").unwrap();
    let mut grid_ev = Evaluator::new(&m, m.lines(), DeviceChoice::Cpu, 64, &[th]).unwrap();
    let from_grid = grid_ev.collect(&mut PoseSource::Grid(Grid::new(&m, vec![axis])), 64, |_| Ok(())).unwrap();
    let degrees: Vec<f64> = (0..24).map(|k| 5.0 + 5.0 * k as f64).collect();
    let mut whole = None;
    for chunk in [1, 7, 1000] {
        let rows = ArrayRows::new(&m, vec![th], degrees.clone(), 24, true).unwrap();
        assert_eq!(rows.len(), 24);
        let mut ev = Evaluator::new(&m, m.lines(), DeviceChoice::Cpu, chunk, &[th]).unwrap();
        let mut heard = Vec::new();
        let c = ev
            .collect(&mut PoseSource::Rows(Box::new(rows)), chunk, |done| {
                heard.push(done);
                Ok(())
            })
            .unwrap();
        assert_eq!(heard.last(), Some(&24));
        assert_eq!(heard.len(), 24usize.div_ceil(chunk.min(24)), "one call a chunk");
        assert_eq!((c.batch.n_poses, c.poses.len(), c.rhythm.len()), (24, 24 * 12, 24));
        match &whole {
            None => whole = Some(c),
            Some(w) => {
                assert_eq!(w.batch, c.batch, "chunks of {chunk}");
                assert_eq!(w.poses, c.poses);
            }
        }
    }
    let whole = whole.unwrap();
    assert_eq!(whole.batch, from_grid.batch, "the same poses from a grid");
    let radians: Vec<f64> = degrees.iter().map(|d| d.to_radians()).collect();
    let rows = ArrayRows::new(&m, vec![th], radians, 24, false).unwrap();
    let mut ev = Evaluator::new(&m, m.lines(), DeviceChoice::Cpu, 64, &[th]).unwrap();
    let c = ev.collect(&mut PoseSource::Rows(Box::new(rows)), 64, |_| Ok(())).unwrap();
    for (a, b) in c.batch.lengths.iter().zip(&whole.batch.lengths) {
        assert!((a - b).abs() <= 1e-12 * b.abs(), "{a} vs {b}");
    }
    // An error from the caller between chunks ends the run with it.
    let rows = ArrayRows::new(&m, vec![th], degrees.clone(), 24, true).unwrap();
    let mut ev = Evaluator::new(&m, m.lines(), DeviceChoice::Cpu, 8, &[th]).unwrap();
    let stopped = ev.collect(&mut PoseSource::Rows(Box::new(rows)), 8, |_| Err(musclewrap::Error::Interrupted));
    assert!(matches!(stopped, Err(musclewrap::Error::Interrupted)));

    let gh = m.coordinate("gh_elevation").unwrap();
    let err = |cols: Vec<usize>, values: &[f64], degrees: bool| {
        let rows = values.len() / cols.len().max(1);
        ArrayRows::new(&m, cols, values.to_vec(), rows, degrees).err().unwrap().to_string()
    };
    assert_eq!(
        err(vec![th, gh], &[1.0, 2.0, 3.0, f64::NAN], true),
        "poses[1, 1] (gh_elevation) = NaN: NaN is not finite"
    );
    assert!(err(vec![th], &[2e6], true).contains("poses[0, 0] (th_elevation) = 2000000: 2e6 degrees is beyond 1e6"));
    assert!(
        err(vec![th], &[1e5], false).contains("poses[0, 0] (th_elevation) = 100000:"),
        "radians beyond 1e6 degrees"
    );
    assert_eq!(err(vec![th, gh], &[1.0, 2.0, 3.0], true), "poses = 3 values: expected 1 poses × 2 columns");
    assert_eq!(err(vec![th, th], &[1.0, 2.0], true), "columns[1] = th_elevation: appears twice");
    assert_eq!(err(vec![40], &[1.0], true), "columns[0] = 40: the model has 12 coordinates");
    // Poses outside a range are kept, and said.
    let rows = ArrayRows::new(&m, vec![th], vec![100.0, 200.0, 300.0], 3, true).unwrap();
    assert_eq!(rows.out_of_range().len(), 1);
    assert!(rows.out_of_range()[0].contains("th_elevation goes from 100.000 to 300.000 degrees (2 of 3 poses)"));
    // A model's every coordinate at its default: rows with no columns.
    let rows = ArrayRows::new(&m, vec![], vec![], 3, true).unwrap();
    let mut ev = Evaluator::new(&m, m.lines(), DeviceChoice::Cpu, 64, &[]).unwrap();
    assert_eq!(ev.collect(&mut PoseSource::Rows(Box::new(rows)), 64, |_| Ok(())).unwrap().batch.n_poses, 3);
}

/// No history: the default K2 sweep evaluated on its poses in reverse order, and in chunks of
/// other sizes, gives every length and moment arm of the sweep in order (to 1e-9 relative; the
/// ellipsoid's solves start from nothing of the pose before, so they are equal).
#[test]
fn the_k2_sweep_backwards_and_in_other_chunks_gives_the_same_answers() {
    use musclewrap::poses::ArrayRows;
    let m = file::k2_shoulder().unwrap();
    let th = m.coordinate("th_elevation").unwrap();
    let mut ev = Evaluator::new(&m, m.lines(), DeviceChoice::Cpu, 64, &[th]).unwrap();
    let forward = ev.collect(&mut PoseSource::Grid(Grid::new(&m, m.sweep.clone())), 64, |_| Ok(())).unwrap();
    let (n, c, l) = (forward.batch.n_poses, m.coordinates.len(), forward.batch.n_lines);
    let reversed: Vec<f64> = forward.poses.chunks_exact(c).rev().flatten().copied().collect();
    let every: Vec<usize> = (0..c).collect();
    for chunk in [1, 7, 1000] {
        let rows = ArrayRows::new(&m, every.clone(), reversed.clone(), n, false).unwrap();
        let mut ev = Evaluator::new(&m, m.lines(), DeviceChoice::Cpu, chunk, &[th]).unwrap().with_given(&every);
        let back = ev.collect(&mut PoseSource::Rows(Box::new(rows)), chunk, |_| Ok(())).unwrap();
        for k in 0..n {
            let j = n - 1 - k;
            for i in 0..l {
                let (a, b) = (forward.batch.lengths[k * l + i], back.batch.lengths[j * l + i]);
                assert!((a - b).abs() <= 1e-9 * a.abs(), "pose {k}, line {i}: {a} vs {b} (chunks of {chunk})");
                let (a, b) = (forward.batch.moment_arms[k * l + i], back.batch.moment_arms[j * l + i]);
                assert!((a - b).abs() <= 1e-9 * a.abs().max(1.0), "pose {k}, line {i}: moment arm {a} vs {b}");
                assert_eq!(forward.batch.status[k * l + i], back.batch.status[j * l + i]);
            }
        }
    }
}
