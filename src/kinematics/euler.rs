//! Euler angles: a rotation matrix composed from, and read back into, three rotations about
//! axes of a frame in sequence. A shoulder rhythm gives each bone's orientation in the thorax;
//! the model's joints take their coordinates in their own sequences (K2: Y-X-Z and Y-X-Y), so
//! the rhythm reads each joint's rotation back into the joint's angles.

use nalgebra::{Matrix3, Rotation3};

use crate::model::Axis;

/// The rotation `angle` (radians) about `axis`.
pub fn rotation(axis: Axis, angle: f64) -> Matrix3<f64> {
    Rotation3::from_axis_angle(&axis.unit(), angle).into_inner()
}

/// R = R₁(a₁) R₂(a₂) R₃(a₃): intrinsic rotations, each about its axis as the ones before it
/// turned it.
pub fn compose(sequence: [Axis; 3], angles: [f64; 3]) -> Matrix3<f64> {
    rotation(sequence[0], angles[0]) * rotation(sequence[1], angles[1]) * rotation(sequence[2], angles[2])
}

/// Where `|cos|` of the middle angle (Tait-Bryan) or `|sin|` of it (proper Euler) falls below
/// this, the first and third axes all but coincide (gimbal lock): the third angle is taken 0
/// and the first carries the whole turn.
const LOCK: f64 = 1e-12;

/// The angles of `r` in the intrinsic `sequence` ([`compose`] gives `r` back): Tait-Bryan
/// (three different axes; the middle angle in [−π/2, π/2]) or proper Euler (first and third
/// axes the same; the middle angle in [0, π]); the others in (−π, π].
pub fn angles(r: &Matrix3<f64>, sequence: [Axis; 3]) -> [f64; 3] {
    let index = |a: Axis| match a {
        Axis::X => 0,
        Axis::Y => 1,
        Axis::Z => 2,
    };
    let (i, j) = (index(sequence[0]), index(sequence[1]));
    let k = 3 - i - j; // the axis not among the first two
                       // +1 where (i, j, k) is a cyclic order of (x, y, z), else −1.
    let s = if (j + 3 - i) % 3 == 1 { 1.0 } else { -1.0 };
    let at = |row: usize, col: usize| r[(row, col)];
    if sequence[2] == sequence[0] {
        let b = at(i, i).clamp(-1.0, 1.0).acos();
        if b.sin().abs() < LOCK {
            return locked(r, sequence, b, (j, k, s));
        }
        let a = f64::atan2(at(j, i), -s * at(k, i));
        let c = f64::atan2(at(i, j), s * at(i, k));
        [a, b, c]
    } else {
        let b = (s * at(i, k)).clamp(-1.0, 1.0).asin();
        if b.cos().abs() < LOCK {
            return locked(r, sequence, b, (j, k, s));
        }
        let a = f64::atan2(-s * at(j, k), at(k, k));
        let c = f64::atan2(-s * at(i, j), at(i, i));
        [a, b, c]
    }
}

/// At the lock, with the third angle 0: R R₂(b)ᵀ = R₁(a), a turn about the first axis whose
/// angle its (j, j) and (k, j) entries give (`s` the sequence's parity).
fn locked(r: &Matrix3<f64>, sequence: [Axis; 3], b: f64, (j, k, s): (usize, usize, f64)) -> [f64; 3] {
    let m = r * rotation(sequence[1], b).transpose();
    [f64::atan2(s * m[(k, j)], m[(j, j)]), b, 0.0]
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::model::Axis::{X, Y, Z};

    /// Every sequence of three axes with no two neighbours the same (six Tait-Bryan, six
    /// proper), at angles across their ranges: composed and read back, the same rotation and,
    /// away from the lock, the same angles.
    #[test]
    fn angles_read_back_what_compose_made() {
        let axes = [X, Y, Z];
        let mut sequences = Vec::new();
        for a in axes {
            for b in axes.into_iter().filter(|&b| b != a) {
                for c in axes.into_iter().filter(|&c| c != b) {
                    sequences.push([a, b, c]);
                }
            }
        }
        assert_eq!(sequences.len(), 12);
        let values: [f64; 9] = [-3.0, -1.9, -0.7, -0.1, 0.0, 0.4, 1.2, 2.5, 3.1];
        for seq in sequences {
            let proper = seq[0] == seq[2];
            for &a in &values {
                for &b in &values {
                    for &c in &values {
                        let middle = if proper { b.abs() } else { b / 2.1 };
                        let r = compose(seq, [a, middle, c]);
                        let back = angles(&r, seq);
                        let again = compose(seq, back);
                        assert!((again - r).abs().max() < 1e-12, "{seq:?} {a} {middle} {c}: {back:?}");
                        let locked = if proper { middle.sin().abs() < 1e-6 } else { middle.cos().abs() < 1e-6 };
                        if !locked {
                            for (x, y) in [a, middle, c].iter().zip(back) {
                                let d = (x - y).rem_euclid(std::f64::consts::TAU);
                                assert!(d.min(std::f64::consts::TAU - d) < 1e-9, "{seq:?} {a} {middle} {c}: {back:?}");
                            }
                        }
                    }
                }
            }
        }
    }

    /// At the lock the first angle carries the whole turn: R_y(0.3) R_x(0) R_y(0.5) reads back
    /// as (0.8, 0, 0).
    #[test]
    fn at_the_lock_the_first_angle_takes_the_turn() {
        let back = angles(&compose([Y, X, Y], [0.3, 0.0, 0.5]), [Y, X, Y]);
        assert!((back[0] - 0.8).abs() < 1e-12 && back[1].abs() < 1e-12 && back[2] == 0.0, "{back:?}");
        let back = angles(&compose([Y, X, Z], [0.3, std::f64::consts::FRAC_PI_2, 0.0]), [Y, X, Z]);
        assert!(
            (compose([Y, X, Z], back) - compose([Y, X, Z], [0.3, std::f64::consts::FRAC_PI_2, 0.0])).abs().max()
                < 1e-12
        );
    }
}
