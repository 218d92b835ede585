//! `musclewrap merge`: the shards of a sweep (`sweep --shard I/N`, one a task of a cluster's
//! job array) joined into the folder that one sweep over all the poses writes. The .npy arrays
//! and results.csv are the shards' concatenated in pose order, byte for byte what the single
//! run writes (a pose's answer does not depend on the poses around it: there is no warm start
//! along the poses); lines.csv is the model's (each shard's checked to be it); the check and the plots
//! are of the whole, made from the merged arrays; summary.json is a single run's summary with
//! a `"merged"` section naming the shards.
//!
//! [`read_shards`] checks the set first (one run's shards, complete, non-overlapping: a
//! missing, doubled or foreign shard is an error naming it); [`run`] writes the merge, every
//! file whole or not at all ([`crate::output::files`]), summary.json last. It prints nothing.

mod replay;
mod shards;

use std::path::{Path, PathBuf};
use std::time::Instant;

use serde_json::{json, Value};

pub use shards::{check_against, read_shards, Checked, ShardDir};

use crate::error::{Error, Result};
use crate::evaluate::RhythmStats;
use crate::kinematics::{complete_pose, PoseRule};
use crate::model::Model;
use crate::output::check::{model_scale, Check, CheckStats};
use crate::output::files::{commit_all, remove_previous_run, write_atomic, write_partial, Partial, SWEEP_ARRAYS};
use crate::output::npy::concatenate;
use crate::output::plots::Plots;
use crate::output::summary::{Seconds, SweepSummary};

/// How to merge.
#[derive(Clone, Debug)]
pub struct MergeOptions {
    /// The merged folder (created if missing; none of the shards' own).
    pub out_dir: PathBuf,
    /// Samples of the whole's check; `None`: the shards' setting.
    pub check: Option<usize>,
    /// Poses per chunk as the merged arrays are read back for the check and the plots.
    pub chunk_poses: usize,
}

/// What a merge did.
#[derive(Clone, Debug)]
pub struct MergeReport {
    /// Poses of the whole.
    pub poses: usize,
    /// Lines per pose.
    pub lines: usize,
    /// Shards joined.
    pub shards: usize,
    /// The check of the whole.
    pub check: CheckStats,
    /// The files written.
    pub files: Vec<PathBuf>,
    /// The summary as written.
    pub summary: Value,
}

/// The shards' results.csv one after another, the header (one in all: [`check_against`]) once.
fn join_csv(shards: &[ShardDir], out: &Path) -> Result<Partial> {
    use std::io::{BufRead, Write};
    let target = Partial::new(out);
    let file = std::fs::File::create(target.partial()).map_err(|e| target.error(e))?;
    let mut writer = std::io::BufWriter::new(file);
    for (k, s) in shards.iter().enumerate() {
        let path = s.dir.join("results.csv");
        let io = |source| Error::Io { path: path.display().to_string(), source };
        let mut reader = std::io::BufReader::new(std::fs::File::open(&path).map_err(io)?);
        let mut header = Vec::new();
        reader.read_until(b'\n', &mut header).map_err(io)?;
        if k == 0 {
            writer.write_all(&header).map_err(|e| target.error(e))?;
        }
        std::io::copy(&mut reader, &mut writer).map_err(|e| target.error(e))?;
    }
    let file = writer.into_inner().map_err(|e| target.error(e.into_error()))?;
    file.sync_all().map_err(|e| target.error(e))?;
    Ok(target)
}

