//! `musclewrap._musclewrap`, the compiled half of the Python module: a thin layer over the
//! musclewrap crate. The package's Python half (`musclewrap/__init__.py`) builds the public
//! API on it: it turns names into coordinate indices and dicts into columns, and wraps the
//! dicts of numpy arrays that come back. Every evaluation runs with the GIL released; every
//! library error becomes a Python exception that carries its message (the field and value).

use std::sync::{Arc, Mutex};

use musclewrap::evaluate::gpu::cases::CasePipelines;
use musclewrap::evaluate::gpu::GpuContext;
use musclewrap::evaluate::{Collected, DeviceChoice, Evaluator};
use musclewrap::model::file::check_grid;
use musclewrap::model::source::{self, Loaded, ModelKind};
use musclewrap::model::{osim, CoordinateKind, GridAxis, Model as RustModel};
use musclewrap::output::jsonl::{error_json, eval_cases, parse_case};
use musclewrap::poses::{out_of_range, stepped_axis, ArrayRows, Grid, PoseSource};
use musclewrap::Error;
use numpy::ndarray::{Array2, Array3};
use numpy::{IntoPyArray, PyReadonlyArray2};
use pyo3::exceptions::{
    PyFileNotFoundError, PyIsADirectoryError, PyKeyboardInterrupt, PyOSError, PyPermissionError, PyRuntimeError,
    PyValueError,
};
use pyo3::prelude::*;
use pyo3::types::PyDict;

pyo3::create_exception!(
    _musclewrap,
    ModelError,
    PyValueError,
    "A model (TOML or OpenSim .osim) that does not describe a valid model; the message names the file, and the line where the file has one."
);
pyo3::create_exception!(_musclewrap, GpuError, PyRuntimeError, "The GPU could not do what was asked.");

/// The library's error as the Python exception a user would catch.
fn py_err(e: Error) -> PyErr {
    let message = e.to_string();
    match e {
        Error::Io { source, .. } => match source.kind() {
            std::io::ErrorKind::NotFound => PyFileNotFoundError::new_err(message),
            std::io::ErrorKind::PermissionDenied => PyPermissionError::new_err(message),
            std::io::ErrorKind::IsADirectory => PyIsADirectoryError::new_err(message),
            _ => PyOSError::new_err(message),
        },
        Error::Model { .. } | Error::Osim { .. } => ModelError::new_err(message),
        Error::Gpu(_) => GpuError::new_err(message),
        Error::Interrupted => PyKeyboardInterrupt::new_err("interrupted"),
        Error::Plot(_) => PyRuntimeError::new_err(message),
        Error::InvalidInput { .. } | Error::Parse { .. } | Error::Poses { .. } | Error::Shard { .. } => {
            PyValueError::new_err(message)
        }
    }
}

/// A model and what it was made from (its text, for files: a pickled model needs no file).
#[pyclass(frozen, module = "musclewrap._musclewrap", name = "Model")]
struct PyModel {
    model: Arc<RustModel>,
    /// How it was made, so that a pickled one is made again the same way.
    kind: ModelKind,
    /// The embedded model's name, or the file as the user gave it.
    source: String,
    /// A file's text (empty for an embedded model).
    text: String,
    skip_unsupported: bool,
    /// What the OpenSim reader noted, and where OpenSim's own answer differs by design.
    notes: Vec<String>,
    /// [`RustModel::fingerprint`], once.
    fingerprint: String,
}

/// What [`PyModel::_rebuild`] takes: the kind, the source, a file's text, `skip_unsupported`.
type Recipe = (String, String, String, bool);

impl PyModel {
    fn build(kind: ModelKind, source: String, text: String, skip_unsupported: bool) -> Result<PyModel, Error> {
        PyModel::of(
            source::from_text(kind, &source, text, osim::Options { skip_unsupported })?,
            source,
            skip_unsupported,
        )
    }

    fn of(loaded: Loaded, source: String, skip_unsupported: bool) -> Result<PyModel, Error> {
        let Loaded { model, kind, text, notes, differences } = loaded;
        let notes = notes.into_iter().chain(differences.iter().map(|d| format!("differs from OpenSim: {d}"))).collect();
        let fingerprint = model.fingerprint();
        Ok(PyModel { model: Arc::new(model), kind, source, text, skip_unsupported, notes, fingerprint })
    }
}

