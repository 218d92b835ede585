//! The main job, `musclewrap sweep`: a model, a batch of poses, every line of every muscle;
//! lengths, status, flags and moment arms streamed to .npy files, tables for pandas, a summary,
//! plots, and a cross-check of sampled evaluations against the f64 reference.
//!
//! Files are written whole or not at all: each goes to `NAME.partial` while the run lasts and all
//! are renamed into place at the end, `summary.json` last; a summary left by an earlier run is
//! removed when a run starts.

use std::io::Write;
use std::path::{Path, PathBuf};
use std::time::Instant;

use serde_json::json;

use crate::error::{Error, Result};
use crate::eval::{evaluate_line, evaluate_line_placed, status_from_code, DeviceChoice, Evaluator};
use crate::io::npy::{write_atomic, NpyWriter};
use crate::kinematics::{body_frames, place_obstacles};
use crate::model::{Line, LineElement, Model};
use crate::moment_arm::{coordinate_motions, moment_arms_placed};
use crate::numeric::SplitMix;
use crate::poses::{CsvRows, Grid, NpyRows, PoseSource};
use crate::wrap::Status;

/// Where the poses come from.
pub enum PoseInput {
    /// A grid (the model's default sweep when built from `[sweep]`).
    Grid(Vec<crate::model::GridAxis>),
    /// A CSV file, header = coordinate names.
    Csv(PathBuf),
    /// An .npy file, one column per model coordinate.
    Npy(PathBuf),
}

/// How to run a sweep.
#[derive(Clone, Debug)]
pub struct SweepOptions {
    /// Output directory (created if missing).
    pub out_dir: PathBuf,
    /// Where to evaluate.
    pub device: DeviceChoice,
    /// How many (pose, line) pairs to re-evaluate with the f64 reference.
    pub check: usize,
    /// Also evaluate and plot the straight-line model.
    pub straight: bool,
    /// Write `results.csv` (long form).
    pub results_csv: bool,
    /// Write the plots.
    pub plots: bool,
    /// Poses per chunk.
    pub chunk_poses: usize,
    /// A label for the model in reports (its file, or the embedded name).
    pub model_source: String,
}

/// What a sweep did, for the closing table and the exit code.
#[derive(Clone, Debug)]
pub struct SweepReport {
    /// Poses evaluated.
    pub poses: usize,
    /// Lines per pose.
    pub lines: usize,
    /// Wall time of the evaluation and writing, seconds.
    pub seconds: f64,
    /// The adapter, or "CPU (f64)".
    pub adapter: String,
    /// Check: samples compared, failures beyond tolerance, near-threshold status flips.
    pub check: CheckStats,
    /// The files written.
    pub files: Vec<PathBuf>,
    /// The summary as written.
    pub summary: serde_json::Value,
}

/// The statistics of `--check`.
#[derive(Clone, Debug, Default)]
pub struct CheckStats {
    /// Samples re-evaluated.
    pub samples: usize,
    /// Largest and median absolute length error where the status agrees.
    pub max_error: f64,
    /// Median absolute length error.
    pub median_error: f64,
    /// Status disagreements within the near-threshold margin (counted, not failed).
    pub near_threshold: usize,
    /// Disagreements beyond tolerance: length or status away from a threshold.
    pub failures: usize,
    /// A description of the first failures.
    pub examples: Vec<String>,
}

/// The length tolerance of the GPU path against the f64 reference (issue 4): max(1e-5 L,
/// 1e-6 × model scale).
pub fn length_tolerance(length: f64, scale: f64) -> f64 {
    (1e-5 * length).max(1e-6 * scale)
}

/// A model's length scale: the largest distance of any point it defines from the origin.
pub fn model_scale(model: &Model) -> f64 {
    let mut scale: f64 = 0.0;
    for line in model.lines() {
        for e in &line.elements {
            if let LineElement::Point(p) = e {
                scale = scale.max(p.point.norm());
            }
        }
    }
    scale.max(1e-300)
}

