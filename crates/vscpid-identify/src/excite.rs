//! Excitation signals for identification, and the plant's simulated response to them.
//!
//! The signal `s(t)` is a spool displacement (m): a Schroeder-phased multisine, a logarithmic
//! chirp, a PRBS, or a sequence of spool pulses (which move the piston in trapezoids). Its
//! band runs from `f_min` to `band_factor` times the hydraulic natural frequency at
//! mid-stroke, `f_h = √(β(A1²/V1 + A2²/V2)/M)/2π`, below the record's Nyquist frequency.
//!
//! A cylinder integrates its flow, so an open-loop spool signal walks the piston into an end
//! stop. The signal is therefore applied through a slow position-holding loop,
//! `xv = s(t) − K·(y − y0)`, with `K` putting that loop's crossover at `hold_bandwidth_hz` (well
//! below the band) from the valve's velocity gain `Kv = Cd·w·√(ps/ρ)/A1`. It is realised as a
//! P controller of the library with the reference `y0 + s(t)/K`, so `vscpid run` of the
//! returned scenario reproduces the record exactly; the logged `spool_command_m` is then the
//! whole valve input. The amplitude is halved (up to six times) until the piston stays within
//! the middle 80 % of the stroke. Every record starts with a rest of [`LEAD_IN_S`].

use std::f64::consts::PI;

use rand::SeedableRng;
use rand_distr::{Distribution, Normal};
use vscpid_plant::Plant;
use vscpid_sim::observer::{Observer, SampleRecord};
use vscpid_sim::reference::{Reference, ReferenceSpec, TableReference};
use vscpid_sim::scenario::{ControllerSpec, PidSpec, PlantModelKind, Scenario, ScenarioPlants};
use vscpid_sim::sensing::SensingSpec;
use vscpid_sim::{run, Disturbance, Sensing};

use crate::error::IdentifyError;
use crate::record::{ColumnMap, Record};
use crate::scales::PlantScales;

/// The rest at the start of every record (s).
pub const LEAD_IN_S: f64 = 0.1;

/// The shape of the excitation.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum ExcitationKind {
    /// A sum of log-spaced sines with Schroeder phases (low crest factor).
    #[default]
    Multisine,
    /// A logarithmic frequency sweep.
    Chirp,
    /// A pseudo-random binary sequence (15-bit maximal-length register).
    Prbs,
    /// Spool pulses out and back: the piston moves in trapezoids.
    Steps,
}

impl ExcitationKind {
    /// The kind from its name.
    pub fn from_name(name: &str) -> Option<Self> {
        match name {
            "multisine" => Some(Self::Multisine),
            "chirp" => Some(Self::Chirp),
            "prbs" => Some(Self::Prbs),
            "steps" => Some(Self::Steps),
            _ => None,
        }
    }

    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Multisine => "multisine",
            Self::Chirp => "chirp",
            Self::Prbs => "prbs",
            Self::Steps => "steps",
        }
    }

    /// Every kind's name.
    pub const NAMES: [&'static str; 4] = ["multisine", "chirp", "prbs", "steps"];
}

/// How to excite.
#[derive(Clone, Debug, PartialEq)]
pub struct ExciteOptions {
    /// The signal's shape.
    pub kind: ExcitationKind,
    /// Record length (s).
    pub duration_s: f64,
    /// Peak spool amplitude as a fraction of the spool stroke, in `(0, 1]`.
    pub amplitude: f64,
    /// Logging and control rate (Hz).
    pub rate_hz: f64,
    /// The upper band edge as a multiple of the hydraulic natural frequency.
    pub band_factor: f64,
    /// The lower band edge (Hz).
    pub min_frequency_hz: f64,
    /// The position-holding loop's crossover (Hz).
    pub hold_bandwidth_hz: f64,
    /// Gaussian noise added to the logged position (m, standard deviation).
    pub noise_position_m: f64,
    /// Gaussian noise added to the logged chamber pressures (Pa).
    pub noise_pressure_pa: f64,
    /// Seed of the noise (and of the PRBS register).
    pub seed: u64,
}

impl Default for ExciteOptions {
    /// An 8 s multisine at 1 kHz, 25 % of the spool stroke, up to 2 `f_h`, from 1 Hz, a 0.3 Hz
    /// holding loop, 2 µm position and 20 kPa pressure noise (a 1 µm encoder, a 0.05 % FS
    /// 400 bar transducer).
    fn default() -> Self {
        Self {
            kind: ExcitationKind::Multisine,
            duration_s: 8.0,
            amplitude: 0.25,
            rate_hz: 1000.0,
            band_factor: 2.0,
            min_frequency_hz: 1.0,
            hold_bandwidth_hz: 0.3,
            noise_position_m: 2e-6,
            noise_pressure_pa: 2e4,
            seed: 1,
        }
    }
}

