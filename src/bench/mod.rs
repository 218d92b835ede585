//! `musclewrap bench`: the same work on each path in turn, in one process, several repetitions,
//! medians: the CPU path (the lean path for lines over one sphere or cylinder, the f64 reference
//! for the rest) on one thread and on all threads, the GPU batch path (end to end: body frames
//! computed on the CPU, uploaded, lengths read back), and, for the workloads whose lines all have
//! the lean GPU kernel, that kernel alone on data already uploaded. Workloads: lines of one kind
//! each (straight, sphere, cylinder, double cylinder, capped cylinder) on a synthetic hinge, a
//! model's lines that have a GPU kernel, and a sweep of the whole model (the K2 shoulder by
//! default); the cylinder lines with moment arms about every coordinate (the work MuJoCo's
//! `mj_tendon` does: a length and its Jacobian); and the model's ellipsoid wraps alone, in
//! sweep order and shuffled ([`wraps`]).

mod wraps;

use wraps::for_each_wrap;

use std::time::Instant;

use serde_json::json;

use crate::error::{Error, Result};
use crate::evaluate::gpu::lean::LeanRunner;
use crate::evaluate::gpu::GpuContext;
use crate::evaluate::plan::{ClosedForm, Plan};
use crate::evaluate::{DeviceChoice, Evaluator};
use crate::kinematics::{complete_pose, PoseRule};
use crate::model::{file, Line, Model};
use crate::poses::{Grid, PoseSource};

/// One measured row of the table.
#[derive(Clone, Debug)]
pub struct Row {
    /// Workload name.
    pub workload: String,
    /// `cpu-1-thread`, `cpu-N-threads`, `gpu` (end to end) or `gpu-kernel-only` (one dispatch).
    pub path: String,
    /// Evaluations per repetition (`gpu-kernel-only`: per dispatch).
    pub evals: usize,
    /// Median wall time of one repetition (`gpu-kernel-only`: of one dispatch), seconds.
    pub median_seconds: f64,
    /// Every repetition's time, seconds.
    pub seconds: Vec<f64>,
}

impl Row {
    /// Evaluations per second at the median.
    pub fn evals_per_second(&self) -> f64 {
        self.evals as f64 / self.median_seconds
    }
    /// Nanoseconds per evaluation at the median.
    pub fn ns_per_eval(&self) -> f64 {
        1e9 * self.median_seconds / self.evals as f64
    }
}

/// Everything one `musclewrap bench` run measured.
#[derive(Clone, Debug)]
pub struct Report {
    /// One row per (workload, path).
    pub rows: Vec<Row>,
    /// The iteration counts of each workload's iterative obstacle sets.
    pub iterations: Vec<Iterations>,
    /// The GPU adapter's name, `None` when there is none (then no GPU rows).
    pub adapter: Option<String>,
    /// What was not measured, and why.
    pub notes: Vec<String>,
}

/// How the root solves of one iterative obstacle set went over one workload's poses, on the f64
/// reference: the iteration counts behind its time per evaluation.
#[derive(Clone, Debug)]
pub struct Iterations {
    /// Workload name.
    pub workload: String,
    /// The obstacle set's kind (`double_cylinder`, `capped_cylinder`, `ellipsoid`).
    pub set: String,
    /// Evaluations of that set: one per (pose, line, obstacle of the kind).
    pub evaluations: usize,
    /// Mean iterations per evaluation (double cylinder: Newton steps; capped cylinder: root-solver
    /// steps of (F.9); ellipsoid: shooting iterations). An evaluation that needed no solve (a
    /// bounding point inside, a case the closed form settles) counts with 0.
    pub mean: f64,
    /// The most iterations any evaluation took.
    pub max: u32,
    /// Evaluations whose solve did not converge (flagged in results).
    pub not_converged: usize,
}

