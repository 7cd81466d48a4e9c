//! `vscpid analyze`: the linear analysis of a scenario and the check of its step and rate.

use std::f64::consts::PI;
use std::fmt::Write as _;
use std::path::PathBuf;

use anyhow::{bail, Result};
use vscpid_output::{self as output, Inputs};
use vscpid_tune::analysis::Complex;
use vscpid_tune::analysis::{Analysis, LoopAnalysis};
use vscpid_tune::{analyze, AnalysisOptions};

use super::Context;
use crate::bode::{bode, stroke, BodeCurve};
use crate::report::{num, Block, Report};

/// The long help of `vscpid analyze` (`--help`).
pub const LONG_ABOUT: &str = "The numbers a commissioning starts from, from the scenario's \
own plant linearised at rest (the linearisation `tune` judges its margins on; Coulomb and \
static friction left out): the hydraulic natural frequency and damping across the stroke \
(and where it is lowest), the valve's flow gain Kq and flow-pressure coefficient Kc at the \
operating point, and for every controller with a linear part the open-loop frequency response \
of valve + cylinder + controller with the sample-and-hold delay, per direction of motion, its \
gain and phase margins, crossover and closed-loop bandwidth; the proportional gains meeting \
--gain-margin and --phase-margin (for each design and for a P controller alone); a suggested \
control rate (crossover·T <= 0.15 and ten samples a hydraulic period); and a convergence check \
that reruns every controller with the integration step halved and with the control rate \
doubled and reports max |Δposition| and ΔRMSE (docs/analysis.md). Writes into --out: \
stroke.csv, response.csv, loops.csv, convergence.csv, bode.svg, stroke.svg, summary.json, \
report.md, report.html.";

/// Arguments of `vscpid analyze`.
#[derive(Debug, clap::Args)]
pub struct Args {
    /// Scenario TOML file or built-in name.
    pub scenario: PathBuf,
    /// The operating position (m from mid-stroke).
    #[arg(long, default_value_t = 0.0, allow_negative_numbers = true)]
    pub position: f64,
    /// The spool opening (m) at which Kq and Kc are evaluated (0: at null).
    #[arg(long, default_value_t = 0.0)]
    pub spool_opening: f64,
    /// Positions of the stroke sweep.
    #[arg(long, default_value_t = 41)]
    pub stroke_points: usize,
    /// Smallest gain margin (dB) of the Kp range.
    #[arg(long, default_value_t = 6.0, allow_negative_numbers = true)]
    pub gain_margin: f64,
    /// Smallest phase margin (degrees) of the Kp range.
    #[arg(long, default_value_t = 45.0, allow_negative_numbers = true)]
    pub phase_margin: f64,
    /// Skip the convergence check (three runs per controller).
    #[arg(long)]
    pub no_converge: bool,
    /// Output directory (created if missing).
    #[arg(long, short)]
    pub out: PathBuf,
}

/// Runs the command.
pub fn execute(_ctx: &Context, args: &Args) -> Result<()> {
    let scenario = super::common::load_scenario(&args.scenario)?;
    if args.out.exists() && !args.out.is_dir() {
        bail!("--out {}: exists and is not a folder", args.out.display());
    }
    let options = AnalysisOptions {
        position_m: args.position,
        spool_opening_m: args.spool_opening,
        stroke_points: args.stroke_points,
        gain_margin_db: args.gain_margin,
        phase_margin_deg: args.phase_margin,
        convergence: !args.no_converge,
    };
    // Everything is computed before the folder is created.
    let a = analyze(&scenario, &options)?;
    let folder = output::begin(
        &args.out,
        "analyze",
        Inputs::new().with("scenario", args.scenario.display().to_string()),
    )?;
    write_outputs(&args.out, &a)?;
    let text = summary_text(&a) + &format!("wrote {}\n", args.out.display());
    crate::stdout::write_then_finish(&text, folder)
}

fn hz(w: f64) -> f64 {
    w / (2.0 * PI)
}

fn cell(x: f64) -> String {
    if x.is_finite() {
        format!("{x}")
    } else {
        String::new()
    }
}

/// A metric for reading: `–` where undefined.
fn show(x: f64) -> String {
    if x.is_finite() {
        num(x)
    } else {
        "–".into()
    }
}

