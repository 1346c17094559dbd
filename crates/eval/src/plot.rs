//! SVG plots of time series (plotters, SVG backend).
//!
//! Text is written as SVG `<text>` elements; plotters' built-in size estimate is used for
//! layout, so no font files or font features are needed. Long series are downsampled to
//! at most [`MAX_PLOT_POINTS`] points per series (minimum and maximum of each bucket, in
//! time order), so a 60 000-sample run gives a small file. Non-finite values (NaN) break
//! lines into separate segments (gaps are kept at bucket resolution when downsampling);
//! they never panic.

use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::Path;

/// Maximum number of points drawn per series.
pub const MAX_PLOT_POINTS: usize = 4000;

/// Size of the written images, pixels (width, height).
pub const PLOT_SIZE: (u32, u32) = (1000, 500);

/// Colour palette (Okabe–Ito, colour-blind safe) indexed by [`Series::style`] modulo its length.
pub const PALETTE: [(u8, u8, u8); 8] = [
    (0, 114, 178),   // blue
    (213, 94, 0),    // vermillion
    (0, 158, 115),   // bluish green
    (0, 0, 0),       // black
    (204, 121, 167), // reddish purple
    (230, 159, 0),   // orange
    (86, 180, 233),  // sky blue
    (140, 140, 140), // grey
];

/// Why a plot could not be written.
#[derive(Debug, Clone, PartialEq, thiserror::Error)]
pub enum PlotError {
    /// A data slice does not have the length of the time slice.
    #[error("series '{label}' has {len} values but the time axis has {t_len}")]
    LengthMismatch {
        /// Label of the offending series.
        label: String,
        /// Its length.
        len: usize,
        /// Length of the time slice.
        t_len: usize,
    },
    /// plotters failed to draw or to write the file.
    #[error("plot drawing failed: {0}")]
    Draw(String),
}

fn draw_err<E: std::fmt::Display>(e: E) -> PlotError {
    PlotError::Draw(e.to_string())
}

/// One line of a time plot.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Series<'a> {
    /// Legend label.
    pub label: &'a str,
    /// Values, one per time stamp (NaN = gap), in the plot's unit.
    pub values: &'a [f64],
    /// Colour index into [`PALETTE`].
    pub style: usize,
    /// Draw dashed instead of solid.
    pub dashed: bool,
}

impl<'a> Series<'a> {
    /// A solid line with colour index `style`.
    pub fn new(label: &'a str, values: &'a [f64], style: usize) -> Self {
        Self {
            label,
            values,
            style,
            dashed: false,
        }
    }

    /// The same series drawn dashed.
    pub fn dashed(mut self) -> Self {
        self.dashed = true;
        self
    }
}

/// An estimate with a ±σ band and an optional truth line (see [`plot_band`]).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Band<'a> {
    /// Legend label of the estimate (the band is labelled `"<label> ±1σ"`).
    pub label: &'a str,
    /// Estimate values, one per time stamp (NaN = gap).
    pub estimate: &'a [f64],
    /// One-sigma half-width of the band, same unit (NaN = no band there).
    pub sigma: &'a [f64],
    /// Truth values, drawn dashed in the same colour, if given.
    pub truth: Option<&'a [f64]>,
    /// Legend label of the truth line.
    pub truth_label: &'a str,
    /// Colour index into [`PALETTE`].
    pub style: usize,
}

fn color(style: usize) -> RGBColor {
    let (r, g, b) = PALETTE[style % PALETTE.len()];
    RGBColor(r, g, b)
}

fn check_len(label: &str, len: usize, t_len: usize) -> Result<(), PlotError> {
    if len == t_len {
        Ok(())
    } else {
        Err(PlotError::LengthMismatch {
            label: label.to_string(),
            len,
            t_len,
        })
    }
}

/// Bucket size so that `n` samples give at most `max_points` points with 2 per bucket.
fn bucket_size(n: usize, max_points: usize) -> usize {
    let buckets = (max_points / 2).max(1);
    n.div_ceil(buckets).max(1)
}

