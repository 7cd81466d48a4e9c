//! SVG figures in the style of the paper's Figures 3–6, drawn with `plotters`' SVG backend.
//!
//! Text is emitted as SVG `<text>` elements, so no system font library is needed. Each function
//! returns the SVG document as a string; the caller writes it (atomically) and inlines it in the
//! HTML report.

use anyhow::{anyhow, Result};
use plotters::prelude::*;

/// One run's recorded signals, in SI units.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct Trace {
    /// Legend label, e.g. `VSCPID`.
    pub label: String,
    /// Sample times (s).
    pub time_s: Vec<f64>,
    /// Reference position `x1d` (m).
    pub reference_m: Vec<f64>,
    /// Piston position `y` (m).
    pub position_m: Vec<f64>,
    /// Applied control output `u` (controller units).
    pub control: Vec<f64>,
    /// Actual spool position `xv` (m).
    pub spool_m: Vec<f64>,
    /// Chamber pressures `p1`, `p2` (Pa), empty for a plant without them.
    pub pressures_pa: Vec<[f64; 2]>,
    /// The run diverged or faulted: its signals do not set the axis range and are clipped to it,
    /// so one runaway run cannot flatten the others into a line.
    pub failed: bool,
    /// When a failed run was first seen failing (s), if known: its samples up to then are a
    /// valid record and set the axes like any other; later ones are not drawn.
    pub failed_at_s: Option<f64>,
}

impl Trace {
    /// Number of leading samples that are a valid record: all of a run that did not fail, and
    /// those up to the failure time of one that did.
    pub fn valid_len(&self) -> usize {
        match (self.failed, self.failed_at_s) {
            (true, Some(t)) => self.time_s.partition_point(|x| *x <= t),
            _ => self.time_s.len(),
        }
    }

    /// Tracking error `e1 = y - x1d` (m).
    pub fn error_m(&self) -> Vec<f64> {
        self.position_m
            .iter()
            .zip(&self.reference_m)
            .map(|(y, r)| y - r)
            .collect()
    }
}

/// Figure size in pixels.
const PANEL_W: u32 = 900;
const PANEL_H: u32 = 260;
/// At most this many points per drawn series (min/max decimation keeps chattering visible).
const MAX_POINTS: usize = 3000;

const COLORS: [RGBColor; 4] = [
    RGBColor(31, 119, 180),
    RGBColor(214, 39, 40),
    RGBColor(44, 160, 44),
    RGBColor(148, 103, 189),
];

/// Reduces `(x, y)` to at most about `max` points, keeping each bucket's min and max in order.
pub fn decimate(x: &[f64], y: &[f64], max: usize) -> Vec<(f64, f64)> {
    let n = x.len().min(y.len());
    if n <= max || max < 4 {
        return x.iter().zip(y).map(|(a, b)| (*a, *b)).collect();
    }
    let buckets = max / 2;
    let mut out = Vec::with_capacity(buckets * 2 + 1);
    for b in 0..buckets {
        let lo = b * n / buckets;
        let hi = ((b + 1) * n / buckets).max(lo + 1);
        let (mut imin, mut imax) = (lo, lo);
        for i in lo..hi {
            if y[i] < y[imin] {
                imin = i;
            }
            if y[i] > y[imax] {
                imax = i;
            }
        }
        let (i0, i1) = if imin <= imax {
            (imin, imax)
        } else {
            (imax, imin)
        };
        out.push((x[i0], y[i0]));
        if i1 != i0 {
            out.push((x[i1], y[i1]));
        }
    }
    out
}

/// Finite range of the values, padded by 5 %, never empty.
fn range<'a>(series: impl Iterator<Item = &'a f64>) -> (f64, f64) {
    let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
    for &v in series.filter(|v| v.is_finite()) {
        lo = lo.min(v);
        hi = hi.max(v);
    }
    if !lo.is_finite() {
        return (-1.0, 1.0);
    }
    let span = hi - lo;
    let pad = if span > 0.0 {
        0.05 * span
    } else {
        0.5 * lo.abs().max(1e-3)
    };
    (lo - pad, hi + pad)
}

fn time_range(traces: &[Trace]) -> (f64, f64) {
    let (lo, hi) = range(traces.iter().flat_map(|t| t.time_s.iter()));
    // Time axes start and end on the data, no padding needed but harmless.
    axis((lo.max(0.0), hi)).0
}

/// The largest magnitude an axis may reach, in plotted units (mm, s, controller units). The
/// plotting library's tick search does not terminate on non-finite or astronomically large
/// ranges (`amplitude_m = 1e307`); data beyond this are clipped to it, with a note.
pub const AXIS_LIMIT: f64 = 1.0e9;

