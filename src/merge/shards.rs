//! The shards a merge is given: each folder's `summary.json` read, and the set checked before
//! anything is written: one run's shards (the same model, pose source, settings and count),
//! each index once, none missing, their ranges tiling the source in order.

use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::error::{Error, Result};
use crate::model::Model;
use crate::output::arrays::RHYTHM_COLUMNS;
use crate::output::csv::lines_csv;
use crate::output::files::{SWEEP_ARRAYS, SWEEP_TABLES};
use crate::output::npy::check_npy;
use crate::output::shard::ShardRecord;
use crate::poses::{grid_fingerprint, Shard};

/// A finished shard: its folder, what its summary says of it, and the summary itself.
pub struct ShardDir {
    /// The folder.
    pub dir: PathBuf,
    /// Its `"shard"` section.
    pub record: ShardRecord,
    /// Its whole summary.json.
    pub summary: Value,
}

impl ShardDir {
    /// The shard as `I/N`.
    pub fn shard(&self) -> Shard {
        Shard { index: self.record.index, count: self.record.count }
    }

    /// An error about this shard.
    pub fn error(&self, message: impl Into<String>) -> Error {
        Error::Shard { dir: self.dir.display().to_string(), message: message.into() }
    }

    /// The names of the files it wrote.
    pub fn files(&self) -> Vec<String> {
        self.summary["files"].as_array().map_or_else(Vec::new, |a| {
            a.iter().filter_map(|f| f.as_str().map(String::from)).filter(|f| f != "summary.json").collect()
        })
    }
}

/// Reads one shard's folder.
fn read_one(dir: &Path) -> Result<ShardDir> {
    let err = |message: String| Error::Shard { dir: dir.display().to_string(), message };
    let path = dir.join("summary.json");
    let text = match std::fs::read_to_string(&path) {
        Ok(t) => t,
        Err(e) if e.kind() == std::io::ErrorKind::NotFound => {
            return Err(err(
                "no summary.json: not a finished shard (a sweep writes its summary last, once every file is in place: did its job fail, or is it still running?)".into(),
            ))
        }
        Err(source) => return Err(Error::Io { path: path.display().to_string(), source }),
    };
    let summary: Value = serde_json::from_str(&text).map_err(|e| err(format!("summary.json: {e}")))?;
    if !summary.is_object() {
        return Err(err("summary.json is not a sweep's summary (not a JSON object)".into()));
    }
    let Some(section) = summary.get("shard").filter(|s| !s.is_null()) else {
        return Err(err("a whole sweep's output, not a shard's (sweep --shard I/N writes shards)".into()));
    };
    let record: ShardRecord =
        serde_json::from_value(section.clone()).map_err(|e| err(format!("summary.json: \"shard\": {e}")))?;
    if record.index >= record.count {
        let reason =
            format!("shard {} of {}: shards count from 0 to {}", record.index, record.count, record.count.max(1) - 1);
        return Err(err(format!("summary.json: \"shard\": {reason}")));
    }
    Ok(ShardDir { dir: dir.to_path_buf(), record, summary })
}

/// Reads the shards in `dirs` and checks that they are one run's, complete and
/// non-overlapping; returns them in shard order. A missing, doubled or foreign shard is an
/// error naming it.
pub fn read_shards(dirs: &[PathBuf]) -> Result<Vec<ShardDir>> {
    let mut shards = dirs.iter().map(|d| read_one(d)).collect::<Result<Vec<_>>>()?;
    let Some(first) = shards.first() else {
        return Err(Error::Shard { dir: "merge".into(), message: "no shards given".into() });
    };
    for s in &shards[1..] {
        if let Some(why) = foreign(first, s) {
            return Err(s.error(format!("not a shard of the same run as {}: {why}", first.dir.display())));
        }
    }
    shards.sort_by_key(|s| s.record.index);
    for w in shards.windows(2) {
        if w[0].record.index == w[1].record.index {
            return Err(w[1].error(format!("shard {} again: {} holds it too", w[1].shard(), w[0].dir.display())));
        }
    }
    let count = shards[0].record.count;
    let missing: Vec<String> =
        (0..count).filter(|i| !shards.iter().any(|s| s.record.index == *i)).map(|i| format!("{i}/{count}")).collect();
    if !missing.is_empty() {
        let given: Vec<String> = shards.iter().map(|s| format!("{} in {}", s.shard(), s.dir.display())).collect();
        return Err(Error::Shard {
            dir: "the shards".into(),
            message: format!(
                "{} of {count} missing: {} (given: {})",
                if missing.len() == 1 { "a shard".to_string() } else { format!("{} shards", missing.len()) },
                missing.join(", "),
                given.join(", ")
            ),
        });
    }
    for s in &shards {
        let r = &s.record;
        let expected = s.shard().range(r.total_poses);
        if r.first_pose != expected.start || r.poses != expected.len() {
            return Err(s.error(format!(
                "holds poses {}..{}, but shard {} of {} poses is poses {}..{}",
                r.first_pose,
                r.first_pose + r.poses,
                s.shard(),
                r.total_poses,
                expected.start,
                expected.end
            )));
        }
    }
    Ok(shards)
}

