//! The main job, `musclewrap sweep`: a model, a batch of poses, every line of every muscle;
//! lengths, status, flags and moment arms streamed to .npy files, tables for pandas, a summary,
//! plots, and a cross-check of sampled evaluations against the f64 reference.
//!
//! [`run`] opens the pose source, runs the [`Evaluator`] chunk by chunk (and, for the plots'
//! straight-line model, a second one on the CPU over the same chunks), hands each chunk to the
//! output writers, and finishes them. Files are written whole or not at all
//! ([`crate::output::files`]): each goes to `NAME.partial` while the run lasts and all are renamed
//! into place at the end, `summary.json` last; an earlier run's files are removed when a run
//! starts. It prints nothing: what happens along the way goes to the caller's `events`.

use std::path::PathBuf;
use std::time::Instant;

use crate::error::{Error, Result};
use crate::evaluate::{Chunk, DeviceChoice, Evaluator};
use crate::model::{GridAxis, Model};
use crate::output::arrays::Arrays;
use crate::output::check::{model_scale, Check, CheckStats};
use crate::output::csv::{lines_csv, ResultsCsv};
use crate::output::files::{commit_all, remove_previous_run, write_atomic, write_partial};
use crate::output::plots::Plots;
use crate::output::shard::{ModelRecord, Settings, ShardRecord, SourceRecord};
use crate::output::summary::{Seconds, SweepSummary};
use crate::poses::{
    file_fingerprint, grid_fingerprint, scan_ranges, CsvRows, Grid, MotRows, NpyRows, PoseSource, Shard,
};

/// Where the poses come from.
#[derive(Clone, Debug)]
pub enum PoseInput {
    /// A grid (the model's default sweep when built from `[sweep]`).
    Grid(Vec<GridAxis>),
    /// A CSV file, header = coordinate names.
    Csv(PathBuf),
    /// An .npy file, one column per model coordinate.
    Npy(PathBuf),
    /// An OpenSim motion file (.mot, .sto), with `FROM=TO` renames of its column labels.
    Mot(PathBuf, Vec<(String, String)>),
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
    /// Write `results.csv` (long form): always, never, or (`None`) where it has at most
    /// [`RESULTS_CSV_MAX_ROWS`] rows.
    pub results_csv: Option<bool>,
    /// Write the plots.
    pub plots: bool,
    /// Poses per chunk.
    pub chunk_poses: usize,
    /// A label for the model in reports (its file, or the embedded name).
    pub model_source: String,
    /// Poses from a file outside a coordinate's range are an error, not a warning.
    pub strict: bool,
    /// Also write `joint_moment_arms.npy`: partial moment arms about every joint coordinate.
    pub joint_moment_arms: bool,
    /// Set when the run should stop (the command's SIGINT handler): the run ends with
    /// [`Error::Interrupted`] at its next chunk, every file it began removed.
    pub interrupt: Option<&'static std::sync::atomic::AtomicBool>,
    /// Run one shard of the poses (`--shard I/N`), for `musclewrap merge` to join: no plots
    /// (the merge draws the whole's), the poses numbered as in the whole source.
    pub shard: Option<ShardRun>,
}

/// A shard to run, and how its model was loaded (for the merge to load it again).
#[derive(Clone, Debug)]
pub struct ShardRun {
    /// Which shard.
    pub shard: Shard,
    /// The MODEL argument as given.
    pub model_argument: String,
    /// Whether an OpenSim model's unsupported wraps were left out.
    pub skip_unsupported: bool,
}

