//! Figures with plotters: each figure is written twice, `<stem>.png` (bitmap) and `<stem>.svg`.
//!
//! Text is drawn through plotters' default `ttf` feature (font-kit + fontconfig): the system needs
//! fontconfig and one sans-serif font (Debian: `libfontconfig1-dev`, which pulls `fonts-dejavu-core`).

use crate::SimError;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// One curve of a line chart.
#[derive(Debug, Clone)]
pub struct Series {
    /// Legend label (an empty label leaves the curve out of the legend).
    pub label: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates (same length as `x`).
    pub y: Vec<f64>,
    /// Dashed line (e.g. a reference such as |g| or a target).
    pub dashed: bool,
    /// Palette index of the colour; `None`: the series' own index.
    pub colour: Option<usize>,
}

impl Series {
    /// A solid curve.
    pub fn new(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Series {
            label: label.into(),
            x,
            y,
            dashed: false,
            colour: None,
        }
    }

    /// A dashed curve.
    pub fn dashed(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Series {
            dashed: true,
            ..Series::new(label, x, y)
        }
    }

    /// The same curve in palette colour `i` (e.g. a joint's target in the joint's colour).
    pub fn with_colour(mut self, i: usize) -> Self {
        self.colour = Some(i);
        self
    }
}

/// A 2-D line chart. The legend sits in a band to the right of the plot area, never on the
/// data.
#[derive(Debug, Clone, Default)]
pub struct LineFigure {
    /// Title above the chart.
    pub title: String,
    /// x-axis label.
    pub xlabel: String,
    /// y-axis label.
    pub ylabel: String,
    /// Curves.
    pub series: Vec<Series>,
    /// Horizontal reference lines (label, value), drawn dashed in grey.
    pub hlines: Vec<(String, f64)>,
    /// Logarithmic y axis (values ≤ 0 and non-finite values are left out).
    pub log_y: bool,
    /// Fixed y-limits (lo, hi); points beyond them are drawn on the limit (clipped). `None`:
    /// the range of the finite data.
    pub y_limits: Option<(f64, f64)>,
}

/// A 3-D path figure: curves (e.g. the tip path) and polylines (e.g. the arm's configuration).
#[derive(Debug, Clone, Default)]
pub struct Path3dFigure {
    /// Title.
    pub title: String,
    /// Curves drawn thin.
    pub paths: Vec<(String, Vec<[f64; 3]>)>,
    /// Polylines drawn thick with markers (links of a configuration).
    pub bodies: Vec<(String, Vec<[f64; 3]>)>,
    /// Marked points (label, point).
    pub points: Vec<(String, [f64; 3])>,
}

const W: u32 = 900;
const H: u32 = 560;
/// Legend font size and row height (px): the row leaves room for descenders (g, j, p, q, y).
const LEGEND_FONT: u32 = 15;
const LEGEND_ROW: i32 = 21;

/// Series colours: 14 distinct ones (robots with up to 14 joints, vehicles with up to 14 rotors
/// get one each); beyond that they repeat.
fn palette(i: usize) -> RGBColor {
    const C: [RGBColor; 14] = [
        RGBColor(31, 119, 180),
        RGBColor(214, 39, 40),
        RGBColor(44, 160, 44),
        RGBColor(255, 127, 14),
        RGBColor(148, 103, 189),
        RGBColor(140, 86, 75),
        RGBColor(227, 119, 194),
        RGBColor(23, 190, 207),
        RGBColor(127, 127, 127),
        RGBColor(188, 189, 34),
        RGBColor(0, 0, 0),
        RGBColor(174, 199, 232),
        RGBColor(255, 187, 120),
        RGBColor(152, 223, 138),
    ];
    C[i % C.len()]
}

const GREY: RGBColor = RGBColor(120, 120, 120);

fn finite_range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (0.0, 1.0);
    }
    let pad = if hi > lo {
        0.05 * (hi - lo)
    } else {
        0.5 * lo.abs().max(1e-9)
    };
    (lo - pad, hi + pad)
}

