//! The WGSL sources, included and assembled in one place: every kernel is the shared modules
//! (types, tangency, sphere, cylinder) followed by its own entry-point file, except the lean
//! kernel, which needs only the shared types.

/// Shared types and constants.
pub const COMMON: &str = include_str!("../../../shaders/common.wgsl");
/// Circle tangency and the wrapping condition.
pub const TANGENCY: &str = include_str!("../../../shaders/tangency.wgsl");
/// Single sphere.
pub const SPHERE: &str = include_str!("../../../shaders/sphere.wgsl");
/// Single cylinder (and the dispatch over kinds).
pub const CYLINDER: &str = include_str!("../../../shaders/cylinder.wgsl");
/// Entry points `wrap_cases` and `tangency_cases`.
pub const CASES: &str = include_str!("../../../shaders/cases.wgsl");
/// Entry point `evaluate` (the full batch kernel, with moment arms).
pub const FULL: &str = include_str!("../../../shaders/full.wgsl");
/// Entry point `evaluate_lean`.
pub const LEAN: &str = include_str!("../../../shaders/lean.wgsl");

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

/// The full batch kernel: lengths, status and moment arms.
pub fn full() -> Kernel {
    Kernel { name: "full", source: assemble(FULL), entry_points: &["evaluate"] }
}

/// How shaders/lean.wgsl declares its pieces and their groups: storage arrays of any length.
const LEAN_PIECES_IN_STORAGE: &str = "@group(0) @binding(1) var<storage, read> pieces: array<Piece>;";
const LEAN_GROUPS_IN_STORAGE: &str = "@group(0) @binding(5) var<storage, read> groups: array<Group>;";

/// Where the lean kernel reads its pieces and their groups from.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum LeanPieces {
    /// Storage buffers (the declarations in shaders/lean.wgsl).
    Storage,
    /// Uniform buffers of exactly this many pieces and groups (at least one each). Every
    /// invocation reads the same piece at once: on hardware a broadcast from the constant
    /// cache; on llvmpipe one gather a field, where a storage load is a loop over the lanes
    /// with a branch per lane and per component.
    Uniform {
        /// Pieces in the array.
        pieces: usize,
        /// Groups in the array.
        groups: usize,
    },
}

/// The lean batch kernel (lengths and status only): the shared types and its own file, with
/// its pieces and groups read from `pieces`.
pub fn lean(pieces: LeanPieces) -> Kernel {
    let mut source = [COMMON, LEAN].join("\n");
    if let LeanPieces::Uniform { pieces, groups } = pieces {
        let uniform = format!("@group(0) @binding(1) var<uniform> pieces: array<Piece, {pieces}>;");
        source = source.replacen(LEAN_PIECES_IN_STORAGE, &uniform, 1);
        let uniform = format!("@group(0) @binding(5) var<uniform> groups: array<Group, {groups}>;");
        source = source.replacen(LEAN_GROUPS_IN_STORAGE, &uniform, 1);
    }
    Kernel { name: "lean", source, entry_points: &["evaluate_lean"] }
}

/// Every kernel, for the tests that compile and reflect them all.
pub fn all() -> Vec<Kernel> {
    vec![cases(), full(), lean(LeanPieces::Storage), lean(LeanPieces::Uniform { pieces: 3, groups: 2 })]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_uniform_lean_kernel_declares_its_pieces_and_groups_uniform() {
        let uniform = lean(LeanPieces::Uniform { pieces: 5, groups: 2 }).source;
        assert!(uniform.contains("var<uniform> pieces: array<Piece, 5>;"));
        assert!(uniform.contains("var<uniform> groups: array<Group, 2>;"));
        assert!(!uniform.contains(LEAN_PIECES_IN_STORAGE) && !uniform.contains(LEAN_GROUPS_IN_STORAGE));
        let storage = lean(LeanPieces::Storage).source;
        assert!(storage.contains(LEAN_PIECES_IN_STORAGE) && storage.contains(LEAN_GROUPS_IN_STORAGE));
    }
}
