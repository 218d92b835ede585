//! Pose batches: a grid sweep over named coordinates, or an explicit list from CSV, .npy or an
//! OpenSim motion file ([`MotRows`]).
//! Batches are produced in chunks, so a sweep far larger than memory streams through.
//!
//! A pose is one value per model coordinate, radians, in [`Model::coordinates`] order. Files
//! and grids are in degrees.

mod mot;
mod shard;

use std::io::Read;

pub use mot::MotRows;
pub use shard::{file_fingerprint, grid_fingerprint, Shard};

use crate::error::{Error, Result};
use crate::model::{CoordinateKind, GridAxis, Model, MAX_POSE_DEGREES};

/// Where poses come from.
pub enum PoseSource {
    /// The Cartesian product of grid axes, the last axis varying fastest; coordinates not on
    /// the grid stay at their defaults.
    Grid(Grid),
    /// Rows of a CSV file or an .npy array, read as they are needed.
    Rows(Box<dyn RowReader>),
}

/// A grid sweep.
#[derive(Clone, Debug)]
pub struct Grid {
    axes: Vec<GridAxis>,
    base: Vec<f64>,
    next: usize,
    total: usize,
}

impl Grid {
    /// A grid over `axes`, every other coordinate at its default.
    pub fn new(model: &Model, axes: Vec<GridAxis>) -> Grid {
        let total = axes.iter().map(|a| a.len()).product();
        Grid { axes, base: model.default_pose(), next: 0, total }
    }

    /// The axes of the grid.
    pub fn axes(&self) -> &[GridAxis] {
        &self.axes
    }

    /// Pose number `index` of the grid.
    pub fn pose(&self, mut index: usize, out: &mut [f64]) {
        out.copy_from_slice(&self.base);
        for axis in self.axes.iter().rev() {
            let n = axis.len();
            out[axis.coordinate] = axis.value(index % n);
            index /= n;
        }
    }
}

/// A source of pose rows (CSV, .npy).
pub trait RowReader {
    /// Appends up to `max` poses to `out`; returns how many (0 at the end).
    fn read(&mut self, max: usize, out: &mut Vec<f64>) -> Result<usize>;

    /// The number of poses, where it is known before they are read.
    fn len_hint(&self) -> Option<usize> {
        None
    }
}

impl PoseSource {
    /// Number of poses, when known in advance (before any is read).
    pub fn len_hint(&self) -> Option<usize> {
        match self {
            PoseSource::Grid(g) => Some(g.total - g.next),
            PoseSource::Rows(r) => r.len_hint(),
        }
    }

    /// Appends up to `max` poses (each `model.coordinates.len()` values) to `out`, returning how
    /// many; 0 when the batch is exhausted.
    pub fn next_chunk(&mut self, n_coordinates: usize, max: usize, out: &mut Vec<f64>) -> Result<usize> {
        match self {
            PoseSource::Grid(g) => {
                let n = max.min(g.total - g.next);
                let start = out.len();
                out.resize(start + n * n_coordinates, 0.0);
                for k in 0..n {
                    let row = &mut out[start + k * n_coordinates..start + (k + 1) * n_coordinates];
                    g.pose(g.next + k, row);
                }
                g.next += n;
                Ok(n)
            }
            PoseSource::Rows(r) => r.read(max, out),
        }
    }
}

/// A pose value (degrees) that cannot be one: not finite, or beyond [`MAX_POSE_DEGREES`].
pub(crate) fn bad_value(v: f64) -> Option<String> {
    match v {
        v if !v.is_finite() => Some(format!("{v} is not finite")),
        v if v.abs() > MAX_POSE_DEGREES => Some(format!("{v:e} degrees is beyond {MAX_POSE_DEGREES:e}")),
        _ => None,
    }
}

pub(crate) fn poses_err(source: &str, message: impl Into<String>) -> Error {
    Error::Poses { source_name: source.to_string(), message: message.into() }
}

/// Parses `NAME=START:STOP:STEP` (degrees), as `--grid` takes it.
pub fn parse_grid_arg(model: &Model, arg: &str) -> Result<GridAxis> {
    let bad = |m: String| poses_err("--grid", format!("{arg}: {m}"));
    let (name, range) = arg.split_once('=').ok_or_else(|| bad("expected NAME=START:STOP:STEP".into()))?;
    let parts: Vec<&str> = range.split(':').collect();
    if parts.len() != 3 {
        return Err(bad("expected NAME=START:STOP:STEP".into()));
    }
    let num = |s: &str| s.trim().parse::<f64>().map_err(|_| bad(format!("\"{s}\" is not a number")));
    stepped_axis(model, name, num(parts[0])?, num(parts[1])?, num(parts[2])?).map_err(bad)
}

