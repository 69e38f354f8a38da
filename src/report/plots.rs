//! SVG plots of a study (plotters, SVG backend): the distribution of the true TCP error
//! per method, and the TCP estimates scattered around the truth (x–y and x–z) per method.

use crate::error::{Error, Result};
use crate::study::StudyRun;
use crate::study::summary::StudyStats;
use plotters::prelude::*;
use std::path::Path;

/// A labelled line of a plot: `(label, [(x, y)])`.
pub type Curve = (String, Vec<(f64, f64)>);

/// Ten distinguishable line colours (a sweep over two parameters draws up to ten curves
/// before one repeats).
const COLORS: [RGBColor; 10] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(255, 127, 14),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
    RGBColor(227, 119, 194),
    RGBColor(127, 127, 127),
    RGBColor(188, 189, 34),
    RGBColor(23, 190, 207),
];

/// The legend of a chart, boxed, at `position`.
fn draw_legend<'a, DB, CT>(
    chart: &mut ChartContext<'a, DB, CT>,
    position: SeriesLabelPosition,
) -> std::result::Result<(), DrawingAreaErrorKind<DB::ErrorType>>
where
    DB: DrawingBackend + 'a,
    CT: plotters::coord::CoordTranslate,
{
    chart
        .configure_series_labels()
        .position(position)
        .border_style(BLACK)
        .background_style(WHITE)
        .draw()
}

fn plot_error<E: std::fmt::Display>(path: &Path) -> impl Fn(E) -> Error + '_ {
    move |e| Error::Io {
        path: path.to_path_buf(),
        action: "cannot draw the plot",
        source: std::io::Error::other(e.to_string()),
    }
}

/// The range of the true-error axis: from the smallest p0.1 to the largest max over the
/// methods (first stylus), or a fixed decade range without spread (noise-free runs).
fn error_range(st: &StudyStats) -> (f64, f64) {
    // Common log-spaced bins from the smallest p0.1 to the largest max.
    let lo = st
        .sets
        .iter()
        .filter_map(|m| m.first())
        .map(|s| s.true_error_mm.quantile(0.001))
        .filter(|v| *v > 0.0)
        .fold(f64::INFINITY, f64::min);
    let hi = st
        .sets
        .iter()
        .filter_map(|m| m.first())
        .map(|s| s.true_error_mm.max())
        .fold(0.0, f64::max);
    // Without spread (noise-free runs) show a fixed decade range around the values.
    if lo.is_finite() && hi > lo {
        (lo, hi)
    } else {
        (1e-12, 1e-6)
    }
}

/// Per method (first stylus), the share of calibrations in each bin between `edges`,
/// at the bins' geometric centres; and the largest share.
fn distribution_curves(st: &StudyStats, edges: &[f64]) -> (Vec<Curve>, f64) {
    let bins = edges.len() - 1;
    let mut curves = Vec::new();
    let mut ymax: f64 = 0.0;
    for (mi, m) in st.methods.iter().enumerate() {
        let Some(set) = st.sets[mi].first() else {
            continue;
        };
        let total = set.true_error_mm.count().max(1) as f64;
        let mut counts = vec![0u64; bins];
        for (a, b, c) in set.true_error_mm.histogram().bins() {
            let mid = 0.5 * (a + b);
            if let Some(i) = edges.windows(2).position(|w| mid >= w[0] && mid < w[1]) {
                counts[i] += c;
            }
        }
        let pts: Vec<(f64, f64)> = (0..bins)
            .map(|i| ((edges[i] * edges[i + 1]).sqrt(), counts[i] as f64 / total))
            .collect();
        ymax = ymax.max(pts.iter().map(|p| p.1).fold(0.0, f64::max));
        curves.push((m.clone(), pts));
    }
    (curves, ymax)
}

/// The true-error distribution of the first stylus, one curve per method (share of
/// calibrations per bin against the error in mm, log-spaced bins).
pub fn error_distribution_svg(run: &StudyRun, path: &Path, title: &str) -> Result<String> {
    let st = &run.stats;
    let err = plot_error(path);
    let (lo, hi) = error_range(st);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (800, 480)).into_drawing_area();
        root.fill(&WHITE).map_err(&err)?;
        let (l0, l1) = (lo.log10().floor(), hi.log10().ceil());
        let bins = 60;
        let edges: Vec<f64> = (0..=bins)
            .map(|i| 10f64.powf(l0 + (l1 - l0) * i as f64 / bins as f64))
            .collect();
        let (curves, ymax) = distribution_curves(st, &edges);
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(60)
            .build_cartesian_2d((edges[0]..edges[bins]).log_scale(), 0.0..ymax * 1.1)
            .map_err(&err)?;
        chart
            .configure_mesh()
            .x_desc(format!(
                "true TCP error of stylus `{}` (mm, log scale)",
                st.styli.first().map_or("", |s| s.as_str())
            ))
            .y_desc("share of calibrations per bin")
            .draw()
            .map_err(&err)?;
        for (i, (name, pts)) in curves.into_iter().enumerate() {
            let color = COLORS[i % COLORS.len()];
            chart
                .draw_series(LineSeries::new(pts, color.stroke_width(2)))
                .map_err(&err)?
                .label(name)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
        }
        draw_legend(&mut chart, SeriesLabelPosition::MiddleRight).map_err(&err)?;
        root.present().map_err(&err)?;
    }
    Ok(svg)
}