/// Downsamples `(t, v)` to at most `max_points` points as a list of line segments
/// (NaN breaks). Below the limit every finite point is kept.
pub fn downsample_segments(t: &[f64], v: &[f64], max_points: usize) -> Vec<Vec<(f64, f64)>> {
    let n = t.len().min(v.len());
    let mut segs: Vec<Vec<(f64, f64)>> = Vec::new();
    let mut cur: Vec<(f64, f64)> = Vec::new();
    let finite = |i: usize| t[i].is_finite() && v[i].is_finite();
    let mut flush = |cur: &mut Vec<(f64, f64)>| {
        if !cur.is_empty() {
            segs.push(std::mem::take(cur));
        }
    };
    if n <= max_points {
        for i in 0..n {
            if finite(i) {
                cur.push((t[i], v[i]));
            } else {
                flush(&mut cur);
            }
        }
    } else {
        let k = bucket_size(n, max_points);
        for start in (0..n).step_by(k) {
            let end = (start + k).min(n);
            let (mut lo, mut hi): (Option<usize>, Option<usize>) = (None, None);
            let mut any_nan = false;
            for i in start..end {
                if !finite(i) {
                    any_nan = true;
                    continue;
                }
                if lo.map_or(true, |j| v[i] < v[j]) {
                    lo = Some(i);
                }
                if hi.map_or(true, |j| v[i] > v[j]) {
                    hi = Some(i);
                }
            }
            if any_nan && !finite(start) {
                flush(&mut cur);
            }
            let mut idx: Vec<usize> = lo.into_iter().chain(hi).collect();
            idx.sort_unstable();
            idx.dedup();
            cur.extend(idx.into_iter().map(|i| (t[i], v[i])));
            if any_nan && finite(start) {
                flush(&mut cur);
            }
        }
    }
    flush(&mut cur);
    segs
}

/// Axis range `[lo, hi]` covering the values with 5 % margin; a fallback for empty or
/// degenerate input.
fn axis_range(values: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for x in values.filter(|x| x.is_finite()) {
        lo = lo.min(x);
        hi = hi.max(x);
    }
    if lo > hi {
        return (-1.0, 1.0);
    }
    let span = hi - lo;
    if span <= 1e-12 * hi.abs().max(1.0) {
        let pad = (hi.abs() * 0.05).max(1.0);
        return (lo - pad, hi + pad);
    }
    (lo - 0.05 * span, hi + 0.05 * span)
}

type Chart<'a, 'b> = ChartContext<
    'a,
    SVGBackend<'b>,
    Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
>;

fn make_chart<'a, 'b>(
    root: &'a DrawingArea<SVGBackend<'b>, Shift>,
    title: &str,
    y_label: &str,
    x: (f64, f64),
    y: (f64, f64),
) -> Result<Chart<'a, 'b>, PlotError> {
    root.fill(&WHITE).map_err(draw_err)?;
    let mut chart = ChartBuilder::on(root)
        .caption(title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(45)
        .y_label_area_size(70)
        .build_cartesian_2d(x.0..x.1, y.0..y.1)
        .map_err(draw_err)?;
    chart
        .configure_mesh()
        .x_desc("time [s]")
        .y_desc(y_label)
        .label_style(("sans-serif", 13))
        .axis_desc_style(("sans-serif", 15))
        .draw()
        .map_err(draw_err)?;
    Ok(chart)
}

fn draw_line<'a, 'b: 'a>(
    chart: &mut Chart<'a, 'b>,
    segs: &[Vec<(f64, f64)>],
    label: &str,
    style: usize,
    dashed: bool,
) -> Result<(), PlotError> {
    let c = color(style);
    let line_style = c.stroke_width(if dashed { 1 } else { 2 });
    let empty: [Vec<(f64, f64)>; 1] = [Vec::new()];
    let segs: &[Vec<(f64, f64)>] = if segs.is_empty() { &empty } else { segs };
    for (i, seg) in segs.iter().enumerate() {
        let anno = if dashed {
            chart
                .draw_series(DashedLineSeries::new(seg.iter().copied(), 8, 5, line_style))
                .map_err(draw_err)?
        } else {
            chart
                .draw_series(LineSeries::new(seg.iter().copied(), line_style))
                .map_err(draw_err)?
        };
        if i == 0 {
            // Legend sample: two pieces, with a gap for dashed lines.
            let (end1, start2) = if dashed { (8, 14) } else { (11, 11) };
            anno.label(label).legend(move |(x, y)| {
                EmptyElement::at((x, y))
                    + PathElement::new(vec![(0, 0), (end1, 0)], c.stroke_width(2))
                    + PathElement::new(vec![(start2, 0), (22, 0)], c.stroke_width(2))
            });
        }
    }
    Ok(())
}

fn finish<'a, 'b: 'a>(
    chart: &mut Chart<'a, 'b>,
    root: &DrawingArea<SVGBackend<'b>, Shift>,
) -> Result<(), PlotError> {
    chart
        .configure_series_labels()
        .position(SeriesLabelPosition::UpperRight)
        .label_font(("sans-serif", 13))
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .draw()
        .map_err(draw_err)?;
    root.present().map_err(draw_err)
}

