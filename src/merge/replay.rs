//! The merged arrays read back in chunks of poses, as a run hands its chunks on, for the
//! merge's check and plots: lengths (float32 or float64), status, flags, moment arms, and the
//! poses converted back from the files' units to radians.

use std::path::Path;

use crate::error::{Error, Result};
use crate::evaluate::{Batch, Chunk};
use crate::model::Model;

/// Values of an .npy file, one after another, as f64.
type Values<T> = Box<dyn Iterator<Item = std::io::Result<T>>>;

fn open(path: &Path) -> Result<npyz::NpyFile<std::io::BufReader<std::fs::File>>> {
    let name = path.display().to_string();
    let file = std::fs::File::open(path).map_err(|source| Error::Io { path: name.clone(), source })?;
    npyz::NpyFile::new(std::io::BufReader::new(file)).map_err(|source| Error::Io { path: name, source })
}

fn floats(path: &Path) -> Result<Values<f64>> {
    let npy = open(path)?;
    let bad = |e: npyz::DTypeError| Error::invalid(path.display().to_string(), "its dtype", e.to_string());
    Ok(match npy.dtype().descr().trim_matches('\'') {
        "<f4" => Box::new(npy.data::<f32>().map_err(bad)?.map(|v| v.map(f64::from))),
        _ => Box::new(npy.data::<f64>().map_err(bad)?),
    })
}

fn bytes(path: &Path) -> Result<Values<u8>> {
    let npy = open(path)?;
    let bad = |e: npyz::DTypeError| Error::invalid(path.display().to_string(), "its dtype", e.to_string());
    Ok(Box::new(npy.data::<u8>().map_err(bad)?))
}

/// Takes `n` values of `values` into `out`.
fn take<T>(values: &mut Values<T>, n: usize, out: &mut Vec<T>, path: &Path) -> Result<()> {
    out.clear();
    for _ in 0..n {
        let v = values
            .next()
            .ok_or_else(|| Error::invalid(path.display().to_string(), "its data", "ends before its shape says"))?
            .map_err(|source| Error::Io { path: path.display().to_string(), source })?;
        out.push(v);
    }
    Ok(())
}

/// Hands `sink` the `poses` poses of the arrays at `paths` (lengths, status, flags, moment
/// arms and poses, in that order) chunk by chunk, `chunk` poses at most each.
pub fn replay(
    model: &Model,
    paths: &[std::path::PathBuf; 5],
    poses: usize,
    n_lines: usize,
    n_moments: usize,
    chunk: usize,
    mut sink: impl FnMut(Chunk<'_>) -> Result<()>,
) -> Result<()> {
    let (mut lengths, mut arms, mut qs) = (floats(&paths[0])?, floats(&paths[3])?, floats(&paths[4])?);
    let (mut status, mut flags) = (bytes(&paths[1])?, bytes(&paths[2])?);
    let n_c = model.coordinates.len();
    let factors: Vec<f64> = model.coordinates.iter().map(|c| c.kind.from_file_factor()).collect();
    let mut q = Vec::new();
    let mut first = 0;
    while first < poses {
        let n = chunk.max(1).min(poses - first);
        let mut batch = Batch { n_poses: n, n_lines, n_moments, ..Batch::default() };
        take(&mut lengths, n * n_lines, &mut batch.lengths, &paths[0])?;
        take(&mut status, n * n_lines, &mut batch.status, &paths[1])?;
        take(&mut flags, n * n_lines, &mut batch.flags, &paths[2])?;
        take(&mut arms, n * n_lines * n_moments, &mut batch.moment_arms, &paths[3])?;
        take(&mut qs, n * n_c, &mut q, &paths[4])?;
        for (i, v) in q.iter_mut().enumerate() {
            *v *= factors[i % n_c];
        }
        sink(Chunk { first_pose: first, poses: &q, batch, rhythm: &[] })?;
        first += n;
    }
    Ok(())
}
