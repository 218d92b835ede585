//! A run's results held in memory, whole, for callers that take arrays rather than files (the
//! Python module): [`Evaluator::collect`].

use super::batch::Batch;
use super::evaluator::Evaluator;
use crate::error::{Error, Result};
use crate::kinematics::rhythm::RhythmPose;
use crate::poses::PoseSource;

/// Every pose of a source and every line's results at it.
#[derive(Clone, Debug)]
pub struct Collected {
    /// The poses as evaluated (locked coordinates, couplers and the rhythm applied), row-major,
    /// one value per model coordinate, inside the model's units (radians for an angle).
    pub poses: Vec<f64>,
    /// Every line's results at them.
    pub batch: Batch,
    /// What the model's rhythm came to at each pose, where it ran (else empty).
    pub rhythm: Vec<RhythmPose>,
}

impl Collected {
    /// Room for `n` poses of `coordinates` values each, or an error that says how much was
    /// asked (a failed allocation would end the process).
    fn reserve(&mut self, n: usize, coordinates: usize) -> Result<()> {
        let b = &mut self.batch;
        let (lines, moments) = (b.n_lines, b.n_moments);
        let too_many = || {
            let bytes = n as f64 * (coordinates as f64 * 8.0 + lines as f64 * (10.0 + 8.0 * moments as f64) + 40.0);
            Error::invalid(
                "poses",
                format!("{n} poses"),
                format!(
                    "their results need about {:.1} GB, more than can be allocated: evaluate them in parts",
                    bytes / 1e9
                ),
            )
        };
        let cells = n.checked_mul(lines).ok_or_else(too_many)?;
        let arms = cells.checked_mul(moments).ok_or_else(too_many)?;
        let values = n.checked_mul(coordinates).ok_or_else(too_many)?;
        self.poses.try_reserve_exact(values).map_err(|_| too_many())?;
        b.lengths.try_reserve_exact(cells).map_err(|_| too_many())?;
        b.status.try_reserve_exact(cells).map_err(|_| too_many())?;
        b.flags.try_reserve_exact(cells).map_err(|_| too_many())?;
        b.moment_arms.try_reserve_exact(arms).map_err(|_| too_many())?;
        Ok(())
    }
}

impl Evaluator<'_> {
    /// Every pose of `source` evaluated as [`Evaluator::run`] does it (chunks of at most
    /// `chunk_poses`, whose size changes no answer), gathered whole. `between` hears how many
    /// poses are done after each chunk; an error from it ends the run with that error.
    pub fn collect(
        &mut self,
        source: &mut PoseSource,
        chunk_poses: usize,
        mut between: impl FnMut(usize) -> Result<()>,
    ) -> Result<Collected> {
        let n_lines = self.lines().len();
        let n_moments = self.moment_coordinates().len();
        let mut all = Collected { poses: Vec::new(), batch: Batch::zeros(0, n_lines, n_moments), rhythm: Vec::new() };
        if let Some(n) = source.len_hint() {
            all.reserve(n, self.model().coordinates.len())?;
        }
        self.run(source, chunk_poses, |chunk| {
            all.poses.extend_from_slice(chunk.poses);
            all.batch.append(&chunk.batch);
            all.rhythm.extend_from_slice(chunk.rhythm);
            between(all.batch.n_poses)
        })?;
        Ok(all)
    }
}