/// The whole decades spanning the positive finite values, at most 15 decades deep (below that,
/// a curve is at rounding level and is drawn on the floor).
fn log_range(vals: impl Iterator<Item = f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for v in vals.filter(|v| v.is_finite() && *v > 0.0) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (1e-3, 1.0);
    }
    let hi = 10f64.powf(hi.log10().ceil());
    let lo = 10f64.powf(lo.max(hi * 1e-15).log10().floor());
    // A hair beyond the decades, so that both end decades get their tick label.
    if hi > lo {
        (lo * 0.999, hi * 1.001)
    } else {
        (lo / 10.0, hi * 10.0)
    }
}

/// Robust y-limits for an overlay where some curves ran away: the range of the `kept` values
/// (the runs that did not diverge) widened by a quarter on each side; `None` when nothing is
/// kept or the data fit anyway.
pub fn robust_limits(kept: &[&[f64]], all: &[&[f64]]) -> Option<(f64, f64)> {
    let (lo, hi) = finite_range(kept.iter().flat_map(|s| s.iter().copied()));
    if kept.iter().all(|s| s.iter().all(|v| !v.is_finite())) {
        return None;
    }
    let pad = 0.25 * (hi - lo);
    let (lo, hi) = (lo - pad, hi + pad);
    let fits = all
        .iter()
        .flat_map(|s| s.iter())
        .all(|v| !v.is_finite() || (*v >= lo && *v <= hi));
    (!fits).then_some((lo, hi))
}

fn perr(path: &Path) -> impl Fn(String) -> SimError + '_ {
    move |reason| SimError::Plot {
        path: path.to_path_buf(),
        reason,
    }
}

/// One legend row: colour, dashed, label.
struct Entry {
    colour: RGBColor,
    dashed: bool,
    label: String,
}

fn entries(fig: &LineFigure) -> Vec<Entry> {
    let mut v: Vec<Entry> = fig
        .series
        .iter()
        .enumerate()
        .filter(|(_, s)| !s.label.is_empty())
        .map(|(i, s)| Entry {
            colour: palette(s.colour.unwrap_or(i)),
            dashed: s.dashed,
            label: s.label.clone(),
        })
        .collect();
    v.extend(
        fig.hlines
            .iter()
            .filter(|h| !h.0.is_empty())
            .map(|h| Entry {
                colour: GREY,
                dashed: true,
                label: h.0.clone(),
            }),
    );
    v
}

/// Width of the legend band for these labels (px; 0 without a legend).
fn legend_width(e: &[Entry]) -> u32 {
    let chars = e.iter().map(|e| e.label.chars().count()).max().unwrap_or(0) as u32;
    if chars == 0 {
        0
    } else {
        (chars * 7 + 52).clamp(90, 320)
    }
}

fn draw_legend<DB: DrawingBackend>(
    area: &DrawingArea<DB, Shift>,
    e: &[Entry],
    top: i32,
    path: &Path,
) -> Result<(), SimError> {
    let err = perr(path);
    let font = ("sans-serif", LEGEND_FONT).into_font().color(&BLACK);
    for (k, en) in e.iter().enumerate() {
        let y = top + k as i32 * LEGEND_ROW;
        let style = en.colour.stroke_width(2);
        if en.dashed {
            for x in [4, 16, 28] {
                area.draw(&PathElement::new(vec![(x, y), (x + 7, y)], style))
                    .map_err(|x| err(x.to_string()))?;
            }
        } else {
            area.draw(&PathElement::new(vec![(4, y), (35, y)], style))
                .map_err(|x| err(x.to_string()))?;
        }
        area.draw(&Text::new(
            en.label.clone(),
            (42, y - (LEGEND_FONT as i32) / 2 - 1),
            font.clone(),
        ))
        .map_err(|x| err(x.to_string()))?;
    }
    Ok(())
}