/// The grid axis over coordinate `name` from `start` to `stop` in steps of `step` (degrees for
/// an angle), as `--grid` and the Python module's `grid=` give it; why not, where it cannot be.
pub fn stepped_axis(
    model: &Model,
    name: &str,
    start: f64,
    stop: f64,
    step: f64,
) -> std::result::Result<GridAxis, String> {
    let raw = crate::model::file::RawGridAxis {
        coordinate: name.trim().to_string(),
        start,
        stop,
        step: Some(step),
        count: None,
    };
    crate::model::file::grid_axis(model, &raw)
}

/// The grid axes whose values leave their coordinate's range, with a message each.
pub fn out_of_range(model: &Model, axes: &[GridAxis]) -> Vec<String> {
    axes.iter()
        .filter_map(|a| {
            let (lo, hi) = a.range();
            leaves_range(model, a.coordinate, lo, hi).then(|| range_message(model, a.coordinate, lo, hi, ""))
        })
        .collect()
}

/// Whether values from `lo` to `hi` leave coordinate `c`'s range.
fn leaves_range(model: &Model, c: usize, lo: f64, hi: f64) -> bool {
    let c = &model.coordinates[c];
    lo < c.min - 1e-12 || hi > c.max + 1e-12
}

/// "NAME goes from LO to HI UNIT[ (N of M poses)], outside its range [MIN, MAX]".
fn range_message(model: &Model, c: usize, lo: f64, hi: f64, count: &str) -> String {
    let c = &model.coordinates[c];
    let (unit, f) = match c.kind {
        CoordinateKind::Rotational => ("degrees", 180.0 / std::f64::consts::PI),
        CoordinateKind::Translational => ("in the model's unit", 1.0),
        CoordinateKind::Coupled => ("as a number", 1.0),
    };
    format!(
        "{} goes from {:.3} to {:.3} {unit}{count}, outside its range [{:.3}, {:.3}]",
        c.name,
        lo * f,
        hi * f,
        c.min * f,
        c.max * f
    )
}

/// Where a batch's values of some coordinates go: per coordinate the lowest and highest value
/// and how many leave its range, told as a pose file's are.
struct RangeTally<'a> {
    model: &'a Model,
    coordinates: &'a [usize],
    extremes: Vec<(f64, f64, usize)>,
}

impl<'a> RangeTally<'a> {
    fn new(model: &'a Model, coordinates: &'a [usize]) -> RangeTally<'a> {
        RangeTally { model, coordinates, extremes: vec![(f64::INFINITY, f64::NEG_INFINITY, 0); coordinates.len()] }
    }

    /// Value `v` (inside the model's units) of the `k`-th coordinate.
    fn add(&mut self, k: usize, v: f64) {
        let (lo, hi, outside) = &mut self.extremes[k];
        (*lo, *hi) = (lo.min(v), hi.max(v));
        *outside += usize::from(leaves_range(self.model, self.coordinates[k], v, v));
    }

    /// A sentence a coordinate that left its range, of `poses` poses.
    fn messages(&self, poses: usize) -> Vec<String> {
        self.coordinates
            .iter()
            .zip(&self.extremes)
            .filter(|(_, e)| e.2 > 0)
            .map(|(&c, &(lo, hi, outside))| {
                range_message(self.model, c, lo, hi, &format!(" ({outside} of {poses} poses)"))
            })
            .collect()
    }
}

/// Reads `source` to its end and says, per coordinate of `given` (those the source sets),
/// where its poses leave the coordinate's range, with how many of them do; the number of
/// poses read. A bad value fails here as it would in the run.
pub fn scan_ranges(model: &Model, source: &mut PoseSource, given: &[usize]) -> Result<(usize, Vec<String>)> {
    let n = model.coordinates.len();
    let mut tally = RangeTally::new(model, given);
    let (mut poses, mut buffer) = (0, Vec::new());
    loop {
        buffer.clear();
        let got = source.next_chunk(n, 4096, &mut buffer)?;
        if got == 0 {
            break;
        }
        poses += got;
        for pose in buffer.chunks_exact(n) {
            for (k, &c) in given.iter().enumerate() {
                tally.add(k, pose[c]);
            }
        }
    }
    Ok((poses, tally.messages(poses)))
}

/// A CSV pose file: a header of coordinate names (any subset, any order; the others stay at
/// their defaults), then one pose a row, degrees.
pub struct CsvRows {
    name: String,
    reader: csv::Reader<Box<dyn Read>>,
    columns: Vec<usize>,
    headers: Vec<String>,
    kinds: Vec<CoordinateKind>,
    base: Vec<f64>,
    row: usize,
    /// The first column is pandas' index, read past.
    index: bool,
}

impl CsvRows {
    /// The model coordinates the file's columns give, in column order.
    pub fn columns(&self) -> &[usize] {
        &self.columns
    }

