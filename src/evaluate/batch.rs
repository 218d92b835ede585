//! A batch's results: row-major (pose, line) arrays of lengths, status codes, flag bits and
//! moment arms, as `lengths.npy`, `status.npy`, `flags.npy` and `moment_arms.npy` hold them.

use crate::kinematics::rhythm::RhythmPose;

/// Results of a batch: row-major (pose, line) arrays.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Batch {
    /// Number of poses.
    pub n_poses: usize,
    /// Number of lines.
    pub n_lines: usize,
    /// Length per (pose, line), in the model's unit.
    pub lengths: Vec<f64>,
    /// Status code per (pose, line) ([`crate::codes::Status::code`]).
    pub status: Vec<u8>,
    /// Flag bits per (pose, line) ([`crate::codes`]).
    pub flags: Vec<u8>,
    /// Moment arms per (pose, line, moment coordinate), empty when none were asked for.
    pub moment_arms: Vec<f64>,
    /// Number of moment coordinates.
    pub n_moments: usize,
}

impl Batch {
    /// A batch of `n_poses` × `n_lines` zeros, with `n_moments` moment arms each.
    pub fn zeros(n_poses: usize, n_lines: usize, n_moments: usize) -> Batch {
        let n = n_poses * n_lines;
        Batch {
            n_poses,
            n_lines,
            lengths: vec![0.0; n],
            status: vec![0; n],
            flags: vec![0; n],
            moment_arms: vec![0.0; n * n_moments],
            n_moments,
        }
    }

    /// Appends `other`'s poses (of the same lines and moment coordinates) after this batch's.
    pub fn append(&mut self, other: &Batch) {
        assert!(
            other.n_lines == self.n_lines && other.n_moments == self.n_moments,
            "batches of other lines or moment coordinates cannot be joined"
        );
        self.n_poses += other.n_poses;
        self.lengths.extend_from_slice(&other.lengths);
        self.status.extend_from_slice(&other.status);
        self.flags.extend_from_slice(&other.flags);
        self.moment_arms.extend_from_slice(&other.moment_arms);
    }
}

/// One chunk of a run: the poses and every line's results at them.
pub struct Chunk<'a> {
    /// Index of the chunk's first pose in the whole batch.
    pub first_pose: usize,
    /// The poses, row-major, radians.
    pub poses: &'a [f64],
    /// Results for every line.
    pub batch: Batch,
    /// What the model's rhythm came to at each pose, where it ran (else empty).
    pub rhythm: &'a [RhythmPose],
}