fn device_choice(device: &str) -> PyResult<DeviceChoice> {
    match device {
        "auto" => Ok(DeviceChoice::Auto),
        "cpu" => Ok(DeviceChoice::Cpu),
        "gpu" => Ok(DeviceChoice::Gpu),
        other => Err(PyValueError::new_err(format!("device = {other:?}: must be \"auto\", \"cpu\" or \"gpu\""))),
    }
}

/// A coordinate's value inside the model in the unit the caller uses: degrees for an angle
/// (`degrees`), else as it is.
fn outside(kind: CoordinateKind, v: f64, degrees: bool) -> f64 {
    match (kind, degrees) {
        (CoordinateKind::Rotational, true) => v.to_degrees(),
        _ => v,
    }
}

/// Poses to evaluate, as they cross into the run without the GIL.
enum Poses {
    Rows(ArrayRows),
    Grid(Grid),
}

/// What a run came to, before it becomes Python objects.
struct Run {
    collected: Collected,
    moments: usize,
    adapter: Option<String>,
    gpu_kernel: Option<&'static str>,
    gpu_fallbacks: usize,
    on_gpu: Vec<bool>,
    notes: Vec<String>,
}

/// The threads a process evaluates on: rayon's pool, made again in a process forked from one
/// that had made it (its threads do not survive a fork: a child would wait on them for ever).
fn pool() -> PyResult<Arc<rayon::ThreadPool>> {
    static POOL: Mutex<Option<(u32, Arc<rayon::ThreadPool>)>> = Mutex::new(None);
    let mut pool = POOL.lock().unwrap_or_else(std::sync::PoisonError::into_inner);
    let pid = std::process::id();
    match pool.as_ref() {
        Some((p, threads)) if *p == pid => Ok(Arc::clone(threads)),
        stale => {
            if let Some(parents) = stale.cloned() {
                std::mem::forget(parents); // the parent's threads: never joined here
            }
            let built = rayon::ThreadPoolBuilder::new().build();
            let threads =
                Arc::new(built.map_err(|e| PyRuntimeError::new_err(format!("no threads to evaluate on: {e}")))?);
            *pool = Some((pid, Arc::clone(&threads)));
            Ok(threads)
        }
    }
}

impl PyModel {
    /// Moment-arm coordinates must be the model's.
    fn check_moments(&self, moments: &[usize]) -> PyResult<()> {
        let n = self.model.coordinates.len();
        match moments.iter().position(|&m| m >= n) {
            Some(k) => {
                Err(PyValueError::new_err(format!("moments[{k}] = {}: the model has {n} coordinates", moments[k])))
            }
            None => Ok(()),
        }
    }

    /// Evaluates every pose of `source` with the GIL released, Ctrl-C checked between chunks.
    fn run(
        &self,
        py: Python<'_>,
        poses: Poses,
        given: Vec<usize>,
        moments: Vec<usize>,
        device: DeviceChoice,
        chunk_poses: usize,
    ) -> PyResult<Run> {
        let model = Arc::clone(&self.model);
        let signal: Mutex<Option<PyErr>> = Mutex::new(None);
        let threads = pool()?;
        let result = py.detach(|| -> Result<Run, Error> {
            threads.install(|| {
                let mut source = match poses {
                    Poses::Rows(rows) => PoseSource::Rows(Box::new(rows)),
                    Poses::Grid(grid) => PoseSource::Grid(grid),
                };
                let lines = model.lines();
                let mut ev = Evaluator::new(&model, lines, device, chunk_poses, &moments)?.with_given(&given);
                let collected = ev.collect(&mut source, chunk_poses, |_| {
                    // A pending Ctrl-C (seen on the main thread only) ends the run.
                    Python::attach(|py| py.check_signals()).map_err(|e| {
                        *signal.lock().unwrap_or_else(std::sync::PoisonError::into_inner) = Some(e);
                        Error::Interrupted
                    })
                })?;
                Ok(Run {
                    collected,
                    moments: moments.len(),
                    adapter: ev.adapter().map(|a| a.to_string()),
                    gpu_kernel: ev.gpu_kernel(),
                    gpu_fallbacks: ev.gpu_fallbacks(),
                    on_gpu: ev.on_gpu(),
                    notes: ev.notes().to_vec(),
                })
            })
        });
        match result {
            Ok(run) => Ok(run),
            Err(Error::Interrupted) => {
                Err(signal.into_inner().ok().flatten().unwrap_or_else(|| PyKeyboardInterrupt::new_err("interrupted")))
            }
            Err(e) => Err(py_err(e)),
        }
    }

