//! `musclewrap import`: an OpenSim model (.osim) to musclewrap's model file (TOML), which
//! evaluates as the .osim does at every pose (it has no `[sweep]`: an .osim has none); with
//! `--compare`, how its paths compare with OpenSim's own answers.

use std::process::ExitCode;
use std::time::Instant;

use crate::compare::{compare, Comparison, Reference, SAME};
use crate::error::Result;
use crate::model::{file, osim};
use crate::output::files::write_atomic;

/// Arguments of `musclewrap import`.
#[derive(clap::Args)]
pub struct Args {
    /// The OpenSim model (.osim, OpenSim 3.3 to 4.6).
    pub model: std::path::PathBuf,
    /// Where to write the model file (TOML); nothing is written without it.
    #[arg(long, value_name = "FILE")]
    pub out: Option<std::path::PathBuf>,
    /// Compare the model's paths with OpenSim's own answers in FILE (written by
    /// tools/opensim_reference.py) and print the report.
    #[arg(long, value_name = "FILE")]
    pub compare: Option<std::path::PathBuf>,
    /// Wrap objects musclewrap cannot wrap are left out of the paths that name them (a note
    /// each) instead of refusing the model.
    #[arg(long)]
    pub skip_unsupported: bool,
}

/// Reads the model, builds it, writes the TOML and prints what it holds.
pub fn run(args: &Args) -> Result<ExitCode> {
    let start = Instant::now();
    let options = osim::Options { skip_unsupported: args.skip_unsupported };
    let (model, import) = osim::load(&args.model, options)?;
    let seconds = start.elapsed().as_secs_f64();
    for note in &import.notes {
        eprintln!("note: {note}");
    }
    for d in &import.differences {
        eprintln!("differs from OpenSim: {d}");
    }
    let lines = model.lines();
    let wraps = lines.iter().filter(|l| !l.wraps.is_empty()).count();
    let mut kinds: Vec<(&str, usize)> = Vec::new();
    for o in &model.obstacles {
        match kinds.iter_mut().find(|(k, _)| *k == o.kind()) {
            Some((_, n)) => *n += 1,
            None => kinds.push((o.kind(), 1)),
        }
    }
    println!("model        {} ({})", model.name, args.model.display());
    println!("read in      {:.3} s", seconds);
    println!("bodies       {}", model.bodies.len());
    println!("coordinates  {} ({})", model.coordinates.len(), names(model.coordinates.iter().map(|c| c.name.as_str())));
    println!(
        "obstacles    {} ({})",
        model.obstacles.len(),
        kinds.iter().map(|(k, n)| format!("{n} {k}")).collect::<Vec<_>>().join(", ")
    );
    println!("paths        {} ({wraps} with wraps that find their own segments)", lines.len());
    if let Some(out) = &args.out {
        let header = format!(
            "musclewrap's model file, written by `musclewrap import` from {}.\nAngles in radians, lengths in {}; docs/model-format.md says what each table means.",
            args.model.display(),
            model.units.as_str()
        );
        write_atomic(out, file::to_toml(&import.raw, &header)?.as_bytes())?;
        println!("written      {}", out.display());
    }
    if let Some(path) = &args.compare {
        let reference = Reference::load(path)?;
        print_comparison(&compare(&model, &reference)?, path);
    }
    Ok(ExitCode::SUCCESS)
}

/// The comparison as a table: each group's agreement, then every category's count.
fn print_comparison(c: &Comparison, path: &std::path::Path) {
    println!();
    println!("compared with {} ({}): {} poses", path.display(), c.opensim, c.poses);
    println!(
        "{:<28} {:>5} {:>7} {:>7} {:>9} {:>9} {:>9} {:>9} {:>10} {:>10}",
        "group", "paths", "p-poses", "agreed", "<=1e-9", "<=1e-6", "not long", "median", "max |d|", "max |dMA|"
    );
    for g in &c.groups {
        let max = g.agreed.iter().fold(0.0f64, |a, d| a.max(d.abs()));
        println!(
            "{:<28} {:>5} {:>7} {:>7} {:>9.4} {:>9.4} {:>9.4} {:>9.1e} {:>10.2e} {:>10.2e}",
            g.name,
            g.paths,
            g.path_poses,
            g.agreed.len(),
            g.within(SAME),
            g.within(1e-6),
            g.not_longer(),
            g.quantile(0.5),
            max,
            g.straight_moment_arm.max(g.wrapped_moment_arm)
        );
    }
    if c.groups.iter().any(|g| g.straight_moment_arm_fd > 0.0 || g.wrapped_moment_arm_fd > 0.0) {
        println!();
        println!(
            "{:<28} {:>16} {:>16} {:>16} {:>16}",
            "moment arms", "straight: MA", "straight: -dL/dq", "wrapped: MA", "wrapped: -dL/dq"
        );
        for g in &c.groups {
            println!(
                "{:<28} {:>16.2e} {:>16.2e} {:>16.2e} {:>16.2e}",
                g.name, g.straight_moment_arm, g.straight_moment_arm_fd, g.wrapped_moment_arm, g.wrapped_moment_arm_fd
            );
        }
        println!("  the largest |musclewrap - OpenSim| of computeMomentArm (MA) and of -dL/dq by OpenSim's own central differences");
    }
    println!("  agreed: both straight, or both wrapping the same objects on the same sides; d = (OpenSim - musclewrap) / OpenSim");
    println!("  not long: the fraction of agreed path-poses where musclewrap is not longer than OpenSim beyond 1e-5");
    println!();
    println!("{:<72} {:<28} {:>7}", "category", "group", "count");
    for ((category, group), n) in &c.categories {
        println!("{:<72} {:<28} {:>7}", category.describe(), group, n);
    }
    for (category, (path, pose, theirs, ours)) in &c.examples {
        println!("  e.g. {}: {path} at pose {pose}: OpenSim {theirs:.6}, musclewrap {ours:.6}", category.describe());
    }
}

/// Up to eight names, then how many more.
fn names<'a>(all: impl Iterator<Item = &'a str>) -> String {
    let all: Vec<&str> = all.collect();
    match all.len() {
        n if n <= 8 => all.join(" "),
        n => format!("{} … and {} more", all[..8].join(" "), n - 8),
    }
}
