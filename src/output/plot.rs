//! Per-muscle plots of a 1-D sweep, SVG and PNG: length and moment arm against the swept
//! coordinate, the muscle's lines as a band (min to max) with their mean, wrap onsets marked,
//! and with `--straight` the straight-line model's mean beside it (after Garner & Pandy's
//! Figs 5, 7, 8 and 9).

use std::path::{Path, PathBuf};

use plotters::coord::Shift;
use plotters::prelude::*;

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

const WIDTH: u32 = 900;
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
    /// x where any of the muscle's lines starts or stops wrapping.
    onsets: Vec<f64>,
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
    let mut onsets = Vec::new();
    for &l in &mine {
        for k in 1..n {
            let (a, b) = (c.status[(k - 1) * n_lines + l] == 1, c.status[k * n_lines + l] == 1);
            if a != b {
                onsets.push(0.5 * (c.x[k - 1] + c.x[k]));
            }
        }
    }
    onsets.sort_by(f64::total_cmp);
    onsets.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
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
    }
}

fn range(values: impl Iterator<Item = f64>) -> std::ops::Range<f64> {
    let (lo, hi) =
        values.fold(
            (f64::INFINITY, f64::NEG_INFINITY),
            |(l, h), v| if v.is_finite() { (l.min(v), h.max(v)) } else { (l, h) },
        );
    if !lo.is_finite() {
        return 0.0..1.0;
    }
    let pad = ((hi - lo) * 0.08).max(hi.abs().max(lo.abs()) * 1e-3).max(1e-9);
    (lo - pad)..(hi + pad)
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
    let mut chart = ChartBuilder::on(area)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(xr.clone(), yr.clone())?;
    chart
        .configure_mesh()
        .x_desc(format!("{} ({})", s.coordinate, s.x_unit))
        .y_desc(y_label)
        .label_style(("sans-serif", 14))
        .draw()?;
    let band_color = RGBColor(70, 110, 200);
    let upper: Vec<(f64, f64)> = s.x.iter().zip(values).map(|(&x, v)| (x, v.2)).collect();
    let lower: Vec<(f64, f64)> = s.x.iter().zip(values).rev().map(|(&x, v)| (x, v.0)).collect();
    chart
        .draw_series(std::iter::once(Polygon::new(
            upper.into_iter().chain(lower).collect::<Vec<_>>(),
            band_color.mix(0.25).filled(),
        )))?
        .label("lines (min to max)")
        .legend(move |(x, y)| Rectangle::new([(x, y - 5), (x + 20, y + 5)], band_color.mix(0.25).filled()));
    chart
        .draw_series(LineSeries::new(s.x.iter().zip(values).map(|(&x, v)| (x, v.1)), band_color.stroke_width(2)))?
        .label("mean, obstacle-set model")
        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], band_color.stroke_width(2)));
    if let Some(st) = straight {
        let c = RGBColor(200, 80, 40);
        chart
            .draw_series(DashedLineSeries::new(s.x.iter().copied().zip(st.iter().copied()), 6, 4, c.stroke_width(2)))?
            .label("mean, straight-line model")
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
    }
    let onset = RGBColor(40, 150, 60);
    for (k, &x) in s.onsets.iter().enumerate() {
        let series =
            chart.draw_series(DashedLineSeries::new(vec![(x, yr.start), (x, yr.end)], 3, 3, onset.stroke_width(1)))?;
        if k == 0 {
            series
                .label("wrap onset of a line")
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], onset.stroke_width(1)));
        }
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .label_font(("sans-serif", 13))
        .draw()?;
    Ok(())
}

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

/// Draws `<muscle>.svg` and `<muscle>.png` for every muscle into `out`; returns the files.
pub fn muscle_plots(model: &Model, lines: &[Line], c: &Curves, out: &Path) -> Result<Vec<PathBuf>> {
    register_font();
    let mut files = Vec::new();
    let mut used = std::collections::HashSet::new();
    for m in 0..model.muscles.len() {
        let s = series(model, lines, c, m);
        // Names that clean up to the same stem get a number.
        let mut stem = file_stem(&s.name);
        let base = stem.clone();
        let mut k = 2;
        while !used.insert(stem.clone()) {
            stem = format!("{base}_{k}");
            k += 1;
        }
        let svg = out.join(format!("{stem}.svg"));
        let png = out.join(format!("{stem}.png"));
        let svg_partial = out.join(format!("{stem}.svg.partial"));
        let png_partial = out.join(format!("{stem}.partial.png"));
        draw(SVGBackend::new(&svg_partial, (WIDTH, HEIGHT)).into_drawing_area(), &s).map_err(plot_err)?;
        draw(BitMapBackend::new(&png_partial, (WIDTH, HEIGHT)).into_drawing_area(), &s).map_err(plot_err)?;
        for (from, to) in [(&svg_partial, &svg), (&png_partial, &png)] {
            std::fs::rename(from, to).map_err(|source| Error::Io { path: to.display().to_string(), source })?;
        }
        files.push(svg);
        files.push(png);
    }
    Ok(files)
}
