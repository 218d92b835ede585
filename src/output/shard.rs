//! What a shard's `summary.json` says of it, under `"shard"`: written by
//! `musclewrap sweep --shard I/N`, read back by `musclewrap merge`, which joins shards only when
//! these agree (the same model, pose source, settings and count) and their ranges tile the
//! source.

use serde::{Deserialize, Serialize};

use crate::evaluate::RhythmStats;
use crate::model::GridAxis;

/// A shard of a sweep.
#[derive(Clone, Debug, Serialize, Deserialize)]
pub struct ShardRecord {
    /// The musclewrap version that ran it.
    pub version: String,
    /// Which shard, from 0.
    pub index: usize,
    /// Of how many.
    pub count: usize,
    /// The number of its first pose in the whole source.
    pub first_pose: usize,
    /// How many poses it holds.
    pub poses: usize,
    /// The whole source's poses.
    pub total_poses: usize,
    /// Where the poses came from.
    pub source: SourceRecord,
    /// The model, and how to load it again.
    pub model: ModelRecord,
    /// What shapes the outputs.
    pub settings: Settings,
    /// The coordinates moment arms are taken about (indices into the model's coordinates).
    pub swept: Vec<usize>,
    /// The grid, exactly, when the poses come from one.
    pub grid: Option<Vec<GridAxis>>,
    /// What the shoulder rhythm came to over the shard's poses, where it ran.
    pub rhythm: Option<RhythmStats>,
}

/// A pose source as a shard names it.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct SourceRecord {
    /// `grid`, `csv`, `npy` or `mot`.
    pub kind: String,
    /// The file as given, or `grid`.
    pub name: String,
    /// [`crate::poses::file_fingerprint`] of the file, or [`crate::poses::grid_fingerprint`].
    pub fingerprint: String,
    /// A motion file's column renames, `FROM`, `TO`.
    pub renames: Vec<(String, String)>,
}

/// The model of a shard.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct ModelRecord {
    /// The MODEL argument as given (a file, or an embedded model's name), for the merge to load.
    pub argument: String,
    /// Whether an OpenSim model's unsupported wraps were left out (`--skip-unsupported`).
    pub skip_unsupported: bool,
    /// [`crate::model::Model::fingerprint`].
    pub fingerprint: String,
}

/// The settings that shape a sweep's outputs; the chunk size and the output folder do not.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
pub struct Settings {
    /// `auto`, `gpu` or `cpu`.
    pub device: String,
    /// Samples of the check.
    pub check: usize,
    /// The straight-line model beside the plots.
    pub straight: bool,
    /// Plots (drawn by the merge for the whole).
    pub plots: bool,
    /// Whether results.csv is written (decided on the whole source's rows).
    pub results_csv: bool,
    /// Poses outside a coordinate's range are an error.
    pub strict: bool,
    /// joint_moment_arms.npy.
    pub joint_moment_arms: bool,
}

impl Settings {
    /// The first setting in which `self` and `other` differ, with both values.
    pub fn difference(&self, other: &Settings) -> Option<String> {
        let (a, b) = (serde_json::to_value(self).ok()?, serde_json::to_value(other).ok()?);
        let (a, b) = (a.as_object()?, b.as_object()?);
        a.iter().find(|(k, v)| b.get(*k) != Some(v)).map(|(k, v)| format!("{k} {v} against {}", b[k]))
    }
}