/// A synthetic hinge model whose `n` lines all wrap (or not) over one kind of obstacle set:
/// `straight`, `sphere`, `cylinder`, `double_cylinder` or `capped_cylinder`. Attachments are
/// spread deterministically around the joint so that a good share of poses wrap.
pub fn synthetic_model(kind: &str, n: usize) -> Result<Model> {
    let obstacle = match kind {
        "straight" => String::new(),
        "sphere" => "[[obstacle]]\nname = \"o\"\nbody = \"upper\"\ntype = \"sphere\"\nradius = 0.02\n".to_string(),
        "cylinder" => "[[obstacle]]\nname = \"o\"\nbody = \"upper\"\ntype = \"cylinder\"\nradius = 0.02\n".to_string(),
        "double_cylinder" => "[[obstacle]]\nname = \"o\"\ntype = \"double_cylinder\"\nu = { body = \"upper\", radius = 0.015, frame = { origin = [0.0, 0.03, 0.0] } }\nv = { body = \"lower\", radius = 0.015, frame = { origin = [0.0, -0.03, 0.0] } }\n".to_string(),
        "capped_cylinder" => "[[obstacle]]\nname = \"o\"\nbody = \"upper\"\ntype = \"capped_cylinder\"\nradius = 0.02\nframe = { origin = [0.0, 0.0, 0.0], x = [1.0, 0.0, 0.0], z = [0.0, 0.0, 1.0] }\n".to_string(),
        other => return Err(Error::invalid("workload", other, "expected straight, sphere, cylinder, double_cylinder or capped_cylinder")),
    };
    let path = if kind == "straight" { "" } else { "path = [ { obstacle = \"o\" } ]\n" };
    let mut text = format!(
        "[model]\nname = \"bench {kind}\"\nunits = \"m\"\n[[body]]\nname = \"upper\"\n[[body]]\nname = \"lower\"\nparent = \"upper\"\njoint = {{ type = \"hinge\", centre = [0.0, 0.0, 0.0], axis = [0.0, 0.0, 1.0] }}\ncoordinates = [ {{ name = \"q\", default = 0.0, min = -180.0, max = 180.0 }} ]\n{obstacle}"
    );
    for k in 0..n {
        let t = k as f64 / n as f64;
        let (a, b) = (std::f64::consts::TAU * t, 1.0 + 2.0 * t);
        let o = [0.05 * (b).cos(), 0.08 + 0.02 * a.sin(), -0.03 + 0.02 * a.cos()];
        let i = [0.04 * (a).cos(), -0.09 - 0.01 * b.sin(), 0.03 - 0.02 * a.sin()];
        text.push_str(&format!(
            "[[muscle]]\nname = \"m{k}\"\norigin = {{ body = \"upper\", point = [{}, {}, {}] }}\ninsertion = {{ body = \"lower\", point = [{}, {}, {}] }}\n{path}",
            o[0], o[1], o[2], i[0], i[1], i[2]
        ));
    }
    file::from_str(&text, &format!("<synthetic {kind}>"))
}

/// Poses a chunk of a timed run holds at most (a software adapter takes fewer,
/// [`crate::evaluate::SOFTWARE_CHUNK_EVALUATIONS`]). The lean kernel runs one invocation per pose,
/// so a hardware GPU needs some 1e5 poses a dispatch to be filled (an H100 holds about 270,000
/// threads at once).
const CHUNK_POSES: usize = 1 << 18;

/// Times `reps` runs of `evals` evaluations of every line of `model` over a grid of its first
/// swept coordinate (the model's `[sweep]`, or its first coordinate over its range).
fn time_path(
    model: &Model,
    lines: &[Line],
    evals: usize,
    reps: usize,
    device: DeviceChoice,
    threads: Option<usize>,
    moments: &[usize],
) -> Result<Vec<f64>> {
    let grid = workload_grid(model, lines, evals);
    // The poses as a sweep completes them: a rhythm's driver on the grid moves the shoulder.
    let given: Vec<usize> = grid.axes().iter().map(|a| a.coordinate).collect();
    let mut ev = Evaluator::new(model, lines.to_vec(), device, CHUNK_POSES, moments)?.with_given(&given);
    let pool = match threads {
        Some(t) => Some(
            rayon::ThreadPoolBuilder::new()
                .num_threads(t)
                .build()
                .map_err(|e| Error::invalid("threads", t, e.to_string()))?,
        ),
        None => None,
    };
    let mut once = || -> Result<f64> {
        let mut source = PoseSource::Grid(grid.clone());
        let start = Instant::now();
        // Each chunk's answers are handed to an opaque reader, which the compiler cannot see
        // through: nothing of the evaluation can be left out, and the harness adds no work of
        // its own (a serial sum of the lengths, as before, cost 0.85 ns an evaluation here).
        ev.run(&mut source, CHUNK_POSES, |chunk| {
            std::hint::black_box(&chunk.batch);
            Ok(())
        })?;
        Ok(start.elapsed().as_secs_f64())
    };
    // One warm-up (pipeline compilation, caches), then the timed repetitions.
    let mut run = || -> Result<Vec<f64>> {
        once()?;
        (0..reps).map(|_| once()).collect()
    };
    match pool {
        Some(p) => p.install(run),
        None => run(),
    }
}

