//! The one error type of the library. Every message names the field and the value.

/// Everything that can go wrong in musclewrap, with enough context to act on.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// A number or vector that cannot describe the geometry (NaN, zero radius, ...).
    #[error("{field} = {value}: {reason}")]
    InvalidInput {
        /// Where the value came from, e.g. `obstacle.radius` or `p[2]`.
        field: String,
        /// The offending value as written.
        value: String,
        /// Why it is rejected.
        reason: String,
    },
    /// A line of a JSON Lines case file that could not be read.
    #[error("line {line}: {message}")]
    Parse {
        /// 1-based line number in the input.
        line: usize,
        /// What the parser said.
        message: String,
    },
    /// A model file (or embedded model) that does not describe a valid model.
    #[error("{file}: {table}: {field}: {message}")]
    Model {
        /// The file, or `<embedded k2_shoulder>` for a model built into the binary.
        file: String,
        /// The table, e.g. `muscle "deltoid"` or `body "scapula"`.
        table: String,
        /// The field within the table, e.g. `joint.axis`.
        field: String,
        /// What is wrong, with the value.
        message: String,
    },
    /// A pose batch that cannot be produced (unknown coordinate, bad grid, bad pose file).
    #[error("{source_name}: {message}")]
    Poses {
        /// Where the poses came from: `--grid`, a file name, ...
        source_name: String,
        /// What is wrong.
        message: String,
    },
    /// The GPU could not do what was asked (no device, a kernel that does not compile, ...).
    #[error("GPU: {0}")]
    Gpu(String),
    /// A plot that could not be drawn.
    #[error("plot: {0}")]
    Plot(String),
    /// A file that could not be read or written.
    #[error("{path}: {source}")]
    Io {
        /// The file.
        path: String,
        /// The operating system's reason.
        #[source]
        source: std::io::Error,
    },
}

impl Error {
    /// Shorthand for [`Error::InvalidInput`].
    pub fn invalid(field: impl Into<String>, value: impl ToString, reason: impl Into<String>) -> Self {
        Error::InvalidInput { field: field.into(), value: value.to_string(), reason: reason.into() }
    }
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;
