//! A streaming .npy writer (NumPy format 1.0, little-endian, C order) that writes a file whole or
//! not at all: data goes to `NAME.partial` and is renamed into place by [`NpyWriter::finish`];
//! dropping an unfinished writer removes the partial file ([`Partial`]).

use std::io::{Seek, SeekFrom, Write};
use std::path::Path;

use super::files::Partial;
use crate::error::{Error, Result};

/// Element types the writer takes.
pub trait Element: Copy {
    /// NumPy's dtype string.
    const DESCR: &'static str;
    /// Appends the little-endian bytes of `self`.
    fn put(self, out: &mut Vec<u8>);
}

impl Element for f64 {
    const DESCR: &'static str = "<f8";
    fn put(self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.to_le_bytes());
    }
}

impl Element for f32 {
    const DESCR: &'static str = "<f4";
    fn put(self, out: &mut Vec<u8>) {
        out.extend_from_slice(&self.to_le_bytes());
    }
}

impl Element for u8 {
    const DESCR: &'static str = "|u1";
    fn put(self, out: &mut Vec<u8>) {
        out.push(self);
    }
}

/// Header length in bytes, fixed so that the row count can be patched in at the end.
const HEADER: usize = 128;

/// An .npy file of shape (rows, inner...), rows counted as they are written.
pub struct NpyWriter {
    target: Partial,
    file: std::io::BufWriter<std::fs::File>,
    descr: &'static str,
    inner: Vec<usize>,
    rows: usize,
    buf: Vec<u8>,
}

fn header(descr: &str, shape: &[usize]) -> Vec<u8> {
    let dims: Vec<String> = shape.iter().map(|d| d.to_string()).collect();
    let shape = if dims.len() == 1 { format!("({},)", dims[0]) } else { format!("({})", dims.join(", ")) };
    let mut h = format!("{{'descr': '{descr}', 'fortran_order': False, 'shape': {shape}, }}");
    while h.len() < HEADER - 10 - 1 {
        h.push(' ');
    }
    h.push('\n');
    let mut out = b"\x93NUMPY\x01\x00".to_vec();
    out.extend_from_slice(&(h.len() as u16).to_le_bytes());
    out.extend_from_slice(h.as_bytes());
    out
}

impl NpyWriter {
    /// Starts `path` (written as `path.partial` until finished) for elements of type `T` and
    /// rows of shape `inner`.
    pub fn create<T: Element>(path: &Path, inner: &[usize]) -> Result<NpyWriter> {
        let target = Partial::new(path);
        let file = std::fs::File::create(target.partial()).map_err(|e| target.error(e))?;
        let mut file = std::io::BufWriter::new(file);
        file.write_all(&header(T::DESCR, &[0].iter().chain(inner).copied().collect::<Vec<_>>()))
            .map_err(|e| target.error(e))?;
        Ok(NpyWriter { target, file, descr: T::DESCR, inner: inner.to_vec(), rows: 0, buf: Vec::new() })
    }

    /// Appends `rows` whole rows of values, in C order (counted explicitly: a row may hold no
    /// values when an inner dimension is 0).
    pub fn write<T: Element>(&mut self, values: &[T], rows: usize) -> Result<()> {
        debug_assert_eq!(T::DESCR, self.descr);
        let per_row: usize = self.inner.iter().product();
        if values.len() != rows * per_row {
            return Err(Error::invalid(
                self.target.partial().display().to_string(),
                values.len(),
                format!("values for {rows} rows of {per_row}"),
            ));
        }
        self.rows += rows;
        self.buf.clear();
        for v in values {
            v.put(&mut self.buf);
        }
        self.file.write_all(&self.buf).map_err(|e| self.target.error(e))
    }

    /// Writes the final shape into the header; the file, still under its temporary name, to
    /// be committed with the run's others ([`super::files::commit_all`]).
    pub fn finish(self) -> Result<Partial> {
        let NpyWriter { target, file, descr, inner, rows, .. } = self;
        let mut file = file.into_inner().map_err(|e| target.error(e.into_error()))?;
        let shape: Vec<usize> = [rows].iter().chain(&inner).copied().collect();
        file.seek(SeekFrom::Start(0)).map_err(|e| target.error(e))?;
        file.write_all(&header(descr, &shape)).map_err(|e| target.error(e))?;
        file.sync_all().map_err(|e| target.error(e))?;
        drop(file);
        Ok(target)
    }
}