/// Writes an SVG line plot of several series against time `t` (s) to `path`.
///
/// `y_label` is the y-axis description including the unit, e.g. `"roll [deg]"`.
/// Used for angles versus truth versus raw gyro integration, errors and biases.
///
/// # Errors
/// [`PlotError::LengthMismatch`] if a series length differs from `t.len()`,
/// [`PlotError::Draw`] if drawing or writing the file fails.
pub fn plot_angles(
    path: &Path,
    title: &str,
    y_label: &str,
    t: &[f64],
    series: &[Series<'_>],
) -> Result<(), PlotError> {
    for s in series {
        check_len(s.label, s.values.len(), t.len())?;
    }
    let max_pts = |s: &Series<'_>| {
        if s.dashed {
            MAX_PLOT_POINTS / 2
        } else {
            MAX_PLOT_POINTS
        }
    };
    let segs: Vec<Vec<Vec<(f64, f64)>>> = series
        .iter()
        .map(|s| downsample_segments(t, s.values, max_pts(s)))
        .collect();
    let x = axis_range(t.iter().copied());
    let y = axis_range(segs.iter().flatten().flatten().map(|p| p.1));
    let root = SVGBackend::new(path, PLOT_SIZE).into_drawing_area();
    let mut chart = make_chart(&root, title, y_label, x, y)?;
    for (s, sg) in series.iter().zip(&segs) {
        draw_line(&mut chart, sg, s.label, s.style, s.dashed)?;
    }
    finish(&mut chart, &root)
}

/// Envelope `(t, lower, upper)` of `estimate ± sigma`, as polygons split at gaps, with at
/// most `max_points` vertices per side.
fn band_polygons(
    t: &[f64],
    est: &[f64],
    sigma: &[f64],
    max_points: usize,
) -> Vec<Vec<(f64, f64, f64)>> {
    let n = t.len().min(est.len()).min(sigma.len());
    let k = if n <= max_points {
        1
    } else {
        n.div_ceil(max_points.max(1))
    };
    let mut polys = Vec::new();
    let mut cur: Vec<(f64, f64, f64)> = Vec::new();
    for start in (0..n).step_by(k) {
        let end = (start + k).min(n);
        let mut env: Option<(f64, f64, f64)> = None;
        let mut any_bad = false;
        for i in start..end {
            let (lo, hi) = (est[i] - sigma[i].abs(), est[i] + sigma[i].abs());
            if !(t[i].is_finite() && lo.is_finite() && hi.is_finite()) {
                any_bad = true;
                continue;
            }
            env = Some(match env {
                None => (t[i], lo, hi),
                Some((t0, l, h)) => (t0, l.min(lo), h.max(hi)),
            });
        }
        if any_bad && !cur.is_empty() {
            if let Some(e) = env {
                cur.push(e);
            }
            polys.push(std::mem::take(&mut cur));
        } else if let Some(e) = env {
            cur.push(e);
        }
    }
    if !cur.is_empty() {
        polys.push(cur);
    }
    polys
}