/// Times the lean GPU kernel alone (`shaders/lean.wgsl`: lengths and status, no transfer) over
/// the workload's poses, as many as one dispatch takes: one warm-up, then `reps` timings, each
/// of which uploads the poses' frame tables and reads the answers back once, untimed, and then
/// times 10 dispatches on them. Returns the evaluations a dispatch makes and each timing's
/// seconds per dispatch; `None` when a line has no lean kernel.
fn time_kernel(
    ctx: &GpuContext,
    model: &Model,
    lines: &[Line],
    evals: usize,
    reps: usize,
) -> Result<Option<(usize, Vec<f64>)>> {
    let Some(plan) = Plan::all(model, lines).filter(|p| !p.is_empty()) else {
        return Ok(None);
    };
    let grid = workload_grid(model, lines, evals);
    let wanted = grid.axes().iter().map(|a| a.len()).product();
    let mut runner = LeanRunner::new(ctx, &plan, wanted)?;
    let mut poses = Vec::new();
    let rule = grid_rule(model, &grid);
    let n_poses = PoseSource::Grid(grid).next_chunk(model.coordinates.len(), runner.max_poses(), &mut poses)?;
    for q in poses.chunks_exact_mut(model.coordinates.len().max(1)) {
        complete_pose(model, &rule, q);
    }
    runner.time_dispatch(ctx, model, &poses, n_poses, 1)?;
    let seconds = (0..reps).map(|_| runner.time_dispatch(ctx, model, &poses, n_poses, 10)).collect::<Result<_>>()?;
    Ok(Some((n_poses * lines.len(), seconds)))
}

/// How a grid's poses are completed (as a sweep's: its axes given).
fn grid_rule(model: &Model, grid: &Grid) -> PoseRule {
    PoseRule::new(model, &grid.axes().iter().map(|a| a.coordinate).collect::<Vec<_>>())
}

/// The poses a workload runs over: `evals / lines` poses spanning the model's first swept
/// coordinate (its `[sweep]`, or its first coordinate over its range).
fn workload_grid(model: &Model, lines: &[Line], evals: usize) -> Grid {
    let n_poses = (evals / lines.len().max(1)).max(1);
    let coordinate = model.sweep.first().map_or(0, |a| a.coordinate);
    let c = &model.coordinates[coordinate];
    let (lo, hi) = model.sweep.first().map_or((c.min, c.max), |a| (a.value(0), a.value(a.len().saturating_sub(1))));
    let (lo, hi) = match c.kind {
        crate::model::CoordinateKind::Rotational => (lo.to_degrees(), hi.to_degrees()),
        crate::model::CoordinateKind::Translational | crate::model::CoordinateKind::Coupled => (lo, hi),
    };
    Grid::new(model, vec![crate::model::GridAxis::spanning(coordinate, lo, hi, n_poses).of_kind(c.kind)])
}

/// The iteration counts of every iterative obstacle set among `lines` over the workload's poses,
/// one entry per kind of set, from the f64 reference (untimed).
fn solver_iterations(workload: &str, model: &Model, lines: &[Line], evals: usize) -> Vec<Iterations> {
    // Lines with a closed form solve nothing.
    if lines.iter().all(|l| ClosedForm::of(model, l).is_some()) {
        return Vec::new();
    }
    let mut found: Vec<Iterations> = Vec::new();
    for_each_wrap(model, lines, evals, |_, set, p, s| {
        let Some(solve) = set.wrap_finite(p, s).solve else { return };
        let k = match found.iter().position(|f| f.set == set.kind()) {
            Some(k) => k,
            None => {
                found.push(Iterations::new(workload, set.kind()));
                found.len() - 1
            }
        };
        found[k].add(&solve);
    });
    found
}

fn median(v: &[f64]) -> f64 {
    let mut s = v.to_vec();
    s.sort_by(f64::total_cmp);
    s[s.len() / 2]
}

/// Peak resident memory of this process so far, bytes (Linux; `None` elsewhere).
pub fn peak_memory() -> Option<u64> {
    let status = std::fs::read_to_string("/proc/self/status").ok()?;
    let line = status.lines().find(|l| l.starts_with("VmHWM:"))?;
    let kb: u64 = line.split_whitespace().nth(1)?.parse().ok()?;
    Some(kb * 1024)
}

/// A workload of lines: its name, model, lines, evaluations a repetition and the coordinates
/// moment arms are taken about (none: lengths only).
type Workload = (String, Model, Vec<Line>, usize, Vec<usize>);

