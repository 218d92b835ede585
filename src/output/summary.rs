//! `summary.json` of a sweep: what was run, where each line ran, how long each stage took and
//! how the check went (README.md, "sweep").

use std::path::PathBuf;

use serde_json::{json, Value};

use super::check::CheckStats;
use crate::evaluate::RhythmStats;
use crate::model::{GridAxis, Line, Model};

/// Seconds per stage of a sweep.
#[derive(Clone, Copy, Debug, Default)]
pub struct Seconds {
    /// Setting up: the model on the device, the files opened.
    pub setup: f64,
    /// Evaluating and writing the chunks.
    pub evaluate_and_write: f64,
    /// The check.
    pub check: f64,
    /// The plots.
    pub plots: f64,
}

/// Everything the summary of a sweep says.
pub struct SweepSummary<'a> {
    /// The model.
    pub model: &'a Model,
    /// Its file, or the embedded name.
    pub model_source: &'a str,
    /// Its lines.
    pub lines: &'a [Line],
    /// The coordinates moment arms were taken about.
    pub swept: &'a [usize],
    /// The grid, when the poses came from one.
    pub grid: Option<&'a [GridAxis]>,
    /// Poses evaluated.
    pub poses: usize,
    /// The adapter, or "CPU (f64)".
    pub adapter: &'a str,
    /// `lean` or `full`, `None` on the CPU.
    pub gpu_kernel: Option<&'static str>,
    /// GPU results evaluated again on the CPU.
    pub gpu_fallbacks: usize,
    /// For each line, whether it ran on the GPU.
    pub on_gpu: &'a [bool],
    /// Seconds per stage.
    pub seconds: Seconds,
    /// The check's statistics, and the model scale its tolerance uses.
    pub check: &'a CheckStats,
    /// The model's length scale.
    pub scale: f64,
    /// What the plots are, or why there are none.
    pub plots: &'a str,
    /// The files written.
    pub files: &'a [PathBuf],
    /// What the model's rhythm came to, where it ran.
    pub rhythm: Option<RhythmStats>,
}

/// What a moment arm about coordinate `c` is, as summary.json says it.
fn moment_arm_kind(model: &Model, c: usize) -> &'static str {
    if model.is_driver(c) {
        "total: -dL/dq with the coordinates the rhythm drives moving along it"
    } else if model.couplers.iter().any(|k| k.partner(c).is_some()) {
        "along the coupler: -dL/dq with the coupled coordinate moving with it"
    } else {
        "partial: -dL/dq with every other coordinate held"
    }
}