/// The half-width of the scatter axes (mm): the largest error component of the kept
/// samples, or without samples the largest of the statistics' (first stylus), with a
/// margin; never 0 (noise-free runs have errors of 1e-12 mm).
fn scatter_extent(run: &StudyRun) -> f64 {
    let from_samples = run
        .samples
        .iter()
        .flatten()
        .flat_map(|s| s.error_mm.map(f64::abs))
        .filter(|v| v.is_finite())
        .fold(0.0f64, f64::max);
    let largest = if from_samples > 0.0 {
        from_samples
    } else {
        run.stats
            .sets
            .iter()
            .filter_map(|m| m.first())
            .flat_map(|s| {
                [&s.error_x_mm, &s.error_y_mm, &s.error_z_mm]
                    .map(|c| c.min().abs().max(c.max().abs()))
            })
            .filter(|v| v.is_finite())
            .fold(0.0f64, f64::max)
    };
    largest.max(1e-15) * 1.1
}

/// Tick labels for an axis spanning `-extent..extent` (about ten ticks): enough decimals
/// that neighbouring ticks differ, in scientific notation for very small or large spans.
pub fn tick_label(value: f64, extent: f64) -> String {
    let step = 2.0 * extent / 10.0;
    if !(1e-3..1e4).contains(&step) {
        return format!("{value:.1e}");
    }
    let decimals = (-step.log10().floor()).max(0.0) as usize;
    // A tick at zero can come out as -0.0.
    let value = if value.abs() < step * 1e-6 {
        0.0
    } else {
        value
    };
    format!("{value:.decimals$}")
}

/// The TCP errors (estimate − truth) of the first stylus, x–y and x–z, per method.
pub fn scatter_svg(run: &StudyRun, path: &Path, title: &str) -> Result<String> {
    let st = &run.stats;
    let err = plot_error(path);
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (1000, 480)).into_drawing_area();
        root.fill(&WHITE).map_err(&err)?;
        let root = root.titled(title, ("sans-serif", 20)).map_err(&err)?;
        let halves = root.split_evenly((1, 2));
        let extent = scatter_extent(run);
        let label = |v: &f64| tick_label(*v, extent);
        for (h, (axis, j)) in halves.iter().zip([("y", 1usize), ("z", 2usize)]) {
            let mut chart = ChartBuilder::on(h)
                .margin(15)
                .x_label_area_size(45)
                .y_label_area_size(70)
                .build_cartesian_2d(-extent..extent, -extent..extent)
                .map_err(&err)?;
            chart
                .configure_mesh()
                .x_desc("x error (mm)")
                .y_desc(format!("{axis} error (mm)"))
                .x_label_formatter(&label)
                .y_label_formatter(&label)
                .draw()
                .map_err(&err)?;
            for (mi, name) in st.methods.iter().enumerate() {
                let color = COLORS[mi % COLORS.len()];
                let pts = run.samples.get(mi).cloned().unwrap_or_default();
                chart
                    .draw_series(pts.iter().map(|s| {
                        Circle::new((s.error_mm[0], s.error_mm[j]), 2, color.mix(0.5).filled())
                    }))
                    .map_err(&err)?
                    .label(name.clone())
                    .legend(move |(x, y)| Circle::new((x + 10, y), 4, color.filled()));
            }
            chart
                .draw_series(std::iter::once(Cross::new(
                    (0.0, 0.0),
                    8,
                    BLACK.stroke_width(2),
                )))
                .map_err(&err)?;
            draw_legend(&mut chart, SeriesLabelPosition::MiddleRight).map_err(&err)?;
        }
        root.present().map_err(&err)?;
    }
    Ok(svg)
}

/// A line plot of one figure against the swept parameter: one curve per label.
pub fn sweep_svg(
    path: &Path,
    title: &str,
    x_label: &str,
    y_label: &str,
    curves: &[Curve],
) -> Result<String> {
    let err = plot_error(path);
    let xs = curves
        .iter()
        .flat_map(|c| c.1.iter().map(|p| p.0))
        .filter(|v| v.is_finite());
    let (x0, x1) = xs
        .clone()
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), v| {
            (a.min(v), b.max(v))
        });
    // The y range includes 0 and every value (signed metrics go below 0).
    let (y0, y1) = curves
        .iter()
        .flat_map(|c| c.1.iter().map(|p| p.1))
        .filter(|v| v.is_finite())
        .fold((0.0f64, 0.0f64), |(a, b), v| (a.min(v), b.max(v)));
    let (x0, x1) = if x1 > x0 {
        (x0, x1)
    } else {
        (x0 - 1.0, x0 + 1.0)
    };
    let (y0, y1) = if y1 > y0 {
        let margin = 0.1 * (y1 - y0);
        (
            if y0 < 0.0 { y0 - margin } else { 0.0 },
            if y1 > 0.0 { y1 + margin } else { 0.0 },
        )
    } else {
        (0.0, 1.0)
    };
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (800, 480)).into_drawing_area();
        root.fill(&WHITE).map_err(&err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(15)
            .x_label_area_size(45)
            .y_label_area_size(70)
            .build_cartesian_2d(x0..x1, y0..y1)
            .map_err(&err)?;
        chart
            .configure_mesh()
            .x_desc(x_label)
            .y_desc(y_label)
            .draw()
            .map_err(&err)?;
        for (i, (name, pts)) in curves.iter().enumerate() {
            let color = COLORS[i % COLORS.len()];
            let pts: Vec<(f64, f64)> = pts
                .iter()
                .copied()
                .filter(|p| p.0.is_finite() && p.1.is_finite())
                .collect();
            chart
                .draw_series(LineSeries::new(pts.clone(), color.stroke_width(2)))
                .map_err(&err)?
                .label(name.clone())
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], color.stroke_width(2))
                });
            chart
                .draw_series(pts.iter().map(|p| Circle::new(*p, 3, color.filled())))
                .map_err(&err)?;
        }
        draw_legend(&mut chart, SeriesLabelPosition::UpperLeft).map_err(&err)?;
        root.present().map_err(&err)?;
    }
    Ok(svg)
}
