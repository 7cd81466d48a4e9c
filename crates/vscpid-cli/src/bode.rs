//! Bode plots and the stroke sweep of `vscpid analyze` (SVG, plotters).

use anyhow::{anyhow, Result};
use plotters::prelude::*;

/// One curve of a Bode plot: label, frequencies (Hz), magnitude (dB), phase (degrees).
pub struct BodeCurve {
    /// Legend label.
    pub label: String,
    /// Frequencies (Hz), increasing.
    pub frequency_hz: Vec<f64>,
    /// `20·log10|L|`.
    pub magnitude_db: Vec<f64>,
    /// Unwrapped phase (degrees).
    pub phase_deg: Vec<f64>,
    /// Drawn lighter (the second direction of motion).
    pub light: bool,
}

const COLORS: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
];

fn err<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("plotting failed: {e}")
}

fn finite_range<'a>(v: impl Iterator<Item = &'a f64>, lo: f64, hi: f64) -> (f64, f64) {
    let (a, b) = v
        .filter(|x| x.is_finite())
        .fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &x| {
            (a.min(x), b.max(x))
        });
    if a.is_finite() && b > a {
        (a.max(lo), b.min(hi))
    } else {
        (lo.max(-1.0), hi.min(1.0))
    }
}

/// Magnitude and phase of each curve against frequency (log axis), with the 0 dB and −180°
/// lines; curves `i` and `i + 1` share a colour when the second is `light`.
pub fn bode(title: &str, curves: &[BodeCurve]) -> Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 640)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let root = root.titled(title, ("sans-serif", 20)).map_err(err)?;
        let (top, bottom) = root.split_vertically(300);
        let f = finite_range(curves.iter().flat_map(|c| c.frequency_hz.iter()), 1e-6, 1e9);
        let (f0, f1) = (f.0.max(f.1 * 1e-9), f.1);
        let m = finite_range(
            curves.iter().flat_map(|c| c.magnitude_db.iter()),
            -200.0,
            200.0,
        );
        let p = finite_range(
            curves.iter().flat_map(|c| c.phase_deg.iter()),
            -1080.0,
            360.0,
        );
        let panels = [
            (&top, "|L| [dB]", (m.0.min(-20.0), m.1.max(20.0)), 0.0, true),
            (
                &bottom,
                "phase of L [°]",
                (p.0.min(-200.0), p.1.max(0.0)),
                -180.0,
                false,
            ),
        ];
        for (area, desc, (y0, y1), line, is_mag) in panels {
            let mut chart = ChartBuilder::on(area)
                .margin(10)
                .x_label_area_size(40)
                .y_label_area_size(70)
                .build_cartesian_2d((f0..f1).log_scale(), y0..y1)
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_desc("frequency [Hz]")
                .y_desc(desc)
                .draw()
                .map_err(err)?;
            chart
                .draw_series(LineSeries::new(
                    [(f0, line), (f1, line)],
                    BLACK.mix(0.5).stroke_width(1),
                ))
                .map_err(err)?;
            let mut colour = 0;
            for (i, c) in curves.iter().enumerate() {
                if i > 0 && !c.light {
                    colour += 1;
                }
                let base = COLORS[colour % COLORS.len()];
                let style = if c.light {
                    base.mix(0.4).stroke_width(1)
                } else {
                    base.stroke_width(2)
                };
                let y = if is_mag {
                    &c.magnitude_db
                } else {
                    &c.phase_deg
                };
                let pts: Vec<(f64, f64)> = c
                    .frequency_hz
                    .iter()
                    .zip(y)
                    .filter(|(a, b)| a.is_finite() && b.is_finite())
                    .map(|(a, b)| (*a, b.clamp(y0, y1)))
                    .collect();
                let s = chart
                    .draw_series(LineSeries::new(pts, style))
                    .map_err(err)?;
                if is_mag {
                    s.label(c.label.clone())
                        .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], style));
                }
            }
            if is_mag {
                chart
                    .configure_series_labels()
                    .position(SeriesLabelPosition::LowerLeft)
                    .background_style(WHITE.mix(0.8))
                    .border_style(BLACK)
                    .draw()
                    .map_err(err)?;
            }
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// The hydraulic natural frequency (Hz) against the position (mm).
pub fn stroke(title: &str, position_mm: &[f64], frequency_hz: &[f64]) -> Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (900, 320)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let x = finite_range(position_mm.iter(), -1e9, 1e9);
        let y = finite_range(frequency_hz.iter(), 0.0, 1e9);
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(x.0..x.1, 0.0..y.1 * 1.1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("position from mid-stroke [mm]")
            .y_desc("natural frequency [Hz]")
            .draw()
            .map_err(err)?;
        chart
            .draw_series(LineSeries::new(
                position_mm
                    .iter()
                    .zip(frequency_hz)
                    .filter(|(a, b)| a.is_finite() && b.is_finite())
                    .map(|(a, b)| (*a, *b)),
                COLORS[0].stroke_width(2),
            ))
            .map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}
