//! `musclewrap sweep --shard I/N` and `musclewrap merge` end to end: shards of grids and of
//! pose files merged equal the single run over all the poses byte for byte (arrays, tables,
//! plots; the summary's check and counts); a missing, doubled or foreign shard is refused by
//! name and the merge writes nothing.

use std::path::{Path, PathBuf};
use std::process::{Command, Output};

mod common;

fn bin() -> Command {
    Command::new(env!("CARGO_BIN_EXE_musclewrap"))
}

fn temp(name: &str) -> PathBuf {
    let d = std::env::temp_dir().join(format!("musclewrap-merge-{name}-{}", std::process::id()));
    let _ = std::fs::remove_dir_all(&d);
    std::fs::create_dir_all(&d).unwrap();
    d
}

/// `musclewrap ARGS`, its output; fails the test with its standard error when it fails and
/// `ok` is asked for.
fn run(args: &[&str], ok: bool) -> Output {
    let out = bin().args(args).output().unwrap();
    if ok {
        assert!(out.status.success(), "musclewrap {args:?}: {}", String::from_utf8_lossy(&out.stderr));
    }
    out
}

fn path(p: &Path) -> &str {
    p.to_str().unwrap()
}

/// Runs the sweep `args` whole into `dir/single` and as `n` shards into `dir/shard-I`, merges
/// them (given in reverse order) into `dir/merged`; returns the single and the merged folders.
fn single_and_merged(dir: &Path, args: &[&str], n: usize) -> (PathBuf, PathBuf) {
    let single = dir.join("single");
    run(&[&["sweep", "--quiet", "--out", path(&single)], args].concat(), true);
    let mut shards = Vec::new();
    for i in 0..n {
        let out = dir.join(format!("shard-{i}"));
        let shard = format!("{i}/{n}");
        run(&[&["sweep", "--quiet", "--shard", &shard, "--out", path(&out)], args].concat(), true);
        shards.push(out);
    }
    let merged = dir.join("merged");
    let mut merge = vec!["merge", "--quiet", "--out", path(&merged)];
    merge.extend(shards.iter().rev().map(|s| path(s)));
    run(&merge, true);
    (single, merged)
}

/// Every file of `a` but summary.json is in `b` with the same bytes, and `b` holds no other
/// but summary.json; the two summaries agree but for the seconds and the merge's own section
/// (and, where lines ran on the GPU, the check's error statistics: the merge checks the lines
/// that ran on the CPU at the float32 values lengths.npy holds, the single run at their f64).
fn same_outputs(a: &Path, b: &Path) -> usize {
    let names = |d: &Path| {
        let mut v: Vec<String> =
            std::fs::read_dir(d).unwrap().map(|e| e.unwrap().file_name().to_string_lossy().to_string()).collect();
        v.sort();
        v
    };
    assert_eq!(names(a), names(b), "{} and {} hold other files", a.display(), b.display());
    let mut compared = 0;
    for name in names(a).iter().filter(|n| *n != "summary.json") {
        let (x, y) = (std::fs::read(a.join(name)).unwrap(), std::fs::read(b.join(name)).unwrap());
        assert!(x == y, "{name} differs between {} and {}", a.display(), b.display());
        compared += 1;
    }
    let summary = |d: &Path| -> serde_json::Value {
        serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap()
    };
    let (mut x, mut y) = (summary(a), summary(b));
    assert!(y["merged"]["shards"].is_array(), "the merged summary names its shards");
    let float32 = x["lengths_dtype"] == "float32";
    for s in [&mut x, &mut y] {
        let m = s.as_object_mut().unwrap();
        for key in ["seconds", "evaluations_per_second", "merged"] {
            m.remove(key);
        }
        if float32 {
            let check = m["check"].as_object_mut().unwrap();
            check.remove("median_length_error");
            check.remove("max_length_error");
        }
    }
    assert_eq!(x, y, "the summaries differ beyond their seconds");
    compared
}

