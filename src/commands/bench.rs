//! `musclewrap bench`: the same work on the CPU (one thread, all threads) and the GPU; a table,
//! the iteration counts of the root solves, and `bench.json`.

use std::process::ExitCode;

use super::load_model;
use crate::bench;
use crate::error::Result;
use crate::output::files::{check_writable, write_atomic};

/// Arguments of `musclewrap bench`.
#[derive(clap::Args)]
pub struct Args {
    /// Evaluations per repetition (the double and capped cylinders and the whole model take a
    /// tenth).
    #[arg(long, default_value_t = 1_000_000)]
    pub evals: usize,
    /// The whole-model workload: a model file or `k2_shoulder` / `garner_elbow`.
    #[arg(long, default_value = "k2_shoulder")]
    pub model: String,
    /// Where bench.json goes.
    #[arg(long, default_value = ".")]
    pub out: std::path::PathBuf,
    /// Timed repetitions per path (after one warm-up).
    #[arg(long, default_value_t = 5)]
    pub reps: usize,
    /// Only these workloads, comma-separated: straight, sphere, cylinder, double_cylinder,
    /// capped_cylinder, cylinder_moment_arms (the cylinder lines with moment arms about every
    /// coordinate), kernel_lines (the model's lines that have a GPU kernel), sweep (the whole
    /// model), ellipsoid (the model's ellipsoid wraps alone, in sweep order), ellipsoid_cold
    /// (the same, shuffled); all when absent.
    #[arg(long, value_delimiter = ',')]
    pub workloads: Vec<String>,
}

/// Runs the workloads and prints the table.
pub fn run(args: &Args) -> Result<ExitCode> {
    let (m, _) = load_model(&args.model, Default::default())?;
    check_writable(&args.out)?;
    let model = args.model.as_str();
    let name = std::path::Path::new(model).file_stem().map_or(model.to_string(), |s| s.to_string_lossy().to_string());
    let reps = args.reps.max(1);
    let report = bench::run(args.evals, reps, &m, &name, &args.workloads, |r| {
        eprintln!("musclewrap: {} on {}: {:.1} ns/eval", r.workload, r.path, r.ns_per_eval());
    })?;
    for note in &report.notes {
        eprintln!("musclewrap: {note}");
    }
    println!("adapter: {}", report.adapter.as_deref().unwrap_or("none (GPU rows omitted)"));
    println!("cpu threads: {}", rayon::current_num_threads());
    print!("{}", bench::table(&report.rows));
    println!(
        "  the double and capped cylinders and the whole-model sweep run a tenth of --evals (their iterative solves take \
         10-1000 times longer an evaluation), the ellipsoid wraps a hundredth (an evaluation is one wrap); vs 1 thread: \
         the same work on one thread, side by side in this run"
    );
    let slower = report.rows.iter().filter(|r| r.path == "cpu-2-threads").any(|r| {
        report
            .rows
            .iter()
            .any(|o| o.workload == r.workload && o.path == "cpu-1-thread" && o.ns_per_eval() < r.ns_per_eval())
    });
    if slower {
        println!(
            "  two threads were slower than one for a workload here: on a machine of two cores the other work on it (or \
             a chunk too small to share) takes the second; compare repeated runs (BENCHMARKS.md)"
        );
    }
    if !report.iterations.is_empty() {
        println!("\nroot solves (f64 reference, same poses):");
        print!("{}", bench::iterations_table(&report.iterations));
        println!(
            "  not converged: solves that stopped short of their tolerance, whose answers carry the flag (flags.npy bit 4); \
             the synthetic double cylinder's are past ±120° of its hinge, where its two cylinders overlap (README)"
        );
    }
    if let Some(p) = bench::peak_memory() {
        println!("peak memory: {:.1} MiB", p as f64 / 1048576.0);
    }
    let json = bench::json(&report, reps);
    let path = args.out.join("bench.json");
    write_atomic(&path, serde_json::to_string_pretty(&json).expect("JSON").as_bytes())?;
    println!("wrote {}", path.display());
    Ok(ExitCode::SUCCESS)
}