/// A generated excitation.
#[derive(Clone, Debug)]
pub struct Excitation {
    /// The closed-loop scenario that produced the record (its reference is the CSV file named
    /// when calling [`excite`]).
    pub scenario: Scenario,
    /// The reference table, `time_s,position_m` text, to be written under that name.
    pub reference_csv: String,
    /// The record as CSV text (`time_s, spool_command_m, spool_m, position_m`, and `p1_pa,
    /// p2_pa` for the two-chamber model), noise on the position and the pressures.
    pub record_csv: String,
    /// The record, parsed back.
    pub record: Record,
    /// The band (Hz).
    pub band_hz: (f64, f64),
    /// The hydraulic natural frequency at mid-stroke (Hz).
    pub natural_frequency_hz: f64,
    /// The peak spool amplitude used (m).
    pub amplitude_m: f64,
    /// The holding loop's gain `K` (m of spool per m of position).
    pub hold_gain: f64,
    /// The largest excursion of the piston from its start (m).
    pub max_excursion_m: f64,
}

/// The normalised signal (peak 1) at the sample instants.
fn shape(kind: ExcitationKind, n: usize, rate_hz: f64, band: (f64, f64), seed: u64) -> Vec<f64> {
    let t = |k: usize| k as f64 / rate_hz;
    let duration = (n - 1) as f64 / rate_hz;
    let mut v: Vec<f64> = match kind {
        ExcitationKind::Multisine => {
            // Tones on the record's frequency grid (whole periods), log-spaced.
            let df = 1.0 / duration;
            let mut tones: Vec<f64> = Vec::new();
            let count = 40;
            for i in 0..count {
                let f = band.0 * (band.1 / band.0).powf(i as f64 / (count - 1) as f64);
                let f = (f / df).round().max(1.0) * df;
                if tones.last().is_none_or(|l| f > *l) {
                    tones.push(f);
                }
            }
            let m = tones.len() as f64;
            (0..n)
                .map(|k| {
                    tones
                        .iter()
                        .enumerate()
                        .map(|(i, f)| {
                            let phase = -PI * (i as f64) * (i as f64 + 1.0) / m;
                            (2.0 * PI * f * t(k) + phase).sin()
                        })
                        .sum()
                })
                .collect()
        }
        ExcitationKind::Chirp => {
            let (f0, f1) = band;
            let k_ = (f1 / f0).ln() / duration;
            (0..n)
                .map(|k| (2.0 * PI * f0 * ((k_ * t(k)).exp() - 1.0) / k_).sin())
                .collect()
        }
        ExcitationKind::Prbs => {
            // Clock at 2.5 times the upper band edge (the PRBS spectrum is flat to about
            // 0.44 of its clock), values ±1.
            let clock = (rate_hz / (2.5 * band.1)).round().max(1.0) as usize;
            let mut reg: u16 = ((seed as u16) & 0x7fff).max(1);
            let mut level = 1.0;
            (0..n)
                .map(|k| {
                    if k % clock == 0 {
                        let bit = ((reg >> 14) ^ (reg >> 13)) & 1;
                        reg = ((reg << 1) | bit) & 0x7fff;
                        level = if bit == 1 { 1.0 } else { -1.0 };
                    }
                    level
                })
                .collect()
        }
        ExcitationKind::Steps => {
            // In each period 1/f_min: +1 over its second eighth, -1 over its sixth, 0 otherwise
            // (the piston moves out, dwells, moves back, dwells: trapezoids).
            let period = 1.0 / band.0;
            (0..n)
                .map(|k| {
                    let phase = (t(k) / period).fract();
                    match (phase * 8.0) as usize {
                        1 => 1.0,
                        5 => -1.0,
                        _ => 0.0,
                    }
                })
                .collect()
        }
    };
    let peak = v.iter().fold(0.0f64, |a, x| a.max(x.abs()));
    if peak > 0.0 {
        v.iter_mut().for_each(|x| *x /= peak);
    }
    v
}

/// What `excite` logs at each sample. `spool_m` is the spool position from `t_k` on: an
/// ideal valve follows the command at once (its position at `t_k` itself, under the command
/// held before, would lag the held input by a sample); a valve with dynamics moves
/// continuously.
#[derive(Default)]
struct Log {
    /// `Some(stroke)`: an ideal valve limited to `±stroke`; `Some(inf)`: unlimited; `None`:
    /// valve dynamics.
    ideal_valve_limit_m: Option<f64>,
    time: Vec<f64>,
    command: Vec<f64>,
    spool: Vec<f64>,
    position: Vec<f64>,
    p1: Vec<f64>,
    p2: Vec<f64>,
}