/// The points of a curve inside the figure: finite, positive on a log axis, clipped to the
/// y-limits.
fn points(s: &Series, fig: &LineFigure, (y0, y1): (f64, f64)) -> Vec<(f64, f64)> {
    s.x.iter()
        .zip(&s.y)
        .filter(|(a, b)| a.is_finite() && b.is_finite() && (!fig.log_y || **b > 0.0))
        .map(|(a, b)| (*a, b.clamp(y0, y1)))
        .collect()
}

fn draw_curves<DB, CT>(
    chart: &mut ChartContext<'_, DB, CT>,
    fig: &LineFigure,
    (x0, x1): (f64, f64),
    yr: (f64, f64),
    path: &Path,
) -> Result<(), SimError>
where
    DB: DrawingBackend,
    CT: CoordTranslate<From = (f64, f64)>,
{
    let e = perr(path);
    for (i, s) in fig.series.iter().enumerate() {
        let c = palette(s.colour.unwrap_or(i));
        let pts = points(s, fig, yr);
        if s.dashed {
            chart
                .draw_series(DashedLineSeries::new(pts, 8, 5, c.stroke_width(2)))
                .map_err(|x| e(x.to_string()))?;
        } else {
            chart
                .draw_series(LineSeries::new(pts, c.stroke_width(2)))
                .map_err(|x| e(x.to_string()))?;
        }
    }
    for (_, v) in &fig.hlines {
        if !v.is_finite() || (fig.log_y && *v <= 0.0) {
            continue;
        }
        let v = v.clamp(yr.0, yr.1);
        chart
            .draw_series(DashedLineSeries::new(
                vec![(x0, v), (x1, v)],
                6,
                6,
                GREY.stroke_width(1),
            ))
            .map_err(|x| e(x.to_string()))?;
    }
    Ok(())
}

/// The plot area and the legend band of a figure.
type Areas<DB> = (DrawingArea<DB, Shift>, DrawingArea<DB, Shift>);

/// White background, the title on top, and below it the plot area with the legend band to its
/// right (as wide as the longest label needs).
fn layout<DB: DrawingBackend>(
    root: &DrawingArea<DB, Shift>,
    title: &str,
    legend: &[Entry],
    path: &Path,
) -> Result<Areas<DB>, SimError> {
    let e = perr(path);
    root.fill(&WHITE).map_err(|x| e(x.to_string()))?;
    let body = root
        .titled(title, ("sans-serif", 22))
        .map_err(|x| e(x.to_string()))?;
    let lw = legend_width(legend);
    Ok(body.split_horizontally(body.dim_in_pixel().0.saturating_sub(lw)))
}

fn draw_line<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    fig: &LineFigure,
    path: &Path,
) -> Result<(), SimError> {
    let e = perr(path);
    let legend = entries(fig);
    let (plot, band) = layout(&root, &fig.title, &legend, path)?;
    let (x0, x1) = finite_range(fig.series.iter().flat_map(|s| s.x.iter().copied()));
    let ys = || {
        fig.series
            .iter()
            .flat_map(|s| s.y.iter().copied())
            .chain(fig.hlines.iter().map(|h| h.1))
    };
    let yr = match fig.y_limits {
        Some(l) => l,
        None if fig.log_y => log_range(ys()),
        None => finite_range(ys()),
    };
    let mut builder = ChartBuilder::on(&plot);
    builder
        .margin(12)
        .margin_right(8)
        .x_label_area_size(40)
        .y_label_area_size(70);
    if fig.log_y {
        let mut chart = builder
            .build_cartesian_2d(x0..x1, (yr.0..yr.1).log_scale())
            .map_err(|x| e(x.to_string()))?;
        chart
            .configure_mesh()
            .x_desc(&fig.xlabel)
            .y_desc(&fig.ylabel)
            .y_label_formatter(&|v| format!("{v:.0e}"))
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|x| e(x.to_string()))?;
        draw_curves(&mut chart, fig, (x0, x1), yr, path)?;
    } else {
        let mut chart = builder
            .build_cartesian_2d(x0..x1, yr.0..yr.1)
            .map_err(|x| e(x.to_string()))?;
        chart
            .configure_mesh()
            .x_desc(&fig.xlabel)
            .y_desc(&fig.ylabel)
            .light_line_style(RGBColor(235, 235, 235))
            .draw()
            .map_err(|x| e(x.to_string()))?;
        draw_curves(&mut chart, fig, (x0, x1), yr, path)?;
    }
    draw_legend(&band, &legend, 24, path)?;
    root.present().map_err(|x| e(x.to_string()))?;
    Ok(())
}

