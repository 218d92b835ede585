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
use crate::model::{file, osim, Model};

/// A model by name: `k2_shoulder` or `garner_elbow` (embedded), else a file, TOML or OpenSim's
/// .osim; with the label the reports give it. What the OpenSim reader noted is printed.
pub fn load_model(name: &str, options: osim::Options) -> Result<(Model, String)> {
    match name {
        "k2_shoulder" => Ok((file::k2_shoulder()?, "embedded k2_shoulder".into())),
        "garner_elbow" => Ok((file::garner_elbow()?, "embedded garner_elbow".into())),
        path if is_osim(path) => {
            let (model, import) = osim::load(std::path::Path::new(path), options)?;
            for note in &import.notes {
                eprintln!("note: {note}");
            }
            for d in &import.differences {
                eprintln!("differs from OpenSim: {d}");
            }
            Ok((model, path.to_string()))
        }
        path if !std::path::Path::new(path).exists() && std::path::Path::new(path).extension().is_none() => {
            Err(crate::error::Error::invalid(
                "MODEL",
                path,
                "neither a model file nor an embedded model (the embedded ones: k2_shoulder, garner_elbow)",
            ))
        }
        path => Ok((file::load(std::path::Path::new(path))?, path.to_string())),
    }
}

/// Whether a model file is OpenSim's (by its extension, `.osim`).
pub fn is_osim(path: &str) -> bool {
    std::path::Path::new(path).extension().is_some_and(|e| e.eq_ignore_ascii_case("osim"))
}
