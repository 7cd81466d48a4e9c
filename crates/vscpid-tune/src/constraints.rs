//! The constraints a candidate must meet on every plant, each with a default, and what a run
//! reports of them.
//!
//! Each constraint is reported as a *margin*: positive when met, negative when violated, in
//! the constraint's own unit (and, for the optimiser, relative to its limit).

use vscpid_sim::observer::{Observer, SampleRecord};
use vscpid_sim::scenario::{PlantModelKind, Scenario};

/// The limits, each with its default.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Limits {
    /// The largest fraction of the run with the spool (or, on the paper model, the command)
    /// at the valve's stroke: 0.02.
    pub spool_at_stop_fraction: f64,
    /// The largest total variation of the spool command per second, `Σ|Δxv|/T` (m/s):
    /// 25 spool strokes per second (0.05 m/s for a 2 mm spool).
    pub roughness_strokes_per_s: f64,
    /// The margin above the pressure floor the chambers must keep, as a fraction of the supply
    /// pressure: 0.02 (no cavitation).
    pub pressure_floor_margin: f64,
    /// The largest chamber pressure as a fraction of the supply pressure: 1.0 (no
    /// over-pressure).
    pub max_pressure_fraction: f64,
    /// The smallest relative margin of each Theorem 1 condition (VS laws): 0.
    pub theorem1_margin: f64,
    /// The smallest gain margin of the linearised loop (dB): 6.
    pub gain_margin_db: f64,
    /// The smallest phase margin of the linearised loop (degrees): 45.
    pub phase_margin_deg: f64,
    /// Whether each constraint is enforced (all by default): spool, roughness, pressures,
    /// stroke, failed runs, Theorem 1, margins.
    pub enforce: Enforce,
}

/// Which constraints are enforced.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Enforce {
    /// Spool at its stop.
    pub spool: bool,
    /// Control roughness.
    pub roughness: bool,
    /// Chamber pressures.
    pub pressures: bool,
    /// Position inside the stroke and runs not failed.
    pub stroke: bool,
    /// Theorem 1 (VS laws).
    pub theorem1: bool,
    /// Gain and phase margins.
    pub margins: bool,
}

impl Enforce {
    /// Every constraint.
    pub const ALL: Enforce = Enforce {
        spool: true,
        roughness: true,
        pressures: true,
        stroke: true,
        theorem1: true,
        margins: true,
    };
    /// None (the unconstrained problem).
    pub const NONE: Enforce = Enforce {
        spool: false,
        roughness: false,
        pressures: false,
        stroke: false,
        theorem1: false,
        margins: false,
    };
}

impl Default for Limits {
    fn default() -> Self {
        Self {
            spool_at_stop_fraction: 0.02,
            roughness_strokes_per_s: 25.0,
            pressure_floor_margin: 0.02,
            max_pressure_fraction: 1.0,
            theorem1_margin: 0.0,
            gain_margin_db: 6.0,
            phase_margin_deg: 45.0,
            enforce: Enforce::ALL,
        }
    }
}

/// The names of the constraints, in [`RunConstraints::margins`] order, then Theorem 1 and
/// the two linear margins.
pub const NAMES: [&str; 8] = [
    "spool_at_stop",
    "roughness",
    "pressure_floor",
    "over_pressure",
    "stroke",
    "theorem1",
    "gain_margin",
    "phase_margin",
];

/// What one run showed of the constraints.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct RunConstraints {
    /// Fraction of samples with the spool (or the paper model's command) at the stroke.
    pub spool_at_stop_fraction: f64,
    /// `Σ|Δxv|/T` of the spool command (m/s).
    pub roughness_m_per_s: f64,
    /// The lowest chamber pressure (Pa), `NaN` without chamber pressures.
    pub min_pressure_pa: f64,
    /// The highest chamber pressure (Pa), `NaN` without chamber pressures.
    pub max_pressure_pa: f64,
    /// The largest |position| (m).
    pub max_abs_position_m: f64,
    /// Whether the run completed (not failed).
    pub completed: bool,
}

/// Collects a run's [`RunConstraints`].
#[derive(Clone, Debug)]
pub struct ConstraintObserver {
    stroke_m: f64,
    samples: u64,
    at_stop: u64,
    tv: f64,
    last_command: Option<f64>,
    min_p: f64,
    max_p: f64,
    max_y: f64,
    first_t: f64,
    last_t: f64,
}

