//! The one error type of the library. Every message names the field and the value.

/// Everything that can go wrong in musclewrap, with enough context to act on.
#[derive(Debug, thiserror::Error)]
pub enum Error {
    /// The run was interrupted (SIGINT, Ctrl-C) and its files removed.
    #[error("interrupted (Ctrl-C): this run's files are removed, the folder holds none of its results")]
    Interrupted,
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
    /// An OpenSim model file that cannot be read: where in it, which element, what is wrong.
    #[error("{file}:{line}:{column}: {element}: {message}")]
    Osim {
        /// The .osim file.
        file: String,
        /// 1-based line of the element (0: the file as a whole).
        line: u32,
        /// 1-based column.
        column: u32,
        /// The element, e.g. `<WrapTorus name="knee">`.
        element: String,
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
    /// Shards that `musclewrap merge` cannot join: missing, doubled, or of another run.
    #[error("merge: {dir}: {message}")]
    Shard {
        /// The shard's folder (or the shards as a whole).
        dir: String,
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

/// The most characters of an offending value an error echoes: enough to recognise it, and no
/// copy of a huge array in every message.
pub const ECHOED: usize = 200;

impl Error {
    /// Shorthand for [`Error::InvalidInput`]; the value is echoed as text, at most [`ECHOED`]
    /// characters of it.
    pub fn invalid(field: impl Into<String>, value: impl std::fmt::Display, reason: impl Into<String>) -> Self {
        Error::InvalidInput { field: field.into(), value: capped(&value, ECHOED), reason: reason.into() }
    }
}

/// `value` as text, cut after `max` characters (marked "…"): the formatting stops there.
pub fn capped(value: &impl std::fmt::Display, max: usize) -> String {
    use std::fmt::Write;
    struct Capped {
        text: String,
        left: usize,
    }
    impl Write for Capped {
        fn write_str(&mut self, s: &str) -> std::fmt::Result {
            for c in s.chars() {
                if self.left == 0 {
                    return Err(std::fmt::Error);
                }
                self.text.push(c);
                self.left -= 1;
            }
            Ok(())
        }
    }
    let mut w = Capped { text: String::new(), left: max };
    if write!(w, "{value}").is_err() {
        w.text.push('…');
    }
    w.text
}

/// The library's result type.
pub type Result<T, E = Error> = std::result::Result<T, E>;

#[cfg(test)]
mod tests {
    #[test]
    fn echoed_values_are_capped() {
        let long = "x".repeat(10_000);
        let Error::InvalidInput { value, .. } = super::Error::invalid("f", &long, "r") else { unreachable!() };
        assert_eq!(value.chars().count(), super::ECHOED + 1);
        assert!(value.ends_with('…'));
        assert_eq!(super::capped(&12.5, 10), "12.5");
    }
    use super::Error;
}
