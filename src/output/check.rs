//! The cross-check of a sweep: (pose, line) pairs sampled as the chunks come, evaluated again
//! with the f64 reference, and their length and status errors against the stated tolerance
//! (README.md, "sweep": `--check`).

use crate::codes::Status;
use crate::evaluate::{evaluate_line, Chunk};
use crate::kinematics::body_frames;
use crate::model::{Line, LineElement, Model};
use crate::numeric::SplitMix;

/// The length tolerance of the GPU path against the f64 reference: max(1e-5 L, 1e-6 × model
/// scale).
pub fn length_tolerance(length: f64, scale: f64) -> f64 {
    (1e-5 * length).max(1e-6 * scale)
}

/// A model's length scale: the largest distance of any point it defines from the origin.
pub fn model_scale(model: &Model) -> f64 {
    let mut scale: f64 = 0.0;
    for line in model.lines() {
        for e in &line.elements {
            if let LineElement::Point(p) = e {
                scale = scale.max(p.point.norm());
            }
        }
    }
    scale.max(1e-300)
}

/// The statistics of `--check`.
#[derive(Clone, Debug, Default)]
pub struct CheckStats {
    /// Samples re-evaluated.
    pub samples: usize,
    /// Largest absolute length error where the status agrees.
    pub max_error: f64,
    /// Median absolute length error.
    pub median_error: f64,
    /// Status disagreements within the near-threshold margin (counted, not failed).
    pub near_threshold: usize,
    /// Disagreements beyond tolerance: length or status away from a threshold.
    pub failures: usize,
    /// A description of the first failures.
    pub examples: Vec<String>,
}

/// One sampled evaluation kept for the check.
#[derive(Clone)]
struct Sample {
    pose: Vec<f64>,
    line: usize,
    length: f64,
    status: u8,
}

/// A uniform sample of the (pose, line) pairs of a run (reservoir sampling, seeded so that runs
/// repeat), checked against the reference at the end.
pub struct Check {
    wanted: usize,
    rng: SplitMix,
    seen: u64,
    samples: Vec<Sample>,
}

impl Check {
    /// A check of `wanted` samples (0: none).
    pub fn new(wanted: usize) -> Check {
        Check { wanted, rng: SplitMix(0x5EED_F0A1), seen: 0, samples: Vec::new() }
    }

    /// Offers every (pose, line) pair of a chunk to the sample.
    pub fn offer(&mut self, chunk: &Chunk<'_>) {
        let b = &chunk.batch;
        let n_c = chunk.poses.len() / b.n_poses.max(1);
        for k in 0..b.n_poses {
            let q = &chunk.poses[k * n_c..(k + 1) * n_c];
            for l in 0..b.n_lines {
                self.seen += 1;
                let i = k * b.n_lines + l;
                let sample = || Sample { pose: q.to_vec(), line: l, length: b.lengths[i], status: b.status[i] };
                if self.samples.len() < self.wanted {
                    self.samples.push(sample());
                } else if self.wanted > 0 {
                    let j = (self.rng.next_u64() % self.seen) as usize;
                    if j < self.wanted {
                        self.samples[j] = sample();
                    }
                }
            }
        }
    }

    /// Changes each sampled pose by `f` before the check: the merge completes the poses it
    /// reads back from poses.npy (rounded to 1e-9 degrees there) again, as the run did, so
    /// that the reference runs at the poses the shards evaluated.
    pub fn repose(&mut self, mut f: impl FnMut(&mut [f64])) {
        for s in &mut self.samples {
            f(&mut s.pose);
        }
    }

    /// Re-evaluates the samples with the f64 reference. A status disagreement counts as near
    /// the threshold when the reference's own status changes within ±1e-4 rad of any coordinate
    /// of `swept`.
    pub fn finish(&self, model: &Model, lines: &[Line], swept: &[usize], scale: f64) -> CheckStats {
        let mut errors = Vec::new();
        let mut stats = CheckStats { samples: self.samples.len(), ..CheckStats::default() };
        for s in &self.samples {
            let line = &lines[s.line];
            // No NaN passes: a length that is not a number is a failure, whatever the reference
            // says.
            if !s.length.is_finite() {
                stats.failures += 1;
                example(&mut stats, model, s, format!("length {}", s.length));
                continue;
            }
            let r = evaluate_line(model, line, &s.pose, &body_frames(model, &s.pose));
            let code = r.status.code();
            if code != s.status {
                let near = swept.iter().any(|&c| {
                    [-1e-4, 1e-4].iter().any(|d| {
                        let mut q = s.pose.clone();
                        q[c] += d;
                        evaluate_line(model, line, &q, &body_frames(model, &q)).status != r.status
                    })
                }) || (r.status == Status::Wrapped
                    && (s.length - r.length).abs() <= length_tolerance(r.length, scale));
                if near {
                    stats.near_threshold += 1;
                } else {
                    stats.failures += 1;
                    example(&mut stats, model, s, format!("status {} vs reference {code}", s.status));
                }
                continue;
            }
            let e = (s.length - r.length).abs();
            errors.push(e);
            if e > length_tolerance(r.length, scale) {
                stats.failures += 1;
                example(&mut stats, model, s, format!("length {} vs reference {}", s.length, r.length));
            }
        }
        errors.sort_by(f64::total_cmp);
        stats.max_error = errors.last().copied().unwrap_or(0.0);
        stats.median_error = errors.get(errors.len() / 2).copied().unwrap_or(0.0);
        stats
    }
}

/// Keeps the first few failures of the check, each with its line and pose.
fn example(stats: &mut CheckStats, model: &Model, s: &Sample, what: String) {
    if stats.examples.len() < 5 {
        let pose: Vec<f64> = s.pose.iter().zip(&model.coordinates).map(|(&v, c)| c.to_file(v)).collect();
        stats.examples.push(format!("line {} at pose {pose:?} (degrees for angles): {what}", s.line));
    }
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::evaluate::{Batch, Chunk};

    /// A length that is not a number fails the check: the sweep's own check printed
    /// `max |dL| NaN ... 0 failures`.
    #[test]
    fn a_nan_length_fails_the_check() {
        let model = crate::model::file::garner_elbow().unwrap();
        let lines = model.lines();
        let pose = model.default_pose();
        let mut batch = Batch::zeros(1, lines.len(), 0);
        batch.lengths.fill(f64::NAN);
        let mut check = Check::new(10);
        check.offer(&Chunk { first_pose: 0, poses: &pose, batch, rhythm: &[] });
        let stats = check.finish(&model, &lines, &[0], model_scale(&model));
        assert_eq!(stats.failures, lines.len().min(10));
        assert!(stats.examples[0].contains("length NaN"), "{:?}", stats.examples);
    }
}