/// Writes an SVG plot of one or more estimates with a shaded ±σ band and optional truth
/// lines (bias convergence figures) to `path`. Times in s; values and sigma in the unit
/// named by `y_label`.
///
/// # Errors
/// [`PlotError::LengthMismatch`] if a slice length differs from `t.len()`,
/// [`PlotError::Draw`] if drawing or writing the file fails.
pub fn plot_band(
    path: &Path,
    title: &str,
    y_label: &str,
    t: &[f64],
    bands: &[Band<'_>],
) -> Result<(), PlotError> {
    for b in bands {
        check_len(b.label, b.estimate.len(), t.len())?;
        check_len(b.label, b.sigma.len(), t.len())?;
        if let Some(tr) = b.truth {
            check_len(b.truth_label, tr.len(), t.len())?;
        }
    }
    struct Prepared {
        polys: Vec<Vec<(f64, f64, f64)>>,
        est: Vec<Vec<(f64, f64)>>,
        truth: Option<Vec<Vec<(f64, f64)>>>,
    }
    let prep: Vec<Prepared> = bands
        .iter()
        .map(|b| Prepared {
            polys: band_polygons(t, b.estimate, b.sigma, MAX_PLOT_POINTS / 2),
            est: downsample_segments(t, b.estimate, MAX_PLOT_POINTS),
            truth: b
                .truth
                .map(|tr| downsample_segments(t, tr, MAX_PLOT_POINTS / 2)),
        })
        .collect();
    let ys = prep.iter().flat_map(|p| {
        let band = p.polys.iter().flatten().flat_map(|&(_, l, h)| [l, h]);
        let est = p.est.iter().flatten().map(|q| q.1);
        let tr = p.truth.iter().flatten().flatten().map(|q| q.1);
        band.chain(est).chain(tr).collect::<Vec<f64>>()
    });
    let x = axis_range(t.iter().copied());
    let y = axis_range(ys);
    let root = SVGBackend::new(path, PLOT_SIZE).into_drawing_area();
    let mut chart = make_chart(&root, title, y_label, x, y)?;
    for (b, p) in bands.iter().zip(&prep) {
        let c = color(b.style);
        let fill = c.mix(0.2).filled();
        let mut labelled = false;
        for poly in &p.polys {
            let pts: Vec<(f64, f64)> = poly
                .iter()
                .map(|&(tt, _, h)| (tt, h))
                .chain(poly.iter().rev().map(|&(tt, l, _)| (tt, l)))
                .collect();
            let anno = chart
                .draw_series(std::iter::once(Polygon::new(pts, fill)))
                .map_err(draw_err)?;
            if !labelled {
                anno.label(format!("{} ±1σ", b.label))
                    .legend(move |(x, y)| {
                        Rectangle::new([(x, y - 5), (x + 22, y + 5)], c.mix(0.2).filled())
                    });
                labelled = true;
            }
        }
        draw_line(&mut chart, &p.est, b.label, b.style, false)?;
        if let Some(tr) = &p.truth {
            draw_line(&mut chart, tr, b.truth_label, b.style, true)?;
        }
    }
    finish(&mut chart, &root)
}

/// Step-line points of a boolean flag in lane `base` (values `base` and `base + 1`);
/// when downsampled, each step shows the fraction of set samples in its bucket.
fn flag_steps(t: &[f64], f: &[bool], base: f64, max_points: usize) -> Vec<(f64, f64)> {
    let n = t.len().min(f.len());
    let k = if n * 2 <= max_points {
        1
    } else {
        n.div_ceil((max_points / 2).max(1))
    };
    let mut pts: Vec<(f64, f64)> = Vec::new();
    let mut level: Option<f64> = None;
    let mut last_t = f64::NAN;
    for start in (0..n).step_by(k) {
        let end = (start + k).min(n);
        let (mut set, mut cnt) = (0usize, 0usize);
        let mut t0 = f64::NAN;
        for i in start..end {
            if t[i].is_finite() {
                if t0.is_nan() {
                    t0 = t[i];
                }
                cnt += 1;
                set += usize::from(f[i]);
                last_t = t[i];
            }
        }
        if cnt == 0 {
            continue;
        }
        let v = base + set as f64 / cnt as f64;
        match level {
            Some(l) if l == v => {}
            Some(l) => {
                pts.push((t0, l));
                pts.push((t0, v));
            }
            None => pts.push((t0, v)),
        }
        level = Some(v);
    }
    if let Some(l) = level {
        pts.push((last_t, l));
    }
    pts
}

/// Writes an SVG step plot of boolean flags (e.g. acceleration detected, GNSS used) to
/// `path`, one lane per flag stacked from the bottom (lane `k` spans `1.5·k .. 1.5·k + 1`;
/// low = false, high = true). Times in s.
///
/// # Errors
/// [`PlotError::LengthMismatch`] if a flag slice length differs from `t.len()`,
/// [`PlotError::Draw`] if drawing or writing the file fails.
pub fn plot_flags(
    path: &Path,
    title: &str,
    t: &[f64],
    flags: &[(&str, &[bool])],
) -> Result<(), PlotError> {
    for (label, f) in flags {
        check_len(label, f.len(), t.len())?;
    }
    let x = axis_range(t.iter().copied());
    let top = 1.5 * flags.len().max(1) as f64 - 0.5;
    let y = (-0.25, top + 0.6);
    let root = SVGBackend::new(path, PLOT_SIZE).into_drawing_area();
    let mut chart = make_chart(
        &root,
        title,
        "flag (stacked lanes, low = 0, high = 1)",
        x,
        y,
    )?;
    for (k, (label, f)) in flags.iter().enumerate() {
        let pts = flag_steps(t, f, 1.5 * k as f64, MAX_PLOT_POINTS);
        draw_line(&mut chart, &[pts], label, k, false)?;
    }
    finish(&mut chart, &root)
}
