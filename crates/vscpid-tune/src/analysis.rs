//! The linear analysis of a scenario (`vscpid analyze`): the numbers an engineer starts from.
//!
//! * **Hydraulic mode across the stroke.** The plant linearised at rest ([`crate::linear`]: the
//!   same linearisation the tuner's margins use) at positions across the stroke, with the valve
//!   made ideal so that the only oscillatory pair of eigenvalues of `A` is the hydraulic one:
//!   its modulus is the natural frequency `ωh`, `−Re λ/|λ|` its damping ratio. For the
//!   two-chamber model `ωh² ≈ (βe(A1²/V1 + A2²/V2) + K)/M` (Jelali & Kroll 2003, eq. 4.247; `K`
//!   the load spring), with the chambers' volumes at that position; the closed-form value is
//!   reported beside the eigenvalue.
//! * **Valve coefficients** at the operating point (rest pressures at the operating position, a
//!   spool opening of [`AnalysisOptions::spool_opening_m`]): the flow gain `Kq = ∂Q1/∂xv` and
//!   the flow-pressure coefficient `Kc = −∂Q1/∂p1` of the cap-side port, per direction, and the
//!   laminar leakage. A critically centred valve has `Kc = 0` at null (Merritt 1967, §5.2): the
//!   hydraulic mode's damping then comes from the leakage and the viscous friction alone.
//! * **Loops.** The open loop `L(jω)` of every controller with a linear part, per direction,
//!   with the sample-and-hold delay, its gain and phase margins and crossover, and the
//!   closed-loop bandwidth (`|L/(1+L)|` first below `1/√2`).
//! * **Kp range.** The proportional gains for which the worse direction meets the gain and
//!   phase margins ([`AnalysisOptions::gain_margin_db`], [`AnalysisOptions::phase_margin_deg`]),
//!   scanned on a log grid of six decades about the design's own `kp` (the other gains kept),
//!   and for a P controller alone about the gain with crossover at 1 rad/s.
//! * **Sample rate.** [`SampleRateAdvice`]: `ωc·T ≤ 0.15` for the fastest crossover of a loop
//!   with positive margins (Åström &
//!   Wittenmark, *Computer-Controlled Systems*, 3rd ed. 1997, on the sampling period of a
//!   discretised continuous design: `ωc·h ≈ 0.15–0.5`; at
//!   0.15 the hold costs about 4° of phase) and ten samples a period of the highest hydraulic
//!   frequency along the stroke.
//!
//! Numerics only: nothing here prints or writes files.

use std::f64::consts::PI;

pub use nalgebra::Complex;
use vscpid_control::Direction;
use vscpid_sim::convergence_check;
use vscpid_sim::scenario::ConvergenceRow;
use vscpid_sim::scenario::{ControllerSpec, PidSpec, Scenario, ScenarioPlants};

use crate::error::TuneError;
use crate::linear::{LinearMargins, Linearised, PlantResponse};

/// What [`analyze`] computes.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct AnalysisOptions {
    /// The operating position (m from mid-stroke), inside the stroke.
    pub position_m: f64,
    /// The spool opening (m, ≥ 0) at which `Kq` and `Kc` are evaluated; 0: at null.
    pub spool_opening_m: f64,
    /// Positions of the stroke sweep, end to end (0.01 % of the stroke inside each end
    /// stop; at least 2).
    pub stroke_points: usize,
    /// The gain margin (dB) of the Kp range.
    pub gain_margin_db: f64,
    /// The phase margin (degrees) of the Kp range.
    pub phase_margin_deg: f64,
    /// Run [`convergence_check`] (three runs per controller).
    pub convergence: bool,
}

impl Default for AnalysisOptions {
    /// Mid-stroke, at null, 41 stroke points, 6 dB and 45°, with the convergence check.
    fn default() -> Self {
        Self {
            position_m: 0.0,
            spool_opening_m: 0.0,
            stroke_points: 41,
            gain_margin_db: 6.0,
            phase_margin_deg: 45.0,
            convergence: true,
        }
    }
}