const DIRS: [&str; 2] = ["extension", "retraction"];

/// Unwrapped phase (degrees) along the frequencies.
fn unwrapped_deg(l: &[Complex<f64>]) -> Vec<f64> {
    let mut out = Vec::with_capacity(l.len());
    let (mut offset, mut last) = (0.0, f64::NAN);
    for v in l {
        let raw = v.arg();
        if last.is_finite() {
            let d = raw - last;
            if d > PI {
                offset -= 2.0 * PI;
            } else if d < -PI {
                offset += 2.0 * PI;
            }
        }
        last = raw;
        out.push((raw + offset).to_degrees());
    }
    out
}

fn kp_range_text(l: &LoopAnalysis) -> String {
    match l.kp_range {
        Some(r) => format!(
            "{}{}{}{}",
            if r.lowest_at_scan_edge {
                "up to ".to_string()
            } else {
                format!("{} .. ", num(r.lowest))
            },
            num(r.highest),
            if r.highest_at_scan_edge {
                " or more"
            } else {
                ""
            },
            if r.contiguous { "" } else { " (with gaps)" }
        ),
        None if l.kp.is_none() => "–".into(),
        None => "none on the scanned grid".into(),
    }
}

/// A negative margin in either direction: the linearised loop is unstable.
fn unstable(l: &LoopAnalysis) -> bool {
    let w = l.worse();
    w.gain_margin_db < 0.0 || w.phase_margin_deg < 0.0
}

fn unstable_note(l: &LoopAnalysis) -> String {
    format!(
        "{} is unstable in the linearisation (a negative margin): in a run it can only be held by the spool's saturation, a limit cycle or the nonlinear terms, not by the design.",
        l.controller
    )
}

fn loop_rows(a: &Analysis) -> Vec<&LoopAnalysis> {
    a.loops.iter().chain(std::iter::once(&a.p_only)).collect()
}

fn summary_text(a: &Analysis) -> String {
    let mut t = String::new();
    let op = &a.operating_point;
    let _ = writeln!(
        t,
        "{} ({}), at {} m: hydraulic natural frequency {} Hz, damping ratio {}",
        a.scenario,
        a.plant,
        num(op.position_m),
        num(hz(op.natural_frequency_rad_s)),
        num(op.damping_ratio)
    );
    let _ = writeln!(
        t,
        "lowest along the stroke: {} Hz at {} m",
        num(hz(a.lowest.natural_frequency_rad_s)),
        num(a.lowest.position_m)
    );
    if let Some(v) = &a.valve {
        for (d, c) in DIRS.iter().zip(v) {
            let _ = writeln!(
                t,
                "valve, {d}: Kq {} m³/s per m, Kc {} m³/s per Pa, velocity gain Kv {} 1/s",
                num(c.flow_gain_m2_per_s),
                num(c.flow_pressure_m3_per_s_pa),
                num(c.velocity_gain_per_s)
            );
        }
    }
    for l in loop_rows(a) {
        let w = l.worse();
        let _ = writeln!(
            t,
            "{}: crossover {} Hz, gain margin {} dB, phase margin {}°, bandwidth {} Hz; kp meeting {} dB and {}°: {}",
            l.controller,
            show(hz(w.crossover_rad_s)),
            show(w.gain_margin_db),
            show(w.phase_margin_deg),
            show(hz(l.closed_loop_bandwidth_rad_s[0].min(l.closed_loop_bandwidth_rad_s[1]))),
            num(a.options.gain_margin_db),
            num(a.options.phase_margin_deg),
            kp_range_text(l)
        );
        if unstable(l) {
            let _ = writeln!(t, "  {}", unstable_note(l));
        }
    }
    for n in &a.without_linear_part {
        let _ = writeln!(t, "{n}: no linear part (no margins)");
    }
    let r = &a.sample_rate;
    let _ = writeln!(
        t,
        "suggested control rate {} Hz (crossover rule {} Hz, hydraulic rule {} Hz); the scenario's {} Hz",
        show(r.suggested_hz),
        show(r.from_crossover_hz),
        show(r.from_hydraulic_hz),
        num(r.scenario_hz)
    );
    if let Some(c) = &a.convergence {
        for row in c {
            let _ = writeln!(
                t,
                "convergence, {}: step halved max |Δposition| {} mm, ΔRMSE {} mm; rate doubled max |Δposition| {} mm, ΔRMSE {} mm",
                row.controller,
                num(row.step_halved.max_abs_position_m * 1e3),
                num(row.step_halved.rmse_change_m * 1e3),
                num(row.rate_doubled.max_abs_position_m * 1e3),
                num(row.rate_doubled.rmse_change_m * 1e3)
            );
        }
    }
    t
}

