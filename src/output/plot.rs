//! Per-muscle plots of a 1-D sweep, SVG and PNG: length and moment arm against the swept
//! coordinate, the muscle's lines as a band (min to max) with their mean, wrap onsets marked,
//! and with `--straight` the straight-line model's mean beside it (after Garner & Pandy's
//! Figs 5, 7, 8 and 9).

use std::path::Path;

use plotters::coord::Shift;
use plotters::prelude::*;

use super::files::Partial;
use crate::error::{Error, Result};
use crate::evaluate::Batch;
use crate::model::{Coordinate, Line, Model};

/// Per-muscle curves of a 1-D sweep, for the plots.
pub struct Curves {
    /// The swept coordinate's name.
    pub coordinate: String,
    /// Its index in the model.
    swept: usize,
    /// The coordinate itself, whose values the x axis gives in the files' unit.
    swept_coordinate: Coordinate,
    /// Its values, degrees.
    pub x: Vec<f64>,
    /// Length per (pose, line).
    pub lengths: Vec<f64>,
    /// Moment arm per (pose, line) about the swept coordinate.
    pub arms: Vec<f64>,
    /// Status per (pose, line).
    pub status: Vec<u8>,
    /// The straight-line model's length and moment arm per (pose, line), with `--straight`.
    pub straight: Option<(Vec<f64>, Vec<f64>)>,
}

/// The most poses a 1-D sweep may have and still be plotted.
pub const MAX_PLOTTED_POSES: usize = 100_000;

impl Curves {
    /// Empty curves over the coordinate `swept` (the sweep's first moment coordinate), with
    /// room for the straight-line model when `straight`.
    pub fn new(model: &Model, swept: usize, straight: bool) -> Curves {
        Curves {
            coordinate: model.coordinates[swept].name.clone(),
            swept,
            swept_coordinate: model.coordinates[swept].clone(),
            x: Vec::new(),
            lengths: Vec::new(),
            arms: Vec::new(),
            status: Vec::new(),
            straight: straight.then(|| (Vec::new(), Vec::new())),
        }
    }

    /// Appends a chunk: its poses (row-major, radians), its results, whose first moment
    /// coordinate is the swept one, and the straight-line model's at the same poses (lengths
    /// and moment arms about the swept coordinate alone) when the curves have room for it.
    pub fn push(&mut self, poses: &[f64], batch: &Batch, straight: Option<&Batch>) {
        let (n_lines, n_m) = (batch.n_lines, batch.n_moments);
        let n_c = poses.len() / batch.n_poses.max(1);
        for k in 0..batch.n_poses {
            self.x.push(self.swept_coordinate.to_file(poses[k * n_c + self.swept]));
        }
        self.lengths.extend_from_slice(&batch.lengths);
        self.status.extend_from_slice(&batch.status);
        self.arms.extend((0..batch.n_poses * n_lines).map(|i| batch.moment_arms[i * n_m]));
        if let (Some((sl, sa)), Some(b)) = (self.straight.as_mut(), straight) {
            sl.extend_from_slice(&b.lengths);
            sa.extend_from_slice(&b.moment_arms);
        }
    }
}

const WIDTH: u32 = 1100;
const HEIGHT: u32 = 700;

fn plot_err(e: impl std::fmt::Display) -> Error {
    Error::Plot(e.to_string())
}

/// A file name made of a muscle's name: letters, digits, `-` and `_`.
pub fn file_stem(name: &str) -> String {
    name.chars().map(|c| if c.is_ascii_alphanumeric() || c == '-' || c == '_' { c } else { '_' }).collect()
}

/// One muscle's series over the sweep.
struct Series {
    name: String,
    units: String,
    coordinate: String,
    x_unit: &'static str,
    x: Vec<f64>,
    /// (min, mean, max) length and moment arm per pose.
    length: Vec<(f64, f64, f64)>,
    arm: Vec<(f64, f64, f64)>,
    /// Mean of the straight-line model, when drawn.
    straight: Option<(Vec<f64>, Vec<f64>)>,
    /// x where any of the muscle's lines starts wrapping (as x grows), and where one stops.
    onsets: Vec<f64>,
    unwraps: Vec<f64>,
}

fn band(values: impl Iterator<Item = f64>) -> (f64, f64, f64) {
    let (mut lo, mut hi, mut sum, mut n) = (f64::INFINITY, f64::NEG_INFINITY, 0.0, 0.0);
    for v in values {
        lo = lo.min(v);
        hi = hi.max(v);
        sum += v;
        n += 1.0;
    }
    (lo, sum / n, hi)
}

