//! Which plots a run draws, and their data gathered as the chunks come: the curves of a 1-D
//! grid sweep (with the straight-line model, evaluated beside it on the CPU, when asked for) or
//! the heat maps of a 2-D one, for grids of at most [`MAX_PLOTTED_POSES`] poses. One rule for a
//! sweep and for the merge of its shards, so that both draw the same files.

use std::path::Path;

use super::files::Partial;
use super::heatmap::{muscle_heat_maps, Grid2};
use super::plot::{muscle_plots, Curves, MAX_PLOTTED_POSES};
use crate::error::Result;
use crate::evaluate::{Chunk, DeviceChoice, Evaluator};
use crate::model::{GridAxis, Line, Model};

/// The plots of a run, as its chunks come.
pub struct Plots<'m> {
    curves: Option<Curves>,
    heat: Option<Grid2>,
    /// The straight-line model on the CPU, moment arms about the swept coordinate alone.
    straight: Option<Evaluator<'m>>,
}

impl<'m> Plots<'m> {
    /// The plots of a run over `grid` (none for a pose file) of `total` poses with moment arms
    /// about `swept`; none unless `wanted`; the straight-line model beside the curves when
    /// `straight`.
    pub fn new(
        model: &'m Model,
        lines: &[Line],
        swept: &[usize],
        grid: Option<&[GridAxis]>,
        total: usize,
        wanted: bool,
        straight: bool,
    ) -> Result<Plots<'m>> {
        let grid = grid.filter(|_| wanted && total <= MAX_PLOTTED_POSES);
        let curves = grid.filter(|_| swept.len() == 1).map(|_| Curves::new(model, swept[0], straight));
        let heat = grid.and_then(|axes| Grid2::new(model, lines, axes));
        let straight = match curves.is_some() && straight {
            true => {
                let straight_lines = lines.iter().map(Line::straight).collect();
                // On the CPU, whose chunks are as the run hands them on.
                Some(Evaluator::new(model, straight_lines, DeviceChoice::Cpu, MAX_PLOTTED_POSES, &swept[..1])?)
            }
            false => None,
        };
        Ok(Plots { curves, heat, straight })
    }

    /// Adds a chunk (its poses numbered as in the whole run).
    pub fn push(&mut self, chunk: &Chunk<'_>) -> Result<()> {
        if let Some(h) = self.heat.as_mut() {
            h.push(chunk);
        }
        if let Some(c) = self.curves.as_mut() {
            let straight = self.straight.as_mut().map(|s| s.evaluate(chunk.poses, chunk.batch.n_poses)).transpose()?;
            c.push(chunk.poses, &chunk.batch, straight.as_ref());
        }
        Ok(())
    }

    /// Draws them into `out` (under temporary names), with what the summary and the terminal
    /// say of them; `wanted` as given to [`Plots::new`].
    pub fn draw(&self, model: &Model, lines: &[Line], wanted: bool, out: &Path) -> (Vec<Partial>, String) {
        draw_plots(model, lines, self.curves.as_ref(), self.heat.as_ref(), wanted, out)
    }
}

/// The plots of a 1-D sweep's `curves` or a 2-D grid's `heat` (none without them), and what
/// the summary and the terminal say of them.
fn draw_plots(
    model: &Model,
    lines: &[Line],
    curves: Option<&Curves>,
    heat: Option<&Grid2>,
    plots: bool,
    out: &Path,
) -> (Vec<Partial>, String) {
    let drawn = match (curves, heat) {
        _ if !plots => return (Vec::new(), "no plots (--no-plots)".to_string()),
        (Some(c), _) => muscle_plots(model, lines, c, out)
            .map(|p| (p, "plots: per muscle, <muscle>.svg and .png: length and moment arm against the swept coordinate")),
        (None, Some(g)) => muscle_heat_maps(model, g, out).map(|p| {
            (p, "plots: per muscle, <muscle>.svg and .png: heat maps of length and of the moment arms over the two swept coordinates")
        }),
        (None, None) => {
            return (
                Vec::new(),
                format!(
                    "no plots: they are drawn for grid sweeps of one or two coordinates of at most {MAX_PLOTTED_POSES} poses (pose files and larger grids have none)"
                ),
            )
        }
    };
    match drawn {
        Ok((files, what)) => (files, what.to_string()),
        Err(e) => (Vec::new(), format!("plots failed: {e}")),
    }
}