/// Joins `shards` (as [`read_shards`] returns them) of a sweep of `model` into `opts.out_dir`.
/// Every file is checked to join before anything is written or removed: a refused merge leaves
/// the folder as it was.
pub fn run(model: &Model, shards: &[ShardDir], opts: &MergeOptions) -> Result<MergeReport> {
    let t_join = Instant::now();
    let out = &opts.out_dir;
    let checked = check_against(model, shards, out)?;
    std::fs::create_dir_all(out).map_err(|source| Error::Io { path: out.display().to_string(), source })?;
    remove_previous_run(out)?;
    let record = &shards[0].record;
    let mut staged = vec![write_partial(&out.join("lines.csv"), checked.lines_csv.as_bytes())?];
    for name in SWEEP_ARRAYS.iter().filter(|a| checked.files.iter().any(|n| n == *a)) {
        let parts: Vec<PathBuf> = shards.iter().map(|s| s.dir.join(name)).collect();
        staged.push(concatenate(&parts, &out.join(name))?);
    }
    if checked.files.iter().any(|n| n == "results.csv") {
        staged.push(join_csv(shards, &out.join("results.csv"))?);
    }
    let join_seconds = t_join.elapsed().as_secs_f64();

    // The check and the plots of the whole, from the merged arrays as a run's chunks.
    let t_check = Instant::now();
    let (lines, swept, total) = (model.lines(), &record.swept, record.total_poses);
    let settings = &record.settings;
    let mut plots = Plots::new(model, &lines, swept, record.grid.as_deref(), total, settings.plots, settings.straight)?;
    let mut check = Check::new(opts.check.unwrap_or(settings.check));
    // The merged arrays, still under their temporary names.
    let staged_path = |name: &str| {
        let p = staged.iter().find(|p| p.path().file_name().is_some_and(|f| f == name));
        p.map(|p| p.partial().to_path_buf()).unwrap_or_default()
    };
    let paths = ["lengths.npy", "status.npy", "flags.npy", "moment_arms.npy", "poses.npy"].map(staged_path);
    replay::replay(model, &paths, total, lines.len(), swept.len(), opts.chunk_poses, |chunk| {
        check.offer(&chunk);
        plots.push(&chunk)
    })?;
    if model.constrains_poses() {
        let rule = PoseRule::new(model, swept);
        check.repose(|q| {
            complete_pose(model, &rule, q);
        });
    }
    let scale = model_scale(model);
    let check = check.finish(model, &lines, swept, scale);
    let check_seconds = t_check.elapsed().as_secs_f64();
    let t_plot = Instant::now();
    let (plot_files, plots) = plots.draw(model, &lines, settings.plots, out);
    let plot_seconds = t_plot.elapsed().as_secs_f64();
    staged.extend(plot_files);
    let mut files = commit_all(staged)?;

    let seconds = [join_seconds, check_seconds, plot_seconds];
    let summary = merged_summary(model, shards, &checked.on_gpu, &check, scale, &plots, &files, seconds);
    let summary_path = out.join("summary.json");
    let text = serde_json::to_string_pretty(&summary).expect("a JSON value serialises");
    write_atomic(&summary_path, text.as_bytes())?;
    files.push(summary_path);
    Ok(MergeReport { poses: total, lines: lines.len(), shards: shards.len(), check, files, summary })
}

/// The merged summary.json: a single run's summary of the whole, the shards' seconds summed,
/// with a `"merged"` section naming the shards.
#[allow(clippy::too_many_arguments)]
fn merged_summary(
    model: &Model,
    shards: &[ShardDir],
    on_gpu: &[bool],
    check: &CheckStats,
    scale: f64,
    plots: &str,
    files: &[PathBuf],
    [join, check_seconds, plot_seconds]: [f64; 3],
) -> Value {
    let first = &shards[0];
    let sum = |key: &str| shards.iter().map(|s| s.summary["seconds"][key].as_f64().unwrap_or(0.0)).sum::<f64>();
    let mut adapters: Vec<&str> = Vec::new();
    for a in shards.iter().filter_map(|s| s.summary["adapter"].as_str()) {
        if !adapters.contains(&a) {
            adapters.push(a);
        }
    }
    let adapter = adapters.join("; ");
    let lines = model.lines();
    let rhythm = shards.iter().filter_map(|s| s.record.rhythm).reduce(|a, b| RhythmStats::join(&a, &b));
    let mut summary = SweepSummary {
        model,
        model_source: first.summary["model_source"].as_str().unwrap_or(&first.record.model.argument),
        lines: &lines,
        swept: &first.record.swept,
        grid: first.record.grid.as_deref(),
        poses: first.record.total_poses,
        adapter: &adapter,
        gpu_kernel: match first.summary["gpu_kernel"].as_str() {
            Some("lean") => Some("lean"),
            Some("full") => Some("full"),
            _ => None,
        },
        gpu_fallbacks: shards.iter().map(|s| s.summary["gpu_fallbacks"].as_u64().unwrap_or(0) as usize).sum(),
        on_gpu,
        seconds: Seconds {
            setup: sum("setup"),
            evaluate_and_write: sum("evaluate_and_write"),
            check: check_seconds,
            plots: plot_seconds,
        },
        check,
        scale,
        plots,
        files,
        rhythm,
    }
    .to_json();
    summary["merged"] = json!({
        "shards": shards.iter().map(|s| json!({
            "dir": s.dir.display().to_string(),
            "shard": s.shard().to_string(),
            "first_pose": s.record.first_pose,
            "poses": s.record.poses,
            "adapter": s.summary["adapter"],
            "seconds": s.summary["seconds"],
            "check": s.summary["check"],
        })).collect::<Vec<_>>(),
        "source": first.record.source,
        "seconds": {"join": join, "check": check_seconds, "plots": plot_seconds},
        "seconds_note": "seconds.setup and seconds.evaluate_and_write are the shards' summed (time on their machines, not the job array's wall time; evaluations_per_second is of that); seconds.check and seconds.plots are the merge's own, of the whole",
    });
    summary
}
