//! `musclewrap bench` end to end on a small run: every workload on every path (the lean kernel
//! alone where all of a workload's lines have it) with a finite time, and the root solves'
//! iteration counts in `bench.json`; `--workloads` picks some of them.

use std::process::Command;

#[test]
fn bench_times_every_workload_on_every_path_and_reports_iterations() {
    let dir = std::env::temp_dir().join(format!("musclewrap-bench-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let out = Command::new(env!("CARGO_BIN_EXE_musclewrap"))
        .args(["bench", "--evals", "2000", "--reps", "1", "--out", dir.to_str().unwrap()])
        .output()
        .unwrap();
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("bench.json")).unwrap()).unwrap();
    let gpu = json["adapter"].is_string();
    assert!(gpu || !musclewrap::evaluate::gpu::gpu_required(), "a GPU is required here but bench found none");
    let rows = json["rows"].as_array().unwrap();
    // Each workload, and whether all its lines have the lean GPU kernel (then it is timed alone).
    // The ellipsoid wraps run on the CPU reference alone (no GPU rows).
    let workloads = [
        ("straight", true, true),
        ("sphere", true, true),
        ("cylinder", true, true),
        ("double_cylinder", false, true),
        ("capped_cylinder", false, true),
        ("cylinder_moment_arms", false, true),
        ("k2_shoulder kernel lines", true, true),
        ("k2_shoulder sweep", false, true),
        ("k2_shoulder ellipsoid", false, false),
        ("k2_shoulder ellipsoid cold", false, false),
    ];
    for (w, kernel, on_gpu) in workloads {
        // The all-threads path is named by this machine's thread count.
        let paths: Vec<&str> = rows
            .iter()
            .filter(|r| r["workload"] == w)
            .map(|r| match r["path"].as_str().unwrap() {
                p if p.starts_with("cpu-") && p != "cpu-1-thread" => "cpu-all-threads",
                p => p,
            })
            .collect();
        let mut expected = vec!["cpu-1-thread", "cpu-all-threads"];
        if gpu && on_gpu {
            expected.push("gpu");
            if kernel {
                expected.push("gpu-kernel-only");
            }
        }
        assert_eq!(paths, expected, "{w}");
    }
    for r in rows {
        let ns = r["ns_per_eval"].as_f64().unwrap();
        assert!(ns.is_finite() && ns > 0.0 && r["evals"].as_u64().unwrap() > 0, "{r}");
    }
    // The iterative sets, each over its workload's poses: means within the solvers' caps, and
    // every count consistent.
    let iterations = json["solver_iterations"].as_array().unwrap();
    let find = |w: &str, set: &str| {
        iterations
            .iter()
            .find(|i| i["workload"] == w && i["obstacle_set"] == set)
            .unwrap_or_else(|| panic!("no iterations for {set} in {w}: {iterations:?}"))
    };
    for (w, set, cap) in [
        ("double_cylinder", "double_cylinder", musclewrap::wrap::double_cylinder::MAX_ITERATIONS),
        ("capped_cylinder", "capped_cylinder", musclewrap::wrap::capped_cylinder::MAX_ITERATIONS),
        ("k2_shoulder sweep", "capped_cylinder", musclewrap::wrap::capped_cylinder::MAX_ITERATIONS),
        ("k2_shoulder sweep", "ellipsoid", u32::MAX),
        ("k2_shoulder ellipsoid", "ellipsoid", u32::MAX),
        ("k2_shoulder ellipsoid cold", "ellipsoid", u32::MAX),
    ] {
        let i = find(w, set);
        let (n, mean, max) =
            (i["evaluations"].as_u64().unwrap(), i["mean"].as_f64().unwrap(), i["max"].as_u64().unwrap());
        assert!(n > 0 && mean >= 0.0 && mean <= max as f64 && max <= cap as u64, "{i}");
        assert!(i["not_converged"].as_u64().unwrap() <= n, "{i}");
    }
    // The hinge's cylinders are parallel: where their cross-sections are apart the solve starts
    // at its closed-form root and takes no step, but past ±120° they overlap, and there it does.
    // On these poses: 1.83 steps on average; 3.34 with the general start everywhere.
    // The same wraps in another order: the same geodesics each (a solve starts from nothing).
    let (warm, cold) = (find("k2_shoulder ellipsoid", "ellipsoid"), find("k2_shoulder ellipsoid cold", "ellipsoid"));
    assert_eq!(warm["evaluations"], cold["evaluations"]);
    assert!(
        (warm["mean"].as_f64().unwrap() - cold["mean"].as_f64().unwrap()).abs() < 1e-9 * warm["mean"].as_f64().unwrap()
    );
    assert!(warm["mean"].as_f64().unwrap() >= 1.0 && warm["not_converged"] == 0, "{warm}");
    let mean = find("double_cylinder", "double_cylinder")["mean"].as_f64().unwrap();
    assert!((0.5..2.5).contains(&mean), "mean Newton steps on the hinge {mean}");
    std::fs::remove_dir_all(&dir).unwrap();
}

#[test]
fn bench_runs_only_the_workloads_asked_for_and_names_a_wrong_one() {
    let dir = std::env::temp_dir().join(format!("musclewrap-bench-only-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&dir);
    std::fs::create_dir_all(&dir).unwrap();
    let bench = |workloads: &str| {
        Command::new(env!("CARGO_BIN_EXE_musclewrap"))
            .args(["bench", "--evals", "2000", "--reps", "1", "--workloads", workloads, "--out", dir.to_str().unwrap()])
            .output()
            .unwrap()
    };
    let out = bench("sphere,sweep");
    assert!(out.status.success(), "{}", String::from_utf8_lossy(&out.stderr));
    let json: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(dir.join("bench.json")).unwrap()).unwrap();
    let mut workloads: Vec<&str> =
        json["rows"].as_array().unwrap().iter().map(|r| r["workload"].as_str().unwrap()).collect();
    workloads.dedup();
    assert_eq!(workloads, ["sphere", "k2_shoulder sweep"]);
    let out = bench("cylinder,elbow");
    assert!(!out.status.success());
    let err = String::from_utf8_lossy(&out.stderr);
    assert!(err.contains("workloads") && err.contains("elbow") && err.contains("double_cylinder"), "{err}");
    std::fs::remove_dir_all(&dir).unwrap();
}