/// What happens along a sweep, for the caller to show.
pub enum Event<'a> {
    /// A sentence the user should read (where lines run, what was passed by).
    Note(&'a str),
    /// Poses done so far, of the total when it is known.
    Progress {
        /// Poses evaluated and written.
        done: usize,
        /// All the poses, when known.
        total: Option<usize>,
    },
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

/// An opened pose source: the source, the coordinates moment arms are taken about, the grid
/// when the poses come from one, and what the user should read about it.
type OpenPoses = (PoseSource, Vec<usize>, Option<Vec<GridAxis>>, Vec<String>);

/// Opens the pose source.
fn open_poses(model: &Model, input: PoseInput) -> Result<OpenPoses> {
    Ok(match input {
        PoseInput::Grid(axes) => {
            let swept: Vec<usize> = axes.iter().map(|a| a.coordinate).collect();
            (PoseSource::Grid(Grid::new(model, axes.clone())), swept, Some(axes), Vec::new())
        }
        PoseInput::Csv(path) => {
            let rows = CsvRows::open(model, &path)?;
            let swept = rows.columns().to_vec();
            (PoseSource::Rows(Box::new(rows)), swept, None, Vec::new())
        }
        PoseInput::Npy(path) => {
            let rows = NpyRows::open(model, &path)?;
            (PoseSource::Rows(Box::new(rows)), (0..model.coordinates.len()).collect(), None, Vec::new())
        }
        PoseInput::Mot(path, renames) => {
            let (rows, notes) = MotRows::open(model, &path, &renames)?;
            let swept = rows.coordinates();
            (PoseSource::Rows(Box::new(rows)), swept, None, notes)
        }
    })
}

/// A pose file read through before the run: its values as the run will read them, and where
/// they leave a coordinate's range (a warning each; with `strict`, an error naming them all).
/// Grids are checked where they are given.
/// Returns the warnings and the file's number of poses (`None` for a grid).
fn check_pose_file(model: &Model, input: &PoseInput, strict: bool) -> Result<(Vec<String>, Option<usize>)> {
    let name = match input {
        PoseInput::Grid(_) => return Ok((Vec::new(), None)),
        PoseInput::Csv(p) | PoseInput::Npy(p) | PoseInput::Mot(p, _) => p.display().to_string(),
    };
    let (mut source, given, _, _) = open_poses(model, input.clone())?;
    let (poses, outside) = scan_ranges(model, &mut source, &given)?;
    if strict && !outside.is_empty() {
        return Err(Error::Poses { source_name: name, message: format!("{} (--strict)", outside.join("; ")) });
    }
    Ok((outside.into_iter().map(|m| format!("warning: {name}: {m}")).collect(), Some(poses)))
}

/// Rows of results.csv above which a sweep leaves it out unless told to write it (about
/// 200 bytes a row for K2: 200 MB; its .npy files hold the same numbers in a tenth).
pub const RESULTS_CSV_MAX_ROWS: usize = 1_000_000;

/// Whether to write results.csv for `rows` rows, and the note that says why not.
fn results_csv_wanted(choice: Option<bool>, rows: Option<usize>) -> (bool, Option<String>) {
    match (choice, rows) {
        (Some(write), _) => (write, None),
        (None, Some(rows)) if rows > RESULTS_CSV_MAX_ROWS => (
            false,
            Some(format!(
                "results.csv left out: {rows} rows (about {:.1} GB at 200 bytes a row; the .npy files hold the same); --results-csv writes it anyway",
                rows as f64 * 200.0 / 1e9
            )),
        ),
        (None, _) => (true, None),
    }
}

/// A note for each coordinate the poses give whose values the model replaces: a locked one
/// (held at its default) or a coupler's dependent one (computed from its independent one).
fn replaced_values(model: &Model, given: &[usize]) -> Vec<String> {
    given
        .iter()
        .filter_map(|&c| {
            let name = &model.coordinates[c].name;
            if model.coordinates[c].locked {
                return Some(format!("warning: {name} is locked: the poses' values are replaced by its default"));
            }
            let k = model.couplers.iter().find(|k| k.dependent == c)?;
            let followed: Vec<&str> = k.terms.iter().map(|(i, _)| model.coordinates[*i].name.as_str()).collect();
            Some(format!(
                "warning: {name} follows {} (coupler {}): the poses' values are replaced by the coupler's",
                followed.join(", "),
                k.name
            ))
        })
        .collect()
}

/// Where a shard's poses came from, with the source's fingerprint.
fn source_record(model: &Model, input: &PoseInput) -> Result<SourceRecord> {
    let file = |kind: &str, path: &std::path::Path, renames: &[(String, String)]| -> Result<SourceRecord> {
        let (name, fingerprint) = (path.display().to_string(), file_fingerprint(path)?);
        Ok(SourceRecord { kind: kind.into(), name, fingerprint, renames: renames.to_vec() })
    };
    match input {
        PoseInput::Grid(axes) => Ok(SourceRecord {
            kind: "grid".into(),
            name: "grid".into(),
            fingerprint: grid_fingerprint(model, axes),
            renames: Vec::new(),
        }),
        PoseInput::Csv(p) => file("csv", p, &[]),
        PoseInput::Npy(p) => file("npy", p, &[]),
        PoseInput::Mot(p, renames) => file("mot", p, renames),
    }
}

/// The settings of `opts` that shape the outputs, as a shard records them.
fn settings(opts: &SweepOptions, results_csv: bool) -> Settings {
    Settings {
        device: format!("{:?}", opts.device).to_lowercase(),
        check: opts.check,
        straight: opts.straight,
        plots: opts.plots,
        results_csv,
        strict: opts.strict,
        joint_moment_arms: opts.joint_moment_arms,
    }
}

/// Runs a sweep; `events` hears of notes and of the progress after each chunk.
pub fn run(
    model: &Model,
    input: PoseInput,
    opts: &SweepOptions,
    events: &mut dyn FnMut(Event<'_>),
) -> Result<SweepReport> {
    let t_setup = Instant::now();
    let out = &opts.out_dir;
    // The poses first, a pose file read through once: one that cannot be read, or (strict)
    // that leaves a coordinate's range, leaves the previous run's files alone.
    let (range_warnings, file_poses) = check_pose_file(model, &input, opts.strict)?;
    let source_record = opts.shard.as_ref().map(|_| source_record(model, &input)).transpose()?;
    let (mut source, swept, grid_axes, mut notes) = open_poses(model, input)?;
    notes.extend(replaced_values(model, &swept));
    let lines = model.lines();
    // The whole source's poses: a grid's count, a pose file's as it was read through above.
    let whole = source.len_hint().or(file_poses).unwrap_or(0);
    let (write_results, results_note) = results_csv_wanted(opts.results_csv, Some(whole * lines.len()));
    notes.extend(results_note);
    // A shard: its range of the whole, its poses numbered from the range's start.
    let range = opts.shard.as_ref().map(|s| s.shard.range(whole));
    if let (Some(run), Some(r)) = (&opts.shard, &range) {
        source = source.window(r.clone());
        notes.push(format!(
            "shard {}: poses {}..{} of {} (no plots: musclewrap merge draws the whole's)",
            run.shard, r.start, r.end, whole
        ));
    }
    let first_pose = range.as_ref().map_or(0, |r| r.start);
    for note in notes.iter().chain(&range_warnings) {
        events(Event::Note(note));
    }
    std::fs::create_dir_all(out).map_err(|source| Error::Io { path: out.display().to_string(), source })?;
    remove_previous_run(out)?;
    let (n_lines, n_m) = (lines.len(), swept.len());
    let mut evaluator =
        Evaluator::new(model, lines.clone(), opts.device, opts.chunk_poses, &swept)?.with_progressive_chunks();
    for note in evaluator.notes() {
        events(Event::Note(note));
    }
    let on_gpu = evaluator.on_gpu();
    let adapter = evaluator.adapter().map_or("CPU (f64)".to_string(), |a| a.to_string());

    let mut arrays = Arrays::create(out, n_lines, n_m, &model.coordinates, on_gpu.iter().any(|&g| g))?;
    if evaluator.drives_rhythm() {
        arrays = arrays.with_rhythm(out)?;
    }
    // Joint moment arms: partial derivatives about every joint coordinate, on the CPU over the
    // same (completed) poses.
    let joint_coordinates: Vec<usize> = (0..model.coordinates.len()).filter(|&c| !model.is_driver(c)).collect();
    let mut joint = match opts.joint_moment_arms {
        true => {
            arrays = arrays.with_joint_moment_arms(out, n_lines, joint_coordinates.len())?;
            let e = Evaluator::new(model, lines.clone(), DeviceChoice::Cpu, opts.chunk_poses, &joint_coordinates)?;
            Some(e.with_partial_moment_arms())
        }
        false => None,
    };
    let mut results = if write_results {
        Some(ResultsCsv::create(&out.join("results.csv"), model, &lines, &swept, &on_gpu)?)
    } else {
        None
    };
    let total = source.len_hint();
    let plots = opts.plots && opts.shard.is_none();
    let mut drawn =
        Plots::new(model, &lines, &swept, grid_axes.as_deref(), total.unwrap_or(usize::MAX), plots, opts.straight)?;
    let mut check = Check::new(opts.check);
    let setup_seconds = t_setup.elapsed().as_secs_f64();

    let t_eval = Instant::now();
    let mut done = 0usize;
    let interrupted = || opts.interrupt.is_some_and(|f| f.load(std::sync::atomic::Ordering::Relaxed));
    let n = evaluator.run(&mut source, opts.chunk_poses, |chunk| {
        if interrupted() {
            return Err(Error::Interrupted);
        }
        let chunk = Chunk { first_pose: first_pose + chunk.first_pose, ..chunk };
        arrays.write(&chunk)?;
        if let Some(j) = joint.as_mut() {
            arrays.write_joint(&j.evaluate(chunk.poses, chunk.batch.n_poses)?)?;
        }
        if let Some(r) = results.as_mut() {
            r.write(&chunk)?;
        }
        check.offer(&chunk);
        drawn.push(&chunk)?;
        done += chunk.batch.n_poses;
        events(Event::Progress { done, total });
        Ok(())
    })?;
    let eval_seconds = t_eval.elapsed().as_secs_f64();
    if whole == 0 {
        return Err(Error::Poses {
            source_name: opts.model_source.clone(),
            message: "no poses to evaluate (an empty pose file or grid)".into(),
        });
    }

    let t_check = Instant::now();
    let scale = model_scale(model);
    let check = check.finish(model, &lines, &swept, scale);
    let check_seconds = t_check.elapsed().as_secs_f64();

    let t_plot = Instant::now();
    let (plot_files, plots) = match &opts.shard {
        Some(_) => (Vec::new(), "no plots in a shard: musclewrap merge draws the whole's".to_string()),
        None => drawn.draw(model, &lines, opts.plots, out),
    };
    let plot_seconds = t_plot.elapsed().as_secs_f64();

    // Everything is written under temporary names: move the files into place, the summary last.
    let mut staged = vec![write_partial(&out.join("lines.csv"), lines_csv(model, &lines).as_bytes())?];
    staged.extend(arrays.finish()?);
    if let Some(r) = results {
        staged.push(r.finish()?);
    }
    staged.extend(plot_files);
    if interrupted() {
        return Err(Error::Interrupted);
    }
    let mut files = commit_all(staged)?;
    let mut summary = SweepSummary {
        model,
        model_source: &opts.model_source,
        lines: &lines,
        swept: &swept,
        grid: grid_axes.as_deref(),
        poses: n,
        adapter: &adapter,
        gpu_kernel: evaluator.gpu_kernel(),
        gpu_fallbacks: evaluator.gpu_fallbacks(),
        on_gpu: &on_gpu,
        seconds: Seconds {
            setup: setup_seconds,
            evaluate_and_write: eval_seconds,
            check: check_seconds,
            plots: plot_seconds,
        },
        check: &check,
        scale,
        plots: &plots,
        files: &files,
        rhythm: evaluator.rhythm_stats(),
    }
    .to_json();
    if let (Some(run), Some(range), Some(source)) = (&opts.shard, range, source_record) {
        let record = ShardRecord {
            version: env!("CARGO_PKG_VERSION").to_string(),
            index: run.shard.index,
            count: run.shard.count,
            first_pose: range.start,
            poses: n,
            total_poses: whole,
            source,
            model: ModelRecord {
                argument: run.model_argument.clone(),
                skip_unsupported: run.skip_unsupported,
                fingerprint: model.fingerprint(),
            },
            settings: settings(opts, write_results),
            swept: swept.clone(),
            grid: grid_axes.clone(),
            rhythm: evaluator.rhythm_stats(),
        };
        summary["shard"] = serde_json::to_value(&record).expect("a shard record serialises");
    }
    let summary_path = out.join("summary.json");
    let text = serde_json::to_string_pretty(&summary).expect("a JSON value serialises");
    write_atomic(&summary_path, text.as_bytes())?;
    files.push(summary_path);
    Ok(SweepReport { poses: n, lines: n_lines, seconds: eval_seconds, adapter, check, files, summary })
}

#[cfg(test)]
mod tests {
    use super::*;

    /// results.csv is written up to its row limit, left out above it with a note naming the
    /// flag that forces it, and written or not as the flags say whatever its size.
    #[test]
    fn results_csv_is_left_out_above_its_limit_unless_asked_for() {
        assert_eq!(results_csv_wanted(None, Some(RESULTS_CSV_MAX_ROWS)), (true, None));
        assert_eq!(results_csv_wanted(None, None), (true, None));
        let (write, note) = results_csv_wanted(None, Some(9_460_000));
        assert!(!write);
        let note = note.unwrap();
        assert!(note.contains("9460000 rows") && note.contains("1.9 GB") && note.contains("--results-csv"), "{note}");
        assert_eq!(results_csv_wanted(Some(true), Some(9_460_000)), (true, None));
        assert_eq!(results_csv_wanted(Some(false), Some(10)), (false, None));
    }
}