    /// Opens `path` and checks its header against the model's coordinates.
    pub fn open(model: &Model, path: &std::path::Path) -> Result<CsvRows> {
        let name = path.display().to_string();
        let file = std::fs::File::open(path).map_err(|source| Error::Io { path: name.clone(), source })?;
        CsvRows::from_reader(model, &name, Box::new(std::io::BufReader::new(file)))
    }

    /// Reads CSV poses from any reader; `name` labels errors.
    pub fn from_reader(model: &Model, name: &str, input: Box<dyn Read>) -> Result<CsvRows> {
        let mut reader = csv::ReaderBuilder::new().trim(csv::Trim::All).from_reader(input);
        let header = reader.headers().map_err(|e| poses_err(name, format!("header: {e}")))?.clone();
        // pandas' to_csv writes its index first, under an empty name (or "Unnamed: 0" read
        // back and written again): read past it.
        let index = header.get(0).is_some_and(|h| (h.is_empty() || h == "Unnamed: 0") && model.coordinate(h).is_none());
        let mut columns = Vec::new();
        for h in header.iter().skip(usize::from(index)) {
            let c = model.coordinate(h).ok_or_else(|| {
                poses_err(name, format!("column \"{h}\" is not a coordinate of the model (it has: {})", names(model)))
            })?;
            if columns.contains(&c) {
                return Err(poses_err(name, format!("column \"{h}\" appears twice")));
            }
            columns.push(c);
        }
        if columns.is_empty() {
            return Err(poses_err(name, "no columns: the header names the coordinates"));
        }
        let headers = header.iter().skip(usize::from(index)).map(String::from).collect();
        let kinds = model.coordinates.iter().map(|c| c.kind).collect();
        let base = model.default_pose();
        Ok(CsvRows { name: name.to_string(), reader, columns, headers, kinds, base, row: 1, index })
    }
}

fn names(model: &Model) -> String {
    model.coordinates.iter().map(|c| c.name.as_str()).collect::<Vec<_>>().join(", ")
}

impl RowReader for CsvRows {
    fn read(&mut self, max: usize, out: &mut Vec<f64>) -> Result<usize> {
        let mut record = csv::StringRecord::new();
        let mut n = 0;
        while n < max {
            let more = self.reader.read_record(&mut record).map_err(|e| poses_err(&self.name, e.to_string()))?;
            if !more {
                break;
            }
            self.row += 1;
            let skip = usize::from(self.index);
            if record.len() != self.columns.len() + skip {
                return Err(poses_err(
                    &self.name,
                    format!("row {}: {} values for {} columns", self.row, record.len(), self.columns.len() + skip),
                ));
            }
            let start = out.len();
            out.extend_from_slice(&self.base);
            for ((value, &c), header) in record.iter().skip(skip).zip(&self.columns).zip(&self.headers) {
                let v: f64 = value
                    .parse()
                    .map_err(|_| poses_err(&self.name, format!("row {}: \"{value}\" is not a number", self.row)))?;
                if let Some(why) = bad_value(v) {
                    return Err(poses_err(&self.name, format!("row {}, column \"{header}\": {why}", self.row)));
                }
                out[start + c] = self.kinds[c].from_file_factor() * v;
            }
            n += 1;
        }
        Ok(n)
    }
}

/// An .npy pose file: a 2-D array, float64 or float32, one pose a row, one column per model
/// coordinate in the model's order, degrees.
pub struct NpyRows {
    name: String,
    values: Box<dyn Iterator<Item = std::io::Result<f64>>>,
    kinds: Vec<CoordinateKind>,
    rows_left: usize,
    row: usize,
}

impl NpyRows {
    /// Opens `path` and checks its shape and dtype.
    pub fn open(model: &Model, path: &std::path::Path) -> Result<NpyRows> {
        let name = path.display().to_string();
        let file = std::fs::File::open(path).map_err(|source| Error::Io { path: name.clone(), source })?;
        let npy = npyz::NpyFile::new(std::io::BufReader::new(file))
            .map_err(|e| poses_err(&name, format!("not a readable .npy file: {e}")))?;
        let shape = npy.shape().to_vec();
        let n = model.coordinates.len();
        if shape.len() != 2 || shape[1] as usize != n {
            return Err(poses_err(
                &name,
                format!("shape {shape:?}: expected (poses, {n}), one column per coordinate ({})", names(model)),
            ));
        }
        if npy.order() != npyz::Order::C {
            return Err(poses_err(&name, "Fortran-ordered arrays are not read: save with np.ascontiguousarray"));
        }
        let rows_left = shape[0] as usize;
        let dtype = npy.dtype();
        let values: Box<dyn Iterator<Item = std::io::Result<f64>>> = match dtype.descr().trim_matches('\'') {
            "<f8" => Box::new(npy.data::<f64>().map_err(|e| poses_err(&name, e.to_string()))?),
            "<f4" => {
                Box::new(npy.data::<f32>().map_err(|e| poses_err(&name, e.to_string()))?.map(|v| v.map(f64::from)))
            }
            other => return Err(poses_err(&name, format!("dtype {other}: expected float64 (<f8) or float32 (<f4)"))),
        };
        let kinds = model.coordinates.iter().map(|c| c.kind).collect();
        Ok(NpyRows { name, values, kinds, rows_left, row: 0 })
    }
}

