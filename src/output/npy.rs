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

/// What an .npy file's header says: its dtype, its shape and where its data begin.
#[derive(Clone, Debug, PartialEq)]
pub struct NpyHeader {
    /// NumPy's dtype string, e.g. `<f8`.
    pub descr: String,
    /// The shape, rows first.
    pub shape: Vec<usize>,
    /// The byte where the data begin.
    pub data_start: u64,
}

/// Reads the header of an .npy file of format 1.0, C order (as [`NpyWriter`] writes them).
pub fn read_header(path: &Path) -> Result<NpyHeader> {
    use std::io::Read;
    let name = path.display().to_string();
    let bad = |why: &str| Error::invalid(name.clone(), "its header", why.to_string());
    let mut file = std::fs::File::open(path).map_err(|source| Error::Io { path: name.clone(), source })?;
    let mut start = [0u8; 10];
    file.read_exact(&mut start).map_err(|_| bad("shorter than an .npy header"))?;
    if &start[..8] != b"\x93NUMPY\x01\x00" {
        return Err(bad("not an .npy file of format 1.0"));
    }
    let len = usize::from(u16::from_le_bytes([start[8], start[9]]));
    let mut text = vec![0u8; len];
    file.read_exact(&mut text).map_err(|_| bad("ends inside its header"))?;
    let text = String::from_utf8(text).map_err(|_| bad("a header that is not text"))?;
    let value_of = |key: &str| {
        let at = text.find(&format!("'{key}': ")).ok_or_else(|| bad(&format!("no '{key}'")))?;
        Ok::<&str, Error>(&text[at + key.len() + 4..])
    };
    let descr = value_of("descr")?.trim_start_matches('\'').split('\'').next().unwrap_or_default().to_string();
    if !value_of("fortran_order")?.starts_with("False") {
        return Err(bad("Fortran order"));
    }
    let shape = value_of("shape")?;
    let inside = shape.strip_prefix('(').and_then(|s| s.split(')').next()).ok_or_else(|| bad("an unreadable shape"))?;
    let shape = inside
        .split(',')
        .map(str::trim)
        .filter(|s| !s.is_empty())
        .map(|s| s.parse::<usize>().map_err(|_| bad("an unreadable shape")))
        .collect::<Result<Vec<usize>>>()?;
    if shape.is_empty() {
        return Err(bad("a shape of no dimensions: not a table of rows"));
    }
    Ok(NpyHeader { descr, shape, data_start: 10 + len as u64 })
}

/// The bytes an element of `descr` takes (the dtypes [`NpyWriter`] writes).
fn element_size(descr: &str) -> Option<u64> {
    match descr {
        "<f8" => Some(8),
        "<f4" => Some(4),
        "|u1" => Some(1),
        _ => None,
    }
}

/// Reads the header of an .npy file that [`NpyWriter`] could have written (format 1.0, C
/// order, float64, float32 or uint8) and checks that the file holds exactly the data it
/// announces.
pub fn check_npy(path: &Path) -> Result<NpyHeader> {
    let h = read_header(path)?;
    let name = path.display().to_string();
    let size = element_size(&h.descr)
        .ok_or_else(|| Error::invalid(name.clone(), &h.descr, "a dtype musclewrap does not write (<f8, <f4, |u1)"))?;
    let data = h.shape.iter().try_fold(size, |n, &d| n.checked_mul(d as u64));
    let len = std::fs::metadata(path).map_err(|source| Error::Io { path: name.clone(), source })?.len();
    if data.and_then(|d| d.checked_add(h.data_start)) != Some(len) {
        return Err(Error::invalid(
            name,
            format!("{len} bytes"),
            format!("its header says shape {:?} of {} after {} bytes of header", h.shape, h.descr, h.data_start),
        ));
    }
    Ok(h)
}

