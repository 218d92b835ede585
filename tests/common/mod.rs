//! Shared test helpers: seeded random geometry and the named degenerate cases.
#![allow(dead_code)]

pub mod brute;
pub mod cases;

use nalgebra::{Matrix3, Vector3};
use rand::{Rng, SeedableRng};
use rand_chacha::ChaCha8Rng;

use musclewrap::Frame;

/// A model of two bodies, `upper` and `lower`, on a hinge about z through the origin (its
/// coordinate `q` from −`range` to `range` degrees), with `rest` (obstacles and muscles, TOML)
/// after them.
pub fn hinge_model(name: &str, range: f64, rest: &str) -> musclewrap::Model {
    let text = format!(
        "[model]\nname = \"{name}\"\nunits = \"m\"\n[[body]]\nname = \"upper\"\n[[body]]\nname = \"lower\"\nparent = \"upper\"\njoint = {{ type = \"hinge\", centre = [0.0, 0.0, 0.0], axis = [0.0, 0.0, 1.0] }}\ncoordinates = [ {{ name = \"q\", default = 0.0, min = {lo:?}, max = {range:?} }} ]\n{rest}",
        lo = -range
    );
    musclewrap::model::file::from_str(&text, &format!("{name}.toml")).unwrap()
}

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
pub fn gpu_or_skip(test: &str) -> Option<musclewrap::evaluate::gpu::GpuContext> {
    gpu_of(musclewrap::evaluate::gpu::BackendChoice::from_env().unwrap(), test)
}

/// The GPU of one backend for a test, with the same rule as [`gpu_or_skip`].
pub fn gpu_of(
    choice: musclewrap::evaluate::gpu::BackendChoice,
    test: &str,
) -> Option<musclewrap::evaluate::gpu::GpuContext> {
    match musclewrap::evaluate::gpu::GpuContext::open(choice) {
        Ok(Some(ctx)) => {
            eprintln!("{test}: running on {}", ctx.adapter);
            Some(ctx)
        }
        other => {
            let why = match other {
                Err(e) => e.to_string(),
                _ => format!("no {choice:?} adapter"),
            };
            if musclewrap::evaluate::gpu::gpu_required() {
                panic!("{test}: a GPU adapter is required (CI=true or MUSCLEWRAP_REQUIRE_GPU=1) but: {why}");
            }
            eprintln!("\n*** SKIPPED {test}: {why}. Install mesa-vulkan-drivers for the software adapter. ***\n");
            None
        }
    }
}

/// Everything an Evaluator run produced, chunks concatenated.
pub struct Run {
    pub lengths: Vec<f64>,
    pub status: Vec<u8>,
    pub flags: Vec<u8>,
    pub poses: Vec<f64>,
    pub arms: Vec<f64>,
    pub on_gpu: Vec<bool>,
    pub chunks: usize,
}

/// Runs every line of `model` over the grid `grid` (`NAME=START:STOP:STEP`, degrees) through an
/// Evaluator on `device`, `chunk` poses at a time, with moment arms about `moments`, collecting
/// every chunk in order.
pub fn run_all(
    model: &musclewrap::Model,
    device: musclewrap::evaluate::DeviceChoice,
    grid: &[&str],
    chunk: usize,
    moments: &[usize],
) -> Run {
    use musclewrap::poses::{parse_grid_arg, Grid, PoseSource};
    let axes = grid.iter().map(|g| parse_grid_arg(model, g).unwrap()).collect();
    let mut source = PoseSource::Grid(Grid::new(model, axes));
    let mut ev = musclewrap::evaluate::Evaluator::new(model, model.lines(), device, chunk, moments).unwrap();
    let (mut lengths, mut status, mut flags, mut poses, mut arms) = (vec![], vec![], vec![], vec![], vec![]);
    let mut expected_first = 0;
    let mut chunks = 0;
    let n = ev
        .run(&mut source, chunk, |c| {
            assert_eq!(c.first_pose, expected_first, "chunks arrive in order");
            expected_first += c.batch.n_poses;
            chunks += 1;
            lengths.extend(&c.batch.lengths);
            status.extend(&c.batch.status);
            flags.extend(&c.batch.flags);
            arms.extend(&c.batch.moment_arms);
            poses.extend_from_slice(c.poses);
            Ok(())
        })
        .unwrap();
    assert_eq!(n, expected_first);
    // The GPU's answers are its own: none came back non-finite and was redone on the CPU.
    assert_eq!(ev.gpu_fallbacks(), 0, "GPU results evaluated again on the CPU");
    Run { lengths, status, flags, poses, arms, on_gpu: ev.on_gpu(), chunks }
}

/// A minimal .npy reader for the tests: dtype string, shape, values as f64.
pub fn read_npy(path: &std::path::Path) -> (String, Vec<usize>, Vec<f64>) {
    let bytes = std::fs::read(path).unwrap();
    assert_eq!(&bytes[..8], b"\x93NUMPY\x01\x00", "{}", path.display());
    let len = u16::from_le_bytes([bytes[8], bytes[9]]) as usize;
    let header = std::str::from_utf8(&bytes[10..10 + len]).unwrap();
    let descr = header.split("'descr': '").nth(1).unwrap().split('\'').next().unwrap().to_string();
    let shape: Vec<usize> = header
        .split("'shape': (")
        .nth(1)
        .unwrap()
        .split(')')
        .next()
        .unwrap()
        .split(',')
        .filter_map(|s| s.trim().parse().ok())
        .collect();
    let data = &bytes[10 + len..];
    let values: Vec<f64> = match descr.as_str() {
        "<f8" => data.chunks_exact(8).map(|c| f64::from_le_bytes(c.try_into().unwrap())).collect(),
        "<f4" => data.chunks_exact(4).map(|c| f32::from_le_bytes(c.try_into().unwrap()) as f64).collect(),
        "|u1" => data.iter().map(|&b| b as f64).collect(),
        other => panic!("dtype {other}"),
    };
    assert_eq!(values.len(), shape.iter().product::<usize>(), "{}", path.display());
    (descr, shape, values)
}
