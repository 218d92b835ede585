//! The command line's commands: each a thin run over the library that reads its arguments,
//! calls the library, and prints what came back. The only code of the crate that prints.

pub mod bench;
pub mod eval;
pub mod fit;
pub mod info;
pub mod inspect;
pub mod sweep;

use crate::error::Result;
use crate::model::{file, Model};

/// A model by name: `k2_shoulder` or `garner_elbow` (embedded), else a file; with the label the
/// reports give it.
pub fn load_model(name: &str) -> Result<(Model, String)> {
    match name {
        "k2_shoulder" => Ok((file::k2_shoulder()?, "embedded k2_shoulder".into())),
        "garner_elbow" => Ok((file::garner_elbow()?, "embedded garner_elbow".into())),
        path => Ok((file::load(std::path::Path::new(path))?, path.to_string())),
    }
}
