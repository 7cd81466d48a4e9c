//! SVG plots of the metric distributions: one empirical CDF per metric, one curve per controller.
//! Each curve is drawn through its 0.5 %-step percentiles (201 points), so a plot's size does not
//! grow with the number of runs.

use plotters::prelude::*;

use crate::stats::percentile_sorted;
use crate::summary::Summary;

const COLOURS: [RGBColor; 6] = [
    RGBColor(31, 119, 180),
    RGBColor(255, 127, 14),
    RGBColor(44, 160, 44),
    RGBColor(214, 39, 40),
    RGBColor(148, 103, 189),
    RGBColor(140, 86, 75),
];

/// The ECDF plot of metric number `mi` as SVG text.
pub fn ecdf_svg(summary: &Summary, mi: usize) -> Result<String, String> {
    let nm = summary.metrics.len();
    let metric = &summary.metrics[mi];
    let curves: Vec<(&str, Vec<(f64, f64)>)> = summary
        .controllers
        .iter()
        .enumerate()
        .map(|(ci, c)| {
            let s = &summary.sorted_values[ci * nm + mi];
            let pts = if s.is_empty() {
                Vec::new()
            } else {
                (0..=200)
                    .map(|k| {
                        let p = k as f64 * 0.5;
                        (percentile_sorted(s, p), p / 100.0)
                    })
                    .collect()
            };
            (c.as_str(), pts)
        })
        .collect();
    let finite = curves
        .iter()
        .flat_map(|(_, p)| p.iter().map(|q| q.0))
        .filter(|x| x.is_finite());
    let (mut lo, mut hi) = finite.fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), x| {
        (a.min(x), b.max(x))
    });
    if !lo.is_finite() {
        (lo, hi) = (0.0, 1.0);
    }
    if hi - lo <= f64::EPSILON * hi.abs().max(1.0) {
        let pad = 0.05 * lo.abs().max(1e-12);
        (lo, hi) = (lo - pad, hi + pad);
    }
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (720, 440)).into_drawing_area();
        root.fill(&WHITE).map_err(|e| e.to_string())?;
        let mut chart = ChartBuilder::on(&root)
            .caption(
                format!("Empirical CDF of {metric} over {} runs", summary.runs),
                ("sans-serif", 18),
            )
            .margin(12)
            .x_label_area_size(40)
            .y_label_area_size(50)
            .build_cartesian_2d(lo..hi, 0.0..1.0)
            .map_err(|e| e.to_string())?;
        chart
            .configure_mesh()
            .x_desc(metric.as_str())
            .y_desc("fraction of runs <= x")
            .x_label_formatter(&|x| crate::summary::g(*x))
            .draw()
            .map_err(|e| e.to_string())?;
        for (i, (name, pts)) in curves.into_iter().enumerate() {
            let colour = COLOURS[i % COLOURS.len()];
            chart
                .draw_series(LineSeries::new(pts, colour.stroke_width(2)))
                .map_err(|e| e.to_string())?
                .label(name)
                .legend(move |(x, y)| {
                    PathElement::new(vec![(x, y), (x + 20, y)], colour.stroke_width(2))
                });
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::LowerRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(|e| e.to_string())?;
        root.present().map_err(|e| e.to_string())?;
    }
    Ok(svg)
}
