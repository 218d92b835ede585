//! Files written whole or not at all. Each file of a run is written under a temporary name,
//! `NAME.partial` ([`Partial`], [`write_partial`]), and all are renamed into place together when
//! the run has written every one ([`commit_all`]; a lone file: [`write_atomic`]); a run removes
//! the previous run's files from its folder before it writes anything ([`remove_previous_run`]),
//! so that a run that fails or is killed leaves nothing that looks complete.

use std::path::{Path, PathBuf};

use crate::error::{Error, Result};

/// A file being written under its temporary name, removed when dropped unless committed.
#[derive(Debug)]
pub struct Partial {
    path: PathBuf,
    partial: PathBuf,
    committed: bool,
}

impl Partial {
    /// The file `path`, to be written as `path.partial` first.
    pub fn new(path: &Path) -> Partial {
        let mut name = path.file_name().unwrap_or_default().to_os_string();
        name.push(".partial");
        Partial { path: path.to_path_buf(), partial: path.with_file_name(name), committed: false }
    }

    /// The file `path`, written as `partial` first (a name whose extension a writer needs,
    /// as `x.partial.png`).
    pub fn at(path: &Path, partial: &Path) -> Partial {
        Partial { path: path.to_path_buf(), partial: partial.to_path_buf(), committed: false }
    }

    /// Where it is written meanwhile.
    pub fn partial(&self) -> &Path {
        &self.partial
    }

    /// Where it goes when committed.
    pub fn path(&self) -> &Path {
        &self.path
    }

    /// An I/O error about it.
    pub fn error(&self, source: std::io::Error) -> Error {
        Error::Io { path: self.partial.display().to_string(), source }
    }

    /// Renames it into place; returns its path.
    pub fn commit(mut self) -> Result<PathBuf> {
        std::fs::rename(&self.partial, &self.path)
            .map_err(|source| Error::Io { path: self.path.display().to_string(), source })?;
        self.committed = true;
        Ok(self.path.clone())
    }
}

impl Drop for Partial {
    fn drop(&mut self) {
        if !self.committed {
            let _ = std::fs::remove_file(&self.partial);
        }
    }
}

/// Writes a whole small file atomically (temporary name, then rename).
pub fn write_atomic(path: &Path, contents: &[u8]) -> Result<()> {
    write_partial(path, contents)?.commit().map(|_| ())
}

/// Writes a whole small file under its temporary name, to be committed with the others.
pub fn write_partial(path: &Path, contents: &[u8]) -> Result<Partial> {
    let file = Partial::new(path);
    std::fs::write(file.partial(), contents).map_err(|source| file.error(source))?;
    Ok(file)
}

/// Renames every file of a run into place, once all are written; returns their paths. A run
/// killed before this leaves only partial names.
pub fn commit_all(files: Vec<Partial>) -> Result<Vec<PathBuf>> {
    files.into_iter().map(Partial::commit).collect()
}

/// The arrays a sweep may write, in the order its summary lists them.
pub const SWEEP_ARRAYS: [&str; 7] =
    ["lengths.npy", "status.npy", "flags.npy", "moment_arms.npy", "poses.npy", "rhythm.npy", "joint_moment_arms.npy"];

/// A sweep's tables.
pub const SWEEP_TABLES: [&str; 2] = ["lines.csv", "results.csv"];

/// Removes an earlier run's files from `out`: its `summary.json` first (so that an interrupted
/// clean-up never leaves a summary over foreign files), then everything it listed, the fixed
/// names of a sweep and any partial file.
pub fn remove_previous_run(out: &Path) -> Result<()> {
    let summary_path = out.join("summary.json");
    let rm = |p: &Path| -> Result<()> {
        match std::fs::remove_file(p) {
            Err(e) if e.kind() != std::io::ErrorKind::NotFound => {
                Err(Error::Io { path: p.display().to_string(), source: e })
            }
            _ => Ok(()),
        }
    };
    let listed: Vec<String> = std::fs::read_to_string(&summary_path)
        .ok()
        .and_then(|t| serde_json::from_str::<serde_json::Value>(&t).ok())
        .and_then(|v| v["files"].as_array().map(|a| a.iter().filter_map(|f| f.as_str().map(String::from)).collect()))
        .unwrap_or_default();
    rm(&summary_path)?;
    for name in listed.iter().map(String::as_str).chain(SWEEP_ARRAYS).chain(SWEEP_TABLES) {
        // Only plain names inside the output folder.
        if !name.contains('/') && !name.contains('\\') && name != ".." {
            rm(&out.join(name))?;
        }
    }
    if let Ok(entries) = std::fs::read_dir(out) {
        for e in entries.flatten() {
            if e.file_name().to_string_lossy().contains(".partial") {
                rm(&e.path())?;
            }
        }
    }
    Ok(())
}

/// The output directory must be writable: tried before any work starts.
pub fn check_writable(dir: &Path) -> Result<()> {
    std::fs::create_dir_all(dir).map_err(|source| Error::Io { path: dir.display().to_string(), source })?;
    let probe = dir.join(".musclewrap-write-test");
    std::fs::write(&probe, b"").map_err(|source| Error::Io { path: dir.display().to_string(), source })?;
    std::fs::remove_file(&probe).map_err(|source| Error::Io { path: probe.display().to_string(), source })
}
