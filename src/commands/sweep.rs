//! `musclewrap sweep`: the main job ([`crate::sweep::run`]) with a progress bar and a closing
//! table.

use std::process::ExitCode;

use super::load_model;
use crate::error::{Error, Result};
use crate::evaluate::DeviceChoice;
use crate::model::file::check_grid;
use crate::model::{osim, Model};
use crate::output::check::CheckStats;
use crate::output::files::check_writable;
use crate::poses::{out_of_range, parse_grid_arg, Shard};
use crate::sweep::{Event, PoseInput, ShardRun, SweepOptions, SweepReport};

/// Arguments of `musclewrap sweep`.
#[derive(clap::Args)]
pub struct Args {
    /// A model file (TOML, or OpenSim's .osim), or an embedded model: `k2_shoulder` (the
    /// default) or `garner_elbow`.
    #[arg(default_value = "k2_shoulder")]
    pub model: String,
    /// A grid axis NAME=START:STOP:STEP in degrees (repeat for a multi-axis grid); the other
    /// coordinates stay at their defaults. Default: the model's `[sweep]`.
    #[arg(long = "grid", value_name = "NAME=START:STOP:STEP")]
    pub grid: Vec<String>,
    /// Poses from a file instead: CSV (header = coordinate names, degrees), .npy (one column
    /// per model coordinate, in the model's order, degrees) or an OpenSim motion file (.mot,
    /// .sto).
    #[arg(long, value_name = "FILE", conflicts_with = "grid")]
    pub poses: Option<std::path::PathBuf>,
    /// A motion file's column label FROM read as the coordinate TO (repeat).
    #[arg(long = "rename", value_name = "FROM=TO")]
    pub rename: Vec<String>,
    /// Where to evaluate: auto (a hardware GPU, else the CPU), the GPU or the CPU.
    #[arg(long, value_enum, default_value_t = Device::Auto)]
    pub device: Device,
    /// Output directory.
    #[arg(long, default_value = "musclewrap-out")]
    pub out: std::path::PathBuf,
    /// Re-evaluate this many random (pose, line) pairs with the f64 reference (0: no check).
    #[arg(long, default_value_t = 2000)]
    pub check: usize,
    /// Also plot the straight-line model beside the obstacle-set model.
    #[arg(long)]
    pub straight: bool,
    /// Print only the closing table and errors.
    #[arg(long)]
    pub quiet: bool,
    /// Skip results.csv (the long table). Without this or --results-csv it is written up to
    /// a million rows (poses × lines, about 200 MB) and left out above, with a note.
    #[arg(long, conflicts_with = "results_csv")]
    pub no_results_csv: bool,
    /// Write results.csv however many rows it has.
    #[arg(long)]
    pub results_csv: bool,
    /// Skip the plots.
    #[arg(long)]
    pub no_plots: bool,
    /// Poses outside a coordinate's range (a grid's or a pose file's) are an error rather
    /// than a warning.
    #[arg(long)]
    pub strict: bool,
    /// Poses per chunk (the GPU may take fewer): memory grows with it, speed barely.
    #[arg(long, default_value_t = 16_384)]
    pub chunk: usize,
    /// An OpenSim model's wrap objects that musclewrap cannot wrap are left out of the paths
    /// that name them (a note each) instead of refusing the model.
    #[arg(long)]
    pub skip_unsupported: bool,
    /// Also write joint_moment_arms.npy: moment arms about every joint coordinate as partial
    /// derivatives (every other coordinate held), beside moment_arms.npy's about the swept
    /// coordinates (total derivatives along a rhythm or a coupler).
    #[arg(long)]
    pub joint_moment_arms: bool,
    /// Run shard I of N (I from 0, as $SLURM_ARRAY_TASK_ID counts): the I-th of N contiguous,
    /// near-equal ranges of the poses, for `musclewrap merge` to join (examples/slurm/).
    #[arg(long, value_name = "I/N")]
    pub shard: Option<String>,
}

/// Set by SIGINT (Ctrl-C) during a sweep.
static INTERRUPTED: std::sync::atomic::AtomicBool = std::sync::atomic::AtomicBool::new(false);