/// The synthetic workloads ([`synthetic_model`]), in the order they run.
const SYNTHETIC: [&str; 5] = ["straight", "sphere", "cylinder", "double_cylinder", "capped_cylinder"];

/// The workloads by the names `--workloads` takes, in the order they run: the synthetic ones,
/// the synthetic cylinder with moment arms, the model's lines that have a GPU kernel, its whole
/// sweep, and its ellipsoid wraps in sweep order and shuffled.
pub const WORKLOADS: [&str; 10] = [
    SYNTHETIC[0],
    SYNTHETIC[1],
    SYNTHETIC[2],
    SYNTHETIC[3],
    SYNTHETIC[4],
    "cylinder_moment_arms",
    "kernel_lines",
    "sweep",
    "ellipsoid",
    "ellipsoid_cold",
];

/// Runs the workloads named in `only` ([`WORKLOADS`]; all when empty) on every path. `evals`
/// per repetition (the iterative sets and the whole model take a tenth: they are 10-1000 times
/// slower per evaluation); `model` is the whole-model workload.
pub fn run(
    evals: usize,
    reps: usize,
    model: &Model,
    model_name: &str,
    only: &[String],
    mut log: impl FnMut(&Row),
) -> Result<Report> {
    if let Some(bad) = only.iter().find(|w| !WORKLOADS.contains(&w.as_str())) {
        return Err(Error::invalid("workloads", bad, format!("expected some of {}", WORKLOADS.join(", "))));
    }
    let wanted = |w: &str| only.is_empty() || only.iter().any(|o| o == w);
    let threads = rayon::current_num_threads();
    let gpu = GpuContext::shared_from_env()?;
    let adapter = gpu.as_ref().map(|g| g.adapter.to_string());
    let (mut rows, mut iterations, mut notes) = (Vec::new(), Vec::new(), Vec::new());
    let mut workloads: Vec<Workload> = Vec::new();
    for kind in SYNTHETIC.into_iter().filter(|w| wanted(w)) {
        let n = if kind.ends_with("cylinder") && kind != "cylinder" { (evals / 10).max(1000) } else { evals };
        let m = synthetic_model(kind, 64)?;
        let lines = m.lines();
        workloads.push((kind.to_string(), m, lines, n, Vec::new()));
    }
    if wanted("cylinder_moment_arms") {
        let m = synthetic_model("cylinder", 64)?;
        let (lines, every) = (m.lines(), (0..m.coordinates.len()).collect());
        workloads.push(("cylinder_moment_arms".to_string(), m, lines, evals, every));
    }
    // The model's lines that have a GPU kernel (straight, sphere, cylinder, fixed points), then
    // the whole model, which is as slow as its slowest lines: K2's serratus lines solve an
    // ellipsoid each (about 0.4 ms), so it takes a tenth of the evaluations.
    let kernel_lines: Vec<Line> = model.lines().into_iter().filter(|l| ClosedForm::of(model, l).is_some()).collect();
    if wanted("kernel_lines") {
        workloads.push((format!("{model_name} kernel lines"), model.clone(), kernel_lines, evals, Vec::new()));
    }
    if wanted("sweep") {
        workloads.push((
            format!("{model_name} sweep"),
            model.clone(),
            model.lines(),
            (evals / 10).max(1000),
            Vec::new(),
        ));
    }
    for (name, m, lines, n, moments) in &workloads {
        let mut paths: Vec<(String, DeviceChoice, Option<usize>)> = vec![
            ("cpu-1-thread".into(), DeviceChoice::Cpu, Some(1)),
            (format!("cpu-{threads}-threads"), DeviceChoice::Cpu, None),
        ];
        if adapter.is_some() {
            paths.push(("gpu".into(), DeviceChoice::Gpu, None));
        }
        for (path, device, t) in paths {
            let seconds = time_path(m, lines, *n, reps, device, t, moments)?;
            let lines = lines.len();
            let row = Row {
                workload: name.clone(),
                path,
                evals: (n / lines).max(1) * lines,
                median_seconds: median(&seconds),
                seconds,
            };
            log(&row);
            rows.push(row);
        }
        // A kernel-only row that fails (say, a buffer the device cannot hold at this size) is
        // reported and left out: the rows measured so far still make the table.
        let kernel = match &gpu {
            Some(_) if !moments.is_empty() => None, // the lean kernel computes no moment arms
            Some(ctx) => time_kernel(ctx, m, lines, *n, reps).unwrap_or_else(|e| {
                notes.push(format!("{name} on gpu-kernel-only: not measured: {e}"));
                None
            }),
            None => None,
        };
        if let Some((evals, seconds)) = kernel {
            let row = Row {
                workload: name.clone(),
                path: "gpu-kernel-only".into(),
                evals,
                median_seconds: median(&seconds),
                seconds,
            };
            log(&row);
            rows.push(row);
        }
        iterations.extend(solver_iterations(name, m, lines, *n));
    }
    let ellipsoids = ["ellipsoid", "ellipsoid_cold"];
    if ellipsoids.iter().any(|w| wanted(w)) {
        let lines = wraps::ellipsoid_lines(model);
        if lines.is_empty() {
            notes.push(format!("{model_name} has no line over an ellipsoid: the ellipsoid workloads are left out"));
        } else {
            // A wrap takes some 1e4 times a straight line's evaluation: a hundredth of --evals.
            let in_order = wraps::ellipsoid_cases(model, &lines, (evals / 100).max(600));
            for w in ellipsoids.into_iter().filter(|w| wanted(w)) {
                let (name, cases) = match w {
                    "ellipsoid" => (format!("{model_name} ellipsoid"), in_order.clone()),
                    _ => (format!("{model_name} ellipsoid cold"), wraps::shuffled(in_order.clone())),
                };
                for (path, t) in [("cpu-1-thread".to_string(), Some(1)), (format!("cpu-{threads}-threads"), None)] {
                    let seconds = wraps::time_cases(&cases, reps, t)?;
                    let row = Row {
                        workload: name.clone(),
                        path,
                        evals: cases.len(),
                        median_seconds: median(&seconds),
                        seconds,
                    };
                    log(&row);
                    rows.push(row);
                }
                iterations.push(wraps::geodesics(&name, &cases));
            }
        }
    }
    Ok(Report { rows, iterations, adapter, notes })
}