/// An axis range (already scaled to plotted units) that the plotting library can handle:
/// finite, within `±AXIS_LIMIT`, and not narrower than `1e-9` of its magnitude (so ticks stay
/// distinct in `f64`). Returns the range and whether it had to be clipped.
pub fn axis((lo, hi): (f64, f64)) -> ((f64, f64), bool) {
    let clip = |v: f64, fallback: f64| {
        if v.is_nan() {
            (fallback, true)
        } else if v.abs() > AXIS_LIMIT {
            (AXIS_LIMIT.copysign(v), true)
        } else {
            (v, false)
        }
    };
    let (mut lo, c0) = clip(lo, -AXIS_LIMIT);
    let (mut hi, c1) = clip(hi, AXIS_LIMIT);
    if lo > hi {
        std::mem::swap(&mut lo, &mut hi);
    }
    let min_span = 1.0e-9 * lo.abs().max(hi.abs()).max(1.0);
    if hi - lo < min_span {
        let mid = 0.5 * (lo + hi);
        (lo, hi) = (mid - min_span, mid + min_span);
    }
    ((lo, hi), c0 || c1)
}

/// `title`, with a note when an axis had to be clipped.
fn noted(title: &str, clipped: bool) -> String {
    if clipped {
        format!("{title} [values beyond ±{AXIS_LIMIT:e} clipped]")
    } else {
        title.to_string()
    }
}

/// Decimated finite points, with `y` (already scaled) clamped to `[lo, hi]`.
fn finite_points(x: &[f64], y: &[f64], scale: f64, (lo, hi): (f64, f64)) -> Vec<(f64, f64)> {
    let ys: Vec<f64> = y.iter().map(|v| v * scale).collect();
    decimate(x, &ys, MAX_POINTS)
        .into_iter()
        .filter(|(a, b)| a.is_finite() && b.is_finite())
        .map(|(a, b)| (a, b.clamp(lo, hi)))
        .collect()
}

/// The label of a trace in a legend, marking a failed run.
fn legend_label(label: &str, failed: bool) -> String {
    if failed {
        format!("{label} (diverged: drawn up to ×)")
    } else {
        label.to_string()
    }
}

/// Where a failed run's line ends: the text beside the × (when it diverged, and when it left
/// the axis if that came first) and the last drawn point.
type Mark = (String, (f64, f64));

/// The points of a trace's signal `y` (scaled) to draw and, for a failed run, where the
/// drawing ends: a failed run is drawn up to its failure time ([`Trace::valid_len`]), and
/// never past a sample that is non-finite or leaves the axis; it is never clamped along the
/// frame. The end is `(failure time, or the time of the first sample not drawn, last drawn
/// point)`.
fn drawn(
    trace: &Trace,
    y: &[f64],
    scale: f64,
    bounds: (f64, f64),
) -> (Vec<(f64, f64)>, Option<Mark>) {
    if !trace.failed {
        return (finite_points(&trace.time_s, y, scale, bounds), None);
    }
    let n = trace.valid_len().min(y.len());
    let end = (0..n)
        .find(|&i| {
            let v = y[i] * scale;
            !(v.is_finite() && v >= bounds.0 && v <= bounds.1)
        })
        .unwrap_or(n);
    let points = finite_points(&trace.time_s[..end], &y[..end], scale, bounds);
    let short = vscpid_output::suggest::short_num;
    let label = match (trace.failed_at_s, trace.time_s.get(end)) {
        // The line left the axis (set by the runs that did not fail) before the failure.
        (Some(t), Some(&off)) if end < n => {
            format!(
                "off the axis at t = {} s, diverged at t = {} s",
                short(off),
                short(t)
            )
        }
        (Some(t), _) => format!("diverged at t = {} s", short(t)),
        (None, Some(&off)) if end < n => format!("diverged at t = {} s", short(off)),
        (None, _) => match trace.time_s.get(n.saturating_sub(1)) {
            Some(&t) => format!("failed, record ends at t = {} s", short(t)),
            None => "failed".into(),
        },
    };
    let mark = points.last().copied().map(|p| (label, p));
    (points, mark)
}

/// Draws the × where a failed run's line ends, with the time it diverged.
fn mark_divergence<DB: DrawingBackend>(
    chart: &mut ChartContext<
        '_,
        DB,
        Cartesian2d<plotters::coord::types::RangedCoordf64, plotters::coord::types::RangedCoordf64>,
    >,
    mark: Option<Mark>,
    color: RGBColor,
) -> Result<()> {
    let Some((label, p)) = mark else {
        return Ok(());
    };
    chart
        .draw_series([EmptyElement::at(p)
            + Cross::new((0, 0), 6, color.stroke_width(2))
            + Text::new(
                label,
                (8, -14),
                ("sans-serif", 13).into_font().color(&color),
            )])
        .map_err(err)?;
    Ok(())
}

fn err<E: std::fmt::Display>(e: E) -> anyhow::Error {
    anyhow!("plotting failed: {e}")
}