/// Writes `out` (under its temporary name, to be committed with a run's others) as the rows of
/// `parts` one after another: the same dtype and row shape, each part's data bytes copied as
/// they are, so that the result is the file one writer would have written for all the rows.
pub fn concatenate(parts: &[std::path::PathBuf], out: &Path) -> Result<Partial> {
    let first =
        parts.first().ok_or_else(|| Error::invalid(out.display().to_string(), "no parts", "nothing to join"))?;
    let head = check_npy(first)?;
    let mut rows = 0usize;
    let mut starts = Vec::new();
    for p in parts {
        let h = check_npy(p)?;
        if h.descr != head.descr || h.shape[1..] != head.shape[1..] {
            return Err(Error::invalid(
                p.display().to_string(),
                format!("dtype {} shape {:?}", h.descr, h.shape),
                format!(
                    "{} has dtype {} and rows of shape {:?}: the parts do not join",
                    first.display(),
                    head.descr,
                    &head.shape[1..]
                ),
            ));
        }
        rows = rows
            .checked_add(h.shape[0])
            .ok_or_else(|| Error::invalid(p.display().to_string(), h.shape[0], "too many rows"))?;
        starts.push(h.data_start);
    }
    let target = Partial::new(out);
    let file = std::fs::File::create(target.partial()).map_err(|e| target.error(e))?;
    let mut file = std::io::BufWriter::new(file);
    let shape: Vec<usize> = [rows].iter().chain(&head.shape[1..]).copied().collect();
    file.write_all(&header(&head.descr, &shape)).map_err(|e| target.error(e))?;
    for (p, &start) in parts.iter().zip(&starts) {
        let io = |source| Error::Io { path: p.display().to_string(), source };
        let mut part = std::fs::File::open(p).map_err(io)?;
        part.seek(SeekFrom::Start(start)).map_err(io)?;
        std::io::copy(&mut part, &mut file).map_err(|e| target.error(e))?;
    }
    let file = file.into_inner().map_err(|e| target.error(e.into_error()))?;
    file.sync_all().map_err(|e| target.error(e))?;
    Ok(target)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Rows written in three files and joined are the file one writer writes for all of them,
    /// byte for byte, numpy's header included; parts that do not join are refused.
    #[test]
    fn parts_joined_are_the_file_written_whole() {
        let dir = std::env::temp_dir().join(format!("musclewrap-npy-join-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let values: Vec<f64> = (0..7 * 3).map(|v| v as f64 * 0.1).collect();
        let write = |name: &str, rows: std::ops::Range<usize>| {
            let mut w = NpyWriter::create::<f64>(&dir.join(name), &[3]).unwrap();
            w.write(&values[rows.start * 3..rows.end * 3], rows.len()).unwrap();
            w.finish().unwrap().commit().unwrap()
        };
        let whole = write("whole.npy", 0..7);
        let parts = vec![write("a.npy", 0..2), write("b.npy", 2..2), write("c.npy", 2..7)];
        let joined = concatenate(&parts, &dir.join("joined.npy")).unwrap().commit().unwrap();
        assert_eq!(std::fs::read(&joined).unwrap(), std::fs::read(&whole).unwrap());
        assert_eq!(read_header(&joined).unwrap().shape, vec![7, 3]);
        let mut w = NpyWriter::create::<f32>(&dir.join("f32.npy"), &[3]).unwrap();
        w.write(&[1f32, 2.0, 3.0], 1).unwrap();
        let f32 = w.finish().unwrap().commit().unwrap();
        let e = concatenate(&[whole.clone(), f32], &dir.join("no.npy")).unwrap_err().to_string();
        assert!(e.contains("f32.npy") && e.contains("<f4") && e.contains("do not join"), "{e}");
        std::fs::write(dir.join("short.npy"), &std::fs::read(&whole).unwrap()[..140]).unwrap();
        let e = concatenate(&[whole.clone(), dir.join("short.npy")], &dir.join("no.npy")).unwrap_err().to_string();
        assert!(e.contains("short.npy") && e.contains("140 bytes"), "{e}");
        // A header announcing more than any file holds is refused, not overflowed.
        let mut huge = header("<f8", &[1 << 61, 8]);
        huge.extend_from_slice(&std::fs::read(&whole).unwrap()[128..]);
        std::fs::write(dir.join("huge.npy"), &huge).unwrap();
        let e = check_npy(&dir.join("huge.npy")).unwrap_err().to_string();
        assert!(e.contains("huge.npy") && e.contains("2305843009213693952"), "{e}");
        assert!(!dir.join("no.npy").exists() && !dir.join("no.npy.partial").exists());
        std::fs::remove_dir_all(&dir).unwrap();
    }
}
