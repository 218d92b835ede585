//! `musclewrap merge`: the shards of a sweep joined ([`crate::merge`]), with a closing table.

use std::process::ExitCode;

use super::load_model;
use crate::error::Result;
use crate::merge::{read_shards, MergeOptions};
use crate::model::osim;

/// Arguments of `musclewrap merge`.
#[derive(clap::Args)]
pub struct Args {
    /// The shards' output folders (`sweep --shard I/N --out DIR`), in any order.
    #[arg(required = true, value_name = "DIR")]
    pub shards: Vec<std::path::PathBuf>,
    /// The merged folder.
    #[arg(long)]
    pub out: std::path::PathBuf,
    /// The model, where it is not where the shards found it (their MODEL argument, as given,
    /// is loaded by default); it must be the same model.
    #[arg(long)]
    pub model: Option<String>,
    /// Re-evaluate this many random (pose, line) pairs of the whole with the f64 reference
    /// (default: the shards' --check).
    #[arg(long)]
    pub check: Option<usize>,
    /// Print only the closing table and errors.
    #[arg(long)]
    pub quiet: bool,
}

/// Runs the merge; the exit code is non-zero when the check of the whole failed.
pub fn run(args: &Args) -> Result<ExitCode> {
    let shards = read_shards(&args.shards)?;
    let first = &shards[0].record;
    let name = args.model.clone().unwrap_or_else(|| first.model.argument.clone());
    let (model, model_source) = load_model(&name, osim::Options { skip_unsupported: first.model.skip_unsupported })?;
    if !args.quiet {
        let source = match first.source.kind.as_str() {
            "grid" => "a grid".to_string(),
            kind => format!("{kind} {}", first.source.name),
        };
        eprintln!(
            "musclewrap: merging {} shards of {} poses ({source}) into {}",
            shards.len(),
            first.total_poses,
            args.out.display()
        );
    }
    let opts = MergeOptions { out_dir: args.out.clone(), check: args.check, chunk_poses: 16_384 };
    let report = crate::merge::run(&model, &shards, &opts)?;
    println!("model        {} ({model_source})", model.name);
    println!("shards       {}", report.shards);
    println!("poses        {}", report.poses);
    println!("lines        {}", report.lines);
    super::sweep::print_check_and_files(&report.check, &model, &args.out, &report.summary);
    Ok(if report.check.failures == 0 { ExitCode::SUCCESS } else { ExitCode::FAILURE })
}