    /// A run's results as a dict of numpy arrays and plain values.
    fn results<'py>(
        &self,
        py: Python<'py>,
        run: Run,
        degrees: bool,
        warnings: Vec<String>,
    ) -> PyResult<Bound<'py, PyDict>> {
        let Run { collected, moments, adapter, gpu_kernel, gpu_fallbacks, on_gpu, notes } = run;
        let Collected { mut poses, batch, rhythm } = collected;
        let (n, lines, coordinates) = (batch.n_poses, batch.n_lines, self.model.coordinates.len());
        let shape_err = |e: numpy::ndarray::ShapeError| PyRuntimeError::new_err(format!("result shape: {e}"));
        for row in poses.chunks_exact_mut(coordinates.max(1)) {
            for (v, c) in row.iter_mut().zip(&self.model.coordinates) {
                *v = outside(c.kind, *v, degrees);
            }
        }
        let d = PyDict::new(py);
        d.set_item("lengths", Array2::from_shape_vec((n, lines), batch.lengths).map_err(shape_err)?.into_pyarray(py))?;
        d.set_item("status", Array2::from_shape_vec((n, lines), batch.status).map_err(shape_err)?.into_pyarray(py))?;
        d.set_item("flags", Array2::from_shape_vec((n, lines), batch.flags).map_err(shape_err)?.into_pyarray(py))?;
        let arms = Array3::from_shape_vec((n, lines, moments), batch.moment_arms).map_err(shape_err)?;
        d.set_item("moment_arms", arms.into_pyarray(py))?;
        d.set_item("poses", Array2::from_shape_vec((n, coordinates), poses).map_err(shape_err)?.into_pyarray(py))?;
        let rhythm = match rhythm.is_empty() {
            true => None,
            false => {
                let rows: Vec<f64> = rhythm.iter().flat_map(|p| p.row()).collect();
                Some(Array2::from_shape_vec((rhythm.len(), 4), rows).map_err(shape_err)?.into_pyarray(py))
            }
        };
        d.set_item("rhythm", rhythm)?;
        d.set_item("adapter", adapter)?;
        d.set_item("gpu_kernel", gpu_kernel)?;
        d.set_item("gpu_fallbacks", gpu_fallbacks)?;
        d.set_item("on_gpu", on_gpu)?;
        d.set_item("notes", notes)?;
        d.set_item("warnings", warnings)?;
        Ok(d)
    }
}

#[pymethods]
impl PyModel {
    /// Loads `name_or_path`: an embedded model by name, a model file (.toml) or an OpenSim model
    /// (.osim). The file is read once; the model keeps its text.
    #[staticmethod]
    #[pyo3(signature = (name_or_path, skip_unsupported = false))]
    fn load(name_or_path: std::path::PathBuf, skip_unsupported: bool) -> PyResult<PyModel> {
        let source = name_or_path.to_string_lossy().into_owned();
        // As the command line reads MODEL (the library's one rule).
        let loaded = source::load_named(&source, "name_or_path", osim::Options { skip_unsupported }).map_err(py_err)?;
        PyModel::of(loaded, source, skip_unsupported).map_err(py_err)
    }

    /// Makes a model again from what [`PyModel::__reduce__`] kept.
    #[staticmethod]
    fn _rebuild(kind: &str, source: String, text: String, skip_unsupported: bool) -> PyResult<PyModel> {
        let kind = ModelKind::parse(kind)
            .ok_or_else(|| PyValueError::new_err(format!("kind = {kind:?}: not a kind of model source")))?;
        PyModel::build(kind, source, text, skip_unsupported).map_err(py_err)
    }

