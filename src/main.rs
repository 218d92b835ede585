//! The musclewrap command line: clap, then a command of [`musclewrap::commands`].

use std::process::ExitCode;

use clap::{Parser, Subcommand};
use musclewrap::commands::{bench, eval, fit, import, info, inspect, merge, sweep};

#[derive(Parser)]
#[command(name = "musclewrap", version, about = "Muscle paths wrapping over bones (Garner & Pandy obstacle sets)")]
struct Cli {
    #[command(subcommand)]
    command: Command,
}

#[derive(Subcommand)]
enum Command {
    /// Evaluate JSON Lines cases (one obstacle set and P, S per line) and write one result a line.
    Eval(eval::Args),
    /// Sweep a model through a range of motion: every line of every muscle at every pose,
    /// lengths, status and moment arms to .npy, tables to CSV, a summary, plots and a check.
    Sweep(sweep::Args),
    /// Join the shards of a sweep (`sweep --shard I/N`, one a task of a cluster's job array) into
    /// the folder one sweep over all the poses writes: the same arrays, byte for byte, with the
    /// check, summary and plots of the whole.
    Merge(merge::Args),
    /// Print every line of a model at one pose: its points in the root frame, and each obstacle's
    /// bounding points in that obstacle's frame, with the path's length and status (JSON Lines).
    Inspect(inspect::Args),
    /// Time the same work on the CPU (1 thread, all threads) and the GPU: lines of each obstacle
    /// set, a model's lines that have a GPU kernel and its whole sweep; prints a table and writes
    /// bench.json.
    Bench(bench::Args),
    /// Read an OpenSim model (.osim) and write musclewrap's model file (TOML) of it.
    Import(import::Args),
    /// Fit a plane, sphere, ellipsoid, cylinder or polynomial line to digitised points (van der
    /// Helm, Appendices A-E); prints the parameters, the mean residual and a TOML snippet.
    Fit(fit::Args),
    /// List the GPU adapters wgpu sees, the one musclewrap would choose and its limits.
    Info,
}

fn main() -> ExitCode {
    let outcome = match Cli::parse().command {
        Command::Eval(args) => eval::run(&args),
        Command::Sweep(args) => sweep::run(&args),
        Command::Merge(args) => merge::run(&args),
        Command::Inspect(args) => inspect::run(&args),
        Command::Bench(args) => bench::run(&args),
        Command::Fit(args) => fit::run(&args),
        Command::Import(args) => import::run(&args),
        Command::Info => info::run(),
    };
    match outcome {
        Ok(code) => code,
        Err(e) => {
            eprintln!("musclewrap: {e}");
            match e {
                // 128 + SIGINT, as a shell reports a process the signal ended.
                musclewrap::error::Error::Interrupted => ExitCode::from(130),
                _ => ExitCode::FAILURE,
            }
        }
    }
}
