//! Per-muscle heat maps of a 2-D grid sweep, SVG and PNG: the mean over the muscle's lines of
//! its length and of its moment arm about each of the two swept coordinates, over the grid
//! (the first axis across, the second up), each panel with its colour scale: lengths from dark
//! blue (shortest) to yellow, moment arms from blue (negative) through white (0) to red.

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::files::Partial;
use super::plot::muscle_files;
use crate::error::{Error, Result};
use crate::evaluate::Chunk;
use crate::model::{GridAxis, Line, Model};

/// The grid's values of a 2-D sweep, for the heat maps: per muscle and grid point the mean of
/// its lines' lengths and moment arms about the two swept coordinates.
pub struct Grid2 {
    axes: [GridAxis; 2],
    /// The swept coordinates' names and units.
    names: [String; 2],
    units: [&'static str; 2],
    /// Each axis's values, in the files' unit.
    values: [Vec<f64>; 2],
    /// Per (grid point, muscle): sum of lengths, of moment arms about axis 0 and axis 1, lines.
    sums: Vec<[f64; 4]>,
    muscles: usize,
    /// Each line's muscle.
    muscle_of: Vec<usize>,
}

impl Grid2 {
    /// Empty heat maps over the grid `axes` (two axes, moment arms about both in that order).
    pub fn new(model: &Model, lines: &[Line], axes: &[GridAxis]) -> Option<Grid2> {
        let [a, b] = axes else { return None };
        let coordinate = |g: &GridAxis| &model.coordinates[g.coordinate];
        Some(Grid2 {
            names: [coordinate(a).name.clone(), coordinate(b).name.clone()],
            units: [coordinate(a).file_unit(model.units), coordinate(b).file_unit(model.units)],
            values: [a, b].map(|g| g.values().map(|v| coordinate(g).to_file(v)).collect()),
            sums: vec![[0.0; 4]; a.len() * b.len() * model.muscles.len()],
            muscles: model.muscles.len(),
            muscle_of: lines.iter().map(|l| l.muscle).collect(),
            axes: [a.clone(), b.clone()],
        })
    }

    /// Adds a chunk of the grid's poses (in grid order, moment arms about the two axes first).
    pub fn push(&mut self, chunk: &Chunk<'_>) {
        let b = &chunk.batch;
        for k in 0..b.n_poses {
            let point = chunk.first_pose + k;
            for (l, &m) in self.muscle_of.iter().enumerate() {
                let i = k * b.n_lines + l;
                let s = &mut self.sums[point * self.muscles + m];
                s[0] += b.lengths[i];
                s[1] += b.moment_arms[i * b.n_moments];
                s[2] += b.moment_arms[i * b.n_moments + 1];
                s[3] += 1.0;
            }
        }
    }