fn draw_3d<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    fig: &Path3dFigure,
    path: &Path,
) -> Result<(), SimError> {
    let e = perr(path);
    // Legend rows in drawing order: paths, bodies, points (colours k = 0, 1, ...).
    let mut legend = Vec::new();
    for (k, label) in fig
        .paths
        .iter()
        .chain(fig.bodies.iter())
        .map(|p| &p.0)
        .chain(fig.points.iter().map(|p| &p.0))
        .enumerate()
    {
        legend.push(Entry {
            colour: palette(k),
            dashed: false,
            label: label.clone(),
        });
    }
    let (plot, band) = layout(&root, &fig.title, &legend, path)?;
    let all = || {
        fig.paths
            .iter()
            .flat_map(|p| p.1.iter())
            .chain(fig.bodies.iter().flat_map(|b| b.1.iter()))
            .chain(fig.points.iter().map(|p| &p.1))
    };
    let r = |k: usize| {
        let (lo, hi) = finite_range(all().map(|p| p[k]));
        lo..hi
    };
    let (xr, yr, zr) = (r(0), r(1), r(2));
    let mut chart = ChartBuilder::on(&plot)
        .margin(12)
        .margin_left(48)
        .build_cartesian_3d(xr, zr, yr)
        .map_err(|x| e(x.to_string()))?;
    chart.with_projection(|mut p| {
        p.pitch = 0.45;
        p.yaw = 0.7;
        p.scale = 0.85;
        p.into_matrix()
    });
    chart
        .configure_axes()
        .light_grid_style(RGBColor(230, 230, 230))
        .max_light_lines(3)
        .x_formatter(&|v| format!("x {v:.2}"))
        .y_formatter(&|v| format!("z {v:.2}"))
        .z_formatter(&|v| format!("y {v:.2}"))
        .draw()
        .map_err(|x| e(x.to_string()))?;
    // Axis mapping: chart (x, y, z) = world (x, z, y) so that world z is up.
    let map = |p: &[f64; 3]| (p[0], p[2], p[1]);
    let mut k = 0;
    for (_, pts) in &fig.paths {
        let c = palette(k);
        k += 1;
        chart
            .draw_series(LineSeries::new(pts.iter().map(map), c.stroke_width(2)))
            .map_err(|x| e(x.to_string()))?;
    }
    for (_, pts) in &fig.bodies {
        let c = palette(k);
        k += 1;
        chart
            .draw_series(LineSeries::new(pts.iter().map(map), c.stroke_width(4)))
            .map_err(|x| e(x.to_string()))?;
        chart
            .draw_series(pts.iter().map(|p| Circle::new(map(p), 4, c.filled())))
            .map_err(|x| e(x.to_string()))?;
    }
    for (_, p) in &fig.points {
        let c = palette(k);
        k += 1;
        chart
            .draw_series(std::iter::once(Cross::new(map(p), 7, c.stroke_width(3))))
            .map_err(|x| e(x.to_string()))?;
    }
    draw_legend(&band, &legend, 24, path)?;
    root.present().map_err(|x| e(x.to_string()))?;
    Ok(())
}

/// Writes `<stem>.png` and `<stem>.svg`; returns both paths.
pub fn line_chart(stem: &Path, fig: &LineFigure) -> Result<Vec<PathBuf>, SimError> {
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    draw_line(
        BitMapBackend::new(&png, (W, H)).into_drawing_area(),
        fig,
        &png,
    )?;
    draw_line(SVGBackend::new(&svg, (W, H)).into_drawing_area(), fig, &svg)?;
    Ok(vec![png, svg])
}

