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

/// The lean batch kernel (lengths and status only): the shared types and its own file.
pub fn lean() -> Kernel {
    Kernel { name: "lean", source: [COMMON, LEAN].join("\n"), entry_points: &["evaluate_lean"] }
}

/// Every kernel, for the tests that compile and reflect them all.
pub fn all() -> Vec<Kernel> {
    vec![cases(), batch(), lean()]
}