/// One sampled evaluation kept for the check.
#[derive(Clone)]
struct Sample {
    pose: Vec<f64>,
    line: usize,
    length: f64,
    status: u8,
}

/// The line with its obstacles removed: the straight-line model of Garner & Pandy's Figs 8-9.
pub fn straight_line(line: &Line) -> Line {
    let mut l = line.clone();
    l.elements.retain(|e| matches!(e, LineElement::Point(_)));
    l
}

/// Per-muscle curves of a 1-D sweep, for the plots.
pub struct Curves {
    /// The swept coordinate's name.
    pub coordinate: String,
    /// Its values, degrees.
    pub x: Vec<f64>,
    /// Length per (pose, line).
    pub lengths: Vec<f64>,
    /// Moment arm per (pose, line) about the swept coordinate.
    pub arms: Vec<f64>,
    /// Status per (pose, line).
    pub status: Vec<u8>,
    /// The straight-line model's length and moment arm per (pose, line), with `--straight`.
    pub straight: Option<(Vec<f64>, Vec<f64>)>,
}

/// The most poses a 1-D sweep may have and still be plotted.
pub const MAX_PLOTTED_POSES: usize = 100_000;

/// Runs a sweep. `progress(done, total)` is called after each chunk.
pub fn run(
    model: &Model,
    input: PoseInput,
    opts: &SweepOptions,
    progress: &mut dyn FnMut(usize, Option<usize>),
) -> Result<SweepReport> {
    let t_setup = Instant::now();
    let out = &opts.out_dir;
    std::fs::create_dir_all(out).map_err(|source| Error::Io { path: out.display().to_string(), source })?;
    // An earlier run's files must not stand beside this run's: the summary first (so that an
    // interrupted clean-up never leaves a summary over foreign files), then everything it
    // listed, the fixed names and any partial file.
    let summary_path = out.join("summary.json");
    remove_previous_run(out, &summary_path)?;
    let (mut source, swept, grid_axes) = match input {
        PoseInput::Grid(axes) => {
            let swept: Vec<usize> = axes.iter().map(|a| a.coordinate).collect();
            (PoseSource::Grid(Grid::new(model, axes.clone())), swept, Some(axes))
        }
        PoseInput::Csv(path) => {
            let rows = CsvRows::open(model, &path)?;
            let swept = rows.columns().to_vec();
            (PoseSource::Rows(Box::new(rows)), swept, None)
        }
        PoseInput::Npy(path) => {
            (PoseSource::Rows(Box::new(NpyRows::open(model, &path)?)), (0..model.coordinates.len()).collect(), None)
        }
    };
    let lines = model.lines();
    let n_lines = lines.len();
    let n_c = model.coordinates.len();
    let n_m = swept.len();
    let mut evaluator = Evaluator::new(model, lines.clone(), opts.device, opts.chunk_poses, &swept)?;
    let on_gpu = evaluator.on_gpu();
    let any_gpu = on_gpu.iter().any(|&g| g);
    let adapter = evaluator.adapter().map_or("CPU (f64)".to_string(), |a| a.to_string());
    let gpu_kernel = evaluator.gpu_kernel();

    let write_lines_csv = || -> Result<PathBuf> {
        let mut csv = String::from("line,muscle,line_in_muscle,obstacle_set,origin_body,insertion_body\n");
        for (i, l) in lines.iter().enumerate() {
            let (o, s) = l.end_bodies();
            csv.push_str(&format!(
                "{i},{},{},{},{},{}\n",
                csv_field(&model.muscles[l.muscle].name),
                l.index_in_muscle,
                l.obstacle_set(model),
                csv_field(&model.bodies[o].name),
                csv_field(&model.bodies[s].name),
            ));
        }
        let path = out.join("lines.csv");
        write_atomic(&path, csv.as_bytes())?;
        Ok(path)
    };

    // Streaming outputs.
    let mut lengths_npy = if any_gpu {
        NpyWriter::create::<f32>(&out.join("lengths.npy"), &[n_lines])?
    } else {
        NpyWriter::create::<f64>(&out.join("lengths.npy"), &[n_lines])?
    };
    let mut arms_npy = if any_gpu {
        NpyWriter::create::<f32>(&out.join("moment_arms.npy"), &[n_lines, n_m])?
    } else {
        NpyWriter::create::<f64>(&out.join("moment_arms.npy"), &[n_lines, n_m])?
    };
    let mut status_npy = NpyWriter::create::<u8>(&out.join("status.npy"), &[n_lines])?;
    let mut flags_npy = NpyWriter::create::<u8>(&out.join("flags.npy"), &[n_lines])?;
    let mut poses_npy = NpyWriter::create::<f64>(&out.join("poses.npy"), &[n_c])?;
    let results_path = out.join("results.csv");
    let results_partial = out.join("results.csv.partial");
    let _results_guard = PartialGuard(results_partial.clone());
    let mut results = if opts.results_csv {
        let f = std::fs::File::create(&results_partial)
            .map_err(|source| Error::Io { path: results_partial.display().to_string(), source })?;
        let mut w = std::io::BufWriter::new(f);
        let mut header = String::from("pose");
        for c in &model.coordinates {
            header.push_str(&format!(",{}", csv_field(&c.name)));
        }
        header.push_str(",muscle,line,length,status,flags");
        for &c in &swept {
            header.push_str(&format!(",{}", csv_field(&format!("moment_arm_{}", model.coordinates[c].name))));
        }
        writeln!(w, "{header}").map_err(|source| Error::Io { path: results_partial.display().to_string(), source })?;
        Some(w)
    } else {
        None
    };
    let plotting = opts.plots && swept.len() == 1 && source.len_hint().is_some_and(|n| n <= MAX_PLOTTED_POSES);
    let mut curves = plotting.then(|| Curves {
        coordinate: model.coordinates[swept[0]].name.clone(),
        x: Vec::new(),
        lengths: Vec::new(),
        arms: Vec::new(),
        status: Vec::new(),
        straight: opts.straight.then(|| (Vec::new(), Vec::new())),
    });
    let straight_lines: Vec<Line> = lines.iter().map(straight_line).collect();

    let total = source.len_hint();
    // The check's reservoir sampling, seeded so that runs repeat.
    let mut rng = SplitMix(0x5EED_F0A1);
    let mut samples: Vec<Sample> = Vec::new();
    let mut seen: u64 = 0;
    let setup_seconds = t_setup.elapsed().as_secs_f64();
    let t_eval = Instant::now();
    let mut done = 0usize;
    let n = evaluator.run(&mut source, opts.chunk_poses, |chunk| {
        let b = &chunk.batch;
        if any_gpu {
            lengths_npy.write(&b.lengths.iter().map(|&v| v as f32).collect::<Vec<f32>>(), b.n_poses)?;
            arms_npy.write(&b.moment_arms.iter().map(|&v| v as f32).collect::<Vec<f32>>(), b.n_poses)?;
        } else {
            lengths_npy.write(&b.lengths, b.n_poses)?;
            arms_npy.write(&b.moment_arms, b.n_poses)?;
        }
        status_npy.write(&b.status, b.n_poses)?;
        flags_npy.write(&b.flags, b.n_poses)?;
        poses_npy.write(&chunk.poses.iter().map(|&v| degrees(v)).collect::<Vec<f64>>(), b.n_poses)?;
        for k in 0..b.n_poses {
            let q = &chunk.poses[k * n_c..(k + 1) * n_c];
            if let Some(w) = results.as_mut() {
                let coords: String = q.iter().map(|&v| format!(",{}", degrees(v))).collect();
                for (l, line) in lines.iter().enumerate() {
                    let i = k * n_lines + l;
                    let arms: String = b.moment_arms[i * n_m..(i + 1) * n_m].iter().map(|a| format!(",{a}")).collect();
                    let status = status_from_code(b.status[i]).map_or("?", |s| s.as_str());
                    writeln!(
                        w,
                        "{}{coords},{},{},{},{status},{}{arms}",
                        chunk.first_pose + k,
                        csv_field(&model.muscles[line.muscle].name),
                        l,
                        b.lengths[i],
                        b.flags[i]
                    )
                    .map_err(|source| Error::Io { path: results_partial.display().to_string(), source })?;
                }
            }
            // Reservoir sampling of (pose, line) pairs for the check.
            for l in 0..n_lines {
                seen += 1;
                let i = k * n_lines + l;
                let sample = || Sample { pose: q.to_vec(), line: l, length: b.lengths[i], status: b.status[i] };
                if samples.len() < opts.check {
                    samples.push(sample());
                } else if opts.check > 0 {
                    let j = (rng.next_u64() % seen) as usize;
                    if j < opts.check {
                        samples[j] = sample();
                    }
                }
            }
            if let Some(c) = curves.as_mut() {
                c.x.push(degrees(q[swept[0]]));
                c.lengths.extend_from_slice(&b.lengths[k * n_lines..(k + 1) * n_lines]);
                c.status.extend_from_slice(&b.status[k * n_lines..(k + 1) * n_lines]);
                c.arms.extend((0..n_lines).map(|l| b.moment_arms[(k * n_lines + l) * n_m]));
                if let Some((sl, sa)) = c.straight.as_mut() {
                    let frames = body_frames(model, q);
                    let placed = place_obstacles(model, &frames);
                    let motions = coordinate_motions(model, q, &frames);
                    for line in &straight_lines {
                        sl.push(evaluate_line_placed(line, q, &frames, &placed).length);
                        sa.push(moment_arms_placed(model, line, q, &frames, &placed, &motions, &swept)[0]);
                    }
                }
            }
        }
        done += b.n_poses;
        progress(done, total);
        Ok(())
    })?;
    let eval_seconds = t_eval.elapsed().as_secs_f64();
    if n == 0 {
        return Err(Error::Poses {
            source_name: opts.model_source.clone(),
            message: "no poses to evaluate (an empty pose file or grid)".into(),
        });
    }

    // The check.
    let t_check = Instant::now();
    let scale = model_scale(model);
    let check = check_samples(model, &lines, &samples, &swept, scale);
    let check_seconds = t_check.elapsed().as_secs_f64();

    // Plots.
    let t_plot = Instant::now();
    let mut files = Vec::new();
    let mut plot_note = if !opts.plots {
        Some("skipped (--no-plots)".to_string())
    } else if !plotting {
        Some(format!("no plots: they are drawn for 1-D grid sweeps of at most {MAX_PLOTTED_POSES} poses"))
    } else {
        None
    };
    let mut plot_files = Vec::new();
    if let Some(c) = &curves {
        match crate::io::plot::muscle_plots(model, &lines, c, out) {
            Ok(p) => plot_files = p,
            Err(e) => plot_note = Some(format!("plots failed: {e}")),
        }
    }
    let plot_seconds = t_plot.elapsed().as_secs_f64();

    // Everything is complete: move the files into place, the summary last.
    files.push(write_lines_csv()?);
    files.push(lengths_npy.finish()?);
    files.push(status_npy.finish()?);
    files.push(flags_npy.finish()?);
    files.push(arms_npy.finish()?);
    files.push(poses_npy.finish()?);
    if let Some(w) = results {
        let f = w
            .into_inner()
            .map_err(|e| Error::Io { path: results_partial.display().to_string(), source: e.into_error() })?;
        f.sync_all().map_err(|source| Error::Io { path: results_partial.display().to_string(), source })?;
        std::fs::rename(&results_partial, &results_path)
            .map_err(|source| Error::Io { path: results_path.display().to_string(), source })?;
        files.push(results_path);
    }
    files.extend(plot_files);

    let mut device_per_set = serde_json::Map::new();
    for (l, line) in lines.iter().enumerate() {
        let set = line.obstacle_set(model);
        let dev = if on_gpu[l] { "gpu" } else { "cpu" };
        let entry = device_per_set.entry(set).or_insert(json!(dev));
        if entry != dev {
            *entry = json!("mixed");
        }
    }
    let evaluations = n * n_lines;
    let summary = json!({
        "model": model.name,
        "model_source": opts.model_source,
        "units": model.units.as_str(),
        "moment_arm_units": format!("{} per radian", model.units.as_str()),
        "coordinates": model.coordinates.iter().map(|c| json!({"name": c.name, "default_deg": c.default.to_degrees(), "min_deg": c.min.to_degrees(), "max_deg": c.max.to_degrees()})).collect::<Vec<_>>(),
        "swept": swept.iter().map(|&c| model.coordinates[c].name.clone()).collect::<Vec<_>>(),
        "grid": grid_axes.map(|axes| axes.iter().map(|a| json!({"coordinate": model.coordinates[a.coordinate].name, "count": a.len(), "start_deg": a.value(0).to_degrees(), "stop_deg": a.value(a.len().saturating_sub(1)).to_degrees()})).collect::<Vec<_>>()),
        "counts": {"poses": n, "lines": n_lines, "muscles": model.muscles.len(), "evaluations": evaluations},
        "adapter": adapter,
        "gpu_kernel": gpu_kernel,
        "gpu_fallbacks": evaluator.gpu_fallbacks(),
        "device_per_obstacle_set": device_per_set,
        "line_devices": on_gpu.iter().map(|&g| if g { "gpu" } else { "cpu" }).collect::<Vec<_>>(),
        "line_t": lines.iter().map(|l| [l.t_origin, l.t_insertion]).collect::<Vec<_>>(),
        "muscle_flags": model.muscles.iter().filter_map(|m| m.flag.as_ref().map(|f| json!({"muscle": m.name, "flag": f}))).collect::<Vec<_>>(),
        "lengths_dtype": if any_gpu { "float32" } else { "float64" },
        "status_codes": {"0": "straight", "1": "wrapped", "2": "inside"},
        "flag_bits": {"1": "pierces: a straight piece cuts an obstacle", "4": "an iterative solve did not converge", "8": "capped cylinder fall-back path"},
        "seconds": {"setup": setup_seconds, "evaluate_and_write": eval_seconds, "check": check_seconds, "plots": plot_seconds},
        "evaluations_per_second": evaluations as f64 / eval_seconds.max(1e-9),
        "check": {
            "samples": check.samples,
            "max_length_error": check.max_error,
            "median_length_error": check.median_error,
            "tolerance": format!("max(1e-5 L, 1e-6 x model scale {scale:.6})"),
            "near_threshold_status_flips": check.near_threshold,
            "failures": check.failures,
            "examples": check.examples,
        },
        "plots": plot_note.unwrap_or_else(|| "per muscle: <muscle>.svg and <muscle>.png".into()),
        "files": files.iter().map(|f| f.file_name().map(|n| n.to_string_lossy().to_string())).collect::<Vec<_>>(),
    });
    let text = serde_json::to_string_pretty(&summary).expect("a JSON value serialises");
    write_atomic(&summary_path, text.as_bytes())?;
    files.push(summary_path);
    Ok(SweepReport { poses: n, lines: n_lines, seconds: eval_seconds, adapter, check, files, summary })
}