impl RowReader for NpyRows {
    fn read(&mut self, max: usize, out: &mut Vec<f64>) -> Result<usize> {
        let n = max.min(self.rows_left);
        for _ in 0..n {
            for (c, kind) in self.kinds.iter().enumerate() {
                let v = self
                    .values
                    .next()
                    .ok_or_else(|| poses_err(&self.name, "file ends before its shape says"))?
                    .map_err(|e| poses_err(&self.name, e.to_string()))?;
                if let Some(why) = bad_value(v) {
                    return Err(poses_err(&self.name, format!("row {}, column {c}: {why}", self.row)));
                }
                out.push(kind.from_file_factor() * v);
            }
            self.row += 1;
        }
        self.rows_left -= n;
        Ok(n)
    }
}

/// Poses held in memory (the Python module's arrays): one row a pose, one value per column,
/// each column a model coordinate (the others at their defaults), in degrees for an angle
/// (`degrees`) or radians. Every value is checked when the rows are made, so that an error
/// names its row and column before anything runs; each pose is completed to every coordinate
/// only as its chunk is read.
pub struct ArrayRows {
    columns: Vec<usize>,
    /// The columns' values, row-major, inside the model's units.
    values: Vec<f64>,
    rows: usize,
    base: Vec<f64>,
    next: usize,
    out_of_range: Vec<String>,
}

impl ArrayRows {
    /// `rows` poses of `values` (row-major, `columns.len()` values a row); `columns` indices
    /// into the model's coordinates, each at most once.
    pub fn new(
        model: &Model,
        columns: Vec<usize>,
        mut values: Vec<f64>,
        rows: usize,
        degrees: bool,
    ) -> Result<ArrayRows> {
        let n = model.coordinates.len();
        for (k, &c) in columns.iter().enumerate() {
            if c >= n {
                return Err(Error::invalid(format!("columns[{k}]"), c, format!("the model has {n} coordinates")));
            }
            if columns[..k].contains(&c) {
                return Err(Error::invalid(format!("columns[{k}]"), &model.coordinates[c].name, "appears twice"));
            }
        }
        let width = columns.len();
        if rows.checked_mul(width) != Some(values.len()) {
            let reason = format!("expected {rows} poses × {width} columns");
            return Err(Error::invalid("poses", format!("{} values", values.len()), reason));
        }
        let mut tally = RangeTally::new(model, &columns);
        for (r, row) in values.chunks_exact_mut(width.max(1)).enumerate().take(rows) {
            for (k, (v, &c)) in row.iter_mut().zip(&columns).enumerate() {
                let kind = model.coordinates[c].kind;
                // The value in the files' units, where the limits are said.
                let file_value = match (degrees, kind) {
                    (false, CoordinateKind::Rotational) => v.to_degrees(),
                    _ => *v,
                };
                if let Some(why) = bad_value(file_value) {
                    return Err(Error::invalid(format!("poses[{r}, {k}] ({})", model.coordinates[c].name), *v, why));
                }
                if degrees {
                    *v *= kind.from_file_factor();
                }
                tally.add(k, *v);
            }
        }
        let out_of_range = tally.messages(rows);
        Ok(ArrayRows { columns, values, rows, base: model.default_pose(), next: 0, out_of_range })
    }

    /// The model coordinates the columns give, in column order.
    pub fn columns(&self) -> &[usize] {
        &self.columns
    }

    /// Where the poses leave a coordinate's range, a sentence a coordinate (how many, the
    /// extremes, the range), as a pose file's are reported.
    pub fn out_of_range(&self) -> &[String] {
        &self.out_of_range
    }

    /// The number of poses.
    pub fn len(&self) -> usize {
        self.rows
    }

    /// Whether there are none.
    pub fn is_empty(&self) -> bool {
        self.rows == 0
    }
}

impl RowReader for ArrayRows {
    fn read(&mut self, max: usize, out: &mut Vec<f64>) -> Result<usize> {
        let n = max.min(self.rows - self.next);
        let width = self.columns.len();
        for r in self.next..self.next + n {
            let start = out.len();
            out.extend_from_slice(&self.base);
            for (&v, &c) in self.values[r * width..(r + 1) * width].iter().zip(&self.columns) {
                out[start + c] = v;
            }
        }
        self.next += n;
        Ok(n)
    }

    fn len_hint(&self) -> Option<usize> {
        Some(self.rows)
    }
}