/// The table: evaluations/s, ns/evaluation and the ratio of each path to CPU 1 thread.
pub fn table(rows: &[Row]) -> String {
    let mut out = format!(
        "{:<30} {:<16} {:>12} {:>14} {:>12} {:>10}\n",
        "workload", "path", "evals", "evals/s", "ns/eval", "vs 1 thread"
    );
    for r in rows {
        let base = rows
            .iter()
            .find(|b| b.workload == r.workload && b.path == "cpu-1-thread")
            .map_or(f64::NAN, |b| b.median_seconds / b.evals as f64);
        out.push_str(&format!(
            "{:<30} {:<16} {:>12} {:>14.3e} {:>12.1} {:>9.2}x\n",
            r.workload,
            r.path,
            r.evals,
            r.evals_per_second(),
            r.ns_per_eval(),
            base / (r.median_seconds / r.evals as f64)
        ));
    }
    out
}

/// The iteration counts, one line per (workload, iterative obstacle set).
pub fn iterations_table(iterations: &[Iterations]) -> String {
    let mut out = format!(
        "{:<30} {:<16} {:>12} {:>10} {:>6} {:>14}\n",
        "workload", "obstacle set", "evaluations", "mean iter", "max", "not converged"
    );
    for i in iterations {
        out.push_str(&format!(
            "{:<30} {:<16} {:>12} {:>10.2} {:>6} {:>14}\n",
            i.workload, i.set, i.evaluations, i.mean, i.max, i.not_converged
        ));
    }
    out
}

/// `bench.json`.
pub fn json(report: &Report, reps: usize) -> serde_json::Value {
    let (rows, adapter) = (&report.rows, &report.adapter);
    json!({
        "adapter": adapter,
        "cpu_threads": rayon::current_num_threads(),
        "repetitions": reps,
        "statistic": "median of the repetitions after one warm-up run",
        "peak_memory_bytes": peak_memory(),
        "rows": rows.iter().map(|r| json!({
            "workload": r.workload, "path": r.path, "evals": r.evals,
            "median_seconds": r.median_seconds, "seconds": r.seconds,
            "evals_per_second": r.evals_per_second(), "ns_per_eval": r.ns_per_eval(),
        })).collect::<Vec<_>>(),
        "solver_iterations": report.iterations.iter().map(|i| json!({
            "workload": i.workload, "obstacle_set": i.set, "evaluations": i.evaluations,
            "mean": i.mean, "max": i.max, "not_converged": i.not_converged,
        })).collect::<Vec<_>>(),
    })
}
