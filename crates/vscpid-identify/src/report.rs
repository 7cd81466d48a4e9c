//! What an identification reports besides the scenario: each parameter's estimate, each signal's
//! fit, each record beside the model's simulation, and the identifiability findings.

use crate::record::Signal;
use crate::stats::Whiteness;

/// One parameter's estimate.
#[derive(Clone, Debug, PartialEq)]
pub struct ParameterEstimate {
    /// The scenario key.
    pub key: String,
    /// Its unit.
    pub unit: &'static str,
    /// The start value (of the user's start).
    pub start: f64,
    /// The estimate.
    pub estimate: f64,
    /// Its standard error, `NaN` when the data do not determine it.
    pub std_error: f64,
    /// The 95 % confidence interval, `NaN` when not determined.
    pub ci95: (f64, f64),
    /// Whether the estimate lies at one of its bounds.
    pub at_bound: bool,
    /// The bounds.
    pub bounds: (f64, f64),
}

impl ParameterEstimate {
    /// `std_error / |estimate|`.
    pub fn relative_std_error(&self) -> f64 {
        self.std_error / self.estimate.abs()
    }
}

/// How well one signal of one record is reproduced by a pure simulation at the estimate.
#[derive(Clone, Debug, PartialEq)]
pub struct SignalFit {
    /// The record.
    pub record: String,
    /// Whether the record is a validation record (not used in the fit).
    pub validation: bool,
    /// The signal.
    pub signal: Signal,
    /// `100·(1 − ‖y − ŷ‖/‖y − ȳ‖)` (%).
    pub fit_percent: f64,
    /// Root mean square error (SI).
    pub rmse: f64,
    /// The autocorrelation of the residuals the statistics assume white: those of the fit's
    /// cost, with its re-anchoring.
    pub whiteness: Whiteness,
}

/// A record with the model's simulation at the estimate.
#[derive(Clone, Debug, PartialEq)]
pub struct RecordComparison {
    /// The record's name.
    pub record: String,
    /// Whether it is a validation record.
    pub validation: bool,
    /// Measurement instants (s).
    pub time_s: Vec<f64>,
    /// The input that drove the model (m).
    pub input_m: Vec<f64>,
    /// Per compared signal: measured and simulated values.
    pub signals: Vec<(Signal, Vec<f64>, Vec<f64>)>,
    /// The model's chamber pressures `(p1, p2)` (Pa) where the model has them.
    pub model_pressures_pa: Option<(Vec<f64>, Vec<f64>)>,
    /// The fraction of samples with the spool input at its stroke limit.
    pub spool_saturated_fraction: f64,
    /// The fraction of samples with a simulated chamber pressure within 1 % of the supply
    /// pressure above the pressure floor.
    pub pressure_floor_fraction: f64,
}

/// What kind of identifiability problem a [`Finding`] reports.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum FindingKind {
    /// A parameter's Jacobian column is zero: the record does not excite it.
    NotExcited,
    /// `JᵀJ` is singular: some combination of parameters is not determined.
    Singular,
    /// Two parameters' estimates are correlated beyond ±0.95.
    Correlated,
    /// A relative standard error above 50 %.
    Uncertain,
    /// An estimate at its bound.
    AtBound,
    /// The spool sits at its stop for part of a record.
    SpoolSaturated,
    /// A chamber sits at the pressure floor for part of a record.
    PressureFloor,
    /// A signal's residuals are not white: the model misses some dynamics (or the noise is
    /// coloured), and the intervals are then too narrow.
    ResidualsNotWhite,
    /// Measured signals the model cannot output.
    SignalIgnored,
}

/// One finding of the identifiability report, in words a user can act on.
#[derive(Clone, Debug, PartialEq)]
pub struct Finding {
    /// Its kind.
    pub kind: FindingKind,
    /// The parameters it concerns.
    pub parameters: Vec<String>,
    /// The finding and what to do about it.
    pub message: String,
}
