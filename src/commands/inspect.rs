//! `musclewrap inspect`: every line of a model at one pose, as JSON Lines on standard output.

use std::io::{BufWriter, Write};
use std::process::ExitCode;

use super::load_model;
use crate::error::{Error, Result};
use crate::kinematics::{complete_pose, PoseRule};
use crate::output::inspect::inspect;

/// Arguments of `musclewrap inspect`.
#[derive(clap::Args)]
pub struct Args {
    /// A model file (TOML), or `k2_shoulder` / `garner_elbow`.
    #[arg(default_value = "k2_shoulder")]
    pub model: String,
    /// A coordinate's value in degrees (repeat); the others at their defaults.
    #[arg(long = "set", value_name = "NAME=DEGREES")]
    pub set: Vec<String>,
}

/// Prints every line at the pose the `--set` values give.
pub fn run(args: &Args) -> Result<ExitCode> {
    let (model, _) = load_model(&args.model, Default::default())?;
    let mut q = model.default_pose();
    let mut given = Vec::new();
    for s in &args.set {
        let bad = |m: &str| Error::Poses { source_name: "--set".into(), message: format!("{s}: {m}") };
        let (name, value) = s.split_once('=').ok_or_else(|| bad("expected NAME=DEGREES"))?;
        let c = model.coordinate(name.trim()).ok_or_else(|| bad("unknown coordinate"))?;
        let v: f64 =
            value.trim().parse().ok().filter(|v: &f64| v.is_finite()).ok_or_else(|| bad("not a finite number"))?;
        q[c] = model.coordinates[c].from_file(v);
        given.push(c);
    }
    // Locked coordinates, the rhythm and the couplers, as a sweep takes them.
    complete_pose(&model, &PoseRule::new(&model, &given), &mut q);
    let mut out = BufWriter::new(std::io::stdout().lock());
    for value in inspect(&model, &q) {
        writeln!(out, "{value}").map_err(|source| Error::Io { path: "stdout".into(), source })?;
    }
    out.flush().map_err(|source| Error::Io { path: "stdout".into(), source })?;
    Ok(ExitCode::SUCCESS)
}