    /// The mean of quantity `q` (0 length, 1 and 2 the moment arms) of muscle `m` at grid
    /// point (i, j).
    fn mean(&self, m: usize, q: usize, i: usize, j: usize) -> f64 {
        let s = &self.sums[(i * self.axes[1].len() + j) * self.muscles + m];
        s[q] / s[3].max(1.0)
    }
}

const WIDTH: u32 = 1500;
const HEIGHT: u32 = 520;

/// A colour on the lengths' scale, t in [0, 1]: dark blue to teal to yellow.
fn sequential(t: f64) -> RGBColor {
    let stops = [(0.0, (40, 30, 110)), (0.5, (30, 150, 140)), (1.0, (250, 230, 50))];
    blend(&stops, t)
}

/// A colour on the moment arms' scale, t in [-1, 1]: blue, white at 0, red.
fn diverging(t: f64) -> RGBColor {
    blend(&[(-1.0, (40, 70, 180)), (0.0, (250, 250, 250)), (1.0, (190, 40, 40))], t)
}

fn blend(stops: &[(f64, (u8, u8, u8))], t: f64) -> RGBColor {
    let t = t.clamp(stops[0].0, stops[stops.len() - 1].0);
    let k = stops.windows(2).position(|w| t <= w[1].0).unwrap_or(stops.len() - 2);
    let ((t0, a), (t1, b)) = (stops[k], stops[k + 1]);
    let f = if t1 > t0 { (t - t0) / (t1 - t0) } else { 0.0 };
    let mix = |x: u8, y: u8| (x as f64 + (y as f64 - x as f64) * f).round() as u8;
    RGBColor(mix(a.0, b.0), mix(a.1, b.1), mix(a.2, b.2))
}

/// Cell edges of an axis's values: halfway between neighbours, half a step beyond the ends.
fn edges(values: &[f64]) -> Vec<f64> {
    let n = values.len();
    let step = if n > 1 { values[1] - values[0] } else { 1.0 };
    let mut e = Vec::with_capacity(n + 1);
    e.push(values[0] - step / 2.0);
    for w in values.windows(2) {
        e.push((w[0] + w[1]) / 2.0);
    }
    e.push(values[n - 1] + step / 2.0);
    e
}

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    g: &Grid2,
    m: usize,
    q: usize,
    title: &str,
    unit: &str,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let (nx, ny) = (g.values[0].len(), g.values[1].len());
    let cells: Vec<(usize, usize, f64)> =
        (0..nx).flat_map(|i| (0..ny).map(move |j| (i, j))).map(|(i, j)| (i, j, g.mean(m, q, i, j))).collect();
    let finite = || cells.iter().map(|c| c.2).filter(|v| v.is_finite());
    let (lo, hi) = finite().fold((f64::INFINITY, f64::NEG_INFINITY), |(l, h), v| (l.min(v), h.max(v)));
    let (lo, hi) = if lo.is_finite() { (lo, hi) } else { (0.0, 0.0) };
    let amax = lo.abs().max(hi.abs()).max(1e-12);
    let colour = |v: f64| match (q, v.is_finite()) {
        (_, false) => RGBColor(128, 128, 128),
        (0, true) => sequential(if hi > lo { (v - lo) / (hi - lo) } else { 0.5 }),
        (_, true) => diverging(v / amax),
    };
    let (ex, ey) = (edges(&g.values[0]), edges(&g.values[1]));
    let (map, bar) = area.split_horizontally(area.dim_in_pixel().0 as i32 - 90);
    let mut chart = ChartBuilder::on(&map)
        .caption(title, ("sans-serif", 18))
        .margin(10)
        .x_label_area_size(40)
        .y_label_area_size(55)
        .build_cartesian_2d(ex[0]..ex[nx], ey[0]..ey[ny])?;
    chart
        .configure_mesh()
        .disable_mesh()
        .x_desc(format!("{} ({})", g.names[0], g.units[0]))
        .y_desc(format!("{} ({})", g.names[1], g.units[1]))
        .label_style(("sans-serif", 13))
        .draw()?;
    chart.draw_series(
        cells.iter().map(|&(i, j, v)| Rectangle::new([(ex[i], ey[j]), (ex[i + 1], ey[j + 1])], colour(v).filled())),
    )?;
    // The colour scale: its ends and middle labelled.
    let (scale_lo, scale_hi) = if q == 0 { (lo, hi) } else { (-amax, amax) };
    let mut scale = ChartBuilder::on(&bar)
        .margin_top(40)
        .margin_bottom(50)
        .margin_right(8)
        .y_label_area_size(50)
        .build_cartesian_2d(0.0..1.0, scale_lo..scale_hi.max(scale_lo + 1e-12))?;
    scale
        .configure_mesh()
        .disable_mesh()
        .disable_x_axis()
        .y_labels(5)
        .y_desc(unit)
        .label_style(("sans-serif", 12))
        .draw()?;
    let steps = 64;
    scale.draw_series((0..steps).map(|k| {
        let (a, b) = (k as f64 / steps as f64, (k + 1) as f64 / steps as f64);
        let v = scale_lo + (scale_hi - scale_lo) * (a + b) / 2.0;
        let (y0, y1) = (scale_lo + (scale_hi - scale_lo) * a, scale_lo + (scale_hi - scale_lo) * b);
        Rectangle::new([(0.0, y0), (1.0, y1)], colour(v).filled())
    }))?;
    Ok(())
}

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    g: &Grid2,
    m: usize,
    name: &str,
    units: &str,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let panels = root.split_evenly((1, 3));
    panel(&panels[0], g, m, 0, &format!("{name}: length (mean of its lines)"), &format!("length ({units})"))?;
    for k in 0..2 {
        let title = format!("{name}: moment arm about {}", g.names[k]);
        panel(&panels[k + 1], g, m, k + 1, &title, &format!("moment arm ({units}/rad)"))?;
    }
    root.present()
}

/// Draws `<muscle>.svg` and `<muscle>.png`, a heat map of each muscle over the 2-D grid, into
/// `out`; returns the files, still under their temporary names.
pub fn muscle_heat_maps(model: &Model, g: &Grid2, out: &Path) -> Result<Vec<Partial>> {
    let plot_err = |e: &dyn std::fmt::Display| Error::Plot(e.to_string());
    let units = model.units.as_str();
    muscle_files(model, out, |m, svg, png| {
        let name = &model.muscles[m].name;
        draw(SVGBackend::new(svg, (WIDTH, HEIGHT)).into_drawing_area(), g, m, name, units).map_err(|e| plot_err(&e))?;
        draw(BitMapBackend::new(png, (WIDTH, HEIGHT)).into_drawing_area(), g, m, name, units).map_err(|e| plot_err(&e))
    })
}
