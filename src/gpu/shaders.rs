//! The WGSL sources, included and assembled in one place: every kernel is the shared modules
//! (types, tangency, sphere, cylinder) followed by its own entry-point file, except the lean
//! kernel, which needs only the shared types.

/// Shared types and constants.
pub const COMMON: &str = include_str!("../../shaders/common.wgsl");
/// Circle tangency and the wrapping condition.
pub const TANGENCY: &str = include_str!("../../shaders/tangency.wgsl");
/// Single sphere.
pub const SPHERE: &str = include_str!("../../shaders/sphere.wgsl");
/// Single cylinder (and the dispatch over kinds).
pub const CYLINDER: &str = include_str!("../../shaders/cylinder.wgsl");
/// Entry points `wrap_cases` and `tangency_cases`.
pub const CASES: &str = include_str!("../../shaders/cases.wgsl");
/// Entry point `evaluate`.
pub const BATCH: &str = include_str!("../../shaders/batch.wgsl");
/// Entry point `evaluate_lean`.
pub const LEAN: &str = include_str!("../../shaders/lean.wgsl");

/// A kernel: its name, its assembled source and its entry points.
pub struct Kernel {
    /// Label.
    pub name: &'static str,
    /// Assembled WGSL.
    pub source: String,
    /// Entry points.
    pub entry_points: &'static [&'static str],
}

fn assemble(main: &str) -> String {
    [COMMON, TANGENCY, SPHERE, CYLINDER, main].join("\n")
}

/// The case kernel (`musclewrap eval --device gpu`, twin tests).
pub fn cases() -> Kernel {
    Kernel { name: "cases", source: assemble(CASES), entry_points: &["wrap_cases", "tangency_cases"] }
}

/// The batch kernel.
pub fn batch() -> Kernel {
    Kernel { name: "batch", source: assemble(BATCH), entry_points: &["evaluate"] }
}

/// How shaders/lean.wgsl declares its pieces: a storage array of any length.
const LEAN_PIECES_IN_STORAGE: &str = "@group(0) @binding(1) var<storage, read> pieces: array<Piece>;";

/// Where the lean kernel reads its pieces from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LeanPieces {
    /// A storage buffer (the declaration in shaders/lean.wgsl).
    Storage,
    /// A uniform buffer of exactly this many pieces (at least one). On llvmpipe a storage load
    /// is a loop over the lanes with a branch per lane and per component, where a uniform load
    /// at per-lane addresses is one gather: the lean kernel runs about a quarter faster there
    /// with its pieces in a uniform buffer. On hardware a uniform (constant) buffer read at a
    /// different address by each lane can be serialised, so there the pieces stay in storage.
    Uniform(usize),
}

/// The lean batch kernel (lengths and status only): the shared types and its own file, with
/// its pieces read from `pieces`.
pub fn lean(pieces: LeanPieces) -> Kernel {
    let mut source = [COMMON, LEAN].join("\n");
    if let LeanPieces::Uniform(n) = pieces {
        let uniform = format!("@group(0) @binding(1) var<uniform> pieces: array<Piece, {n}>;");
        source = source.replacen(LEAN_PIECES_IN_STORAGE, &uniform, 1);
    }
    Kernel { name: "lean", source, entry_points: &["evaluate_lean"] }
}

/// Every kernel, for the tests that compile and reflect them all.
pub fn all() -> Vec<Kernel> {
    vec![cases(), batch(), lean(LeanPieces::Storage), lean(LeanPieces::Uniform(3))]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_uniform_lean_kernel_declares_its_pieces_uniform() {
        let uniform = lean(LeanPieces::Uniform(5)).source;
        assert!(uniform.contains("var<uniform> pieces: array<Piece, 5>;"));
        assert!(!uniform.contains(LEAN_PIECES_IN_STORAGE));
        assert!(lean(LeanPieces::Storage).source.contains(LEAN_PIECES_IN_STORAGE));
    }
}
