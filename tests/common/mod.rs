//! Shared test helpers: seeded random geometry and the named degenerate cases.
#![allow(dead_code)]

pub mod brute;
pub mod cases;

use nalgebra::{Matrix3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use musclewrap::Frame;

/// The seeded generator every randomised test uses.
pub fn rng(seed: u64) -> ChaCha8Rng {
    ChaCha8Rng::seed_from_u64(seed)
}

/// A point uniformly distributed in the cube [-h, h]^3.
pub fn point(rng: &mut ChaCha8Rng, h: f64) -> Vector3<f64> {
    Vector3::new(rng.random_range(-h..h), rng.random_range(-h..h), rng.random_range(-h..h))
}

/// A uniformly random unit vector.
pub fn unit(rng: &mut ChaCha8Rng) -> Vector3<f64> {
    loop {
        let v = point(rng, 1.0);
        let n = v.norm();
        if n > 0.1 && n < 1.0 {
            return v / n;
        }
    }
}

/// A random right-handed frame with its origin in [-h, h]^3.
pub fn frame(rng: &mut ChaCha8Rng, h: f64) -> Frame {
    let z = unit(rng);
    let a = unit(rng);
    let x = (a - z * a.dot(&z)).normalize();
    Frame { origin: point(rng, h), axes: Matrix3::from_columns(&[x, z.cross(&x), z]) }
}

/// Relative difference |a − b| / max(|a|, |b|, tiny).
pub fn rel(a: f64, b: f64) -> f64 {
    (a - b).abs() / a.abs().max(b.abs()).max(1e-300)
}

/// The GPU for a test: when none is found, fails under `CI=true` or `MUSCLEWRAP_REQUIRE_GPU=1`
/// and otherwise skips loudly.
pub fn gpu_or_skip(test: &str) -> Option<musclewrap::gpu::GpuContext> {
    gpu_of(musclewrap::gpu::BackendChoice::from_env().unwrap(), test)
}

/// The GPU of one backend for a test, with the same rule as [`gpu_or_skip`].
pub fn gpu_of(choice: musclewrap::gpu::BackendChoice, test: &str) -> Option<musclewrap::gpu::GpuContext> {
    match musclewrap::gpu::GpuContext::open(choice) {
        Ok(Some(ctx)) => {
            eprintln!("{test}: running on {}", ctx.adapter);
            Some(ctx)
        }
        other => {
            let why = match other {
                Err(e) => e.to_string(),
                _ => format!("no {choice:?} adapter"),
            };
            if musclewrap::gpu::gpu_required() {
                panic!("{test}: a GPU adapter is required (CI=true or MUSCLEWRAP_REQUIRE_GPU=1) but: {why}");
            }
            eprintln!("\n*** SKIPPED {test}: {why}. Install mesa-vulkan-drivers for the software adapter. ***\n");
            None
        }
    }
}
