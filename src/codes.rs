//! What one path's answer is beside its length, and how every path writes it down: the one
//! definition of the status codes (`status.npy`), the flag bits (`flags.npy`) and the GPU's
//! status word, which the reference, the CPU batch path, the kernels and the files all share.
//! WGSL twins: `STATUS_*` and `FLAG_PIERCES` in `shaders/common.wgsl` (a test holds them equal).

/// What kind of path an obstacle set produced (DESIGN.md, "Status"). Its code ([`Status::code`])
/// orders the statuses so that a line over several obstacles takes the highest of them.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash, PartialOrd, Ord)]
#[repr(u8)]
pub enum Status {
    /// The obstacle via points are inactive (A.2): the path is the straight line PS.
    Straight = 0,
    /// The obstacle via points are active: the path wraps the obstacle.
    Wrapped = 1,
    /// A bounding point lies inside the obstacle, so no tangent exists: the path is reported
    /// straight and flagged.
    Inside = 2,
}

impl Status {
    /// The name used in files: `straight`, `wrapped` or `inside`.
    pub fn as_str(self) -> &'static str {
        match self {
            Status::Straight => "straight",
            Status::Wrapped => "wrapped",
            Status::Inside => "inside",
        }
    }

    /// Its code in `status.npy` and in the low byte of a GPU status word.
    pub fn code(self) -> u8 {
        self as u8
    }

    /// The status of a code of `status.npy`; `None` for a code no status has.
    pub fn from_code(code: u8) -> Option<Status> {
        match code {
            0 => Some(Status::Straight),
            1 => Some(Status::Wrapped),
            2 => Some(Status::Inside),
            _ => None,
        }
    }

    /// The status of a line whose pieces had statuses `self` and `other`: inside over wrapped
    /// over straight.
    pub fn combine(self, other: Status) -> Status {
        self.max(other)
    }
}

/// A straight piece of the path cuts an obstacle's solid (see `WrapResult::pierces`).
pub const PIERCES: u8 = 1;
/// An iterative obstacle set's solve did not converge.
pub const NOT_CONVERGED: u8 = 4;
/// The capped cylinder's decision tree had no valid answer; the fall-back path was used.
pub const FALLBACK: u8 = 8;

/// Bit 7 of a GPU status word's flags, never in `flags.npy`: the kernel's answer is outside what
/// f32 holds to the stated bound (`f32_cannot_hold` in `shaders/common.wgsl`), and the host
/// evaluates it again on the f64 reference.
pub const GPU_RECHECK: u8 = 0x80;

/// The GPU kernels' status word of a status code and flag bits: the code in bits 0-7, the flags
/// in bits 8-15.
pub fn word(status: u8, flags: u8) -> u32 {
    status as u32 | (flags as u32) << 8
}

/// The status code and flag bits of a GPU status word ([`word`]).
pub fn split_word(word: u32) -> (u8, u8) {
    ((word & 0xff) as u8, (word >> 8 & 0xff) as u8)
}

/// The word of a line whose pieces had words `a` and `b`: the higher status (as
/// [`Status::combine`]) and the union of the flags.
pub fn combine_words(a: u32, b: u32) -> u32 {
    (a & 0xff).max(b & 0xff) | ((a | b) & 0xff00)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn codes_and_words_round_trip() {
        for s in [Status::Straight, Status::Wrapped, Status::Inside] {
            assert_eq!(Status::from_code(s.code()), Some(s));
            for flags in [0, PIERCES, NOT_CONVERGED | FALLBACK] {
                assert_eq!(split_word(word(s.code(), flags)), (s.code(), flags));
            }
        }
        assert_eq!(Status::from_code(3), None);
        let (a, b) = (word(1, PIERCES), word(2, NOT_CONVERGED));
        assert_eq!(split_word(combine_words(a, b)), (2, PIERCES | NOT_CONVERGED));
        assert_eq!(Status::Wrapped.combine(Status::Straight), Status::Wrapped);
        assert_eq!(Status::Wrapped.combine(Status::Inside), Status::Inside);
    }
}