/// Reference and position of each run, one panel per run (Figures 3 and 5).
pub fn trajectories(title: &str, traces: &[Trace]) -> Result<String> {
    let mut svg = String::new();
    {
        let n = traces.len().max(1);
        let root = SVGBackend::with_string(&mut svg, (PANEL_W, PANEL_H * n as u32 + 40))
            .into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let root = root
            .titled(title, ("sans-serif", 20).into_font())
            .map_err(err)?;
        let (t0, t1) = time_range(traces);
        let panels = root.split_evenly((n, 1));
        for (i, (trace, area)) in traces.iter().zip(panels.iter()).enumerate() {
            // A failed run's panel is scaled to its record up to the failure (without a
            // failure time: to the reference, ±100 %).
            let (y0, y1) = if trace.failed && trace.failed_at_s.is_none() {
                let (a, b) = range(trace.reference_m.iter());
                let half = 0.5 * (b - a).max(1e-3);
                (a - 2.0 * half, b + 2.0 * half)
            } else {
                let k = trace.valid_len();
                range(
                    trace.reference_m[..k.min(trace.reference_m.len())]
                        .iter()
                        .chain(&trace.position_m[..k.min(trace.position_m.len())]),
                )
            };
            let (bounds, clipped) = axis((y0 * 1e3, y1 * 1e3));
            let mut chart = ChartBuilder::on(area)
                .caption(noted(&trace.label, clipped), ("sans-serif", 16))
                .margin(8)
                .x_label_area_size(36)
                .y_label_area_size(64)
                .build_cartesian_2d(t0..t1, bounds.0..bounds.1)
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_desc("time [s]")
                .y_desc("position [mm]")
                .draw()
                .map_err(err)?;
            chart
                .draw_series(LineSeries::new(
                    finite_points(&trace.time_s, &trace.reference_m, 1e3, bounds),
                    BLACK.stroke_width(1),
                ))
                .map_err(err)?
                .label("reference x1d")
                .legend(|(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], BLACK));
            let color = COLORS[i % COLORS.len()];
            let (points, mark) = drawn(trace, &trace.position_m, 1e3, bounds);
            chart
                .draw_series(LineSeries::new(points, color.stroke_width(2)))
                .map_err(err)?
                .label(format!(
                    "position y ({})",
                    legend_label(&trace.label, trace.failed)
                ))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
            mark_divergence(&mut chart, mark, color)?;
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::LowerRight)
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()
                .map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// Overlaid signals of several runs on one axis.
fn overlay(
    title: &str,
    traces: &[Trace],
    y_desc: &str,
    scale: f64,
    signal: impl Fn(&Trace) -> Vec<f64>,
) -> Result<String> {
    let mut svg = String::new();
    {
        let root = SVGBackend::with_string(&mut svg, (PANEL_W, 420)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let signals: Vec<Vec<f64>> = traces.iter().map(&signal).collect();
        let (t0, t1) = time_range(traces);
        let any_ok = traces.iter().any(|t| !t.failed);
        let (y0, y1) = range(
            traces
                .iter()
                .zip(&signals)
                .filter(|(t, _)| !any_ok || !t.failed)
                .flat_map(|(t, s)| s[..t.valid_len().min(s.len())].iter()),
        );
        let (bounds, clipped) = axis((y0 * scale, y1 * scale));
        let mut chart = ChartBuilder::on(&root)
            .caption(noted(title, clipped), ("sans-serif", 20))
            .margin(10)
            .x_label_area_size(40)
            .y_label_area_size(70)
            .build_cartesian_2d(t0..t1, bounds.0..bounds.1)
            .map_err(err)?;
        chart
            .configure_mesh()
            .x_desc("time [s]")
            .y_desc(y_desc)
            .draw()
            .map_err(err)?;
        let mut marks = Vec::new();
        for (i, (trace, s)) in traces.iter().zip(&signals).enumerate() {
            let color = COLORS[i % COLORS.len()];
            let (points, mark) = drawn(trace, s, scale, bounds);
            marks.push((mark, color));
            chart
                .draw_series(LineSeries::new(points, color.stroke_width(2)))
                .map_err(err)?
                .label(legend_label(&trace.label, trace.failed))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
        }
        for (mark, color) in marks {
            mark_divergence(&mut chart, mark, color)?;
        }
        chart
            .configure_series_labels()
            .position(SeriesLabelPosition::UpperRight)
            .background_style(WHITE.mix(0.8))
            .border_style(BLACK)
            .draw()
            .map_err(err)?;
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// Tracking errors of each run, overlaid (Figures 4 and 6).
pub fn errors(title: &str, traces: &[Trace]) -> Result<String> {
    overlay(
        title,
        traces,
        "error e1 = y - x1d [mm]",
        1e3,
        Trace::error_m,
    )
}

/// Control outputs, one panel per run with a thin, lighter line: a chattering law fills its
/// own band without hiding the others, and its mean level stays readable.
pub fn control(title: &str, traces: &[Trace], unit: &str) -> Result<String> {
    let mut svg = String::new();
    {
        let n = traces.len().max(1);
        let root = SVGBackend::with_string(&mut svg, (PANEL_W, PANEL_H * n as u32 + 40))
            .into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let root = root
            .titled(title, ("sans-serif", 20).into_font())
            .map_err(err)?;
        let (t0, t1) = time_range(traces);
        let panels = root.split_evenly((n, 1));
        // A failed run's panel follows its record up to the failure (without a failure
        // time: the runs that did not fail, as in the overlays).
        let ok: Vec<&f64> = traces
            .iter()
            .filter(|t| !t.failed)
            .flat_map(|t| t.control.iter())
            .collect();
        for (i, (trace, area)) in traces.iter().zip(panels.iter()).enumerate() {
            let (y0, y1) = if trace.failed && trace.failed_at_s.is_none() && !ok.is_empty() {
                range(ok.iter().copied())
            } else {
                range(trace.control[..trace.valid_len().min(trace.control.len())].iter())
            };
            let (bounds, clipped) = axis((y0, y1));
            let mut chart = ChartBuilder::on(area)
                .caption(noted(&trace.label, clipped), ("sans-serif", 16))
                .margin(8)
                .x_label_area_size(36)
                .y_label_area_size(64)
                .build_cartesian_2d(t0..t1, bounds.0..bounds.1)
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_desc("time [s]")
                .y_desc(format!("control output u [{unit}]"))
                .draw()
                .map_err(err)?;
            let color = COLORS[i % COLORS.len()];
            let light = color.mix(0.55);
            let (points, mark) = drawn(trace, &trace.control, 1.0, bounds);
            chart
                .draw_series(LineSeries::new(points, light.stroke_width(1)))
                .map_err(err)?
                .label(legend_label(&trace.label, trace.failed))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
            mark_divergence(&mut chart, mark, color)?;
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::UpperRight)
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()
                .map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// The valve's limits drawn in [`valve`]: the spool stroke, and the pressure floor and supply.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ValveLimits {
    /// Spool stroke `±xv_max` (m), `None` without a stroke limit.
    pub spool_stroke_m: Option<f64>,
    /// Lowest chamber pressure the model allows (Pa), `None` without a floor.
    pub pressure_floor_pa: Option<f64>,
    /// Supply pressure (Pa).
    pub supply_pressure_pa: f64,
}

/// A horizontal dashed line at `y` across `[t0, t1]`.
fn dashed(t0: f64, t1: f64, y: f64, color: RGBColor) -> Vec<PathElement<(f64, f64)>> {
    let n = 60;
    (0..n)
        .filter(|k| k % 2 == 0)
        .map(|k| {
            let a = t0 + (t1 - t0) * k as f64 / n as f64;
            let b = t0 + (t1 - t0) * (k + 1) as f64 / n as f64;
            PathElement::new(vec![(a, y), (b, y)], color.stroke_width(1))
        })
        .collect()
}

/// The valve of each run, one row per run: the spool position with its stroke limits (left),
/// and, for a plant with chamber pressures, `p1` and `p2` with the pressure floor and the
/// supply (right). One panel per run, so a chattering law hides no other.
pub fn valve(title: &str, traces: &[Trace], limits: ValveLimits) -> Result<String> {
    let mut svg = String::new();
    {
        let n = traces.len().max(1);
        let root = SVGBackend::with_string(&mut svg, (PANEL_W, PANEL_H * n as u32 + 40))
            .into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let root = root
            .titled(title, ("sans-serif", 20).into_font())
            .map_err(err)?;
        let (t0, t1) = time_range(traces);
        let rows = root.split_evenly((n, 1));
        let grey = RGBColor(90, 90, 90);
        for (i, (trace, row)) in traces.iter().zip(rows.iter()).enumerate() {
            let with_pressures = !trace.pressures_pa.is_empty();
            let (left, right) = if with_pressures {
                let (a, b) = row.split_horizontally(PANEL_W / 2);
                (a, Some(b))
            } else {
                (row.clone(), None)
            };
            let color = COLORS[i % COLORS.len()];
            let stroke_mm = limits.spool_stroke_m.map(|x| x * 1e3);
            let (y0, y1) = range(
                trace
                    .spool_m
                    .iter()
                    .map(|v| v * 1e3)
                    .chain(stroke_mm.into_iter().flat_map(|x| [x, -x]))
                    .collect::<Vec<_>>()
                    .iter(),
            );
            let (bounds, clipped) = axis((y0, y1));
            let mut chart = ChartBuilder::on(&left)
                .caption(
                    noted(&format!("{}: spool", trace.label), clipped),
                    ("sans-serif", 16),
                )
                .margin(8)
                .x_label_area_size(36)
                .y_label_area_size(64)
                .build_cartesian_2d(t0..t1, bounds.0..bounds.1)
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_desc("time [s]")
                .y_desc("spool xv [mm]")
                .draw()
                .map_err(err)?;
            if let Some(x) = stroke_mm {
                chart
                    .draw_series(dashed(t0, t1, x, grey))
                    .map_err(err)?
                    .label(format!(
                        "stroke ±{} mm",
                        vscpid_output::suggest::short_num(x)
                    ))
                    .legend(move |(a, b)| PathElement::new(vec![(a, b), (a + 20, b)], grey));
                chart.draw_series(dashed(t0, t1, -x, grey)).map_err(err)?;
            }
            let (points, mark) = drawn(trace, &trace.spool_m, 1e3, bounds);
            chart
                .draw_series(LineSeries::new(points, color.stroke_width(1)))
                .map_err(err)?
                .label(format!(
                    "spool xv ({})",
                    legend_label(&trace.label, trace.failed)
                ))
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
            mark_divergence(&mut chart, mark, color)?;
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::LowerRight)
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()
                .map_err(err)?;
            let Some(right) = right else { continue };
            let bar = 1e-5;
            let p1: Vec<f64> = trace.pressures_pa.iter().map(|p| p[0]).collect();
            let p2: Vec<f64> = trace.pressures_pa.iter().map(|p| p[1]).collect();
            let marks: Vec<f64> = [Some(limits.supply_pressure_pa), limits.pressure_floor_pa]
                .into_iter()
                .flatten()
                .collect();
            let scaled: Vec<f64> = p1
                .iter()
                .chain(&p2)
                .chain(&marks)
                .map(|p| p * bar)
                .collect();
            let (bounds, clipped) = axis(range(scaled.iter()));
            let mut chart = ChartBuilder::on(&right)
                .caption(
                    noted(&format!("{}: chamber pressures", trace.label), clipped),
                    ("sans-serif", 16),
                )
                .margin(8)
                .x_label_area_size(36)
                .y_label_area_size(64)
                .build_cartesian_2d(t0..t1, bounds.0..bounds.1)
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_desc("time [s]")
                .y_desc("pressure [bar]")
                .draw()
                .map_err(err)?;
            let supply = limits.supply_pressure_pa * bar;
            chart
                .draw_series(dashed(t0, t1, supply, grey))
                .map_err(err)?
                .label(format!(
                    "supply {} bar",
                    vscpid_output::suggest::short_num(supply)
                ))
                .legend(move |(a, b)| PathElement::new(vec![(a, b), (a + 20, b)], grey));
            if let Some(floor) = limits.pressure_floor_pa {
                let floor = floor * bar;
                let red = RGBColor(214, 39, 40);
                chart
                    .draw_series(dashed(t0, t1, floor, red))
                    .map_err(err)?
                    .label(format!(
                        "floor {} bar",
                        vscpid_output::suggest::short_num(floor)
                    ))
                    .legend(move |(a, b)| PathElement::new(vec![(a, b), (a + 20, b)], red));
            }
            let light = color.mix(0.55);
            chart
                .draw_series(LineSeries::new(
                    finite_points(&trace.time_s, &p1, bar, bounds),
                    color.stroke_width(1),
                ))
                .map_err(err)?
                .label("p1 (cap side)")
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], color));
            chart
                .draw_series(LineSeries::new(
                    finite_points(&trace.time_s, &p2, bar, bounds),
                    light.stroke_width(1),
                ))
                .map_err(err)?
                .label("p2 (rod side)")
                .legend(move |(x, y)| PathElement::new(vec![(x, y), (x + 20, y)], light));
            chart
                .configure_series_labels()
                .position(SeriesLabelPosition::LowerRight)
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()
                .map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// Colours of the claim map's verdicts: holds, partly, does not hold, failed.
pub const VERDICT_COLORS: [RGBColor; 4] = [
    RGBColor(44, 160, 44),
    RGBColor(255, 191, 0),
    RGBColor(214, 39, 40),
    RGBColor(150, 150, 150),
];

/// A grid of verdicts: one column per level (`columns`), one row per entry of `rows`, each cell
/// coloured by its verdict's index (into [`VERDICT_COLORS`]) and marked with `marks[index]`.
/// `cells[row][column]`; the default column's label is drawn as given (e.g. in brackets).
pub fn verdict_grid(
    title: &str,
    x_desc: &str,
    columns: &[String],
    rows: &[String],
    cells: &[Vec<usize>],
    marks: &[&str; 4],
) -> Result<String> {
    let mut svg = String::new();
    {
        let nx = columns.len().max(1) as i32;
        let ny = rows.len().max(1) as i32;
        let w = (160 + 90 * nx as u32).max(520);
        let h = 120 + 26 * ny as u32;
        let root = SVGBackend::with_string(&mut svg, (w, h)).into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let mut chart = ChartBuilder::on(&root)
            .caption(title, ("sans-serif", 16))
            .margin(10)
            .x_label_area_size(44)
            .y_label_area_size(130)
            .build_cartesian_2d((0..nx).into_segmented(), (0..ny).into_segmented())
            .map_err(err)?;
        let col_label = |v: &SegmentValue<i32>| match v {
            SegmentValue::CenterOf(i) | SegmentValue::Exact(i) => usize::try_from(*i)
                .ok()
                .and_then(|i| columns.get(i))
                .cloned()
                .unwrap_or_default(),
            SegmentValue::Last => String::new(),
        };
        // Rows from the top: row 0 is drawn at the highest y.
        let row_label = |v: &SegmentValue<i32>| match v {
            SegmentValue::CenterOf(j) | SegmentValue::Exact(j) => usize::try_from(ny - 1 - *j)
                .ok()
                .and_then(|j| rows.get(j))
                .cloned()
                .unwrap_or_default(),
            SegmentValue::Last => String::new(),
        };
        chart
            .configure_mesh()
            .disable_mesh()
            .x_labels(columns.len())
            .y_labels(rows.len())
            .x_label_formatter(&col_label)
            .y_label_formatter(&row_label)
            .x_desc(x_desc)
            .draw()
            .map_err(err)?;
        for (j, row) in cells.iter().enumerate() {
            let y = ny - 1 - j as i32;
            for (i, &v) in row.iter().enumerate() {
                let x = i as i32;
                let color = VERDICT_COLORS[v.min(3)];
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [
                            (SegmentValue::Exact(x), SegmentValue::Exact(y)),
                            (SegmentValue::Exact(x + 1), SegmentValue::Exact(y + 1)),
                        ],
                        color.filled(),
                    )))
                    .map_err(err)?;
                chart
                    .draw_series(std::iter::once(Rectangle::new(
                        [
                            (SegmentValue::Exact(x), SegmentValue::Exact(y)),
                            (SegmentValue::Exact(x + 1), SegmentValue::Exact(y + 1)),
                        ],
                        WHITE.stroke_width(1),
                    )))
                    .map_err(err)?;
                chart
                    .draw_series(std::iter::once(Text::new(
                        marks[v.min(3)].to_string(),
                        (SegmentValue::CenterOf(x), SegmentValue::CenterOf(y)),
                        ("sans-serif", 11).into_font(),
                    )))
                    .map_err(err)?;
            }
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}

/// Measured against simulated signals of one record, one panel per signal: `panels` holds the
/// panel's y label, its scale to the plotted unit, the measured and the simulated values.
pub fn measured_vs_model(
    title: &str,
    time_s: &[f64],
    panels: &[(String, f64, &[f64], &[f64])],
) -> Result<String> {
    let mut svg = String::new();
    {
        let n = panels.len().max(1);
        let root = SVGBackend::with_string(&mut svg, (PANEL_W, PANEL_H * n as u32 + 40))
            .into_drawing_area();
        root.fill(&WHITE).map_err(err)?;
        let root = root.titled(title, ("sans-serif", 18)).map_err(err)?;
        let areas = root.split_evenly((n, 1));
        let t0 = time_s.first().copied().unwrap_or(0.0);
        let t1 = time_s.last().copied().unwrap_or(1.0).max(t0 + 1e-9);
        for ((label, scale, measured, model), area) in panels.iter().zip(areas.iter()) {
            let m: Vec<f64> = measured.iter().map(|v| v * scale).collect();
            let s: Vec<f64> = model.iter().map(|v| v * scale).collect();
            let lo = m.iter().chain(&s).fold(f64::INFINITY, |a, v| a.min(*v));
            let hi = m.iter().chain(&s).fold(f64::NEG_INFINITY, |a, v| a.max(*v));
            let ((lo, hi), _) = axis((lo, hi));
            let mut chart = ChartBuilder::on(area)
                .margin(8)
                .x_label_area_size(30)
                .y_label_area_size(70)
                .build_cartesian_2d(t0..t1, lo..hi)
                .map_err(err)?;
            chart
                .configure_mesh()
                .x_desc("time [s]")
                .y_desc(label.as_str())
                .draw()
                .map_err(err)?;
            chart
                .draw_series(LineSeries::new(
                    decimate(time_s, &m, MAX_POINTS),
                    RGBColor(150, 150, 150).stroke_width(1),
                ))
                .map_err(err)?
                .label("measured")
                .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], RGBColor(150, 150, 150)));
            chart
                .draw_series(LineSeries::new(
                    decimate(time_s, &s, MAX_POINTS),
                    COLORS[0].stroke_width(1),
                ))
                .map_err(err)?
                .label("model")
                .legend(|(x, y)| PathElement::new([(x, y), (x + 16, y)], COLORS[0]));
            chart
                .configure_series_labels()
                .background_style(WHITE.mix(0.8))
                .border_style(BLACK)
                .draw()
                .map_err(err)?;
        }
        root.present().map_err(err)?;
    }
    Ok(svg)
}

