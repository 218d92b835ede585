//! The shards a merge is given: each folder's `summary.json` read, and the set checked before
//! anything is written: one run's shards (the same model, pose source, settings and count),
//! each index once, none missing, their ranges tiling the source in order.

use std::path::{Path, PathBuf};

use serde_json::Value;

use crate::error::{Error, Result};
use crate::output::shard::ShardRecord;
use crate::poses::Shard;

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
    let Some(section) = summary.get("shard").filter(|s| !s.is_null()) else {
        return Err(err("a whole sweep's output, not a shard's (sweep --shard I/N writes shards)".into()));
    };
    let record: ShardRecord =
        serde_json::from_value(section.clone()).map_err(|e| err(format!("summary.json: \"shard\": {e}")))?;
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