impl ConstraintObserver {
    /// For a plant whose valve has `stroke_m` of spool travel.
    pub fn new(stroke_m: f64) -> Self {
        Self {
            stroke_m,
            samples: 0,
            at_stop: 0,
            tv: 0.0,
            last_command: None,
            min_p: f64::INFINITY,
            max_p: f64::NEG_INFINITY,
            max_y: 0.0,
            first_t: f64::NAN,
            last_t: f64::NAN,
        }
    }

    /// The run's constraints (`completed` as given).
    pub fn result(&self, completed: bool) -> RunConstraints {
        let t = (self.last_t - self.first_t).max(f64::MIN_POSITIVE);
        RunConstraints {
            spool_at_stop_fraction: self.at_stop as f64 / self.samples.max(1) as f64,
            roughness_m_per_s: self.tv / t,
            min_pressure_pa: if self.min_p.is_finite() {
                self.min_p
            } else {
                f64::NAN
            },
            max_pressure_pa: if self.max_p.is_finite() {
                self.max_p
            } else {
                f64::NAN
            },
            max_abs_position_m: self.max_y,
            completed,
        }
    }
}

impl Observer for ConstraintObserver {
    fn on_sample(&mut self, s: &SampleRecord) {
        if self.samples == 0 {
            self.first_t = s.time_s;
        }
        self.last_t = s.time_s;
        self.samples += 1;
        // The spool itself where the plant has one (its actual position), else the command.
        let spool = if s.plant.cap_pressure_pa.is_some() {
            s.plant.spool_position_m
        } else {
            s.spool_command_m
        };
        if spool.abs() >= 0.999 * self.stroke_m {
            self.at_stop += 1;
        }
        if let Some(last) = self.last_command {
            self.tv += (s.spool_command_m - last).abs();
        }
        self.last_command = Some(s.spool_command_m);
        if let (Some(a), Some(b)) = (s.plant.cap_pressure_pa, s.plant.rod_pressure_pa) {
            self.min_p = self.min_p.min(a.min(b));
            self.max_p = self.max_p.max(a.max(b));
        }
        self.max_y = self.max_y.max(s.plant.position_m.abs());
    }
}

/// The plant's limits the margins are measured against.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PlantLimits {
    /// The valve's spool stroke (m).
    pub spool_stroke_m: f64,
    /// The pressure floor (Pa).
    pub floor_pa: f64,
    /// The supply pressure (Pa).
    pub supply_pa: f64,
    /// Half the piston stroke (m).
    pub half_stroke_m: f64,
}

impl PlantLimits {
    /// The limits of `s`'s plant (the paper model takes the valve's stroke and the piston's
    /// stroke from `[plant.twochamber]`).
    pub fn of(s: &Scenario) -> Self {
        let t = &s.plant.twochamber;
        let supply = match s.plant.model {
            PlantModelKind::Paper => s.plant.paper_spec().supply_pressure_pa,
            _ => t.supply_pressure_pa,
        };
        Self {
            spool_stroke_m: t.spool_stroke_m,
            floor_pa: t.pressure_floor_pa,
            supply_pa: supply,
            half_stroke_m: t.stroke_m / 2.0,
        }
    }
}

impl RunConstraints {
    /// The margins of the run constraints, relative to each limit (positive = met), in
    /// [`NAMES`] order (the first five); a failed run has margin −1 on the stroke.
    pub fn margins(&self, l: &Limits, p: &PlantLimits) -> [f64; 5] {
        let spool = (l.spool_at_stop_fraction - self.spool_at_stop_fraction)
            / l.spool_at_stop_fraction.max(1e-9);
        let rough_limit = l.roughness_strokes_per_s * p.spool_stroke_m;
        let rough = (rough_limit - self.roughness_m_per_s) / rough_limit;
        let floor_limit = p.floor_pa + l.pressure_floor_margin * p.supply_pa;
        let (floor, over) = if self.min_pressure_pa.is_finite() {
            (
                (self.min_pressure_pa - floor_limit) / p.supply_pa,
                (l.max_pressure_fraction * p.supply_pa - self.max_pressure_pa) / p.supply_pa,
            )
        } else {
            (f64::INFINITY, f64::INFINITY)
        };
        let stroke = if self.completed {
            (p.half_stroke_m - self.max_abs_position_m) / p.half_stroke_m
        } else {
            -1.0
        };
        [spool, rough, floor, over, stroke]
    }
}