#[cfg(test)]
mod tests {
    use super::*;

    fn trace(label: &str) -> Trace {
        let time_s: Vec<f64> = (0..2001).map(|i| i as f64 * 1e-3).collect();
        let reference_m: Vec<f64> = time_s
            .iter()
            .map(|t| 0.05 * (2.0 * std::f64::consts::PI * t).sin())
            .collect();
        let position_m = reference_m.iter().map(|r| r * 0.98).collect();
        let control = time_s.iter().map(|t| t.cos()).collect();
        Trace {
            label: label.into(),
            time_s,
            reference_m,
            position_m,
            control,
            failed: false,
            ..Trace::default()
        }
    }

    #[test]
    fn a_failed_run_does_not_set_the_axis_range() {
        let ok = trace("PID");
        let mut bad = trace("VSPID");
        bad.position_m
            .iter_mut()
            .enumerate()
            .for_each(|(i, y)| *y = 1e16 * i as f64);
        bad.failed = true;
        let e = errors("Fig. 6", &[ok.clone(), bad.clone()]).unwrap();
        // The axis follows the good run's ±1 mm error; the runaway run's 1e19 mm is clipped.
        assert!(!e.contains("0000000000"), "axis scaled by the failed run");
        assert!(e.contains("VSPID (diverged: drawn up to ×)"));
        let t = trajectories("Fig. 5", &[ok, bad]).unwrap();
        assert!(!t.contains("0000000000"));
        // Without the flag the same data does set the range (the test can fail): up to the
        // axis limit, with a note beyond it.
        let mut unflagged = trace("VSPID");
        unflagged.position_m = vec![5e5; unflagged.time_s.len()];
        let e = errors("Fig. 6", &[trace("PID"), unflagged.clone()]).unwrap();
        assert!(e.contains("00000000") && !e.contains("clipped]"));
        unflagged.position_m = vec![1e19; unflagged.time_s.len()];
        let e = errors("Fig. 6", &[trace("PID"), unflagged]).unwrap();
        assert!(e.contains("000000000") && e.contains("clipped]"));
    }

