//! Grids of poses: the default sweep of a model file, and the checks every grid passes
//! (`--grid` takes the same).

use super::raw::RawGridAxis;
use super::Builder;
use crate::error::Result;
use crate::model::{GridAxis, Model, MAX_POSE_DEGREES};

impl Builder<'_> {
    /// The axes of the model's `[sweep]`.
    pub(super) fn sweep(&self, model: &Model, raw: &[RawGridAxis]) -> Result<Vec<GridAxis>> {
        let axes = raw
            .iter()
            .map(|g| grid_axis(model, g).map_err(|e| self.err("sweep", "grid", e)))
            .collect::<Result<Vec<_>>>()?;
        check_grid(model, &axes).map_err(|e| self.err("sweep", "grid", e))?;
        Ok(axes)
    }
}

/// The most values one grid axis takes.
pub const MAX_GRID_VALUES: usize = 1 << 30;

/// Checks a grid as a whole: no coordinate twice, and a product of axis lengths that fits.
pub fn check_grid(model: &Model, axes: &[GridAxis]) -> std::result::Result<(), String> {
    let mut total: usize = 1;
    for (k, a) in axes.iter().enumerate() {
        if axes[..k].iter().any(|b| b.coordinate == a.coordinate) {
            return Err(format!("coordinate \"{}\" appears in two grid axes", model.coordinates[a.coordinate].name));
        }
        total = total.checked_mul(a.len()).filter(|&t| t <= 1 << 40).ok_or("the grid has more than 2^40 poses")?;
    }
    Ok(())
}

/// The values of a grid axis over a model coordinate (degrees in, radians out); the message
/// says what is wrong.
pub fn grid_axis(model: &Model, g: &RawGridAxis) -> std::result::Result<GridAxis, String> {
    let coordinate = model.coordinate(&g.coordinate).ok_or_else(|| {
        format!(
            "unknown coordinate \"{}\" (the model has: {})",
            g.coordinate,
            model.coordinates.iter().map(|c| c.name.as_str()).collect::<Vec<_>>().join(", ")
        )
    })?;
    let kind = model.coordinates[coordinate].kind;
    if !g.start.is_finite() || !g.stop.is_finite() || g.start.abs().max(g.stop.abs()) > MAX_POSE_DEGREES {
        return Err(format!(
            "{}: start {} and stop {} must be finite and within ±{MAX_POSE_DEGREES:e} degrees",
            g.coordinate, g.start, g.stop
        ));
    }
    match (g.step, g.count) {
        (Some(step), None) => {
            if !(step.is_finite() && step > 0.0) {
                return Err(format!("{}: step {step} must be > 0", g.coordinate));
            }
            let span = g.stop - g.start;
            let steps = (span.abs() / step * (1.0 + 1e-12)).floor();
            if steps >= MAX_GRID_VALUES as f64 {
                return Err(format!(
                    "{}: {steps} steps of {step} from {} to {}: at most {MAX_GRID_VALUES} values an axis",
                    g.coordinate, g.start, g.stop
                ));
            }
            let dir = if span < 0.0 { -1.0 } else { 1.0 };
            Ok(GridAxis::stepped(coordinate, g.start, dir * step, steps as usize + 1).of_kind(kind))
        }
        (None, Some(count)) => {
            if count == 0 || count > MAX_GRID_VALUES {
                return Err(format!("{}: count {count} must lie in 1..={MAX_GRID_VALUES}", g.coordinate));
            }
            Ok(GridAxis::spanning(coordinate, g.start, g.stop, count).of_kind(kind))
        }
        _ => Err(format!("{}: give exactly one of step or count", g.coordinate)),
    }
}