/// The hydraulic mode at one position.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct StrokePoint {
    /// Position (m from mid-stroke).
    pub position_m: f64,
    /// `|λ|` of the linearisation's oscillatory pair (rad/s).
    pub natural_frequency_rad_s: f64,
    /// `−Re λ / |λ|`.
    pub damping_ratio: f64,
    /// The closed form `sqrt((βe(A1²/V1 + A2²/V2) + K)/M)` (rad/s) of the two-chamber model
    /// (`NaN` for the paper's model).
    pub formula_rad_s: f64,
}

/// The valve's coefficients at the operating point in one direction of motion.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ValveCoefficients {
    /// Extension (supply to the cap side) or retraction (cap side to tank).
    pub direction: Direction,
    /// The cap side's pressure at the operating point (Pa).
    pub cap_pressure_pa: f64,
    /// `Kq = ∂Q1/∂xv` (m³/s per m of spool).
    pub flow_gain_m2_per_s: f64,
    /// `Kc = −∂Q1/∂p1` of the valve's port (m³/s per Pa).
    pub flow_pressure_m3_per_s_pa: f64,
    /// `Kq2 = ∂Q2/∂xv` of the rod port (`Q2` out of the rod side; m³/s per m).
    pub rod_flow_gain_m2_per_s: f64,
    /// The linearised plant's low-frequency piston velocity per metre of spool (1/s):
    /// `Kv = (A1·Kq1/V1 + A2·Kq2/V2)/(A1²/V1 + A2²/V2)`, the ports' velocities `Kq1/A1` and
    /// `Kq2/A2` weighted by the chambers' stiffness (equal at the rest pressures extending).
    pub velocity_gain_per_s: f64,
}

/// The proportional gains meeting the margins, on the scanned grid.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct KpRange {
    /// The smallest gain meeting both margins (the controller's unit per metre).
    pub lowest: f64,
    /// The largest.
    pub highest: f64,
    /// The lowest is the scan's first point (smaller gains may meet the margins too).
    pub lowest_at_scan_edge: bool,
    /// The highest is the scan's last point.
    pub highest_at_scan_edge: bool,
    /// Every scanned gain between the two meets the margins.
    pub contiguous: bool,
}

/// One controller's loop.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopAnalysis {
    /// The controller's display name.
    pub controller: String,
    /// Its index in the scenario (`None`: the P controller of [`Analysis::p_only`]).
    pub index: Option<usize>,
    /// Its proportional gain (`None`: a law without one).
    pub kp: Option<f64>,
    /// Margins in extension, retraction.
    pub margins: [LinearMargins; 2],
    /// The closed-loop bandwidth (rad/s) in extension, retraction (`NaN`: none below
    /// Nyquist).
    pub closed_loop_bandwidth_rad_s: [f64; 2],
    /// `L(jω)` in extension, retraction, at [`Analysis::frequencies_rad_s`].
    pub open_loop: [Vec<Complex<f64>>; 2],
    /// The gains meeting the margins (`None`: no `kp`, or no scanned gain meets them).
    pub kp_range: Option<KpRange>,
}

impl LoopAnalysis {
    /// The worse direction's margins ([`LinearMargins::worse`]).
    pub fn worse(&self) -> LinearMargins {
        LinearMargins::worse(self.margins[0], self.margins[1])
    }
}

/// The suggested control rate and the two rules behind it.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampleRateAdvice {
    /// `ωc,max / 0.15` (Hz): the fastest crossover of the scenario's loops with positive gain
    /// and phase margins in that direction (`NaN`: none).
    pub from_crossover_hz: f64,
    /// `10 · ωh,max / 2π` (Hz): ten samples a period of the highest hydraulic frequency
    /// along the stroke.
    pub from_hydraulic_hz: f64,
    /// The larger of the two.
    pub suggested_hz: f64,
    /// The scenario's own rate (Hz).
    pub scenario_hz: f64,
}