    #[test]
    fn a_failed_run_is_drawn_up_to_its_divergence_and_marked() {
        // Error ±1 mm until t = 0.5 s, then growing past any axis.
        let mut bad = trace("VSPID");
        for (i, y) in bad.position_m.iter_mut().enumerate() {
            if i >= 500 {
                *y = 1e3 * (i - 499) as f64;
            }
        }
        bad.failed = true;
        let (points, mark) = drawn(&bad, &bad.error_m(), 1e3, (-2.0, 2.0));
        assert!(points.iter().all(|&(t, e)| t < 0.5 && e.abs() <= 2.0));
        let near = |a: Option<f64>, b: f64| a.is_some_and(|a| (a - b).abs() < 1e-12);
        assert!(near(points.last().map(|p| p.0), 0.499));
        assert_eq!(mark.map(|m| m.0).as_deref(), Some("diverged at t = 0.5 s"));
        let svg = errors("Fig. 6", &[trace("PID"), bad.clone()]).unwrap();
        assert!(svg.contains("diverged at t = 0.5 s"), "{svg}");
        // With its failure time known, the record up to it is drawn and the mark names it.
        let mut timed = bad.clone();
        timed.failed_at_s = Some(0.3);
        let (points, mark) = drawn(&timed, &timed.error_m(), 1e3, (-2.0, 2.0));
        assert!(points.iter().all(|&(t, _)| t <= 0.3));
        assert!(near(points.last().map(|p| p.0), 0.3));
        assert_eq!(mark.map(|m| m.0).as_deref(), Some("diverged at t = 0.3 s"));
        // Failing later than it leaves the axis: both times are named.
        let mut late = bad.clone();
        late.failed_at_s = Some(0.8);
        let (points, mark) = drawn(&late, &late.error_m(), 1e3, (-2.0, 2.0));
        assert!(near(points.last().map(|p| p.0), 0.499));
        assert_eq!(
            mark.map(|m| m.0).as_deref(),
            Some("off the axis at t = 0.5 s, diverged at t = 0.8 s")
        );
        // The runaway after the failure time neither sets the overlay's axis nor is drawn.
        let svg = errors("Fig. 6", &[trace("PID"), timed]).unwrap();
        assert!(svg.contains("diverged at t = 0.3 s"), "{svg}");
        assert!(!svg.contains("0000000"), "axis scaled by the runaway part");
        // A run that did not fail is drawn whole and carries no mark.
        let (points, mark) = drawn(&trace("PID"), &trace("PID").control, 1.0, (-2.0, 2.0));
        assert_eq!((points.len(), mark), (2001, None));
        // A failed run that stays inside the axis ends, and is marked, at its last sample.
        let mut faulted = trace("VSCPID");
        faulted.failed = true;
        let (points, mark) = drawn(&faulted, &faulted.control, 1.0, (-2.0, 2.0));
        assert_eq!(points.len(), 2001);
        assert_eq!(
            mark.map(|m| m.0).as_deref(),
            Some("failed, record ends at t = 2 s")
        );
        for u in &mut bad.control[500..] {
            *u = 1e12;
        }
        assert!(control("u", &[trace("PID"), bad], "mm")
            .unwrap()
            .contains("diverged at t = 0.5 s"));
    }

