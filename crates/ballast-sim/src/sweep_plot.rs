//! The error-distribution figure of a sampled sweep (`sweep_errors.png` / `.svg`): one box per
//! grid point (controller × setting), in the style of [`crate::plot`] (900×560, white, light
//! grey mesh, sans-serif captions, the same colours).
//!
//! Box: p25 to p75 with the median (p50) across it; whiskers from p5 to p95; a dot at p99 and a
//! cross at the maximum. Quantiles are [`crate::sample::quantile`] (numpy's linear rule), over
//! the runs that did not fail, as in `sweep_summary.json`.
use crate::sample::quantile;
use crate::SimError;
use plotters::coord::Shift;
use plotters::prelude::*;
use std::path::{Path, PathBuf};

/// One box: its label and its sorted values.
#[derive(Debug, Clone)]
pub struct BoxData {
    /// Label under the box.
    pub label: String,
    /// Values, sorted ascending (finite).
    pub values: Vec<f64>,
}

/// A box-plot figure.
#[derive(Debug, Clone, Default)]
pub struct BoxFigure {
    /// Title.
    pub title: String,
    /// y-axis label.
    pub ylabel: String,
    /// Boxes, left to right.
    pub boxes: Vec<BoxData>,
}

const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

fn draw<DB: DrawingBackend>(
    root: DrawingArea<DB, Shift>,
    fig: &BoxFigure,
    path: &Path,
) -> Result<(), SimError> {
    let e = |x: String| SimError::Plot {
        path: path.to_path_buf(),
        reason: x,
    };
    root.fill(&WHITE).map_err(|x| e(x.to_string()))?;
    let all = fig.boxes.iter().flat_map(|b| b.values.iter().copied());
    let (mut lo, mut hi) = all.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
        (a.min(v), b.max(v))
    });
    if !lo.is_finite() {
        (lo, hi) = (0.0, 1.0);
    }
    let pad = if hi > lo { 0.05 * (hi - lo) } else { 0.5 };
    let n = fig.boxes.len().max(1);
    let labels: Vec<String> = fig.boxes.iter().map(|b| b.label.clone()).collect();
    let mut chart = ChartBuilder::on(&root)
        .caption(&fig.title, ("sans-serif", 22))
        .margin(12)
        .x_label_area_size(40)
        .y_label_area_size(70)
        .build_cartesian_2d(-0.5f64..n as f64 - 0.5, (lo - pad)..(hi + pad))
        .map_err(|x| e(x.to_string()))?;
    chart
        .configure_mesh()
        .disable_x_mesh()
        .x_labels(n)
        .x_label_formatter(&|x| {
            let i = x.round();
            if (x - i).abs() < 1e-6 && i >= 0.0 {
                labels.get(i as usize).cloned().unwrap_or_default()
            } else {
                String::new()
            }
        })
        .y_desc(&fig.ylabel)
        .light_line_style(RGBColor(235, 235, 235))
        .draw()
        .map_err(|x| e(x.to_string()))?;
    for (i, b) in fig.boxes.iter().enumerate() {
        let c = COLOURS[i % COLOURS.len()];
        let q = |p: f64| quantile(&b.values, p);
        let (Some(p5), Some(p25), Some(p50), Some(p75), Some(p95), Some(p99), Some(max)) =
            (q(0.05), q(0.25), q(0.5), q(0.75), q(0.95), q(0.99), q(1.0))
        else {
            continue;
        };
        let x = i as f64;
        let w = 0.3;
        let line = |pts: Vec<(f64, f64)>| PathElement::new(pts, c.stroke_width(2));
        chart
            .draw_series([
                Rectangle::new([(x - w, p25), (x + w, p75)], c.mix(0.25).filled()),
                Rectangle::new([(x - w, p25), (x + w, p75)], c.stroke_width(2)),
            ])
            .map_err(|x| e(x.to_string()))?;
        chart
            .draw_series([
                line(vec![(x - w, p50), (x + w, p50)]),
                line(vec![(x, p75), (x, p95)]),
                line(vec![(x, p25), (x, p5)]),
                line(vec![(x - w / 2.0, p95), (x + w / 2.0, p95)]),
                line(vec![(x - w / 2.0, p5), (x + w / 2.0, p5)]),
            ])
            .map_err(|x| e(x.to_string()))?;
        chart
            .draw_series([Circle::new((x, p99), 3, c.filled())])
            .map_err(|x| e(x.to_string()))?;
        chart
            .draw_series([Cross::new((x, max), 5, c.stroke_width(2))])
            .map_err(|x| e(x.to_string()))?;
    }
    root.present().map_err(|x| e(x.to_string()))?;
    Ok(())
}

/// Writes `<stem>.png` and `<stem>.svg`; returns both paths.
pub fn box_chart(stem: &Path, fig: &BoxFigure) -> Result<Vec<PathBuf>, SimError> {
    let png = stem.with_extension("png");
    let svg = stem.with_extension("svg");
    draw(
        BitMapBackend::new(&png, (900, 560)).into_drawing_area(),
        fig,
        &png,
    )?;
    draw(
        SVGBackend::new(&svg, (900, 560)).into_drawing_area(),
        fig,
        &svg,
    )?;
    Ok(vec![png, svg])
}