/// Why `b` is not a shard of `a`'s run, if it is not.
fn foreign(a: &ShardDir, b: &ShardDir) -> Option<String> {
    let (x, y) = (&a.record, &b.record);
    if x.version != y.version {
        return Some(format!("musclewrap {} against {}", y.version, x.version));
    }
    if x.count != y.count {
        return Some(format!("one of {} shards against {}", y.count, x.count));
    }
    if x.model.fingerprint != y.model.fingerprint {
        return Some(format!(
            "another model ({} against {}: fingerprints {} and {})",
            y.model.argument, x.model.argument, y.model.fingerprint, x.model.fingerprint
        ));
    }
    let (s, t) = (&x.source, &y.source);
    if s.kind != t.kind || s.fingerprint != t.fingerprint || s.renames != t.renames || x.total_poses != y.total_poses {
        return Some(format!(
            "another pose source ({} {}, {} poses, fingerprint {}, against {} {}, {} poses, fingerprint {})",
            t.kind, t.name, y.total_poses, t.fingerprint, s.kind, s.name, x.total_poses, s.fingerprint
        ));
    }
    if let Some(d) = y.settings.difference(&x.settings) {
        return Some(format!("other settings: {d}"));
    }
    if x.swept != y.swept {
        return Some("moment arms about other coordinates".into());
    }
    if a.summary["line_devices"] != b.summary["line_devices"] {
        return Some(format!(
            "its lines ran on other devices ({} against {}: lengths would be float32 in one, float64 in the other; run every shard with the same --device gpu or cpu)",
            b.summary["adapter"], a.summary["adapter"]
        ));
    }
    None
}

/// What the merge joins, checked before anything is written.
pub struct Checked {
    /// The files every shard wrote but summary.json, in the summaries' order.
    pub files: Vec<String>,
    /// For each line, whether it ran on the GPU.
    pub on_gpu: Vec<bool>,
    /// lines.csv, as every shard wrote it.
    pub lines_csv: String,
}

/// The files a sweep always writes.
const ALWAYS: [&str; 6] = ["lines.csv", "lengths.npy", "status.npy", "flags.npy", "moment_arms.npy", "poses.npy"];

/// Whether `a` and `b` are one folder.
fn same_dir(a: &Path, b: &Path) -> bool {
    matches!((a.canonicalize(), b.canonicalize()), (Ok(x), Ok(y)) if x == y)
}

/// Checks that the shards (as [`read_shards`] returns them) are of `model` and that every file
/// they wrote joins: each array's rows the shard's poses, its shape and dtype the model's, every
/// results.csv whole, lines.csv the model's; and that `out` is none of their folders.
pub fn check_against(model: &Model, shards: &[ShardDir], out: &Path) -> Result<Checked> {
    let first = &shards[0];
    let r = &first.record;
    if model.fingerprint() != r.model.fingerprint {
        return Err(first.error(format!(
            "the model {} as loaded now is not the one the shards ran (fingerprint {} against {}): has its file changed since?",
            r.model.argument,
            model.fingerprint(),
            r.model.fingerprint
        )));
    }
    let (n, lines) = (model.coordinates.len(), model.lines());
    if let Some(c) = r.swept.iter().find(|&&c| c >= n) {
        return Err(first.error(format!("summary.json: \"shard\": swept coordinate {c} of a model of {n}")));
    }
    let devices = first.summary["line_devices"].as_array().filter(|d| d.len() == lines.len());
    let on_gpu: Vec<bool> = devices
        .ok_or_else(|| {
            first.error(format!("summary.json: \"line_devices\" does not name the devices of {} lines", lines.len()))
        })?
        .iter()
        .map(|d| d == "gpu")
        .collect();
    let files = first.files();
    let known = |f: &String| SWEEP_ARRAYS.contains(&f.as_str()) || SWEEP_TABLES.contains(&f.as_str());
    let missing: Vec<&str> = ALWAYS.iter().copied().filter(|a| !files.iter().any(|f| f == a)).collect();
    let unknown: Vec<&String> = files.iter().filter(|f| !known(f)).collect();
    if !missing.is_empty() || !unknown.is_empty() {
        return Err(first.error(format!(
            "summary.json lists files {files:?}: not a sweep's (missing {missing:?}, not a sweep's own {unknown:?})"
        )));
    }
    let table = lines_csv(model, &lines);
    let header = results_header(first)?;
    for s in shards {
        if same_dir(&s.dir, out) {
            return Err(s.error("is also the --out folder: a merge writes into a folder of its own"));
        }
        check_grid(model, s)?;
        if s.files() != files {
            return Err(s.error(format!("wrote {:?}, but {} wrote {files:?}", s.files(), first.dir.display())));
        }
        let path = s.dir.join("lines.csv");
        let text = std::fs::read(&path).map_err(|source| Error::Io { path: path.display().to_string(), source })?;
        if text != table.as_bytes() {
            return Err(s.error("lines.csv is not the model's lines (as the sweep of this model writes them)"));
        }
        for name in files.iter().filter(|f| f.ends_with(".npy")) {
            check_array(model, s, name, &on_gpu)?;
        }
        if files.iter().any(|f| f == "results.csv") {
            check_results(s, header.as_deref().unwrap_or_default(), lines.len())?;
        }
    }
    Ok(Checked { files, on_gpu, lines_csv: table })
}