/// Everything [`analyze`] computes.
#[derive(Clone, Debug, PartialEq)]
pub struct Analysis {
    /// The scenario's name.
    pub scenario: String,
    /// The plant model (`twochamber`, `paper`).
    pub plant: &'static str,
    /// The options used.
    pub options: AnalysisOptions,
    /// The hydraulic mode at the operating position.
    pub operating_point: StrokePoint,
    /// The hydraulic mode across the stroke, end to end.
    pub stroke: Vec<StrokePoint>,
    /// The stroke point of the lowest natural frequency.
    pub lowest: StrokePoint,
    /// The valve in extension, retraction (`None` for the paper's model, whose `Kq`, `Kc` are
    /// its own parameters).
    pub valve: Option<[ValveCoefficients; 2]>,
    /// The laminar leakage coefficient, internal plus external (m³/s per Pa; `NaN` for the
    /// paper's model).
    pub leakage_m3_per_s_pa: f64,
    /// The frequencies (rad/s) of the responses, log-spaced up to Nyquist.
    pub frequencies_rad_s: Vec<f64>,
    /// `P(jω)` (m of position per m of spool) in extension, retraction.
    pub plant_response: [Vec<Complex<f64>>; 2],
    /// The scenario's controllers with a linear part.
    pub loops: Vec<LoopAnalysis>,
    /// The controllers without one (SMC, the `sign` laws): their names.
    pub without_linear_part: Vec<String>,
    /// A P controller alone, at the highest gain of its Kp range (or the gain with crossover
    /// at 1 rad/s when none meets the margins).
    pub p_only: LoopAnalysis,
    /// The suggested control rate.
    pub sample_rate: SampleRateAdvice,
    /// The convergence check (`None` unless [`AnalysisOptions::convergence`]).
    pub convergence: Option<Vec<ConvergenceRow>>,
}

const DIRECTIONS: [Direction; 2] = [Direction::Extension, Direction::Retraction];

/// Gains scanned per decade, and decades each side of the centre, of the Kp range.
const SCAN_PER_DECADE: usize = 40;
const SCAN_DECADES: usize = 3;

