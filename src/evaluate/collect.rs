//! A run's results held in memory, whole, for callers that take arrays rather than files (the
//! Python module): [`Evaluator::collect`].

use super::batch::Batch;
use super::evaluator::Evaluator;
use crate::error::Result;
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
        self.run(source, chunk_poses, |chunk| {
            all.poses.extend_from_slice(chunk.poses);
            all.batch.append(&chunk.batch);
            all.rhythm.extend_from_slice(chunk.rhythm);
            between(all.batch.n_poses)
        })?;
        Ok(all)
    }
}