/// A grid source's axes: the model's coordinates, the fingerprint's values, the poses' count
/// and the moment coordinates; a file source has none.
fn check_grid(model: &Model, shard: &ShardDir) -> Result<()> {
    let r = &shard.record;
    let bad = |why: String| Err(shard.error(format!("summary.json: \"shard\": {why}")));
    match (&r.grid, r.source.kind.as_str()) {
        (None, "grid") => bad("a grid source without its axes".into()),
        (None, _) => Ok(()),
        (Some(_), kind) if kind != "grid" => bad(format!("grid axes for a {kind} source")),
        (Some(axes), _) => {
            if axes.iter().any(|a| a.coordinate >= model.coordinates.len()) {
                return bad("a grid axis over a coordinate the model does not have".into());
            }
            let poses = axes.iter().try_fold(1usize, |n, a| n.checked_mul(a.len()));
            if poses != Some(r.total_poses) {
                return bad(format!("grid axes of {poses:?} poses for a source of {}", r.total_poses));
            }
            if grid_fingerprint(model, axes) != r.source.fingerprint {
                return bad("grid axes that are not the source's (their fingerprint differs)".into());
            }
            if axes.iter().map(|a| a.coordinate).collect::<Vec<_>>() != r.swept {
                return bad("moment arms about other coordinates than the grid's".into());
            }
            Ok(())
        }
    }
}

/// One of a shard's arrays: its rows the shard's poses, its row shape and dtype what a sweep
/// of `model` writes.
fn check_array(model: &Model, shard: &ShardDir, name: &str, on_gpu: &[bool]) -> Result<()> {
    let (n_lines, n_swept) = (on_gpu.len(), shard.record.swept.len());
    let n_joint = (0..model.coordinates.len()).filter(|&c| !model.is_driver(c)).count();
    let float = if on_gpu.iter().any(|&g| g) { "<f4" } else { "<f8" };
    let (descr, inner) = match name {
        "lengths.npy" => (float, vec![n_lines]),
        "status.npy" | "flags.npy" => ("|u1", vec![n_lines]),
        "moment_arms.npy" => (float, vec![n_lines, n_swept]),
        "poses.npy" => ("<f8", vec![model.coordinates.len()]),
        "rhythm.npy" => ("<f8", vec![RHYTHM_COLUMNS.len()]),
        _ => (float, vec![n_lines, n_joint]),
    };
    let path = shard.dir.join(name);
    let h = check_npy(&path)?;
    let expected: Vec<usize> = [shard.record.poses].iter().chain(&inner).copied().collect();
    if h.descr != descr || h.shape != expected {
        return Err(shard.error(format!(
            "{name} is {} of shape {:?}: a shard of {} poses of this model writes {descr} of shape {expected:?}",
            h.descr, h.shape, shard.record.poses
        )));
    }
    Ok(())
}

/// The first shard's results.csv header, if it wrote one.
fn results_header(shard: &ShardDir) -> Result<Option<Vec<u8>>> {
    if !shard.files().iter().any(|f| f == "results.csv") {
        return Ok(None);
    }
    use std::io::BufRead;
    let path = shard.dir.join("results.csv");
    let io = |source| Error::Io { path: path.display().to_string(), source };
    let mut line = Vec::new();
    std::io::BufReader::new(std::fs::File::open(&path).map_err(io)?).read_until(b'\n', &mut line).map_err(io)?;
    Ok(Some(line))
}

/// A shard's results.csv: `header`, then a whole row a (pose, line).
fn check_results(shard: &ShardDir, header: &[u8], n_lines: usize) -> Result<()> {
    use std::io::{BufRead, Read};
    let path = shard.dir.join("results.csv");
    let io = |source| Error::Io { path: path.display().to_string(), source };
    let mut reader = std::io::BufReader::new(std::fs::File::open(&path).map_err(io)?);
    let mut first = Vec::new();
    reader.read_until(b'\n', &mut first).map_err(io)?;
    if first != header || !header.ends_with(b"\n") {
        return Err(shard.error("results.csv: its header is not the first shard's"));
    }
    let (mut rows, mut last, mut buffer) = (0usize, b'\n', vec![0u8; 1 << 16]);
    loop {
        let got = reader.read(&mut buffer).map_err(io)?;
        if got == 0 {
            break;
        }
        rows += buffer[..got].iter().filter(|&&b| b == b'\n').count();
        last = buffer[got - 1];
    }
    let expected = shard.record.poses.saturating_mul(n_lines);
    if rows != expected || last != b'\n' {
        return Err(shard.error(format!(
            "results.csv holds {rows} whole rows{}: a shard of {} poses of {n_lines} lines writes {expected}",
            if last == b'\n' { "" } else { " and a cut one" },
            shard.record.poses
        )));
    }
    Ok(())
}