/// The linear analysis of `scenario` (module docs).
///
/// # Errors
/// [`TuneError::Option`] for an operating position outside the stroke, a negative or
/// non-finite spool opening, fewer than 2 stroke points; [`TuneError::Scenario`] for an
/// invalid scenario; [`TuneError::Sim`] from the convergence runs.
pub fn analyze(scenario: &Scenario, options: &AnalysisOptions) -> Result<Analysis, TuneError> {
    scenario.validate()?;
    let half = 0.5 * scenario.plant.twochamber.stroke_m;
    let o = options;
    if !(o.position_m.is_finite() && o.position_m.abs() < half * (1.0 - 1e-4)) {
        return Err(TuneError::option(
            "position_m",
            o.position_m,
            format!(
                "inside the stroke, between {} and {half} m from mid-stroke",
                -half
            ),
        ));
    }
    if !(o.spool_opening_m.is_finite() && o.spool_opening_m >= 0.0) {
        return Err(TuneError::option(
            "spool_opening_m",
            o.spool_opening_m,
            "a finite opening >= 0 m",
        ));
    }
    if !(2..=10_000).contains(&o.stroke_points) {
        return Err(TuneError::option(
            "stroke_points",
            o.stroke_points,
            "2 to 10000 positions",
        ));
    }
    for (name, v) in [
        ("gain_margin_db", o.gain_margin_db),
        ("phase_margin_deg", o.phase_margin_deg),
    ] {
        if !v.is_finite() {
            return Err(TuneError::option(name, v, "a finite margin"));
        }
    }
    let unsupported = || {
        TuneError::option(
            "plant.model",
            "?",
            "a plant model with a linearisation (twochamber, paper)",
        )
    };
    let plants = scenario.build_plants()?;
    let plant_name = plants.name();

    let operating_point = hydraulic_mode(scenario, o.position_m).ok_or_else(unsupported)?;
    let stroke: Vec<StrokePoint> = (0..o.stroke_points)
        .map(|k| {
            // 0.01 % of the stroke inside each end stop: the linearisation's difference step
            // must not reach the end stop's spring.
            let inner = half * (1.0 - 2e-4);
            let y = -inner + 2.0 * inner * k as f64 / (o.stroke_points - 1) as f64;
            hydraulic_mode(scenario, y).ok_or_else(unsupported)
        })
        .collect::<Result<_, _>>()?;
    let lowest = *stroke
        .iter()
        .min_by(|a, b| {
            a.natural_frequency_rad_s
                .total_cmp(&b.natural_frequency_rad_s)
        })
        .expect("at least 2 stroke points");

    let (valve, leakage) = match &plants {
        ScenarioPlants::TwoChamber(p) => {
            let m = &p[0].plant;
            let spec = m.params().spec();
            let (p1, p2) = m.rest_pressures_pa(o.position_m, 0.0);
            let coeff = |d: Direction| {
                let sign: f64 = d.sign();
                let xv = sign * o.spool_opening_m.max(1e-12);
                let hx = sign * 1e-9;
                let q = |xv: f64, p1: f64| m.valve_flows_m3_s(xv, p1, p2).0;
                let q2 = |xv: f64| m.valve_flows_m3_s(xv, p1, p2).1;
                // One-sided towards the flow's own branch, as the linearisation.
                let dp = -sign * 1e-3 * (spec.supply_pressure_pa - spec.tank_pressure_pa);
                let kq = (q(xv + hx, p1) - q(xv, p1)) / hx;
                let kq2 = (q2(xv + hx) - q2(xv)) / hx;
                let (v1, v2) = m.chamber_volumes_m3(o.position_m);
                let (a1, a2) = (spec.cap_area_m2, spec.rod_side_area_m2);
                ValveCoefficients {
                    direction: d,
                    cap_pressure_pa: p1,
                    flow_gain_m2_per_s: kq,
                    flow_pressure_m3_per_s_pa: -(q(xv, p1 + dp) - q(xv, p1)) / dp,
                    rod_flow_gain_m2_per_s: kq2,
                    velocity_gain_per_s: (a1 * kq / v1 + a2 * kq2 / v2)
                        / (a1 * a1 / v1 + a2 * a2 / v2),
                }
            };
            (
                Some(DIRECTIONS.map(coeff)),
                spec.internal_leakage_m3_per_s_pa + spec.external_leakage_m3_per_s_pa,
            )
        }
        _ => (None, f64::NAN),
    };

    let response = PlantResponse::at(scenario, o.position_m).ok_or_else(unsupported)?;
    let frequencies_rad_s = response.frequencies_rad_s().to_vec();
    let plant_response = DIRECTIONS.map(|d| response.plant_in(d).to_vec());
    let mut loops = Vec::new();
    let mut without_linear_part = Vec::new();
    for (i, spec) in scenario.controllers.iter().enumerate() {
        match loop_analysis(&response, spec, Some(i), o) {
            Some(l) => loops.push(l),
            None => without_linear_part.push(spec.name()),
        }
    }

    // A P controller alone: its range scanned about the gain with crossover at 1 rad/s.
    let mut p_spec = PidSpec {
        name: "P".into(),
        kp: 1.0,
        ki: 0.0,
        kd: 0.0,
        velocity_feedforward: 0.0,
        ..PidSpec::default()
    };
    let at_1 = response
        .open_loop_in(&ControllerSpec::Pid(p_spec.clone()), Direction::Extension)
        .and_then(|l| {
            let k = frequencies_rad_s.partition_point(|&w| w < 1.0);
            l.get(k.min(l.len() - 1)).map(|v| v.norm())
        })
        .filter(|m| m.is_finite() && *m > 0.0)
        .ok_or_else(unsupported)?;
    p_spec.kp = 1.0 / at_1;
    let centre = ControllerSpec::Pid(p_spec.clone());
    let range = kp_range(&response, &centre, o);
    p_spec.kp = range.map_or(p_spec.kp, |r| r.highest);
    let mut p_only =
        loop_analysis(&response, &ControllerSpec::Pid(p_spec), None, o).ok_or_else(unsupported)?;
    p_only.kp_range = range;

    // Only loops stable in the linearisation: an unstable loop's crossover says nothing
    // about the rate its design needs.
    let wc_max = loops
        .iter()
        .flat_map(|l| l.margins.iter())
        .filter(|m| m.gain_margin_db > 0.0 && m.phase_margin_deg > 0.0)
        .map(|m| m.crossover_rad_s)
        .filter(|w| w.is_finite())
        .fold(f64::NAN, f64::max);
    let wh_max = stroke
        .iter()
        .map(|p| p.natural_frequency_rad_s)
        .fold(f64::NAN, f64::max);
    let from_crossover_hz = wc_max / 0.15;
    let from_hydraulic_hz = 10.0 * wh_max / (2.0 * PI);
    let sample_rate = SampleRateAdvice {
        from_crossover_hz,
        from_hydraulic_hz,
        suggested_hz: from_crossover_hz.max(from_hydraulic_hz),
        scenario_hz: scenario.sample.rate_hz,
    };
    let convergence = if o.convergence {
        Some(convergence_check(scenario)?)
    } else {
        None
    };
    Ok(Analysis {
        scenario: scenario.name.clone(),
        plant: plant_name,
        options: *o,
        operating_point,
        stroke,
        lowest,
        valve,
        leakage_m3_per_s_pa: leakage,
        frequencies_rad_s,
        plant_response,
        loops,
        without_linear_part,
        p_only,
        sample_rate,
        convergence,
    })
}