    /// Pickling: the model is made again from its source (the embedded name, or the file's
    /// text as it was read), not from its tables.
    fn __reduce__<'py>(slf: &Bound<'py, Self>) -> PyResult<(Bound<'py, PyAny>, Recipe)> {
        let m = slf.get();
        let rebuild = slf.get_type().getattr("_rebuild")?;
        Ok((rebuild, (m.kind.as_str().to_string(), m.source.clone(), m.text.clone(), m.skip_unsupported)))
    }

    #[getter]
    fn name(&self) -> String {
        self.model.name.clone()
    }

    #[getter]
    fn source(&self) -> String {
        self.source.clone()
    }

    #[getter]
    fn fingerprint(&self) -> String {
        self.fingerprint.clone()
    }

    #[getter]
    fn coordinate_names(&self) -> Vec<String> {
        self.model.coordinates.iter().map(|c| c.name.clone()).collect()
    }

    #[getter]
    fn kind(&self) -> &'static str {
        self.kind.as_str()
    }

    #[getter]
    fn units(&self) -> &'static str {
        self.model.units.as_str()
    }

    #[getter]
    fn notes(&self) -> Vec<String> {
        self.notes.clone()
    }

    /// One dict a coordinate, in the model's order; values in degrees for an angle.
    #[getter]
    fn coordinates<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let m = &self.model;
        m.coordinates
            .iter()
            .enumerate()
            .map(|(i, c)| {
                let d = PyDict::new(py);
                d.set_item("name", &c.name)?;
                d.set_item("kind", c.kind.as_str())?;
                d.set_item("unit", c.file_unit(m.units))?;
                d.set_item("default", outside(c.kind, c.default, true))?;
                d.set_item("min", outside(c.kind, c.min, true))?;
                d.set_item("max", outside(c.kind, c.max, true))?;
                d.set_item("locked", c.locked)?;
                d.set_item("clamped", c.clamped)?;
                d.set_item("driver", m.is_driver(i))?;
                d.set_item("body", &m.bodies[c.body].name)?;
                Ok(d)
            })
            .collect()
    }

    /// One dict a line, as lines.csv has them.
    #[getter]
    fn lines<'py>(&self, py: Python<'py>) -> PyResult<Vec<Bound<'py, PyDict>>> {
        let m = &self.model;
        m.lines()
            .iter()
            .enumerate()
            .map(|(i, l)| {
                let (o, s) = l.end_bodies();
                let d = PyDict::new(py);
                d.set_item("line", i)?;
                d.set_item("muscle", &m.muscles[l.muscle].name)?;
                d.set_item("line_in_muscle", l.index_in_muscle)?;
                d.set_item("obstacle_set", l.obstacle_set(m))?;
                d.set_item("origin_body", &m.bodies[o].name)?;
                d.set_item("insertion_body", &m.bodies[s].name)?;
                Ok(d)
            })
            .collect()
    }

    #[getter]
    fn muscles(&self) -> Vec<String> {
        self.model.muscles.iter().map(|m| m.name.clone()).collect()
    }

    /// The coordinates of the model's own sweep (`[sweep]`), in its order.
    #[getter]
    fn sweep_coordinates(&self) -> Vec<usize> {
        self.model.sweep.iter().map(|a| a.coordinate).collect()
    }

    /// Evaluates every line at the poses `values` ((n, len(columns)), the columns model
    /// coordinates; the others at their defaults), with moment arms about `moments`, the pose
    /// rule taking the coordinates `columns` as given.
    #[pyo3(signature = (columns, values, degrees, moments, device, chunk_poses))]
    #[allow(clippy::too_many_arguments)] // the Python call's arguments, one parameter each
    fn _evaluate<'py>(
        &self,
        py: Python<'py>,
        columns: Vec<usize>,
        values: PyReadonlyArray2<'py, f64>,
        degrees: bool,
        moments: Vec<usize>,
        device: &str,
        chunk_poses: usize,
    ) -> PyResult<Bound<'py, PyDict>> {
        let device = device_choice(device)?;
        self.check_moments(&moments)?;
        let array = values.as_array();
        if array.ncols() != columns.len() {
            return Err(PyValueError::new_err(format!(
                "poses has {} columns for {} coordinates",
                array.ncols(),
                columns.len()
            )));
        }
        let rows = array.nrows();
        // Row-major whatever the array's layout (a Fortran-ordered one is contiguous too).
        let flat: Vec<f64> = match array.as_slice() {
            Some(row_major) => row_major.to_vec(),
            None => array.iter().copied().collect(),
        };
        let rows = ArrayRows::new(&self.model, columns.clone(), flat, rows, degrees).map_err(py_err)?;
        let warnings = rows.out_of_range().to_vec();
        let run = self.run(py, Poses::Rows(rows), columns, moments, device, chunk_poses)?;
        self.results(py, run, degrees, warnings)
    }

    /// Evaluates every line over a grid: `axes` as (coordinate, start, stop, step) in degrees
    /// for an angle, or the model's own sweep when None; moment arms about `moments`.
    #[pyo3(signature = (axes, moments, device, chunk_poses))]
    fn _sweep<'py>(
        &self,
        py: Python<'py>,
        axes: Option<Vec<(String, f64, f64, f64)>>,
        moments: Vec<usize>,
        device: &str,
        chunk_poses: usize,
    ) -> PyResult<Bound<'py, PyDict>> {
        let device = device_choice(device)?;
        self.check_moments(&moments)?;
        let axes: Vec<GridAxis> = match axes {
            None if self.model.sweep.is_empty() => {
                return Err(PyValueError::new_err(format!(
                    "the model {} has no [sweep]: give grid={{name: (start, stop, step)}}",
                    self.source
                )))
            }
            None => self.model.sweep.clone(),
            Some(axes) => axes
                .into_iter()
                .map(|(coordinate, start, stop, step)| {
                    stepped_axis(&self.model, &coordinate, start, stop, step)
                        .map_err(|m| PyValueError::new_err(format!("grid: {m}")))
                })
                .collect::<PyResult<_>>()?,
        };
        check_grid(&self.model, &axes).map_err(|m| PyValueError::new_err(format!("grid: {m}")))?;
        let warnings = out_of_range(&self.model, &axes);
        let given: Vec<usize> = axes.iter().map(|a| a.coordinate).collect();
        let grid = Grid::new(&self.model, axes);
        let run = self.run(py, Poses::Grid(grid), given, moments, device, chunk_poses)?;
        self.results(py, run, true, warnings)
    }

    fn __repr__(&self) -> String {
        format!(
            "musclewrap.Model({:?}: {}, {} coordinates, {} muscles, {} lines)",
            self.source,
            self.model.name,
            self.model.coordinates.len(),
            self.model.muscles.len(),
            self.model.lines().len()
        )
    }
}