impl Observer for Log {
    fn on_sample(&mut self, s: &SampleRecord) {
        self.time.push(s.time_s);
        self.command.push(s.spool_command_m);
        self.spool.push(match self.ideal_valve_limit_m {
            Some(limit) => s.spool_command_m.clamp(-limit, limit),
            None => s.plant.spool_position_m,
        });
        self.position.push(s.plant.position_m);
        if let (Some(a), Some(b)) = (s.plant.cap_pressure_pa, s.plant.rod_pressure_pa) {
            self.p1.push(a);
            self.p2.push(b);
        }
    }
}

/// Designs an excitation for `scenario`'s plant, simulates it, and returns the record, the
/// reference table (to be written as `reference_file`) and the scenario that reproduces it.
///
/// # Errors
/// [`IdentifyError::Option`] for options out of range (naming the option), or when the band
/// does not fit below the record's Nyquist frequency; [`IdentifyError::Sim`] when the
/// simulation fails.
pub fn excite(
    scenario: &Scenario,
    options: &ExciteOptions,
    reference_file: &str,
) -> Result<Excitation, IdentifyError> {
    let o = options;
    if !(o.duration_s.is_finite() && o.duration_s > 0.0 && o.duration_s <= 3600.0) {
        return Err(IdentifyError::option(
            "--duration",
            o.duration_s,
            "in (0, 3600] s",
        ));
    }
    if !(o.amplitude.is_finite() && o.amplitude > 0.0 && o.amplitude <= 1.0) {
        return Err(IdentifyError::option(
            "--amplitude",
            o.amplitude,
            "a fraction of the spool stroke in (0, 1]",
        ));
    }
    if !(o.rate_hz.is_finite() && (10.0..=1e5).contains(&o.rate_hz)) {
        return Err(IdentifyError::option(
            "--rate",
            o.rate_hz,
            "in [10, 1e5] Hz",
        ));
    }
    if o.duration_s * o.rate_hz > 1e7 {
        return Err(IdentifyError::option(
            "--duration",
            o.duration_s,
            "at most 1e7 samples (duration × rate)",
        ));
    }
    for (name, v) in [
        ("--noise-position", o.noise_position_m),
        ("--noise-pressure", o.noise_pressure_pa),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(IdentifyError::option(
                name,
                v,
                "a finite standard deviation >= 0",
            ));
        }
    }
    if !(o.band_factor.is_finite() && o.band_factor > 0.0) {
        return Err(IdentifyError::option("band_factor", o.band_factor, "> 0"));
    }
    if !(o.hold_bandwidth_hz.is_finite() && o.hold_bandwidth_hz > 0.0) {
        return Err(IdentifyError::option(
            "hold_bandwidth_hz",
            o.hold_bandwidth_hz,
            "> 0",
        ));
    }
    scenario.validate()?;
    let scales = PlantScales::of(scenario);
    let fh = scales.hydraulic_hz();
    let spool_stroke = scales.spool_stroke_m;
    let f_max = (o.band_factor * fh).min(0.4 * o.rate_hz);
    let f_min = o.min_frequency_hz.max(2.0 / o.duration_s);
    if !(o.min_frequency_hz.is_finite() && o.min_frequency_hz > 0.0) || f_min >= f_max {
        return Err(IdentifyError::option(
            "--min-frequency",
            o.min_frequency_hz,
            format!("> 0 and below the upper band edge {f_max:.1} Hz (the record must span at least two periods of it)"),
        ));
    }
    let hold_gain = 2.0 * PI * o.hold_bandwidth_hz / scales.velocity_gain_per_s;

    let mut s = scenario.clone();
    s.uncertainty = vscpid_plant::ParameterScaling::default();
    s.disturbance.clear();
    s.sensing = SensingSpec::default();
    let step = 1.0 / (scenario.sample.rate_hz * scenario.sample.substeps as f64);
    s.sample.rate_hz = o.rate_hz;
    s.sample.substeps = ((1.0 / o.rate_hz / step) - 1e-9).ceil().max(1.0) as usize;
    s.duration_s = o.duration_s;
    let unit = s.controller.output_unit.spool_m_per_unit();
    s.controllers = vec![ControllerSpec::Pid(PidSpec {
        name: "excite".into(),
        kp: hold_gain / unit,
        ki: 0.0,
        kd: 0.0,
        ..PidSpec::default()
    })];
    s.reference = ReferenceSpec::Csv {
        path: reference_file.to_string(),
    };
    s.name = format!("{}-excite", scenario.name);
    s.description = format!(
        "{} excitation of `{}`: spool s(t) applied as xv = s(t) - K (y - y0), K = {hold_gain:.4e} m/m (a P controller whose reference is y0 + s/K)",
        o.kind.name(),
        scenario.name
    );
    let n = (o.duration_s * o.rate_hz - 1e-9).ceil() as usize + 1;
    let y0 = s.initial_position_m;
    let limit = 0.8 * scales.half_stroke_m;
    let mut unit_shape = shape(o.kind, n, o.rate_hz, (f_min, f_max), o.seed);
    // A rest of LEAD_IN_S first: identification averages the initial position over it.
    let lead_in = ((LEAD_IN_S * o.rate_hz).round() as usize).min(n / 10);
    unit_shape[..lead_in].iter_mut().for_each(|v| *v = 0.0);
    let mut amplitude_m = o.amplitude * spool_stroke;
    let plants = s.build_plants()?;
    let ideal_valve_limit = match s.plant.model {
        PlantModelKind::Paper => Some(f64::INFINITY),
        PlantModelKind::Twochamber => {
            let t = &s.plant.twochamber;
            (t.valve_dynamics == vscpid_plant::ValveDynamics::None).then_some(
                if t.spool_saturation {
                    t.spool_stroke_m
                } else {
                    f64::INFINITY
                },
            )
        }
    };
    for attempt in 0..7 {
        let mut reference_csv = String::from("time_s,position_m\n");
        for (k, v) in unit_shape.iter().enumerate() {
            reference_csv += &format!(
                "{},{}\n",
                k as f64 / o.rate_hz,
                y0 + amplitude_m * v / hold_gain
            );
        }
        let table = TableReference::from_csv_reader(reference_csv.as_bytes())
            .map_err(|e| IdentifyError::option("reference", "table", e.to_string()))?;
        let reference = Reference::Table(table);
        let mut law = s.build_law(0)?;
        let mut log = Log {
            ideal_valve_limit_m: ideal_valve_limit,
            ..Log::default()
        };
        let config = s.run_config();
        let observers: &mut [&mut dyn Observer] = &mut [&mut log];
        match &plants {
            ScenarioPlants::TwoChamber(p) => {
                let x0 = p[0].plant.rest_state(y0, 0.0);
                run(
                    p,
                    x0,
                    &reference,
                    &Disturbance::none(),
                    &mut Sensing::Ideal,
                    &mut law,
                    &config,
                    observers,
                )?;
            }
            ScenarioPlants::Paper(p) => {
                let x0 = p[0].plant.rest_state(y0, 0.0);
                run(
                    p,
                    x0,
                    &reference,
                    &Disturbance::none(),
                    &mut Sensing::Ideal,
                    &mut law,
                    &config,
                    observers,
                )?;
            }
            _ => {
                return Err(IdentifyError::option(
                    "plant.model",
                    plants.name(),
                    "paper or twochamber",
                ))
            }
        }
        let max_excursion_m = log
            .position
            .iter()
            .fold(0.0f64, |a, y| a.max((y - y0).abs()));
        if (y0.abs() + max_excursion_m > limit) && attempt < 6 {
            amplitude_m /= 2.0;
            continue;
        }
        let mut rng = rand_chacha::ChaCha8Rng::seed_from_u64(o.seed ^ 0x9e37_79b9_7f4a_7c15);
        let pos_noise = Normal::new(0.0, o.noise_position_m.max(0.0)).map_err(|e| {
            IdentifyError::option("--noise-position", o.noise_position_m, e.to_string())
        })?;
        let p_noise = Normal::new(0.0, o.noise_pressure_pa.max(0.0)).map_err(|e| {
            IdentifyError::option("--noise-pressure", o.noise_pressure_pa, e.to_string())
        })?;
        let pressures = !log.p1.is_empty();
        let mut csv = String::from("time_s,spool_command_m,spool_m,position_m");
        if pressures {
            csv += ",p1_pa,p2_pa";
        }
        csv.push('\n');
        for k in 0..log.time.len() {
            let y = log.position[k] + pos_noise.sample(&mut rng);
            csv += &format!("{},{},{},{}", log.time[k], log.command[k], log.spool[k], y);
            if pressures {
                let a = log.p1[k] + p_noise.sample(&mut rng);
                let b = log.p2[k] + p_noise.sample(&mut rng);
                csv += &format!(",{a},{b}");
            }
            csv.push('\n');
        }
        let record = Record::from_csv_reader("excitation", csv.as_bytes(), &ColumnMap::default())?;
        return Ok(Excitation {
            scenario: s,
            reference_csv,
            record_csv: csv,
            record,
            band_hz: (f_min, f_max),
            natural_frequency_hz: fh,
            amplitude_m,
            hold_gain,
            max_excursion_m,
        });
    }
    unreachable!("the last attempt returns")
}