    #[test]
    fn control_has_one_panel_per_run() {
        let svg = control("u", &[trace("PID"), trace("VSPID"), trace("VSCPID")], "mm").unwrap();
        assert_eq!(svg.matches("control output u [mm]").count(), 3, "{svg}");
        let one = control("u", &[trace("PID")], "mm").unwrap();
        assert_eq!(one.matches("control output u [mm]").count(), 1);
    }

    #[test]
    fn svgs_contain_axis_labels_as_text() {
        let t = [trace("PID"), trace("VSCPID")];
        let s = trajectories("Fig. 5", &t).unwrap();
        assert!(s.starts_with("<svg"));
        assert!(s.contains("<text"));
        assert!(s.contains("time [s]"));
        assert!(s.contains("position [mm]"));
        assert!(s.contains("VSCPID"));
        let e = errors("Fig. 6", &t).unwrap();
        assert!(e.contains("error e1 = y - x1d [mm]"));
        let c = control("u", &t, "mm").unwrap();
        assert!(c.contains("control output u [mm]"));
    }

    #[test]
    fn non_finite_and_empty_data_do_not_panic() {
        let mut t = trace("bad");
        t.position_m[100] = f64::NAN;
        t.position_m[101] = f64::INFINITY;
        assert!(errors("x", &[t]).is_ok());
        assert!(trajectories("x", &[Trace::default()]).is_ok());
    }