impl SweepSummary<'_> {
    /// The rhythm: what drives what, and whether it ran.
    fn rhythm_json(&self) -> Value {
        let Some(r) = &self.model.rhythm else { return Value::Null };
        let names = |cs: &[usize]| cs.iter().map(|&c| self.model.coordinates[c].name.clone()).collect::<Vec<_>>();
        let stats = self.rhythm.unwrap_or_default();
        json!({
            "name": r.name,
            "drivers": names(&r.drivers),
            "driven": names(&r.driven),
            "applied": stats.poses > 0,
            "poses": stats.poses,
            "max_scapula_adjustment_degrees": stats.max_adjustment_degrees,
            "contact_not_converged": stats.not_converged,
            "kept_line": r.keep.name,
            "kept_line_max_length_error": stats.max_keep_error,
        })
    }

    /// The rhythm's contact constraints: each point's largest distance from its ellipsoid.
    fn constraints_json(&self) -> Value {
        let (Some(r), Some(stats)) = (&self.model.rhythm, self.rhythm) else { return json!([]) };
        let Some(c) = &r.contact else { return json!([]) };
        json!(c
            .points
            .iter()
            .zip(stats.max_distance)
            .map(|((name, _), d)| json!({"name": format!("{name} on {}", c.ellipsoid), "max_distance": d}))
            .collect::<Vec<_>>())
    }

    /// The summary as JSON.
    pub fn to_json(&self) -> Value {
        let (model, lines, on_gpu) = (self.model, self.lines, self.on_gpu);
        let any_gpu = on_gpu.iter().any(|&g| g);
        let mut device_per_set = serde_json::Map::new();
        for (l, line) in lines.iter().enumerate() {
            let set = line.obstacle_set(model);
            let dev = if on_gpu[l] { "gpu" } else { "cpu" };
            let entry = device_per_set.entry(set).or_insert(json!(dev));
            if entry != dev {
                *entry = json!("mixed");
            }
        }
        let evaluations = self.poses * lines.len();
        let s = &self.seconds;
        let check = self.check;
        let grid = self.grid.map(|axes| {
            axes.iter()
                .map(|a| {
                    let c = &model.coordinates[a.coordinate];
                    json!({
                        "coordinate": c.name,
                        "unit": c.file_unit(model.units),
                        "count": a.len(),
                        "start": c.to_file(a.value(0)),
                        "stop": c.to_file(a.value(a.len().saturating_sub(1))),
                    })
                })
                .collect::<Vec<_>>()
        });
        json!({
            "model": model.name,
            "model_source": self.model_source,
            "units": model.units.as_str(),
            "moment_arm_units": format!("{} per radian", model.units.as_str()),
            "coordinates": model.coordinates.iter().map(|c| json!({"name": c.name, "unit": c.file_unit(model.units), "default": c.to_file(c.default), "min": c.to_file(c.min), "max": c.to_file(c.max), "clamped": c.clamped, "locked": c.locked})).collect::<Vec<_>>(),
            "swept": self.swept.iter().map(|&c| model.coordinates[c].name.clone()).collect::<Vec<_>>(),
            "moment_arms": self.swept.iter().map(|&c| json!({"coordinate": model.coordinates[c].name, "derivative": moment_arm_kind(model, c)})).collect::<Vec<_>>(),
            "rhythm": self.rhythm_json(),
            "constraints": self.constraints_json(),
            "grid": grid,
            "counts": {"poses": self.poses, "lines": lines.len(), "muscles": model.muscles.len(), "evaluations": evaluations},
            "adapter": self.adapter,
            "gpu_kernel": self.gpu_kernel,
            "gpu_fallbacks": self.gpu_fallbacks,
            "device_per_obstacle_set": device_per_set,
            "line_devices": on_gpu.iter().map(|&g| if g { "gpu" } else { "cpu" }).collect::<Vec<_>>(),
            "line_t": lines.iter().map(|l| [l.t_origin, l.t_insertion]).collect::<Vec<_>>(),
            "muscle_flags": model.muscles.iter().filter_map(|m| m.flag.as_ref().map(|f| json!({"muscle": m.name, "flag": f}))).collect::<Vec<_>>(),
            "lengths_dtype": if any_gpu { "float32" } else { "float64" },
            "status_codes": {"0": "straight", "1": "wrapped", "2": "inside"},
            "flag_bits": {"1": "pierces: a straight piece cuts an obstacle", "4": "an iterative solve did not converge", "8": "capped cylinder fall-back path"},
            "seconds": {"setup": s.setup, "evaluate_and_write": s.evaluate_and_write, "check": s.check, "plots": s.plots},
            "evaluations_per_second": evaluations as f64 / s.evaluate_and_write.max(1e-9),
            "check": {
                "samples": check.samples,
                "max_length_error": check.max_error,
                "median_length_error": check.median_error,
                "tolerance": format!("max(1e-5 L, 1e-6 x model scale {:.6})", self.scale),
                "near_threshold_status_flips": check.near_threshold,
                "failures": check.failures,
                "examples": check.examples,
            },
            "plots": self.plots,
            "files": self.files.iter().map(|f| f.file_name().map(|n| n.to_string_lossy().to_string())).collect::<Vec<_>>(),
        })
    }
}
