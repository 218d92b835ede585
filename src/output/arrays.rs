//! The sweep's .npy arrays, streamed chunk by chunk: `lengths.npy`, `status.npy`, `flags.npy`,
//! `moment_arms.npy` and `poses.npy`; where the model's rhythm ran, `rhythm.npy`; with joint
//! moment arms, `joint_moment_arms.npy` (README.md, "sweep").

use std::path::Path;

use super::files::Partial;

use super::npy::NpyWriter;
use crate::error::Result;
use crate::evaluate::Chunk;
use crate::model::Coordinate;

/// The five arrays of a sweep, each written under a temporary name until [`Arrays::finish`].
pub struct Arrays {
    /// Lengths and moment arms in float32 (any line ran on the GPU) rather than float64.
    single: bool,
    lengths: NpyWriter,
    moment_arms: NpyWriter,
    status: NpyWriter,
    flags: NpyWriter,
    poses: NpyWriter,
    /// Per pose the rhythm's contact distances (TS, AI), the scapula's turn from the regression
    /// (degrees) and the kept line's length error, where the rhythm runs.
    rhythm: Option<NpyWriter>,
    /// Per (pose, line) the partial moment arms about every joint coordinate, if asked for.
    joint_moment_arms: Option<NpyWriter>,
    /// The model's coordinates, whose values the poses are written in the files' units of.
    coordinates: Vec<Coordinate>,
}

/// The columns of `rhythm.npy`.
pub const RHYTHM_COLUMNS: [&str; 4] =
    ["ts_distance", "ai_distance", "scapula_adjustment_degrees", "kept_line_length_error"];

impl Arrays {
    /// Starts the arrays in `out` for `n_lines` lines, `n_moments` moment coordinates and the
    /// model's `coordinates` a pose; lengths and moment arms in float32 when `single`.
    pub fn create(
        out: &Path,
        n_lines: usize,
        n_moments: usize,
        coordinates: &[Coordinate],
        single: bool,
    ) -> Result<Arrays> {
        let float = |name: &str, shape: &[usize]| match single {
            true => NpyWriter::create::<f32>(&out.join(name), shape),
            false => NpyWriter::create::<f64>(&out.join(name), shape),
        };
        Ok(Arrays {
            single,
            lengths: float("lengths.npy", &[n_lines])?,
            moment_arms: float("moment_arms.npy", &[n_lines, n_moments])?,
            status: NpyWriter::create::<u8>(&out.join("status.npy"), &[n_lines])?,
            flags: NpyWriter::create::<u8>(&out.join("flags.npy"), &[n_lines])?,
            poses: NpyWriter::create::<f64>(&out.join("poses.npy"), &[coordinates.len()])?,
            rhythm: None,
            joint_moment_arms: None,
            coordinates: coordinates.to_vec(),
        })
    }

    /// Also writes `rhythm.npy`, one row of [`RHYTHM_COLUMNS`] a pose.
    pub fn with_rhythm(mut self, out: &Path) -> Result<Arrays> {
        self.rhythm = Some(NpyWriter::create::<f64>(&out.join("rhythm.npy"), &[RHYTHM_COLUMNS.len()])?);
        Ok(self)
    }

    /// Also writes `joint_moment_arms.npy`, (poses, lines, `n_joint` joint coordinates).
    pub fn with_joint_moment_arms(mut self, out: &Path, n_lines: usize, n_joint: usize) -> Result<Arrays> {
        let shape = [n_lines, n_joint];
        self.joint_moment_arms = Some(match self.single {
            true => NpyWriter::create::<f32>(&out.join("joint_moment_arms.npy"), &shape)?,
            false => NpyWriter::create::<f64>(&out.join("joint_moment_arms.npy"), &shape)?,
        });
        Ok(self)
    }

    /// Appends a chunk's joint moment arms.
    pub fn write_joint(&mut self, batch: &crate::evaluate::Batch) -> Result<()> {
        let Some(w) = self.joint_moment_arms.as_mut() else { return Ok(()) };
        match self.single {
            true => w.write(&batch.moment_arms.iter().map(|&x| x as f32).collect::<Vec<f32>>(), batch.n_poses),
            false => w.write(&batch.moment_arms, batch.n_poses),
        }
    }

    /// Appends a chunk's results and its poses (degrees for an angle).
    pub fn write(&mut self, chunk: &Chunk<'_>) -> Result<()> {
        let b = &chunk.batch;
        if self.single {
            let single = |v: &[f64]| v.iter().map(|&x| x as f32).collect::<Vec<f32>>();
            self.lengths.write(&single(&b.lengths), b.n_poses)?;
            self.moment_arms.write(&single(&b.moment_arms), b.n_poses)?;
        } else {
            self.lengths.write(&b.lengths, b.n_poses)?;
            self.moment_arms.write(&b.moment_arms, b.n_poses)?;
        }
        self.status.write(&b.status, b.n_poses)?;
        self.flags.write(&b.flags, b.n_poses)?;
        let n = self.coordinates.len().max(1);
        let poses: Vec<f64> =
            chunk.poses.iter().enumerate().map(|(i, &v)| self.coordinates[i % n].to_file(v)).collect();
        self.poses.write(&poses, b.n_poses)?;
        if let Some(w) = self.rhythm.as_mut() {
            let rows: Vec<f64> = chunk.rhythm.iter().flat_map(|p| p.row()).collect();
            w.write(&rows, chunk.rhythm.len())?;
        }
        Ok(())
    }

    /// Finishes every array, still under its temporary name; returns them.
    pub fn finish(self) -> Result<Vec<Partial>> {
        let mut files = vec![
            self.lengths.finish()?,
            self.status.finish()?,
            self.flags.finish()?,
            self.moment_arms.finish()?,
            self.poses.finish()?,
        ];
        for w in [self.rhythm, self.joint_moment_arms].into_iter().flatten() {
            files.push(w.finish()?);
        }
        Ok(files)
    }
}