/// The check: three shards of a 2-D K2 grid (the rhythm, the ellipsoid's iterative
/// solves, heat maps) merged equal the single run byte for byte.
#[test]
fn three_shards_of_a_2d_k2_grid_merge_into_the_single_run_byte_for_byte() {
    let dir = temp("k2-grid");
    let args = K2_GRID;
    let (single, merged) = single_and_merged(&dir, &args, 3);
    let compared = same_outputs(&single, &merged);
    // lines.csv, results.csv, six arrays and two heat maps a muscle.
    assert!(compared > 8 + 2 * 20, "{compared} files compared");
    let summary: serde_json::Value =
        serde_json::from_str(&std::fs::read_to_string(merged.join("summary.json")).unwrap()).unwrap();
    assert_eq!(summary["counts"]["poses"], 84);
    assert_eq!(summary["merged"]["shards"].as_array().unwrap().len(), 3);
    assert!(summary.get("shard").is_none(), "a merge is not itself a shard");
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A one-coordinate sweep's shards, with the straight-line model: its curves are drawn by the
/// merge, the same as the single run's; so on the GPU, where there is one.
#[test]
fn a_one_coordinate_sweep_merges_with_its_plots_on_the_cpu_and_the_gpu() {
    let dir = temp("elbow");
    let (single, merged) = single_and_merged(&dir, &["garner_elbow", "--straight", "--device", "cpu"], 4);
    same_outputs(&single, &merged);
    let svg = std::fs::read_dir(&merged).unwrap().any(|e| e.unwrap().path().extension().is_some_and(|x| x == "svg"));
    assert!(svg, "the merge drew the curves");
    if common::gpu_or_skip("a_one_coordinate_sweep_merges_with_its_plots_on_the_gpu").is_some() {
        let dir = temp("elbow-gpu");
        let (single, merged) = single_and_merged(&dir, &["garner_elbow", "--device", "gpu"], 3);
        same_outputs(&single, &merged);
        std::fs::remove_dir_all(&dir).unwrap();
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// Shards of pose files: a CSV file (more shards than it has rows: some shards are empty),
/// the .npy a sweep wrote fed back, and DAS3's motion file (OpenSim's path wraps, iterative
/// solves) where ../shared has it.
#[test]
fn shards_of_pose_files_merge_into_the_single_run() {
    let dir = temp("files");
    let csv = dir.join("poses.csv");
    std::fs::write(&csv, "th_elevation,th_plane_of_elevation\n20,10\n45,30\n90,60\n").unwrap();
    let (single, merged) =
        single_and_merged(&dir.join("csv"), &["k2_shoulder", "--poses", path(&csv), "--device", "cpu"], 5);
    same_outputs(&single, &merged);
    let npy = single.join("poses.npy");
    let (single, merged) = single_and_merged(
        &dir.join("npy"),
        &["k2_shoulder", "--poses", path(&npy), "--device", "cpu", "--check", "50"],
        2,
    );
    same_outputs(&single, &merged);
    let das3 = PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("../shared/models/das3");
    if das3.exists() {
        let (model, mot) = (das3.join("das3.osim"), das3.join("poses/angles_deltscap1.mot"));
        let args = [path(&model), "--poses", path(&mot), "--device", "cpu", "--check", "50"];
        let (single, merged) = single_and_merged(&dir.join("das3"), &args, 3);
        same_outputs(&single, &merged);
    } else {
        assert!(!std::env::var("CI").is_ok_and(|v| v == "true"), "CI must have ../shared/models/das3");
        eprintln!("SKIPPED the DAS3 part: {} is not here", das3.display());
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// What a merge refuses, each by name, leaving its folder without a summary: a missing shard,
/// a doubled one, a shard of another grid, of other settings, a whole sweep's folder, a shard
/// that never finished, and a merge into a shard's own folder; and `--shard` values that
/// cannot be.
#[test]
fn a_merge_missing_doubled_or_foreign_shard_is_refused() {
    let dir = temp("refused");
    let grid = ["k2_shoulder", "--grid", "th_elevation=10:120:10", "--device", "cpu", "--check", "0", "--no-plots"];
    let shard = |i: usize, n: usize, name: &str, extra: &[&str]| {
        let out = dir.join(name);
        let s = format!("{i}/{n}");
        run(&[&["sweep", "--quiet", "--shard", &s, "--out", path(&out)], &grid[..], extra].concat(), true);
        out
    };
    let s: Vec<PathBuf> = (0..3).map(|i| shard(i, 3, &format!("s{i}"), &[])).collect();
    let merged = dir.join("merged");
    let refused = |dirs: &[&Path], expect: &[&str]| {
        let mut args = vec!["merge", "--out", path(&merged)];
        args.extend(dirs.iter().map(|d| path(d)));
        let out = run(&args, false);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success(), "merge {dirs:?} was not refused");
        for e in expect {
            assert!(err.contains(e), "merge {dirs:?}: expected {e:?} in: {err}");
        }
        assert!(!merged.join("summary.json").exists(), "a refused merge wrote its summary");
    };
    refused(&[&s[0], &s[2]], &["missing", "1/3", "0/3 in", "2/3 in"]);
    refused(&[&s[0], &s[1], &s[1], &s[2]], &["shard 1/3 again", path(&s[1])]);
    let other_grid = dir.join("other-grid");
    run(
        &[
            "sweep",
            "k2_shoulder",
            "--grid",
            "th_elevation=10:120:5",
            "--device",
            "cpu",
            "--check",
            "0",
            "--no-plots",
            "--quiet",
            "--shard",
            "1/3",
            "--out",
            path(&other_grid),
        ],
        true,
    );
    refused(&[&s[0], &other_grid, &s[2]], &[path(&other_grid), "another pose source"]);
    let other_settings = shard(1, 3, "other-settings", &["--joint-moment-arms"]);
    refused(&[&s[0], &other_settings, &s[2]], &[path(&other_settings), "other settings", "joint_moment_arms"]);
    let other_count = shard(1, 4, "other-count", &[]);
    refused(&[&s[0], &s[1], &s[2], &other_count], &[path(&other_count), "one of 4 shards against 3"]);
    let whole = dir.join("whole");
    run(&[&["sweep", "--quiet", "--out", path(&whole)], &grid[..]].concat(), true);
    refused(&[&s[0], &whole, &s[2]], &[path(&whole), "not a shard's"]);
    let unfinished = dir.join("unfinished");
    std::fs::create_dir_all(&unfinished).unwrap();
    refused(&[&s[0], &s[1], &unfinished], &[path(&unfinished), "no summary.json"]);
    let out = run(&["merge", "--out", path(&s[1]), path(&s[0]), path(&s[1]), path(&s[2])], false);
    assert!(String::from_utf8_lossy(&out.stderr).contains("is also the --out folder"));
    assert!(s[1].join("summary.json").exists() && s[1].join("lengths.npy").exists(), "the shard's own files are kept");
    // The three merge when all are there.
    run(&["merge", "--quiet", "--out", path(&merged), path(&s[0]), path(&s[1]), path(&s[2])], true);
    assert!(merged.join("summary.json").exists());
    // Shards whose files do not join, or whose summary was edited by hand, are refused before
    // anything is written: the earlier merge stays as it was.
    let before = std::fs::read(merged.join("lengths.npy")).unwrap();
    let edited = |name: &str, edit: &dyn Fn(&Path)| {
        let copy = dir.join(name);
        std::fs::create_dir_all(&copy).unwrap();
        for e in std::fs::read_dir(&s[1]).unwrap() {
            let e = e.unwrap();
            std::fs::copy(e.path(), copy.join(e.file_name())).unwrap();
        }
        edit(&copy);
        copy
    };
    let json = |d: &Path, edit: &dyn Fn(&mut serde_json::Value)| {
        let mut v: serde_json::Value =
            serde_json::from_str(&std::fs::read_to_string(d.join("summary.json")).unwrap()).unwrap();
        edit(&mut v);
        std::fs::write(d.join("summary.json"), serde_json::to_string(&v).unwrap()).unwrap();
    };
    let cases: Vec<(PathBuf, &str)> = vec![
        (
            edited("rows", &|d| {
                let mut w = musclewrap::output::npy::NpyWriter::create::<u8>(&d.join("status.npy"), &[79]).unwrap();
                w.write(&[0u8; 5 * 79], 5).unwrap();
                w.finish().unwrap().commit().unwrap();
            }),
            "status.npy is |u1 of shape [5, 79]",
        ),
        (
            edited("cut-csv", &|d| {
                let t = std::fs::read(d.join("results.csv")).unwrap();
                std::fs::write(d.join("results.csv"), &t[..t.len() - 10]).unwrap();
            }),
            "and a cut one",
        ),
        (edited("count-0", &|d| json(d, &|v| v["shard"]["count"] = 0.into())), "shards count from 0"),
        (edited("axis", &|d| json(d, &|v| v["shard"]["grid"][0]["count"] = 13.into())), "grid axes of Some(13) poses"),
        (
            edited("files", &|d| json(d, &|v| v["files"].as_array_mut().unwrap().retain(|f| f != "poses.npy"))),
            "\"results.csv\"], but ",
        ),
        (
            edited("lines", &|d| {
                let t = std::fs::read_to_string(d.join("lines.csv")).unwrap();
                std::fs::write(d.join("lines.csv"), t.replace("deltoid", "deltoideus")).unwrap();
            }),
            "lines.csv is not the model's",
        ),
    ];
    for (bad, why) in &cases {
        let out = run(&["merge", "--out", path(&merged), path(&s[0]), path(bad), path(&s[2])], false);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains(why), "{}: expected {why:?} in: {err}", bad.display());
        assert!(err.contains(path(bad)) || why.contains("count"), "{}: the error names it: {err}", bad.display());
        assert_eq!(
            std::fs::read(merged.join("lengths.npy")).unwrap(),
            before,
            "{}: the earlier merge was touched",
            bad.display()
        );
        assert!(merged.join("summary.json").exists());
    }
    for (bad, why) in [("3/3", "from 0/3 to 2/3"), ("1/0", "N is 0"), ("x", "expected I/N")] {
        let out = run(&["sweep", "garner_elbow", "--shard", bad, "--out", path(&dir.join("bad"))], false);
        let err = String::from_utf8_lossy(&out.stderr);
        assert!(!out.status.success() && err.contains("--shard") && err.contains(why), "--shard {bad}: {err}");
    }
    std::fs::remove_dir_all(&dir).unwrap();
}

/// A 2-D K2 grid of 84 poses (the rhythm, the ellipsoid's iterative solves, heat maps).
const K2_GRID: [&str; 9] = [
    "k2_shoulder",
    "--grid",
    "th_elevation=10:120:10",
    "--grid",
    "th_plane_of_elevation=0:90:15",
    "--device",
    "cpu",
    "--check",
    "200",
];

fn example(script: &str) -> PathBuf {
    PathBuf::from(env!("CARGO_MANIFEST_DIR")).join("examples/slurm").join(script)
}

/// examples/slurm's job script `script` run with `args` as Slurm runs it, its variables `env`
/// set, on this build's binary.
fn job(script: &str, args: &[&str], env: &[(&str, &str)]) -> Output {
    let mut command = Command::new("bash");
    command.arg(example(script)).args(args).env("MUSCLEWRAP", env!("CARGO_BIN_EXE_musclewrap"));
    for (k, v) in env {
        command.env(k, v);
    }
    command.output().unwrap()
}

/// examples/slurm's two job scripts run by hand as a job array of three tasks and the merge
/// after it would run them (Slurm's array variables set): the merged folder is the single
/// run's. This runs wherever bash does; the next test runs them on Slurm itself.
#[test]
fn the_slurm_example_s_steps_run_by_hand_merge_into_the_single_run() {
    let dir = temp("slurm-by-hand");
    let single = dir.join("single");
    run(&[&["sweep", "--quiet", "--out", path(&single)], &K2_GRID[..]].concat(), true);
    let run_dir = dir.join("run");
    let sweep_args: Vec<&str> = [&[path(&run_dir)], &K2_GRID[..]].concat();
    for task in ["0", "1", "2"] {
        let env = [
            ("SLURM_ARRAY_TASK_ID", task),
            ("SLURM_ARRAY_TASK_MIN", "0"),
            ("SLURM_ARRAY_TASK_MAX", "2"),
            ("SLURM_ARRAY_TASK_COUNT", "3"),
            ("SLURM_CPUS_PER_TASK", "1"),
        ];
        let out = job("sweep.sbatch", &sweep_args, &env);
        assert!(out.status.success(), "task {task}: {}", String::from_utf8_lossy(&out.stderr));
    }
    let merge = || job("merge.sbatch", &[path(&run_dir)], &[]);
    let out = merge();
    assert!(out.status.success(), "merge: {}", String::from_utf8_lossy(&out.stderr));
    same_outputs(&single, &run_dir.join("merged"));
    // A task run again alone (`MUSCLEWRAP_SHARDS=3 sbatch --array=1 ...`: an array of one)
    // rewrites its shard as it was, and the merge again gives the single run.
    let lengths = std::fs::read(run_dir.join("shard-1/lengths.npy")).unwrap();
    let env = [
        ("MUSCLEWRAP_SHARDS", "3"),
        ("SLURM_ARRAY_TASK_ID", "1"),
        ("SLURM_ARRAY_TASK_MIN", "1"),
        ("SLURM_ARRAY_TASK_MAX", "1"),
        ("SLURM_ARRAY_TASK_COUNT", "1"),
    ];
    let out = job("sweep.sbatch", &sweep_args, &env);
    assert!(out.status.success(), "task 1 again: {}", String::from_utf8_lossy(&out.stderr));
    assert_eq!(std::fs::read(run_dir.join("shard-1/lengths.npy")).unwrap(), lengths);
    let out = merge();
    assert!(out.status.success(), "merge again: {}", String::from_utf8_lossy(&out.stderr));
    same_outputs(&single, &run_dir.join("merged"));
    // An array that does not start at 0, without MUSCLEWRAP_SHARDS, is refused before anything runs.
    let env = [("SLURM_ARRAY_TASK_ID", "1"), ("SLURM_ARRAY_TASK_MIN", "1"), ("SLURM_ARRAY_TASK_MAX", "3")];
    let out = job("sweep.sbatch", &[&[path(&dir.join("bad"))], &K2_GRID[..]].concat(), &env);
    assert!(!out.status.success() && String::from_utf8_lossy(&out.stderr).contains("0-(N-1)"));
    std::fs::remove_dir_all(&dir).unwrap();
}

/// examples/slurm/submit.sh on a real Slurm: three shards as a job array, the merge a job
/// that depends on it, equal to the single run. Where no Slurm answers (`sinfo`), it skips
/// loudly; with MUSCLEWRAP_REQUIRE_SLURM=1 (.ci/run sets it once tools/slurm_local.sh has
/// started one) that fails instead.
#[test]
fn the_slurm_example_runs_on_slurm() {
    let sinfo = Command::new("sinfo").args(["-h", "-o", "%t"]).output();
    let idle = sinfo.as_ref().is_ok_and(|o| o.status.success() && String::from_utf8_lossy(&o.stdout).contains("idle"));
    if !idle {
        let why = match &sinfo {
            Err(e) => format!("sinfo: {e}"),
            Ok(o) => format!("sinfo: no idle node ({})", String::from_utf8_lossy(&o.stdout).trim()),
        };
        assert!(
            std::env::var("MUSCLEWRAP_REQUIRE_SLURM").as_deref() != Ok("1"),
            "a Slurm is required (MUSCLEWRAP_REQUIRE_SLURM=1) but {why}"
        );
        eprintln!("\n*** SKIPPED the_slurm_example_runs_on_slurm: {why}. `sudo bash tools/slurm_local.sh install && sudo bash tools/slurm_local.sh start` starts a single-node Slurm. ***\n");
        return;
    }
    let dir = temp("slurm");
    let single = dir.join("single");
    run(&[&["sweep", "--quiet", "--out", path(&single)], &K2_GRID[..]].concat(), true);
    let run_dir = dir.join("run");
    let out = Command::new("timeout")
        .arg("300")
        .arg("bash")
        .arg(example("submit.sh"))
        .arg("3")
        .arg(&run_dir)
        .args(K2_GRID)
        .env("MUSCLEWRAP", env!("CARGO_BIN_EXE_musclewrap"))
        .env("WAIT", "1")
        .output()
        .unwrap();
    let logs = std::fs::read_dir(run_dir.join("logs"))
        .map(|d| {
            d.flatten()
                .map(|e| format!("{}:\n{}", e.path().display(), std::fs::read_to_string(e.path()).unwrap_or_default()))
                .collect::<Vec<_>>()
                .join("\n")
        })
        .unwrap_or_default();
    assert!(
        out.status.success(),
        "submit.sh: {}{}\n{logs}",
        String::from_utf8_lossy(&out.stdout),
        String::from_utf8_lossy(&out.stderr)
    );
    eprintln!("{}", String::from_utf8_lossy(&out.stdout));
    same_outputs(&single, &run_dir.join("merged"));
    std::fs::remove_dir_all(&dir).unwrap();
}