/// Answers `musclewrap eval` cases, one JSON text each, in order: a result's or an error's
/// JSON text each (the error names the field and the value). With `device` "gpu", sphere and
/// cylinder cases run on the GPU in f32, the others on the f64 reference.
#[pyfunction]
#[pyo3(signature = (cases, device = "cpu"))]
fn _eval_json(py: Python<'_>, cases: Vec<String>, device: &str) -> PyResult<Vec<String>> {
    let gpu = match device {
        "cpu" => false,
        "gpu" => true,
        other => return Err(PyValueError::new_err(format!("device = {other:?}: must be \"cpu\" or \"gpu\""))),
    };
    py.detach(|| -> Result<Vec<String>, Error> {
        let block: Vec<((), Result<_, serde_json::Value>)> =
            cases.iter().map(|text| ((), parse_case(text).map_err(|(id, e)| error_json(&id, &e)))).collect();
        let answers = match gpu {
            false => eval_cases(&block, None)?,
            true => {
                let ctx = GpuContext::shared_from_env()?
                    .ok_or_else(|| Error::Gpu("no GPU adapter found (use device=\"cpu\")".into()))?;
                let pipes = CasePipelines::new(&ctx)?;
                eval_cases(&block, Some((&ctx, &pipes)))?
            }
        };
        Ok(answers.into_iter().map(|a| a.unwrap_or_else(|e| e).to_string()).collect())
    })
    .map_err(py_err)
}

#[pymodule]
fn _musclewrap(m: &Bound<'_, PyModule>) -> PyResult<()> {
    m.add_class::<PyModel>()?;
    m.add_function(wrap_pyfunction!(_eval_json, m)?)?;
    m.add("ModelError", m.py().get_type::<ModelError>())?;
    m.add("GpuError", m.py().get_type::<GpuError>())?;
    m.add("__version__", env!("CARGO_PKG_VERSION"))?;
    Ok(())
}