fn series(model: &Model, lines: &[Line], c: &Curves, muscle: usize) -> Series {
    let n_lines = lines.len();
    let mine: Vec<usize> = (0..n_lines).filter(|&l| lines[l].muscle == muscle).collect();
    let n = c.x.len();
    let length = (0..n).map(|k| band(mine.iter().map(|&l| c.lengths[k * n_lines + l]))).collect();
    let arm = (0..n).map(|k| band(mine.iter().map(|&l| c.arms[k * n_lines + l]))).collect();
    let straight = c.straight.as_ref().map(|(sl, sa)| {
        let mean = |v: &Vec<f64>, k: usize| mine.iter().map(|&l| v[k * n_lines + l]).sum::<f64>() / mine.len() as f64;
        ((0..n).map(|k| mean(sl, k)).collect(), (0..n).map(|k| mean(sa, k)).collect())
    });
    let (mut onsets, mut unwraps) = (Vec::new(), Vec::new());
    for &l in &mine {
        for k in 1..n {
            let (a, b) = (c.status[(k - 1) * n_lines + l] == 1, c.status[k * n_lines + l] == 1);
            let x = 0.5 * (c.x[k - 1] + c.x[k]);
            // "Starts" as x grows along the sweep.
            match (a, b, c.x[k] >= c.x[k - 1]) {
                (false, true, true) | (true, false, false) => onsets.push(x),
                (true, false, true) | (false, true, false) => unwraps.push(x),
                _ => {}
            }
        }
    }
    for v in [&mut onsets, &mut unwraps] {
        v.sort_by(f64::total_cmp);
        v.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    }
    Series {
        name: model.muscles[muscle].name.clone(),
        units: model.units.as_str().to_string(),
        coordinate: c.coordinate.clone(),
        x_unit: c.swept_coordinate.file_unit(model.units),
        x: c.x.clone(),
        length,
        arm,
        straight,
        onsets,
        unwraps,
    }
}

/// An axis range for `values`, padded; a (nearly) constant series gets a range of its own
/// size (±5 % of its value, at least ±1) so that its ticks read as numbers.
fn range(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) =
        values.fold(
            (f64::INFINITY, f64::NEG_INFINITY),
            |(l, h), v| if v.is_finite() { (l.min(v), h.max(v)) } else { (l, h) },
        );
    if !lo.is_finite() {
        return 0.0..1.0;
    }
    let size = hi.abs().max(lo.abs());
    if hi - lo < 1e-6 * size.max(1.0) {
        let half = (0.05 * size).max(1.0);
        return (lo - half)..(hi + half);
    }
    let pad = (hi - lo) * 0.08;
    (lo - pad)..(hi + pad)
}

/// A tick label: as many decimals as the axis's span asks, and never "-0".
fn tick(v: f64, span: f64) -> String {
    let decimals = (2.0 - span.abs().max(1e-12).log10().floor()).clamp(0.0, 6.0) as usize;
    let text = format!("{v:.decimals$}");
    match text.trim_start_matches('-').chars().all(|c| c == '0' || c == '.') {
        true => text.trim_start_matches('-').to_string(),
        false => text,
    }
}

