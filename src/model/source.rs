//! What a MODEL argument names, by the one rule the command line and the Python module read
//! it by, and the model made from it: an embedded model's name first ([`EMBEDDED`]); a path
//! with the `.osim` extension is OpenSim's; any other path is a model file (TOML); a path that
//! is not there and has no extension is taken for a misspelt embedded name.

use std::path::Path;

use super::{file, osim, Model};
use crate::error::{Error, Result};

/// The models built into the binary.
pub const EMBEDDED: [&str; 2] = ["k2_shoulder", "garner_elbow"];

/// What a MODEL argument names.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ModelKind {
    /// One of [`EMBEDDED`].
    Embedded,
    /// musclewrap's model file.
    Toml,
    /// OpenSim's model file.
    Osim,
}

impl ModelKind {
    /// What `name` names; `field` labels the error for a name that is neither a file nor an
    /// embedded model.
    pub fn of(name: &str, field: &str) -> Result<ModelKind> {
        let path = Path::new(name);
        if EMBEDDED.contains(&name) {
            return Ok(ModelKind::Embedded);
        }
        if !path.exists() && path.extension().is_none() {
            return Err(not_embedded(field, name));
        }
        let osim = path.extension().is_some_and(|e| e.eq_ignore_ascii_case("osim"));
        Ok(if osim { ModelKind::Osim } else { ModelKind::Toml })
    }

    /// `embedded`, `toml` or `osim`.
    pub fn as_str(self) -> &'static str {
        match self {
            ModelKind::Embedded => "embedded",
            ModelKind::Toml => "toml",
            ModelKind::Osim => "osim",
        }
    }

    /// The kind [`ModelKind::as_str`] gives as `text`.
    pub fn parse(text: &str) -> Option<ModelKind> {
        [ModelKind::Embedded, ModelKind::Toml, ModelKind::Osim].into_iter().find(|k| k.as_str() == text)
    }
}

fn not_embedded(field: &str, name: &str) -> Error {
    let reason = format!("neither a model file nor an embedded model (the embedded ones: {})", EMBEDDED.join(", "));
    Error::invalid(field, name, reason)
}

/// A model as loaded, with what it was made from and what the OpenSim reader said of it.
pub struct Loaded {
    /// The model.
    pub model: Model,
    /// What its name named.
    pub kind: ModelKind,
    /// A file's text (empty for an embedded model), from which it can be made again.
    pub text: String,
    /// What the OpenSim reader noted: elements left out, assumptions made.
    pub notes: Vec<String>,
    /// Where OpenSim's own answer would differ, by design.
    pub differences: Vec<String>,
}

/// The model `name` names ([`ModelKind::of`], `field` labelling its error), a file read whole.
pub fn load_named(name: &str, field: &str, options: osim::Options) -> Result<Loaded> {
    let kind = ModelKind::of(name, field)?;
    let text = match kind {
        ModelKind::Embedded => String::new(),
        _ => std::fs::read_to_string(name).map_err(|source| Error::Io { path: name.to_string(), source })?,
    };
    from_text(kind, name, text, options)
}

/// The model of `kind` from `text` (a file's; for an embedded model, `source` is its name and
/// the text is empty); `source` names it in errors.
pub fn from_text(kind: ModelKind, source: &str, text: String, options: osim::Options) -> Result<Loaded> {
    let (model, notes, differences) = match kind {
        ModelKind::Embedded => match source {
            "k2_shoulder" => (file::k2_shoulder()?, Vec::new(), Vec::new()),
            "garner_elbow" => (file::garner_elbow()?, Vec::new(), Vec::new()),
            other => return Err(not_embedded("name", other)),
        },
        ModelKind::Toml => (file::from_str(&text, source)?, Vec::new(), Vec::new()),
        ModelKind::Osim => {
            let (model, import) = osim::from_str(&text, source, options)?;
            (model, import.notes, import.differences)
        }
    };
    Ok(Loaded { model, kind, text, notes, differences })
}