extern "C" fn interrupted(_: libc::c_int) {
    INTERRUPTED.store(true, std::sync::atomic::Ordering::Relaxed);
}

/// Catches SIGINT for the sweep: the run stops at its next chunk and removes its files
/// (`sweep::run` returns `Error::Interrupted`), where the default would kill it and leave its
/// partial files behind.
fn on_interrupt() -> &'static std::sync::atomic::AtomicBool {
    #[cfg(unix)]
    // SAFETY: the handler only stores to an atomic, which is async-signal-safe.
    unsafe {
        libc::signal(libc::SIGINT, interrupted as extern "C" fn(libc::c_int) as libc::sighandler_t);
    }
    &INTERRUPTED
}

/// Where `sweep` evaluates.
#[derive(Clone, Copy, PartialEq, Eq, clap::ValueEnum)]
pub enum Device {
    /// A hardware GPU when one is found, else the CPU (a software adapter only when
    /// MUSCLEWRAP_BACKEND names its backend).
    Auto,
    /// The GPU, or an error.
    Gpu,
    /// The CPU.
    Cpu,
}

/// Runs the sweep; the exit code is non-zero when the check failed.
pub fn run(args: &Args) -> Result<ExitCode> {
    let (model, model_source) = load_model(&args.model, osim::Options { skip_unsupported: args.skip_unsupported })?;
    let input = pose_input(args, &model, &model_source)?;
    let shard = args.shard.as_deref().map(Shard::parse).transpose()?;
    check_writable(&args.out)?;
    let opts = SweepOptions {
        out_dir: args.out.clone(),
        device: match args.device {
            Device::Auto => DeviceChoice::Auto,
            Device::Gpu => DeviceChoice::Gpu,
            Device::Cpu => DeviceChoice::Cpu,
        },
        check: args.check,
        straight: args.straight,
        results_csv: match (args.results_csv, args.no_results_csv) {
            (true, _) => Some(true),
            (_, true) => Some(false),
            _ => None,
        },
        plots: !args.no_plots,
        chunk_poses: args.chunk.max(1),
        model_source: model_source.clone(),
        strict: args.strict,
        joint_moment_arms: args.joint_moment_arms,
        interrupt: Some(on_interrupt()),
        shard: shard.map(|shard| ShardRun {
            shard,
            model_argument: args.model.clone(),
            skip_unsupported: args.skip_unsupported,
        }),
    };
    let mut progress = Progress::new(args.quiet);
    let report = crate::sweep::run(&model, input, &opts, &mut |e| progress.show(e))?;
    progress.finish();
    print_report(&report, &model, &model_source, &args.out);
    Ok(if report.check.failures == 0 { ExitCode::SUCCESS } else { ExitCode::FAILURE })
}

/// The poses the arguments ask for: a pose file, `--grid` axes (checked against the ranges), or
/// the model's own `[sweep]`.
fn pose_input(args: &Args, model: &Model, model_source: &str) -> Result<PoseInput> {
    if let Some(path) = &args.poses {
        let ext = path.extension().map(|e| e.to_string_lossy().to_ascii_lowercase()).unwrap_or_default();
        return Ok(match ext.as_str() {
            "npy" => PoseInput::Npy(path.clone()),
            "mot" | "sto" => PoseInput::Mot(path.clone(), renames(&args.rename)?),
            _ => PoseInput::Csv(path.clone()),
        });
    }
    if args.grid.is_empty() {
        if model.sweep.is_empty() {
            return Err(Error::Poses {
                source_name: model_source.to_string(),
                message: "the model has no [sweep]: give --grid NAME=START:STOP:STEP or --poses FILE".into(),
            });
        }
        return Ok(PoseInput::Grid(model.sweep.clone()));
    }
    let axes = args.grid.iter().map(|g| parse_grid_arg(model, g)).collect::<Result<Vec<_>>>()?;
    check_grid(model, &axes).map_err(|m| Error::Poses { source_name: "--grid".into(), message: m })?;
    for w in out_of_range(model, &axes) {
        if args.strict {
            return Err(Error::Poses { source_name: "--grid".into(), message: format!("{w} (--strict)") });
        }
        eprintln!("musclewrap: warning: {w}");
    }
    Ok(PoseInput::Grid(axes))
}