fn panel<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    s: &Series,
    title: &str,
    y_label: &str,
    values: &[(f64, f64, f64)],
    straight: Option<&Vec<f64>>,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    let xr = range(s.x.iter().copied());
    let yr = range(values.iter().flat_map(|v| [v.0, v.2]).chain(straight.into_iter().flatten().copied()));
    // The legend in a column of its own at the right, never over the data.
    let (area, legend) = area.split_horizontally(area.dim_in_pixel().0 as i32 - LEGEND_WIDTH);
    let (x_span, y_span) = (xr.end - xr.start, yr.end - yr.start);
    let mut chart = ChartBuilder::on(&area)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(xr.clone(), yr.clone())?;
    chart
        .configure_mesh()
        .x_desc(format!("{} ({})", s.coordinate, s.x_unit))
        .y_desc(y_label)
        .x_label_formatter(&|v| tick(*v, x_span))
        .y_label_formatter(&|v| tick(*v, y_span))
        .label_style(("sans-serif", 14))
        .draw()?;
    let mut entries: Vec<(String, ShapeStyle, bool)> = Vec::new();
    let band_color = RGBColor(70, 110, 200);
    let upper: Vec<(f64, f64)> = s.x.iter().zip(values).map(|(&x, v)| (x, v.2)).collect();
    let lower: Vec<(f64, f64)> = s.x.iter().zip(values).rev().map(|(&x, v)| (x, v.0)).collect();
    chart.draw_series(std::iter::once(Polygon::new(
        upper.into_iter().chain(lower).collect::<Vec<_>>(),
        band_color.mix(0.25).filled(),
    )))?;
    entries.push(("lines (min to max)".into(), band_color.mix(0.25).filled(), true));
    chart.draw_series(LineSeries::new(s.x.iter().zip(values).map(|(&x, v)| (x, v.1)), band_color.stroke_width(2)))?;
    entries.push(("mean, obstacle-set model".into(), band_color.stroke_width(2), false));
    if let Some(st) = straight {
        let c = RGBColor(200, 80, 40);
        chart.draw_series(DashedLineSeries::new(
            s.x.iter().copied().zip(st.iter().copied()),
            6,
            4,
            c.stroke_width(2),
        ))?;
        entries.push(("mean, straight-line model".into(), c.stroke_width(2), false));
    }
    for (xs, colour, label) in [
        (&s.onsets, RGBColor(40, 150, 60), "a line starts to wrap"),
        (&s.unwraps, RGBColor(200, 130, 20), "a line stops wrapping"),
    ] {
        for &x in xs {
            chart.draw_series(DashedLineSeries::new(vec![(x, yr.start), (x, yr.end)], 3, 3, colour.stroke_width(1)))?;
        }
        if !xs.is_empty() {
            entries.push((label.into(), colour.stroke_width(1), false));
        }
    }
    for (k, (label, style, filled)) in entries.iter().enumerate() {
        let y = 50 + 22 * k as i32;
        match filled {
            true => legend.draw(&Rectangle::new([(6, y - 6), (28, y + 6)], *style))?,
            false => legend.draw(&PathElement::new(vec![(6, y), (28, y)], *style))?,
        }
        legend.draw(&Text::new(label.clone(), (34, y - 7), ("sans-serif", 13)))?;
    }
    Ok(())
}

/// The width of the legend's column beside each panel, pixels.
const LEGEND_WIDTH: i32 = 210;

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    s: &Series,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>> {
    root.fill(&WHITE)?;
    let (top, bottom) = root.split_vertically(HEIGHT / 2);
    panel(
        &top,
        s,
        &format!("{}: length", s.name),
        &format!("length ({})", s.units),
        &s.length,
        s.straight.as_ref().map(|v| &v.0),
    )?;
    panel(
        &bottom,
        s,
        &format!("{}: moment arm", s.name),
        &format!("moment arm ({}/rad)", s.units),
        &s.arm,
        s.straight.as_ref().map(|v| &v.1),
    )?;
    root.present()
}

static FONT: std::sync::Once = std::sync::Once::new();

/// DejaVu Sans, shipped inside the binary, as the plots' "sans-serif": PNG text needs no system
/// fonts.
pub fn register_font() {
    FONT.call_once(|| {
        let _ = plotters::style::register_font("sans-serif", FontStyle::Normal, dejavu::sans::regular());
    });
}

/// Draws `<muscle>.svg` and `<muscle>.png` for every muscle into `out`; returns the files,
/// still under their temporary names.
pub fn muscle_plots(model: &Model, lines: &[Line], c: &Curves, out: &Path) -> Result<Vec<Partial>> {
    muscle_files(model, out, |m, svg, png| {
        let s = series(model, lines, c, m);
        draw(SVGBackend::new(svg, (WIDTH, HEIGHT)).into_drawing_area(), &s).map_err(plot_err)?;
        draw(BitMapBackend::new(png, (WIDTH, HEIGHT)).into_drawing_area(), &s).map_err(plot_err)
    })
}

/// An SVG and a PNG for every muscle, `draw(muscle, svg, png)` writing them at the temporary
/// paths it is given; names that clean up to the same stem get a number. Returns the files
/// under their temporary names, to be committed with the run's others.
pub fn muscle_files(
    model: &Model,
    out: &Path,
    mut draw: impl FnMut(usize, &Path, &Path) -> Result<()>,
) -> Result<Vec<Partial>> {
    register_font();
    let mut files = Vec::new();
    let mut used = std::collections::HashSet::new();
    for (m, muscle) in model.muscles.iter().enumerate() {
        let mut stem = file_stem(&muscle.name);
        let (base, mut k) = (stem.clone(), 2);
        while !used.insert(stem.clone()) {
            stem = format!("{base}_{k}");
            k += 1;
        }
        let svg = Partial::at(&out.join(format!("{stem}.svg")), &out.join(format!("{stem}.svg.partial")));
        let png = Partial::at(&out.join(format!("{stem}.png")), &out.join(format!("{stem}.partial.png")));
        draw(m, svg.partial(), png.partial())?;
        files.extend([svg, png]);
    }
    Ok(files)
}