/// Writes `<stem>.png` and `<stem>.svg` of a 3-D figure; returns both paths.
pub fn path_3d(stem: &Path, fig: &Path3dFigure) -> Result<Vec<PathBuf>, SimError> {
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    draw_3d(
        BitMapBackend::new(&png, (W, W)).into_drawing_area(),
        fig,
        &png,
    )?;
    draw_3d(SVGBackend::new(&svg, (W, W)).into_drawing_area(), fig, &svg)?;
    Ok(vec![png, svg])
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn writes_png_and_svg() {
        let dir = std::env::temp_dir().join(format!("ballast-plot-{}", std::process::id()));
        std::fs::create_dir_all(&dir).unwrap();
        let t: Vec<f64> = (0..100).map(|i| i as f64 * 0.1).collect();
        let fig = LineFigure {
            title: "test".into(),
            xlabel: "t [s]".into(),
            ylabel: "y".into(),
            series: vec![
                Series::new("sin", t.clone(), t.iter().map(|x| x.sin()).collect()),
                Series::dashed("cos", t.clone(), t.iter().map(|x| x.cos()).collect()),
            ],
            hlines: vec![("zero".into(), 0.0)],
            ..Default::default()
        };
        let files = line_chart(&dir.join("f"), &fig).unwrap();
        let png = std::fs::read(&files[0]).unwrap();
        assert_eq!(&png[1..4], b"PNG");
        let svg = std::fs::read_to_string(&files[1]).unwrap();
        assert!(svg.contains("<svg") && svg.contains("sin"));
        let f3 = Path3dFigure {
            title: "3d".into(),
            paths: vec![("p".into(), vec![[0.0, 0.0, 0.0], [1.0, 1.0, 1.0]])],
            bodies: vec![],
            points: vec![("B".into(), [1.0, 1.0, 1.0])],
        };
        path_3d(&dir.join("g"), &f3).unwrap();
        // A log axis with zeros and a negative value in the data (left out), fixed limits.
        let fig = LineFigure {
            title: "log".into(),
            series: vec![Series::new(
                "e",
                t.clone(),
                t.iter().map(|x| (-x).exp() - 0.5).collect(),
            )],
            log_y: true,
            y_limits: Some((1e-3, 1.0)),
            ..Default::default()
        };
        line_chart(&dir.join("h"), &fig).unwrap();
        std::fs::remove_dir_all(&dir).ok();
    }

    #[test]
    fn log_range_spans_whole_decades() {
        let (lo, hi) = log_range([0.03, 1.3, 0.0, -1.0, f64::NAN].into_iter());
        assert!((lo / 0.01 - 0.999).abs() < 1e-12 && (hi / 10.0 - 1.001).abs() < 1e-12);
        // at most 15 decades below the top
        let (lo, _) = log_range([1e-300, 1.0].into_iter());
        assert!((lo / 1e-15 - 0.999).abs() < 1e-9, "{lo}");
        assert_eq!(log_range(std::iter::empty()), (1e-3, 1.0));
    }

    #[test]
    fn robust_limits_ignore_the_diverged_run() {
        let ok = [0.0, 1.0, 2.0];
        let bad = [0.0, 5.0, 4e9];
        let (lo, hi) = robust_limits(&[&ok], &[&ok, &bad]).unwrap();
        // the kept range [0, 2] padded by 5 % (finite_range), then by a quarter: ±0.65
        assert!(
            (lo + 0.65).abs() < 1e-12 && (hi - 2.65).abs() < 1e-12,
            "{lo} {hi}"
        );
        // nothing diverged beyond the kept range, or nothing kept: the data's own range
        assert_eq!(robust_limits(&[&ok], &[&ok]), None);
        assert_eq!(robust_limits(&[], &[&bad]), None);
    }
}
