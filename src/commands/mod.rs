//! The command line's commands: each a thin run over the library that reads its arguments,
//! calls the library, and prints what came back. The only code of the crate that prints.

pub mod bench;
pub mod eval;
pub mod fit;
pub mod import;
pub mod info;
pub mod inspect;
pub mod merge;
pub mod sweep;

use crate::error::Result;
use crate::model::{osim, source, Model};

/// A model by name: `k2_shoulder` or `garner_elbow` (embedded), else a file, TOML or OpenSim's
/// .osim ([`source::ModelKind::of`]); with the label the reports give it. What the OpenSim
/// reader noted is printed.
pub fn load_model(name: &str, options: osim::Options) -> Result<(Model, String)> {
    let loaded = source::load_named(name, "MODEL", options)?;
    for note in &loaded.notes {
        eprintln!("note: {note}");
    }
    for d in &loaded.differences {
        eprintln!("differs from OpenSim: {d}");
    }
    let label = match loaded.kind {
        source::ModelKind::Embedded => format!("embedded {name}"),
        _ => name.to_string(),
    };
    Ok((loaded.model, label))
}
