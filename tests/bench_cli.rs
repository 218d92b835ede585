//! `musclewrap bench` end to end on a small run: every workload on every path with a finite
//! time, and the root solves' iteration counts in `bench.json`.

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
    assert!(gpu || !musclewrap::gpu::gpu_required(), "a GPU is required here but bench found none");
    let rows = json["rows"].as_array().unwrap();
    let workloads = [
        "straight",
        "sphere",
        "cylinder",
        "double_cylinder",
        "capped_cylinder",
        "k2_shoulder kernel lines",
        "k2_shoulder sweep",
    ];
    for w in workloads {
        let paths: Vec<&str> =
            rows.iter().filter(|r| r["workload"] == w).map(|r| r["path"].as_str().unwrap()).collect();
        assert_eq!(paths.len(), if gpu { 3 } else { 2 }, "{w}: {paths:?}");
        assert_eq!(paths[0], "cpu-1-thread", "{w}");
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
    ] {
        let i = find(w, set);
        let (n, mean, max) =
            (i["evaluations"].as_u64().unwrap(), i["mean"].as_f64().unwrap(), i["max"].as_u64().unwrap());
        assert!(n > 0 && mean >= 0.0 && mean <= max as f64 && max <= cap as u64, "{i}");
        assert!(i["not_converged"].as_u64().unwrap() <= n, "{i}");
    }
    // The double cylinder's Newton solve takes steps on most of the hinge's poses.
    assert!(find("double_cylinder", "double_cylinder")["mean"].as_f64().unwrap() >= 1.0);
    std::fs::remove_dir_all(&dir).unwrap();
}