    /// Runs `f` on a thread and fails if it does not finish within `secs`.
    fn within<T: Send + 'static>(secs: u64, f: impl FnOnce() -> T + Send + 'static) -> T {
        let (tx, rx) = std::sync::mpsc::channel();
        std::thread::spawn(move || {
            let _ = tx.send(f());
        });
        rx.recv_timeout(std::time::Duration::from_secs(secs))
            .expect("plotting did not finish in time (hang)")
    }

    /// Astronomically large and overflowing values (`amplitude_m = 1e307`,
    /// `initial_position_m = 1e308`: `1e308 m` is `inf` mm) give a figure with a clipped axis
    /// and a note, in bounded time; ordinary data get no note.
    #[test]
    fn huge_values_give_a_clipped_axis_with_a_note_not_a_hang() {
        for big in [1e307, 1e308, f64::MAX, -1e308, 1e12] {
            let mut t = trace("PID");
            t.reference_m
                .iter_mut()
                .for_each(|r| *r = big * (*r / 0.05));
            t.position_m = vec![big; t.time_s.len()];
            t.control = vec![big; t.time_s.len()];
            let (a, b, c) = within(60, move || {
                let a = trajectories("Fig. 5", std::slice::from_ref(&t)).unwrap();
                let b = errors("Fig. 6", std::slice::from_ref(&t)).unwrap();
                let c = control("u", std::slice::from_ref(&t), "mm").unwrap();
                (a, b, c)
            });
            for (i, svg) in [&a, &b, &c].into_iter().enumerate() {
                assert!(
                    svg.contains("clipped]"),
                    "no note in figure {i} for {big:e}"
                );
            }
        }
        let plain = errors("Fig. 6", &[trace("PID")]).unwrap();
        assert!(!plain.contains("clipped]"));
    }

    #[test]
    fn axis_ranges_are_finite_bounded_and_not_degenerate() {
        assert_eq!(axis((-1.0, 2.0)), ((-1.0, 2.0), false));
        for r in [
            (f64::NEG_INFINITY, f64::INFINITY),
            (f64::NAN, f64::NAN),
            (1e300, 1e301),
            (-1e308, 0.0),
        ] {
            let ((lo, hi), clipped) = axis(r);
            assert!(clipped, "{r:?}");
            assert!(
                lo.is_finite() && hi.is_finite() && hi > lo,
                "{r:?}: {lo} {hi}"
            );
            assert!(lo >= -AXIS_LIMIT - 1.0 && hi <= AXIS_LIMIT + 1.0, "{r:?}");
        }
        let ((lo, hi), clipped) = axis((1e8, 1e8));
        assert!(!clipped && hi - lo >= 0.1 && lo < 1e8 && hi > 1e8);
    }

    #[test]
    fn decimation_keeps_extremes_and_bounds_size() {
        let x: Vec<f64> = (0..100_000).map(f64::from).collect();
        let mut y = vec![0.0; 100_000];
        y[54_321] = 7.0;
        y[12_345] = -3.0;
        let d = decimate(&x, &y, 1000);
        assert!(d.len() <= 1001);
        assert!(d.iter().any(|p| p.1 == 7.0));
        assert!(d.iter().any(|p| p.1 == -3.0));
        assert!(d.windows(2).all(|w| w[0].0 < w[1].0));
    }
}