/// Radians to degrees, rounded to 1e-9 degree so that a grid's 120 comes back as 120.
fn degrees(v: f64) -> f64 {
    (v.to_degrees() * 1e9).round() / 1e9
}

/// The fixed output names of a sweep.
const OUTPUTS: [&str; 7] =
    ["lengths.npy", "status.npy", "flags.npy", "moment_arms.npy", "poses.npy", "lines.csv", "results.csv"];

fn remove_previous_run(out: &Path, summary_path: &Path) -> Result<()> {
    let rm = |p: &Path| -> Result<()> {
        match std::fs::remove_file(p) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                Err(Error::Io { path: p.display().to_string(), source: e })
            }
            _ => Ok(()),
        }
    };
    let listed: Vec<String> = std::fs::read_to_string(summary_path)
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| v["files"].as_array().map(|a| a.iter().filter_map(|f| f.as_str().map(String::from)).collect()))
        .unwrap_or_default();
    rm(summary_path)?;
    for name in listed.iter().map(String::as_str).chain(OUTPUTS) {
        // Only plain names inside the output folder.
        if !name.contains('/') && !name.contains('\\') && name != ".." {
            rm(&out.join(name))?;
        }
    }
    if let Ok(entries) = std::fs::read_dir(out) {
        for e in entries.flatten() {
            if e.file_name().to_string_lossy().contains(".partial") {
                rm(&e.path())?;
            }
        }
    }
    Ok(())
}