/// The hydraulic mode of `scenario`'s plant at rest at `position_m`, the valve made ideal.
fn hydraulic_mode(scenario: &Scenario, position_m: f64) -> Option<StrokePoint> {
    let mut s = scenario.clone();
    s.plant.twochamber.valve_dynamics = vscpid_plant::ValveDynamics::None;
    let lin = Linearised::at(&s, position_m)?;
    let a = balanced(&lin.ab[0].0);
    let pair = a
        .complex_eigenvalues()
        .iter()
        .copied()
        .filter(|l| l.im > 0.0)
        .max_by(|x, y| x.norm().total_cmp(&y.norm()))?;
    let formula_rad_s = match s.build_plants().ok()? {
        ScenarioPlants::TwoChamber(p) => {
            let m = &p[0].plant;
            let spec = m.params().spec();
            let (v1, v2) = m.chamber_volumes_m3(position_m);
            ((spec.bulk_modulus_pa
                * (spec.cap_area_m2.powi(2) / v1 + spec.rod_side_area_m2.powi(2) / v2)
                + spec.stiffness_n_per_m)
                / spec.mass_kg)
                .sqrt()
        }
        _ => f64::NAN,
    };
    Some(StrokePoint {
        position_m,
        natural_frequency_rad_s: pair.norm(),
        damping_ratio: -pair.re / pair.norm(),
        formula_rad_s,
    })
}

/// `D A D⁻¹` with a diagonal `D` of powers of two that equalises the norms of each row and
/// column (Osborne's balancing, as LAPACK's `gebal`): the plant's states span units from
/// metres to pascals, and unbalanced entries from 1e-5 to 1e10 cost the eigenvalues digits.
fn balanced(a: &nalgebra::DMatrix<f64>) -> nalgebra::DMatrix<f64> {
    let mut a = a.clone();
    let n = a.nrows();
    for _ in 0..100 {
        let mut done = true;
        for i in 0..n {
            let c: f64 = (0..n).filter(|&j| j != i).map(|j| a[(j, i)].abs()).sum();
            let r: f64 = (0..n).filter(|&j| j != i).map(|j| a[(i, j)].abs()).sum();
            if c == 0.0 || r == 0.0 {
                continue;
            }
            let mut f = 1.0;
            let (mut c2, mut r2) = (c, r);
            while c2 < r2 / 2.0 {
                c2 *= 2.0;
                r2 /= 2.0;
                f *= 2.0;
            }
            while c2 > r2 * 2.0 {
                c2 /= 2.0;
                r2 *= 2.0;
                f /= 2.0;
            }
            if (c2 + r2) < 0.95 * (c + r) {
                done = false;
                for j in 0..n {
                    a[(i, j)] /= f;
                    a[(j, i)] *= f;
                }
            }
        }
        if done {
            break;
        }
    }
    a
}

