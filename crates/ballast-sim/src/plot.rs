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
    /// Legend label.
    pub label: String,
    /// Abscissae.
    pub x: Vec<f64>,
    /// Ordinates (same length as `x`).
    pub y: Vec<f64>,
    /// Dashed line (e.g. a reference such as |g|).
    pub dashed: bool,
}

impl Series {
    /// A solid curve.
    pub fn new(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Series {
            label: label.into(),
            x,
            y,
            dashed: false,
        }
    }

    /// A dashed curve.
    pub fn dashed(label: impl Into<String>, x: Vec<f64>, y: Vec<f64>) -> Self {
        Series {
            label: label.into(),
            x,
            y,
            dashed: true,
        }
    }
}

/// A 2-D line chart.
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

fn perr(path: &Path) -> impl Fn(String) -> SimError + '_ {
    move |reason| SimError::Plot {
        path: path.to_path_buf(),
        reason,
    }
}

fn draw_line<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    fig: &LineFigure,
    path: &Path,
) -> Result<(), SimError> {
    let e = perr(path);
    root.fill(&WHITE).map_err(|x| e(x.to_string()))?;
    let (x0, x1) = finite_range(fig.series.iter().flat_map(|s| s.x.iter().copied()));
    let (y0, y1) = finite_range(
        fig.series
            .iter()
            .flat_map(|s| s.y.iter().copied())
            .chain(fig.hlines.iter().map(|h| h.1)),
    );
    let mut chart = ChartBuilder::on(&root)
        .caption(&fig.title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(x0..x1, y0..y1)
        .map_err(|x| e(x.to_string()))?;
    chart
        .configure_mesh()
        .x_desc(&fig.xlabel)
        .y_desc(&fig.ylabel)
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|x| e(x.to_string()))?;
    for (i, s) in fig.series.iter().enumerate() {
        let c = palette(i);
        let pts: Vec<(f64, f64)> =
            s.x.iter()
                .zip(&s.y)
                .filter(|(a, b)| a.is_finite() && b.is_finite())
                .map(|(a, b)| (*a, *b))
                .collect();
        let anno = if s.dashed {
            chart
                .draw_series(DashedLineSeries::new(pts, 8, 5, c.stroke_width(2)))
                .map_err(|x| e(x.to_string()))?
        } else {
            chart
                .draw_series(LineSeries::new(pts, c.stroke_width(2)))
                .map_err(|x| e(x.to_string()))?
        };
        anno.label(s.label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
    }
    for (label, v) in &fig.hlines {
        let g = RGBColor(120, 120, 120);
        let anno = chart
            .draw_series(DashedLineSeries::new(
                vec![(x0, *v), (x1, *v)],
                6,
                6,
                g.stroke_width(1),
            ))
            .map_err(|x| e(x.to_string()))?;
        if !label.is_empty() {
            anno.label(label.clone())
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], g));
        }
    }
    if fig.series.len() + fig.hlines.len() > 1 || fig.series.iter().any(|s| !s.label.is_empty()) {
        chart
            .configure_series_labels()
            .background_style(WHITE.mix(0.85))
            .border_style(BLACK)
            .position(SeriesLabelPosition::UpperRight)
            .draw()
            .map_err(|x| e(x.to_string()))?;
    }
    root.present().map_err(|x| e(x.to_string()))?;
    Ok(())
}

fn draw_3d<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    fig: &Path3dFigure,
    path: &Path,
) -> Result<(), SimError> {
    let e = perr(path);
    root.fill(&WHITE).map_err(|x| e(x.to_string()))?;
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
    let mut chart = ChartBuilder::on(&root)
        .caption(&fig.title, ("sans-serif", 22))
        .margin(12)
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
    for (label, pts) in &fig.paths {
        let c = palette(k);
        k += 1;
        chart
            .draw_series(LineSeries::new(pts.iter().map(map), c.stroke_width(2)))
            .map_err(|x| e(x.to_string()))?
            .label(label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(2)));
    }
    for (label, pts) in &fig.bodies {
        let c = palette(k);
        k += 1;
        chart
            .draw_series(LineSeries::new(pts.iter().map(map), c.stroke_width(4)))
            .map_err(|x| e(x.to_string()))?
            .label(label.clone())
            .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], c.stroke_width(4)));
        chart
            .draw_series(pts.iter().map(|p| Circle::new(map(p), 4, c.filled())))
            .map_err(|x| e(x.to_string()))?;
    }
    for (label, p) in &fig.points {
        let c = palette(k);
        k += 1;
        chart
            .draw_series(std::iter::once(Cross::new(map(p), 7, c.stroke_width(3))))
            .map_err(|x| e(x.to_string()))?
            .label(label.clone())
            .legend(move |(x, y)| Cross::new((x + 10, y), 5, c.stroke_width(2)));
    }
    chart
        .configure_series_labels()
        .background_style(WHITE.mix(0.85))
        .border_style(BLACK)
        .position(SeriesLabelPosition::UpperLeft)
        .draw()
        .map_err(|x| e(x.to_string()))?;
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
        std::fs::remove_dir_all(&dir).ok();
    }
}