/// Removes `results.csv.partial` unless the run finished and renamed it.
struct PartialGuard(PathBuf);

impl Drop for PartialGuard {
    fn drop(&mut self) {
        let _ = std::fs::remove_file(&self.0);
    }
}

fn csv_field(s: &str) -> String {
    if s.contains([',', '"', '\n']) {
        format!("\"{}\"", s.replace('"', "\"\""))
    } else {
        s.to_string()
    }
}

/// Re-evaluates the samples with the f64 reference. A status disagreement counts as near the
/// threshold when the reference's own status changes within ±1e-4 rad of any swept coordinate.
fn check_samples(model: &Model, lines: &[Line], samples: &[Sample], swept: &[usize], scale: f64) -> CheckStats {
    let mut errors = Vec::new();
    let mut stats = CheckStats { samples: samples.len(), ..CheckStats::default() };
    for s in samples {
        let line = &lines[s.line];
        let r = evaluate_line(model, line, &s.pose, &body_frames(model, &s.pose));
        let code = crate::eval::status_code(r.status);
        if code != s.status {
            let near = swept.iter().any(|&c| {
                [-1e-4, 1e-4].iter().any(|d| {
                    let mut q = s.pose.clone();
                    q[c] += d;
                    evaluate_line(model, line, &q, &body_frames(model, &q)).status != r.status
                })
            }) || (r.status == Status::Wrapped
                && (s.length - r.length).abs() <= length_tolerance(r.length, scale));
            if near {
                stats.near_threshold += 1;
            } else {
                stats.failures += 1;
                example(&mut stats, s, format!("status {} vs reference {code}", s.status));
            }
            continue;
        }
        let e = (s.length - r.length).abs();
        errors.push(e);
        if e > length_tolerance(r.length, scale) {
            stats.failures += 1;
            example(&mut stats, s, format!("length {} vs reference {}", s.length, r.length));
        }
    }
    errors.sort_by(f64::total_cmp);
    stats.max_error = errors.last().copied().unwrap_or(0.0);
    stats.median_error = errors.get(errors.len() / 2).copied().unwrap_or(0.0);
    stats
}

/// Keeps the first few failures of the check, each with its line and pose.
fn example(stats: &mut CheckStats, s: &Sample, what: String) {
    if stats.examples.len() < 5 {
        let pose: Vec<f64> = s.pose.iter().map(|&v| degrees(v)).collect();
        stats.examples.push(format!("line {} at pose {pose:?} deg: {what}", s.line));
    }
}

/// The output directory must be writable: tried before any work starts.
pub fn check_writable(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|source| Error::Io { path: dir.display().to_string(), source })?;
    let probe = dir.join(".musclewrap-write-test");
    std::fs::write(&probe, b"").map_err(|source| Error::Io { path: dir.display().to_string(), source })?;
    std::fs::remove_file(&probe).map_err(|source| Error::Io { path: probe.display().to_string(), source })
}