/// The loop of `spec` on `response`, `None` for a law without a linear part.
fn loop_analysis(
    response: &PlantResponse,
    spec: &ControllerSpec,
    index: Option<usize>,
    o: &AnalysisOptions,
) -> Option<LoopAnalysis> {
    let margins = [
        response.margins_in(spec, Direction::Extension)?,
        response.margins_in(spec, Direction::Retraction)?,
    ];
    let open_loop = DIRECTIONS.map(|d| response.open_loop_in(spec, d).unwrap_or_default());
    let w = response.frequencies_rad_s();
    let closed_loop_bandwidth_rad_s = open_loop.each_ref().map(|l| bandwidth(w, l));
    let kp = kp_of(spec);
    Some(LoopAnalysis {
        controller: spec.name(),
        index,
        kp,
        margins,
        closed_loop_bandwidth_rad_s,
        kp_range: kp.and_then(|_| kp_range(response, spec, o)),
        open_loop,
    })
}

/// The first frequency where `|L/(1+L)|` falls below `1/√2`, interpolated in `log ω`.
fn bandwidth(w: &[f64], l: &[Complex<f64>]) -> f64 {
    let t: Vec<f64> = l.iter().map(|l| (l / (l + 1.0)).norm()).collect();
    let target = 0.5f64.sqrt();
    for k in 1..t.len() {
        if t[k - 1] >= target && t[k] < target {
            let f = (t[k - 1] - target) / (t[k - 1] - t[k]);
            return (w[k - 1].ln() + f * (w[k].ln() - w[k - 1].ln())).exp();
        }
    }
    f64::NAN
}

fn kp_of(spec: &ControllerSpec) -> Option<f64> {
    match spec {
        ControllerSpec::Pid(p) => Some(p.kp),
        ControllerSpec::Vscpid(v) => Some(v.kp),
        _ => None,
    }
}

fn with_kp(spec: &ControllerSpec, kp: f64) -> ControllerSpec {
    let mut s = spec.clone();
    match &mut s {
        ControllerSpec::Pid(p) => p.kp = kp,
        ControllerSpec::Vscpid(v) => v.kp = kp,
        _ => {}
    }
    s
}

/// The gains meeting the margins on a log grid of `±SCAN_DECADES` about the spec's `kp` (about
/// 1 for a zero `kp`).
fn kp_range(
    response: &PlantResponse,
    spec: &ControllerSpec,
    o: &AnalysisOptions,
) -> Option<KpRange> {
    let k0 = kp_of(spec)?;
    let centre = if k0 > 0.0 && k0.is_finite() { k0 } else { 1.0 };
    let n = 2 * SCAN_DECADES * SCAN_PER_DECADE;
    let ok: Vec<(f64, bool)> = (0..=n)
        .map(|i| {
            let kp = centre * 10f64.powf((i as f64 - (n / 2) as f64) / SCAN_PER_DECADE as f64);
            let m = response.margins(&with_kp(spec, kp));
            let meets = m.is_some_and(|m| {
                m.gain_margin_db >= o.gain_margin_db && m.phase_margin_deg >= o.phase_margin_deg
            });
            (kp, meets)
        })
        .collect();
    let first = ok.iter().position(|p| p.1)?;
    let last = ok.iter().rposition(|p| p.1)?;
    Some(KpRange {
        lowest: ok[first].0,
        highest: ok[last].0,
        lowest_at_scan_edge: first == 0,
        highest_at_scan_edge: last == n,
        contiguous: ok[first..=last].iter().all(|p| p.1),
    })
}