/// `--rename FROM=TO` pairs.
fn renames(args: &[String]) -> Result<Vec<(String, String)>> {
    args.iter()
        .map(|a| match a.split_once('=') {
            Some((from, to)) if !from.trim().is_empty() && !to.trim().is_empty() => {
                Ok((from.trim().to_string(), to.trim().to_string()))
            }
            _ => Err(Error::Poses { source_name: "--rename".into(), message: format!("{a}: expected FROM=TO") }),
        })
        .collect()
}

/// The sweep's progress on standard error: a bar in a terminal (shown once the run has lasted
/// about a second), else a line every five seconds; with `--quiet`, the warnings alone.
struct Progress {
    quiet: bool,
    bar: Option<indicatif::ProgressBar>,
    started: std::time::Instant,
    last_line: std::time::Instant,
}

impl Progress {
    fn new(quiet: bool) -> Progress {
        use std::io::IsTerminal;
        let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let b = indicatif::ProgressBar::new(0);
            b.set_style(
                indicatif::ProgressStyle::with_template(
                    "{spinner} {elapsed_precise} [{bar:40}] {pos}/{len} poses ({per_sec}, eta {eta})",
                )
                .expect("a valid template")
                .progress_chars("=> "),
            );
            b
        });
        let now = std::time::Instant::now();
        Progress { quiet, bar, started: now, last_line: now }
    }

    fn show(&mut self, event: Event<'_>) {
        let (done, total) = match event {
            // --quiet keeps the warnings only.
            Event::Note(note) if self.quiet && !note.starts_with("warning:") => return,
            Event::Note(note) => return eprintln!("musclewrap: {note}"),
            Event::Progress { done, total } => (done, total),
        };
        if let Some(b) = &self.bar {
            if self.started.elapsed().as_secs_f64() > 1.0 {
                if let Some(t) = total {
                    b.set_length(t as u64);
                }
                b.set_position(done as u64);
            }
        } else if !self.quiet && self.last_line.elapsed().as_secs() >= 5 {
            self.last_line = std::time::Instant::now();
            match total {
                Some(t) => eprintln!("musclewrap: {done} of {t} poses ({:.0}%)", 100.0 * done as f64 / t.max(1) as f64),
                None => eprintln!("musclewrap: {done} poses"),
            }
        }
    }

    fn finish(self) {
        if let Some(b) = self.bar {
            b.finish_and_clear();
        }
    }
}

/// The closing table, and the check's failures on standard error.
fn print_report(report: &SweepReport, model: &Model, model_source: &str, out: &std::path::Path) {
    let evals = report.poses * report.lines;
    println!("model        {} ({model_source})", model.name);
    println!("poses        {}", report.poses);
    println!("lines        {}", report.lines);
    println!("evaluations  {evals}");
    println!("time         {:.3} s", report.seconds);
    println!("evals/s      {:.3e}", evals as f64 / report.seconds.max(1e-9));
    println!("adapter      {}", report.adapter);
    print_check_and_files(&report.check, model, out, &report.summary);
}

/// The closing table's last rows (the check, the folder, the plots), and the check's failures
/// on standard error: a sweep's and a merge's.
pub fn print_check_and_files(c: &CheckStats, model: &Model, out: &std::path::Path, summary: &serde_json::Value) {
    let check = if c.samples == 0 {
        "off".to_string()
    } else {
        format!(
            "{} samples, max |dL| {:.3e}, median {:.3e} {}, {} near-threshold flips, {} failures",
            c.samples,
            c.max_error,
            c.median_error,
            model.units.as_str(),
            c.near_threshold,
            c.failures
        )
    };
    println!("check        {check}");
    println!("files        {}", out.display());
    println!("{}", summary["plots"].as_str().unwrap_or(""));
    for e in &c.examples {
        eprintln!("musclewrap: check failed: {e}");
    }
}