fn write_outputs(out: &std::path::Path, a: &Analysis) -> Result<()> {
    let mut s = String::from("position_m,natural_frequency_hz,damping_ratio,formula_hz\n");
    for p in &a.stroke {
        let _ = writeln!(
            s,
            "{},{},{},{}",
            p.position_m,
            cell(hz(p.natural_frequency_rad_s)),
            cell(p.damping_ratio),
            cell(hz(p.formula_rad_s))
        );
    }
    output::write_bytes(&out.join("stroke.csv"), s.as_bytes())?;

    let mut r = String::from("loop,direction,frequency_hz,magnitude_db,phase_deg\n");
    let mut curves = Vec::new();
    let f_hz: Vec<f64> = a.frequencies_rad_s.iter().map(|w| hz(*w)).collect();
    let mut series: Vec<(String, usize, &[Complex<f64>])> = Vec::new();
    for (d, p) in a.plant_response.iter().enumerate() {
        series.push(("plant".into(), d, p));
    }
    for l in loop_rows(a) {
        for (d, ol) in l.open_loop.iter().enumerate() {
            series.push((l.controller.clone(), d, ol));
        }
    }
    for (name, d, values) in &series {
        let mag: Vec<f64> = values.iter().map(|v| 20.0 * v.norm().log10()).collect();
        let ph = unwrapped_deg(values);
        for k in 0..values.len() {
            let _ = writeln!(
                r,
                "{name},{},{},{},{}",
                DIRS[*d],
                f_hz[k],
                cell(mag[k]),
                cell(ph[k])
            );
        }
        if name != "plant" {
            curves.push(BodeCurve {
                label: format!("{name}, {}", DIRS[*d]),
                frequency_hz: f_hz.clone(),
                magnitude_db: mag,
                phase_deg: ph,
                light: *d == 1,
            });
        }
    }
    output::write_bytes(&out.join("response.csv"), r.as_bytes())?;

    let mut lp = String::from("loop,kp,direction,crossover_hz,phase_margin_deg,phase_crossover_hz,gain_margin_db,closed_loop_bandwidth_hz,kp_lowest,kp_highest\n");
    for l in loop_rows(a) {
        for (d, dir) in DIRS.iter().enumerate() {
            let m = l.margins[d];
            let _ = writeln!(
                lp,
                "{},{},{},{},{},{},{},{},{},{}",
                l.controller,
                l.kp.map_or(String::new(), cell),
                dir,
                cell(hz(m.crossover_rad_s)),
                cell(m.phase_margin_deg),
                cell(hz(m.phase_crossover_rad_s)),
                cell(m.gain_margin_db),
                cell(hz(l.closed_loop_bandwidth_rad_s[d])),
                l.kp_range.map_or(String::new(), |r| cell(r.lowest)),
                l.kp_range.map_or(String::new(), |r| cell(r.highest)),
            );
        }
    }
    output::write_bytes(&out.join("loops.csv"), lp.as_bytes())?;

    if let Some(c) = &a.convergence {
        let mut cs = String::from("controller,rmse_m,step_halved_max_abs_position_m,step_halved_rmse_change_m,rate_doubled_max_abs_position_m,rate_doubled_rmse_change_m\n");
        for row in c {
            let _ = writeln!(
                cs,
                "{},{},{},{},{},{}",
                row.controller,
                cell(row.rmse_m),
                cell(row.step_halved.max_abs_position_m),
                cell(row.step_halved.rmse_change_m),
                cell(row.rate_doubled.max_abs_position_m),
                cell(row.rate_doubled.rmse_change_m)
            );
        }
        output::write_bytes(&out.join("convergence.csv"), cs.as_bytes())?;
    }

    let f = |x: f64| {
        if x.is_finite() {
            serde_json::json!(x)
        } else {
            serde_json::Value::Null
        }
    };
    let json = serde_json::json!({
        "scenario": a.scenario,
        "plant": a.plant,
        "position_m": a.operating_point.position_m,
        "natural_frequency_hz": f(hz(a.operating_point.natural_frequency_rad_s)),
        "damping_ratio": f(a.operating_point.damping_ratio),
        "lowest_natural_frequency_hz": f(hz(a.lowest.natural_frequency_rad_s)),
        "lowest_at_position_m": a.lowest.position_m,
        "valve": a.valve.map(|v| v.iter().zip(DIRS).map(|(c, d)| serde_json::json!({"direction": d, "kq_m2_per_s": f(c.flow_gain_m2_per_s), "kc_m3_per_s_pa": f(c.flow_pressure_m3_per_s_pa), "velocity_gain_per_s": f(c.velocity_gain_per_s), "cap_pressure_pa": f(c.cap_pressure_pa)})).collect::<Vec<_>>()),
        "leakage_m3_per_s_pa": f(a.leakage_m3_per_s_pa),
        "loops": loop_rows(a).iter().map(|l| { let w = l.worse(); serde_json::json!({"controller": l.controller, "kp": l.kp, "crossover_hz": f(hz(w.crossover_rad_s)), "gain_margin_db": f(w.gain_margin_db), "phase_margin_deg": f(w.phase_margin_deg), "closed_loop_bandwidth_hz": l.closed_loop_bandwidth_rad_s.map(|b| f(hz(b))), "kp_range": l.kp_range.map(|r| serde_json::json!({"lowest": r.lowest, "highest": r.highest, "lowest_at_scan_edge": r.lowest_at_scan_edge, "highest_at_scan_edge": r.highest_at_scan_edge, "contiguous": r.contiguous}))}) }).collect::<Vec<_>>(),
        "without_linear_part": a.without_linear_part,
        "sample_rate": {"suggested_hz": f(a.sample_rate.suggested_hz), "from_crossover_hz": f(a.sample_rate.from_crossover_hz), "from_hydraulic_hz": f(a.sample_rate.from_hydraulic_hz), "scenario_hz": a.sample_rate.scenario_hz},
    });
    output::write_bytes(
        &out.join("summary.json"),
        serde_json::to_string_pretty(&json)?.as_bytes(),
    )?;

    let mut report = Report::new(format!("vscpid analyze: {}", a.scenario));
    report.push(Block::Para(format!(
        "The {} plant linearised at rest at {} m from mid-stroke (Coulomb and static friction left out), the loops with the sample-and-hold delay.",
        a.plant,
        num(a.operating_point.position_m)
    )));
    report.push(Block::Heading(2, "Hydraulic mode".into()));
    report.push(Block::Para(format!(
        "Natural frequency {} Hz with damping ratio {} at the operating point; the lowest along the stroke is {} Hz at {} m.",
        num(hz(a.operating_point.natural_frequency_rad_s)),
        num(a.operating_point.damping_ratio),
        num(hz(a.lowest.natural_frequency_rad_s)),
        num(a.lowest.position_m)
    )));
    let stroke_svg = stroke(
        &format!("{}: hydraulic natural frequency", a.scenario),
        &a.stroke
            .iter()
            .map(|p| p.position_m * 1e3)
            .collect::<Vec<_>>(),
        &a.stroke
            .iter()
            .map(|p| hz(p.natural_frequency_rad_s))
            .collect::<Vec<_>>(),
    )?;
    output::write_bytes(&out.join("stroke.svg"), stroke_svg.as_bytes())?;
    report.push(Block::Figure {
        caption: "hydraulic natural frequency across the stroke".into(),
        file: "stroke.svg".into(),
        svg: stroke_svg,
    });
    if let Some(v) = &a.valve {
        report.push(Block::Heading(2, "Valve".into()));
        report.push(Block::Table {
            header: [
                "direction",
                "cap pressure [MPa]",
                "Kq [m³/s per m]",
                "Kc [m³/s per Pa]",
                "velocity gain Kv [1/s]",
            ]
            .map(String::from)
            .to_vec(),
            rows: v
                .iter()
                .zip(DIRS)
                .map(|(c, d)| {
                    vec![
                        d.to_string(),
                        num(c.cap_pressure_pa * 1e-6),
                        num(c.flow_gain_m2_per_s),
                        num(c.flow_pressure_m3_per_s_pa),
                        num(c.velocity_gain_per_s),
                    ]
                })
                .collect(),
        });
        report.push(Block::Para(format!(
            "Laminar leakage, internal plus external: {} m³/s per Pa.",
            num(a.leakage_m3_per_s_pa)
        )));
    }
    report.push(Block::Heading(2, "Loops".into()));
    report.push(Block::Table {
        header: [
            "loop",
            "kp",
            "crossover [Hz]",
            "gain margin [dB]",
            "phase margin [°]",
            "bandwidth ext./retr. [Hz]",
            "kp meeting the margins",
        ]
        .map(String::from)
        .to_vec(),
        rows: loop_rows(a)
            .iter()
            .map(|l| {
                let w = l.worse();
                vec![
                    l.controller.clone(),
                    l.kp.map_or("–".into(), num),
                    show(hz(w.crossover_rad_s)),
                    show(w.gain_margin_db),
                    show(w.phase_margin_deg),
                    format!(
                        "{} / {}",
                        show(hz(l.closed_loop_bandwidth_rad_s[0])),
                        show(hz(l.closed_loop_bandwidth_rad_s[1]))
                    ),
                    kp_range_text(l),
                ]
            })
            .collect(),
    });
    report.push(Block::Para(format!(
        "Margins are the worse of the two directions of motion; the Kp range meets {} dB and {}° in both. The P row is a P controller alone at the highest such gain.",
        num(a.options.gain_margin_db),
        num(a.options.phase_margin_deg)
    )));
    for l in loop_rows(a).into_iter().filter(|l| unstable(l)) {
        report.push(Block::Para(unstable_note(l)));
    }
    if !a.without_linear_part.is_empty() {
        report.push(Block::Para(format!(
            "Without a linear part (no margins): {}.",
            a.without_linear_part.join(", ")
        )));
    }
    let bode_svg = bode(&format!("{}: open loop L(jω)", a.scenario), &curves)?;
    output::write_bytes(&out.join("bode.svg"), bode_svg.as_bytes())?;
    report.push(Block::Figure {
        caption: "open-loop Bode plots, extension (solid) and retraction (light)".into(),
        file: "bode.svg".into(),
        svg: bode_svg,
    });
    report.push(Block::Heading(2, "Sample rate".into()));
    let sr = &a.sample_rate;
    report.push(Block::Para(format!(
        "Suggested control rate {} Hz: the fastest crossover times 1/0.15 gives {} Hz, ten samples a period of the highest hydraulic frequency along the stroke {} Hz; the scenario runs at {} Hz.",
        show(sr.suggested_hz),
        show(sr.from_crossover_hz),
        show(sr.from_hydraulic_hz),
        num(sr.scenario_hz)
    )));
    if let Some(c) = &a.convergence {
        report.push(Block::Heading(2, "Convergence".into()));
        report.push(Block::Table {
            header: [
                "controller",
                "RMSE [mm]",
                "step halved: max |Δposition| [mm]",
                "ΔRMSE [mm]",
                "rate doubled: max |Δposition| [mm]",
                "ΔRMSE [mm]",
            ]
            .map(String::from)
            .to_vec(),
            rows: c
                .iter()
                .map(|r| {
                    vec![
                        r.controller.clone(),
                        show(r.rmse_m * 1e3),
                        show(r.step_halved.max_abs_position_m * 1e3),
                        show(r.step_halved.rmse_change_m * 1e3),
                        show(r.rate_doubled.max_abs_position_m * 1e3),
                        show(r.rate_doubled.rmse_change_m * 1e3),
                    ]
                })
                .collect(),
        });
    }
    output::write_bytes(&out.join("report.md"), report.to_markdown().as_bytes())?;
    output::write_bytes(&out.join("report.html"), report.to_html().as_bytes())?;
    Ok(())
}
