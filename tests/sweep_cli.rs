//! `musclewrap sweep` end to end: run the binary, read the .npy and CSV files back, compare with
//! the library; errors a user can act on; nothing half-written.

use std::path::PathBuf;
use std::process::Command;

use musclewrap::evaluate::cpu::evaluate_reference;
use musclewrap::model::file;
use musclewrap::poses::{parse_grid_arg, Grid, PoseSource};

mod common;
use common::read_npy;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_musclewrap"))
}

fn arm_path() -> String {
    concat!(env!("CARGO_MANIFEST_DIR"), "/tests/data/arm.toml").to_string()
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("musclewrap-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    d
}

#[test]
fn a_cpu_sweep_of_a_small_model_writes_files_that_match_the_library() {
    let out = temp("arm");
    let status = bin()
        .args([
            "sweep",
            &arm_path(),
            "--grid",
            "elbow_flexion=0:140:5",
            "--device",
            "cpu",
            "--check",
            "50",
            "--straight",
            "--quiet",
            "--out",
        ])
        .arg(&out)
        .status()
        .unwrap();
    assert!(status.success());
    let m = file::from_str(include_str!("data/arm.toml"), "arm.toml").unwrap();
    let lines = m.lines();
    let (descr, shape, lengths) = read_npy(&out.join("lengths.npy"));
    assert_eq!((descr.as_str(), shape.as_slice()), ("<f8", &[29, lines.len()][..]));
    let (_, pshape, poses_deg) = read_npy(&out.join("poses.npy"));
    assert_eq!(pshape, [29, m.coordinates.len()]);
    let poses: Vec<f64> = poses_deg.iter().map(|d| d.to_radians()).collect();
    let mut source = PoseSource::Grid(Grid::new(&m, vec![parse_grid_arg(&m, "elbow_flexion=0:140:5").unwrap()]));
    let mut expect_poses = Vec::new();
    source.next_chunk(m.coordinates.len(), usize::MAX, &mut expect_poses).unwrap();
    for (a, b) in poses.iter().zip(&expect_poses) {
        assert!((a - b).abs() < 1e-12);
    }
    let reference = evaluate_reference(&m, &lines, &expect_poses, 29, &[0]);
    // The CPU path: the lean closed forms for the one-cylinder line (tests/lean.rs holds them
    // to 1e-12), the reference itself for the others.
    for (i, (a, b)) in lengths.iter().zip(&reference.lengths).enumerate() {
        assert!((a - b).abs() <= 1e-12 * b.max(1.0), "eval {i}: {a} vs the reference's {b}");
    }
    let (_, sshape, status_codes) = read_npy(&out.join("status.npy"));
    assert_eq!(sshape, [29, lines.len()]);
    assert_eq!(status_codes, reference.status.iter().map(|&s| s as f64).collect::<Vec<_>>());
    let (_, ashape, arms) = read_npy(&out.join("moment_arms.npy"));
    assert_eq!(ashape, [29, lines.len(), 1]);
    assert_eq!(arms, reference.moment_arms);
    // lines.csv: the documented header, one row a line.
    let csv = std::fs::read_to_string(out.join("lines.csv")).unwrap();
    let mut rows = csv.lines();
    assert_eq!(rows.next().unwrap(), "line,muscle,line_in_muscle,obstacle_set,origin_body,insertion_body");
    assert_eq!(
        rows.next().unwrap().split(',').take(6).collect::<Vec<_>>(),
        ["0", "extensor", "0", "cylinder", "humerus", "forearm"]
    );
    assert_eq!(csv.lines().count(), 1 + lines.len());
    // results.csv: long form, one row per (pose, line).
    let results = std::fs::read_to_string(out.join("results.csv")).unwrap();
    let header = results.lines().next().unwrap();
    assert_eq!(
        header,
        "pose,elbow_flexion,plane,elevation,axial,muscle,line,length,status,flags,moment_arm_elbow_flexion"
    );
    assert_eq!(results.lines().count(), 1 + 29 * lines.len());
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["counts"]["evaluations"], 29 * lines.len());
    assert_eq!(summary["check"]["failures"], 0);
    assert_eq!(summary["lengths_dtype"], "float64");
    assert!(out.join("extensor.svg").exists() && out.join("extensor.png").exists());
    // No partial file is left behind.
    for f in std::fs::read_dir(&out).unwrap() {
        let name = f.unwrap().file_name().to_string_lossy().to_string();
        assert!(!name.contains("partial"), "{name}");
    }
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn the_default_sweep_runs_on_the_embedded_model() {
    let out = temp("default");
    let o = bin().args(["sweep", "--quiet", "--no-results-csv", "--out"]).arg(&out).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let table = String::from_utf8_lossy(&o.stdout);
    for key in ["poses", "lines", "evaluations", "evals/s", "adapter", "check", "files"] {
        assert!(table.lines().any(|l| l.starts_with(key)), "closing table has {key}: {table}");
    }
    let (_, shape, lengths) = read_npy(&out.join("lengths.npy"));
    assert_eq!(shape.len(), 2);
    assert!(lengths.iter().all(|l| l.is_finite() && *l > 0.0));
    assert!(!out.join("results.csv").exists());
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn poses_from_csv_sweep_the_named_columns() {
    let out = temp("csvposes");
    std::fs::create_dir_all(&out).unwrap();
    let poses = out.join("poses.csv");
    std::fs::write(&poses, "elbow_flexion,elevation\n10,20\n90,40\n130,60\n").unwrap();
    let o = bin()
        .args(["sweep", &arm_path(), "--device", "cpu", "--quiet", "--poses"])
        .arg(&poses)
        .arg("--out")
        .arg(out.join("run"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (_, shape, _) = read_npy(&out.join("run/moment_arms.npy"));
    assert_eq!(shape, [3, 5, 2], "moment arms about both named coordinates");
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn user_errors_are_clear_and_leave_nothing_behind() {
    let out = temp("errors");
    let run = |args: &[&str]| bin().args(args).output().unwrap();
    let o = run(&["sweep", &arm_path(), "--grid", "elbow=0:10:1", "--out", out.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("unknown coordinate \"elbow\""));
    assert!(!out.exists(), "nothing written for a bad grid");
    let o =
        run(&["sweep", &arm_path(), "--grid", "elbow_flexion=-20:150:10", "--strict", "--out", out.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("outside its range"));
    let o = run(&[
        "sweep",
        &arm_path(),
        "--grid",
        "elbow_flexion=-20:150:10",
        "--quiet",
        "--device",
        "cpu",
        "--out",
        out.to_str().unwrap(),
    ]);
    assert!(o.status.success(), "a grid outside the range warns without --strict");
    assert!(String::from_utf8_lossy(&o.stderr).contains("warning"));
    let o = run(&["sweep", &arm_path(), "--poses", "/nonexistent/poses.csv", "--out", out.to_str().unwrap()]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("/nonexistent/poses.csv"));
    let o = run(&["sweep", &arm_path(), "--out", "/proc/musclewrap-cannot-write-here"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("/proc/musclewrap-cannot-write-here"));
    let o = run(&["sweep", "/nonexistent/model.toml"]);
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("/nonexistent/model.toml"));
    let _ = std::fs::remove_dir_all(&out);
}

#[test]
fn inspect_prints_bounding_points_in_the_obstacle_frame() {
    let o = bin().args(["inspect", &arm_path(), "--set", "elbow_flexion=90"]).output().unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let first: serde_json::Value =
        serde_json::from_str(String::from_utf8_lossy(&o.stdout).lines().next().unwrap()).unwrap();
    assert_eq!(first["muscle"], "extensor");
    let ob = &first["obstacles"][0];
    assert_eq!(ob["obstacle"], "elbow");
    let v = |k: &str| -> Vec<f64> { ob[k].as_array().unwrap().iter().map(|x| x.as_f64().unwrap()).collect() };
    // By hand: P = (−0.03, −0.1, 0) − (0, −0.3, 0); S = the insertion (−0.025, −0.33, 0), 0.03
    // below and 0.025 behind the elbow centre, turned 90° about +z: (0.03, −0.025, 0).
    for (a, b) in v("p").iter().zip([-0.03, 0.2, 0.0]).chain(v("s").iter().zip([0.03, -0.025, 0.0])) {
        assert!((a - b).abs() < 1e-12, "{ob}");
    }
    let bad = bin().args(["inspect", &arm_path(), "--set", "elbow=90"]).output().unwrap();
    assert!(!bad.status.success());
    assert!(String::from_utf8_lossy(&bad.stderr).contains("elbow=90: unknown coordinate"));
}

#[test]
fn a_new_run_never_leaves_an_earlier_runs_files_beside_its_own() {
    let out = temp("stale");
    let run = |args: &[&str]| {
        bin()
            .args(["sweep", &arm_path(), "--device", "cpu", "--quiet"])
            .args(args)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap()
    };
    assert!(run(&["--grid", "elbow_flexion=0:25:5"]).status.success());
    assert!(out.join("results.csv").exists() && out.join("extensor.png").exists());
    // A second run without the table and plots: the first run's table and plots must go.
    assert!(run(&["--grid", "elbow_flexion=50:52:1", "--no-results-csv", "--no-plots"]).status.success());
    assert!(!out.join("results.csv").exists(), "stale results.csv");
    assert!(!out.join("extensor.png").exists(), "stale plot");
    let (_, shape, _) = read_npy(&out.join("poses.npy"));
    assert_eq!(shape[0], 3);
    // A pose file that fails at its third row is read through before anything is touched:
    // the previous run's files stay as they were.
    let before = std::fs::read(out.join("lengths.npy")).unwrap();
    let bad = out.join("bad.csv");
    std::fs::write(&bad, "elbow_flexion\n10\n20\nabc\n").unwrap();
    let o = bin()
        .args(["sweep", &arm_path(), "--device", "cpu", "--quiet", "--poses"])
        .arg(&bad)
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(!o.status.success());
    assert!(String::from_utf8_lossy(&o.stderr).contains("abc"));
    let mut left: Vec<String> =
        std::fs::read_dir(&out).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().to_string()).collect();
    left.sort();
    let kept = [
        "bad.csv",
        "flags.npy",
        "lengths.npy",
        "lines.csv",
        "moment_arms.npy",
        "poses.npy",
        "status.npy",
        "summary.json",
    ];
    assert_eq!(left, kept, "the previous run is left whole");
    assert_eq!(std::fs::read(out.join("lengths.npy")).unwrap(), before);
    std::fs::remove_dir_all(&out).unwrap();
}

#[test]
fn grids_and_pose_files_that_give_no_sensible_batch_are_errors() {
    let out = temp("badgrids");
    let run = |args: &[&str]| {
        bin()
            .args(["sweep", &arm_path(), "--device", "cpu", "--quiet"])
            .args(args)
            .arg("--out")
            .arg(&out)
            .output()
            .unwrap()
    };
    let err = |o: std::process::Output| {
        assert!(!o.status.success());
        String::from_utf8_lossy(&o.stderr).to_string()
    };
    assert!(err(run(&["--grid", "elbow_flexion=0:10:1e-11"])).contains("at most"));
    assert!(err(run(&["--grid", "elbow_flexion=0:2:1", "--grid", "elbow_flexion=10:11:1"]))
        .contains("appears in two grid axes"));
    std::fs::create_dir_all(&out).unwrap();
    let empty = out.join("empty.csv");
    std::fs::write(&empty, "elbow_flexion\n").unwrap();
    assert!(err(run(&["--poses", empty.to_str().unwrap()])).contains("no poses"));
    let o = bin().args(["inspect", &arm_path(), "--set", "elbow_flexion=nan"]).output().unwrap();
    assert!(err(o).contains("not a finite number"));
    let _ = std::fs::remove_dir_all(&out);
}

/// A 2-D grid sweep draws a heat map per muscle (length and the moment arms about both swept
/// coordinates) and says so on the terminal and in summary.json; a pose file draws none and
/// says why.
#[test]
fn a_two_dimensional_sweep_draws_heat_maps_and_says_which_plots_it_made() {
    let out = temp("heat");
    let o = bin()
        .args(["sweep", &arm_path(), "--grid", "elbow_flexion=0:120:20", "--grid", "plane=0:40:20", "--device", "cpu"])
        .arg("--out")
        .arg(&out)
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let said = String::from_utf8_lossy(&o.stdout);
    assert!(said.contains("heat maps"), "{said}");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(out.join("summary.json")).unwrap()).unwrap();
    assert!(summary["plots"].as_str().unwrap().contains("heat maps"));
    let model = file::load(std::path::Path::new(&arm_path())).unwrap();
    for m in &model.muscles {
        for ext in ["svg", "png"] {
            let f = out.join(format!("{}.{ext}", m.name));
            assert!(std::fs::metadata(&f).map(|x| x.len() > 1000).unwrap_or(false), "{}", f.display());
        }
    }
    let poses = out.join("poses.csv");
    std::fs::write(&poses, "elbow_flexion\n10\n20\n").unwrap();
    let o = bin()
        .args(["sweep", &arm_path(), "--poses", poses.to_str().unwrap(), "--device", "cpu", "--out"])
        .arg(out.join("file"))
        .output()
        .unwrap();
    assert!(String::from_utf8_lossy(&o.stdout).contains("no plots: they are drawn for grid sweeps"));
    let _ = std::fs::remove_dir_all(&out);
}

/// A CSV written by pandas' `to_csv` (its index first, under an empty name) sweeps as its
/// named columns; a misspelt embedded model's name lists the embedded models.
#[test]
fn a_pandas_csv_reads_and_a_misspelt_model_lists_the_embedded_ones() {
    let out = temp("pandas");
    std::fs::create_dir_all(&out).unwrap();
    let poses = out.join("poses.csv");
    std::fs::write(&poses, ",elbow_flexion\n0,10\n1,20\n").unwrap();
    let o = bin()
        .args(["sweep", &arm_path(), "--poses", poses.to_str().unwrap(), "--device", "cpu", "--quiet", "--out"])
        .arg(out.join("run"))
        .output()
        .unwrap();
    assert!(o.status.success(), "{}", String::from_utf8_lossy(&o.stderr));
    let (_, shape, _) = read_npy(&out.join("run/poses.npy"));
    assert_eq!(shape[0], 2);
    let o = bin().args(["sweep", "k2_shoulders", "--device", "cpu"]).output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(!o.status.success() && err.contains("k2_shoulder, garner_elbow"), "{err}");
    let _ = std::fs::remove_dir_all(&out);
}

/// Ctrl-C (SIGINT) during a sweep: it says so, exits 130, and leaves no file of the run, no
/// partial one and none under its final name (every file is written under a temporary name
/// until the run completes, then all are moved into place).
#[cfg(unix)]
#[test]
fn an_interrupted_sweep_says_so_and_leaves_nothing() {
    let out = temp("interrupt");
    let child = bin()
        .args(["sweep", "k2_shoulder", "--grid", "th_elevation=5:120:1", "--grid", "th_plane_of_elevation=0:110:1"])
        .args(["--device", "cpu", "--out"])
        .arg(&out)
        .stderr(std::process::Stdio::piped())
        .stdout(std::process::Stdio::null())
        .spawn()
        .unwrap();
    // Wait until the run has written its first chunk (its partial files exist).
    let started = std::time::Instant::now();
    while !out.join("lengths.npy.partial").exists() {
        assert!(started.elapsed().as_secs() < 60, "the sweep never started writing");
        std::thread::sleep(std::time::Duration::from_millis(50));
    }
    let status = Command::new("kill").args(["-INT", &child.id().to_string()]).status().unwrap();
    assert!(status.success());
    let o = child.wait_with_output().unwrap();
    let err = String::from_utf8_lossy(&o.stderr);
    assert_eq!(o.status.code(), Some(130), "{err}");
    assert!(err.contains("interrupted (Ctrl-C)"), "{err}");
    let left: Vec<String> =
        std::fs::read_dir(&out).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().to_string()).collect();
    assert!(left.is_empty(), "left behind: {left:?}");
    let _ = std::fs::remove_dir_all(&out);
}

/// Progress comes as evaluations finish: a sweep's first chunk is 256 poses and the later ones
/// grow to a quarter second of work, so a run of a few thousand poses reports several times,
/// its counts rising to the total.
#[test]
fn a_sweep_reports_progress_as_chunks_finish() {
    use musclewrap::evaluate::DeviceChoice;
    use musclewrap::sweep::{run, Event, PoseInput, SweepOptions};
    let model = file::load(std::path::Path::new(&arm_path())).unwrap();
    let axes = vec![parse_grid_arg(&model, "elbow_flexion=0:140:0.05").unwrap()];
    let out = temp("progress");
    let opts = SweepOptions {
        out_dir: out.clone(),
        device: DeviceChoice::Cpu,
        check: 0,
        straight: false,
        results_csv: Some(false),
        plots: false,
        chunk_poses: 16_384,
        model_source: "arm".into(),
        strict: false,
        joint_moment_arms: false,
        interrupt: None,
        shard: None,
    };
    let mut counts = Vec::new();
    let report = run(&model, PoseInput::Grid(axes), &opts, &mut |e| {
        if let Event::Progress { done, total } = e {
            counts.push((done, total));
        }
    })
    .unwrap();
    assert_eq!(report.poses, 2801);
    assert!(counts.len() >= 2, "{counts:?}");
    assert_eq!(counts[0], (256, Some(2801)));
    assert!(counts.windows(2).all(|w| w[1].0 > w[0].0) && counts.last().unwrap().0 == 2801, "{counts:?}");
    let _ = std::fs::remove_dir_all(&out);
}

/// A CSV or .npy pose file outside a coordinate's range: a warning naming the coordinate, how
/// many poses and the range; with --strict an error, nothing written.
#[test]
fn pose_files_outside_a_range_warn_and_strict_refuses_them() {
    let out = temp("csv-range");
    std::fs::create_dir_all(&out).unwrap();
    let csv = out.join("poses.csv");
    std::fs::write(&csv, "elbow_flexion\n10\n170\n").unwrap();
    let sweep = |extra: &[&str]| {
        bin()
            .args(["sweep", &arm_path(), "--poses", csv.to_str().unwrap(), "--device", "cpu", "--quiet", "--out"])
            .arg(out.join("run"))
            .args(extra)
            .output()
            .unwrap()
    };
    let o = sweep(&[]);
    let err = String::from_utf8_lossy(&o.stderr);
    assert!(
        o.status.success() && err.contains("elbow_flexion goes from 10.000 to 170.000 degrees (1 of 2 poses)"),
        "{err}"
    );
    let o = sweep(&["--strict"]);
    assert!(!o.status.success() && String::from_utf8_lossy(&o.stderr).contains("(--strict)"));
    let _ = std::fs::remove_dir_all(&out);
}
