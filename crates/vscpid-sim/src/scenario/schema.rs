//! The scenario schema: the serde structs of a TOML scenario file, their defaults, and the
//! range checks of the sections that can be checked on their own.
//!
//! Every table rejects unknown keys (`deny_unknown_fields`); missing keys take the defaults
//! documented in `docs/scenarios.md`.

use std::path::PathBuf;

use serde::{Deserialize, Serialize};
use vscpid_plant::{PaperParamsSpec, ParameterScaling, TwoChamberSpec};

use crate::check::{invalid, non_neg, pos};
use crate::disturbance::DisturbanceSpec;
use crate::error::ScenarioError;
use crate::reference::ReferenceSpec;
use crate::sensing::SensingSpec;

pub use vscpid_control::OutputUnit;

/// A complete simulation scenario.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct Scenario {
    /// Short identifier.
    pub name: String,
    /// Free text.
    pub description: String,
    /// Run length (s), in `(0, 3600]`.
    pub duration_s: f64,
    /// Initial piston position (m), the plant starts at rest there.
    pub initial_position_m: f64,
    /// Whether a reference that leaves the stroke (the two-chamber plant's `|x| <= stroke_m / 2`,
    /// the paper model's `divergence_bound_m`) may run; default `false`: such a scenario is
    /// refused, since its runs would end in the stops or "diverge" by construction.
    #[serde(skip_serializing_if = "std::ops::Not::not")]
    pub allow_out_of_stroke: bool,
    /// Controller sampling.
    pub sample: SampleSpec,
    /// The true plant.
    pub plant: PlantSection,
    /// Scale factors on the true plant (controllers keep the nominal values).
    pub uncertainty: ParameterScaling,
    /// Sensing.
    pub sensing: SensingSpec,
    /// The reference trajectory.
    pub reference: ReferenceSpec,
    /// Load contributions (summed).
    pub disturbance: Vec<DisturbanceSpec>,
    /// Settings shared by all controllers.
    pub controller: ControllerSection,
    /// The controllers to compare (each run separately).
    pub controllers: Vec<ControllerSpec>,
    /// Metric settings.
    pub metrics: MetricsSection,
    /// Folder against which a relative CSV path is resolved (not serialised).
    #[serde(skip)]
    pub base_dir: Option<PathBuf>,
}

/// `[sample]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SampleSpec {
    /// Controller sample rate (Hz), in `[1, 1e6]`.
    pub rate_hz: f64,
    /// RK4 steps per sample, in `[1, 1000]` (sampled mode only).
    pub substeps: usize,
    /// `"sampled"` (default: zero-order hold at `rate_hz`) or `"continuous"` (the law inside
    /// the right-hand side of an adaptive solver, recorded on the `rate_hz` grid;
    /// [`crate::continuous`]).
    #[serde(skip_serializing_if = "SampleMode::is_sampled")]
    pub mode: SampleMode,
    /// Relative tolerance of the continuous mode's DOPRI5 solver, in `[1e-14, 1e-2]`.
    #[serde(skip_serializing_if = "is_default_rtol")]
    pub rtol: f64,
    /// Absolute tolerance (state units) of the continuous mode's solver, in `[1e-18, 1e-2]`.
    #[serde(skip_serializing_if = "is_default_atol")]
    pub atol: f64,
}

/// How the controller meets the plant (`[sample] mode`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum SampleMode {
    /// Sampled-data loop: zero-order hold at `rate_hz`, RK4 with `substeps` per sample.
    #[default]
    Sampled,
    /// Continuous-time reading: the law evaluated at every stage of the adaptive solver.
    Continuous,
}

impl SampleMode {
    fn is_sampled(&self) -> bool {
        *self == SampleMode::Sampled
    }
}

const DEFAULT_RTOL: f64 = 1e-8;
const DEFAULT_ATOL: f64 = 1e-12;

fn is_default_rtol(v: &f64) -> bool {
    *v == DEFAULT_RTOL
}

fn is_default_atol(v: &f64) -> bool {
    *v == DEFAULT_ATOL
}

impl Default for SampleSpec {
    /// 10 kHz, 4 substeps (see the convergence study in `docs/scenarios.md`), sampled; the
    /// continuous mode's tolerances `rtol = 1e-8`, `atol = 1e-12`.
    fn default() -> Self {
        Self {
            rate_hz: 10_000.0,
            substeps: 4,
            mode: SampleMode::Sampled,
            rtol: DEFAULT_RTOL,
            atol: DEFAULT_ATOL,
        }
    }
}

impl SampleSpec {
    /// Checks `[sample]` for a run of `duration_s` seconds.
    ///
    /// # Errors
    /// [`ScenarioError::Invalid`] naming `sample.rate_hz` or `sample.substeps`.
    pub fn validate(&self, duration_s: f64) -> Result<(), ScenarioError> {
        let r = self.rate_hz;
        if !(r.is_finite() && (1.0..=1e6).contains(&r)) {
            return Err(invalid("sample.rate_hz", r, "in [1, 1e6]"));
        }
        if !(1..=crate::runner::MAX_SUBSTEPS).contains(&self.substeps) {
            return Err(invalid("sample.substeps", self.substeps, "in [1, 1000]"));
        }
        if self.mode == SampleMode::Continuous {
            if !(self.rtol.is_finite() && (1e-14..=1e-2).contains(&self.rtol)) {
                return Err(invalid("sample.rtol", self.rtol, "in [1e-14, 1e-2]"));
            }
            if !(self.atol.is_finite() && (1e-18..=1e-2).contains(&self.atol)) {
                return Err(invalid("sample.atol", self.atol, "in [1e-18, 1e-2]"));
            }
        }
        if duration_s * r > crate::runner::MAX_SAMPLES {
            return Err(invalid(
                "sample.rate_hz",
                r,
                "such that duration_s * rate_hz <= 1e8 samples",
            ));
        }
        Ok(())
    }
}

/// Which plant model is the truth.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum PlantModelKind {
    /// The paper's third-order model (`vscpid_plant::PaperModel`).
    #[default]
    Paper,
    /// The two-chamber model (`vscpid_plant::TwoChamberModel`).
    Twochamber,
}

/// `[plant]` with `[plant.paper]` and `[plant.twochamber]`.
///
/// One cylinder: the controllers' design model (the paper's third-order model of the SMC's
/// nominal model and the Theorem 1 check) is the true plant's own, see
/// [`PlantSection::design_model`]. With `model = "twochamber"`, a `[plant.paper]` table is a
/// design model that differs from the plant on purpose (a robustness study).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(from = "PlantSectionToml")]
pub struct PlantSection {
    /// `"paper"` or `"twochamber"`.
    pub model: PlantModelKind,
    /// `[plant.paper]`: the paper model's parameters. With `model = "paper"` the true plant
    /// (eq. (23) when the table is absent; always `Some` once parsed); with
    /// `model = "twochamber"` an explicit design model, `None` to derive it from the cylinder.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub paper: Option<PaperParamsSpec>,
    /// Parameters of the two-chamber model.
    pub twochamber: TwoChamberSpec,
}

impl Default for PlantSection {
    /// The paper model with eq. (23).
    fn default() -> Self {
        Self {
            model: PlantModelKind::Paper,
            paper: Some(PaperParamsSpec::default()),
            twochamber: TwoChamberSpec::default(),
        }
    }
}

/// `[plant]` as read: an absent `[plant.paper]` is `None` whatever the model.
#[derive(Deserialize)]
#[serde(deny_unknown_fields, default)]
struct PlantSectionToml {
    model: PlantModelKind,
    #[serde(default)]
    paper: Option<PaperParamsSpec>,
    twochamber: TwoChamberSpec,
}

impl Default for PlantSectionToml {
    fn default() -> Self {
        Self {
            model: PlantModelKind::Paper,
            paper: None,
            twochamber: TwoChamberSpec::default(),
        }
    }
}

impl From<PlantSectionToml> for PlantSection {
    fn from(t: PlantSectionToml) -> Self {
        let paper = match t.model {
            PlantModelKind::Paper => Some(t.paper.unwrap_or_default()),
            PlantModelKind::Twochamber => t.paper,
        };
        Self {
            model: t.model,
            paper,
            twochamber: t.twochamber,
        }
    }
}

/// `v` with six significant digits in exponent form, trailing zeros dropped (`3.11725e-3`,
/// `2e7`).
fn sig(v: f64) -> String {
    let text = format!("{v:.5e}");
    match text.split_once('e') {
        Some((mantissa, exp)) if mantissa.contains('.') => {
            let m = mantissa.trim_end_matches('0').trim_end_matches('.');
            format!("{m}e{exp}")
        }
        _ => text,
    }
}

/// Where a scenario's design model comes from ([`PlantSection::design_model`]).
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
#[non_exhaustive]
pub enum DesignModelSource {
    /// The true plant is the paper model: the design model is that plant (`[plant.paper]`).
    PaperPlant,
    /// Derived from `[plant.twochamber]` ([`TwoChamberSpec::design_model`]).
    DerivedFromTwoChamber,
    /// `[plant.paper]` stated beside a two-chamber plant: a design model that differs from it.
    Explicit,
}

impl DesignModelSource {
    /// One line for reports: where the design model's parameters come from.
    pub fn describe(self) -> &'static str {
        match self {
            Self::PaperPlant => "the plant itself ([plant.paper], the paper's model)",
            Self::DerivedFromTwoChamber => {
                "derived from the two-chamber cylinder ([plant.twochamber])"
            }
            Self::Explicit => {
                "[plant.paper], stated apart from the two-chamber plant ([plant.twochamber])"
            }
        }
    }
}

impl PlantSection {
    /// The paper model's parameters of `[plant.paper]` (eq. (23) when absent).
    pub fn paper_spec(&self) -> PaperParamsSpec {
        self.paper.unwrap_or_default()
    }

    /// `[plant.paper]` to edit, created with eq. (23) when absent (with `model = "twochamber"`
    /// that makes the design model explicit).
    pub fn paper_mut(&mut self) -> &mut PaperParamsSpec {
        self.paper.get_or_insert_with(PaperParamsSpec::default)
    }

    /// The controllers' design model (unscaled by `[uncertainty]`) and where it comes from:
    /// the paper plant itself, the two-chamber cylinder's own third-order model, or an
    /// explicit `[plant.paper]` beside a two-chamber plant.
    pub fn design_model(&self) -> (PaperParamsSpec, DesignModelSource) {
        match (self.model, self.paper) {
            (PlantModelKind::Paper, p) => (p.unwrap_or_default(), DesignModelSource::PaperPlant),
            (PlantModelKind::Twochamber, None) => (
                self.twochamber.design_model(),
                DesignModelSource::DerivedFromTwoChamber,
            ),
            (PlantModelKind::Twochamber, Some(p)) => (p, DesignModelSource::Explicit),
        }
    }

    /// The design model as text for reports: where it comes from and its parameters; when it
    /// is stated apart from a two-chamber plant, every parameter that differs from the
    /// cylinder's own design model beside it (`design` vs. `plant`).
    pub fn design_model_text(&self) -> String {
        let (d, source) = self.design_model();
        let own = self.twochamber.design_model();
        let rows = |p: &PaperParamsSpec| {
            [
                ("supply_pressure_pa", p.supply_pressure_pa),
                ("return_pressure_pa", p.return_pressure_pa),
                ("cap_area_m2", p.cap_area_m2),
                ("rod_side_area_m2", p.rod_side_area_m2),
                ("cap_volume_m3", p.cap_volume_m3),
                ("rod_side_volume_m3", p.rod_side_volume_m3),
                ("bulk_modulus_pa", p.bulk_modulus_pa),
                ("mass_kg", p.mass_kg),
                ("viscous_damping_n_s_per_m", p.viscous_damping_n_s_per_m),
                ("stiffness_n_per_m", p.stiffness_n_per_m),
                ("discharge_coefficient", p.discharge_coefficient),
                ("area_gradient_m", p.area_gradient_m),
                ("oil_density_kg_per_m3", p.oil_density_kg_per_m3),
            ]
        };
        let mut text = format!(
            "design model: {}
",
            source.describe()
        );
        if source == DesignModelSource::Explicit {
            let mut differ = false;
            for ((key, a), (_, b)) in rows(&d).into_iter().zip(rows(&own)) {
                if a != b {
                    differ = true;
                    text.push_str(&format!("  {key}: design {}, plant {}\n", sig(a), sig(b)));
                }
            }
            if !differ {
                text.push_str("  (equal to the cylinder's own design model)\n");
            }
        } else {
            for (key, v) in rows(&d) {
                text.push_str(&format!("  {key} = {}\n", sig(v)));
            }
        }
        text
    }

    /// The section that states the design model, for error messages.
    pub fn design_model_section(&self) -> &'static str {
        match self.design_model().1 {
            DesignModelSource::DerivedFromTwoChamber => "plant.twochamber (its design model)",
            _ => "plant.paper",
        }
    }
}

/// `[controller]`: settings shared by every law.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct ControllerSection {
    /// `"mm"` (default) or `"m"`.
    #[serde(with = "output_unit_serde")]
    pub output_unit: OutputUnit,
    /// Lower output limit (controller units), finite, `< max_u`.
    pub min_u: f64,
    /// Upper output limit (controller units), finite.
    pub max_u: f64,
}

impl Default for ControllerSection {
    /// `mm`, limits ±1e6 units (the paper gives none: effectively unlimited).
    fn default() -> Self {
        Self {
            output_unit: OutputUnit::Millimetre,
            min_u: -1e6,
            max_u: 1e6,
        }
    }
}

impl ControllerSection {
    /// The output limits, checked.
    ///
    /// # Errors
    /// [`ScenarioError::Controller`] naming `controller.min_u` or `controller.max_u`.
    pub fn limits(&self) -> Result<vscpid_control::OutputLimits<f64>, ScenarioError> {
        vscpid_control::OutputLimits::try_new(self.min_u, self.max_u).map_err(|e| {
            let min_ok = self.min_u.is_finite();
            ScenarioError::Controller {
                path: if min_ok {
                    "controller.max_u"
                } else {
                    "controller.min_u"
                }
                .into(),
                value: if min_ok { self.max_u } else { self.min_u },
                source: e,
            }
        })
    }
}

/// The switching function, flat in TOML: `switching = "sign"|"saturation"|"tanh"|"smooth"` plus
/// `switching_width` (boundary layer / width / delta, in m/s², ignored for `sign`).
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SwitchingKind {
    /// `sign(s)` (the paper).
    #[default]
    Sign,
    /// `sat(s/Φ)`.
    Saturation,
    /// `tanh(s/w)`.
    Tanh,
    /// `s/(|s| + δ)`.
    Smooth,
}

/// PID derivative source.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum DerivativeKind {
    /// `e1' = e2` (measured or estimated velocity error).
    #[default]
    MeasuredRate,
    /// Filtered difference of `e1`, exact-ramp discretisation.
    Filtered,
    /// Filtered difference of `e1`, Tustin.
    FilteredTustin,
}

/// PID anti-windup.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum AntiWindupKind {
    /// Integrate unconditionally.
    None,
    /// Back-calculation with `tracking_time_s`.
    BackCalculation,
    /// Conditional integration (clamping).
    #[default]
    Conditional,
}

/// `[[controllers]] kind = "pid"`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct PidSpec {
    /// Display name.
    pub name: String,
    /// `Kp` (units/m), `>= 0`.
    pub kp: f64,
    /// `Ki` (units/(m·s)), `>= 0`.
    pub ki: f64,
    /// `Kd` (units/(m/s)), `>= 0`.
    pub kd: f64,
    /// Derivative source.
    pub derivative: DerivativeKind,
    /// Derivative filter time constant (s), `> 0` (filtered modes only).
    pub derivative_time_constant_s: f64,
    /// Anti-windup.
    pub anti_windup: AntiWindupKind,
    /// Back-calculation tracking time (s), `> 0` (back-calculation only).
    pub tracking_time_s: f64,
    /// Velocity feedforward `Kff` (units/(m/s)), `>= 0`: the output gains `Kff·x2d`.
    #[serde(skip_serializing_if = "is_zero_f64")]
    pub velocity_feedforward: f64,
}

fn is_zero_f64(v: &f64) -> bool {
    *v == 0.0
}

impl Default for PidSpec {
    /// Eq. (24): `Kp = 1000`, `Kd = 80`; `Ki = 0` (the paper gives none).
    fn default() -> Self {
        Self {
            name: "PID".into(),
            kp: 1000.0,
            ki: 0.0,
            kd: 80.0,
            derivative: DerivativeKind::MeasuredRate,
            derivative_time_constant_s: 1e-3,
            anti_windup: AntiWindupKind::Conditional,
            tracking_time_s: 0.01,
            velocity_feedforward: 0.0,
        }
    }
}

/// `[[controllers]] kind = "vscpid"` or `"vspid"` (same keys).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct VsSpec {
    /// Display name.
    pub name: String,
    /// `Kp` (units/m), `>= 0`.
    pub kp: f64,
    /// `Kd` (units/(m/s)), `>= 0`.
    pub kd: f64,
    /// `λ1` (1/s²), `> 0`.
    pub lambda1: f64,
    /// `λ2` (1/s), `> 0`.
    pub lambda2: f64,
    /// `h` (units), `>= 0`.
    pub h: f64,
    /// Switching function.
    pub switching: SwitchingKind,
    /// Width of the continuous switching functions (m/s²), `> 0` unless `sign`.
    pub switching_width: f64,
}

impl Default for VsSpec {
    /// Eq. (24)–(25): `Kp = 1000`, `Kd = 80`, `λ1 = 200`, `λ2 = 1`, `h = 2`, `sign`.
    fn default() -> Self {
        Self {
            name: String::new(),
            kp: 1000.0,
            kd: 80.0,
            lambda1: 200.0,
            lambda2: 1.0,
            h: 2.0,
            switching: SwitchingKind::Sign,
            switching_width: 1.0,
        }
    }
}

/// `[[controllers]] kind = "smc"`; the nominal model is `[plant.paper]` at `pL = 0`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct SmcSpec {
    /// Display name.
    pub name: String,
    /// `λ1` (1/s²), `> 0`.
    pub lambda1: f64,
    /// `λ2` (1/s), `> 0`.
    pub lambda2: f64,
    /// `h` (units), `>= 0`.
    pub h: f64,
    /// Switching function.
    pub switching: SwitchingKind,
    /// Width of the continuous switching functions (m/s²).
    pub switching_width: f64,
}

impl Default for SmcSpec {
    /// `λ1 = 200`, `λ2 = 1` (eq. (25)), `h = 2`, `sign`.
    fn default() -> Self {
        Self {
            name: "SMC".into(),
            lambda1: 200.0,
            lambda2: 1.0,
            h: 2.0,
            switching: SwitchingKind::Sign,
            switching_width: 1.0,
        }
    }
}

/// One `[[controllers]]` entry.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case")]
#[non_exhaustive]
pub enum ControllerSpec {
    /// Traditional PID.
    Pid(PidSpec),
    /// Eq. (26).
    Vspid(VsSpec),
    /// Eq. (8).
    Vscpid(VsSpec),
    /// Eq. (7).
    Smc(SmcSpec),
}

impl ControllerSpec {
    /// The display name (the kind in capitals when empty).
    pub fn name(&self) -> String {
        let (n, d) = match self {
            Self::Pid(s) => (&s.name, "PID"),
            Self::Vspid(s) => (&s.name, "VSPID"),
            Self::Vscpid(s) => (&s.name, "VSCPID"),
            Self::Smc(s) => (&s.name, "SMC"),
        };
        if n.is_empty() {
            d.to_string()
        } else {
            n.clone()
        }
    }
}

/// `[metrics]`.
#[derive(Clone, Copy, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields, default)]
pub struct MetricsSection {
    /// Settling band as a fraction of the step height, in `(0, 1)`.
    pub settling_fraction: f64,
    /// Band for tracking references' settling time and the recovery tolerance (m), `> 0`.
    pub tracking_band_m: f64,
    /// Half-width of the windows around velocity reversals (s), `>= 0`.
    pub reversal_window_s: f64,
    /// Earliest start of the phase-lag window (s), `>= 0`.
    pub phase_skip_s: f64,
}

impl Default for MetricsSection {
    fn default() -> Self {
        Self {
            settling_fraction: 0.02,
            tracking_band_m: 1e-4,
            reversal_window_s: 0.02,
            phase_skip_s: 0.0,
        }
    }
}

impl MetricsSection {
    /// Checks `[metrics]`.
    ///
    /// # Errors
    /// [`ScenarioError::Invalid`] naming `metrics.<key>`.
    pub fn validate(&self) -> Result<(), ScenarioError> {
        let f = self.settling_fraction;
        if !(f.is_finite() && f > 0.0 && f < 1.0) {
            return Err(invalid("metrics.settling_fraction", f, "in (0, 1)"));
        }
        pos("metrics.tracking_band_m", self.tracking_band_m)?;
        let w = self.reversal_window_s;
        if !(w.is_finite() && (0.0..=1.0).contains(&w)) {
            return Err(invalid("metrics.reversal_window_s", w, "in [0, 1]"));
        }
        non_neg("metrics.phase_skip_s", self.phase_skip_s)
    }
}

/// `output_unit = "mm" | "m"` (the control crate's [`OutputUnit`] has no serde dependency).
mod output_unit_serde {
    use serde::{de::Error, Deserialize, Deserializer, Serializer};
    use vscpid_control::OutputUnit;

    const SYMBOLS: &[&str] = &["mm", "m"];

    pub fn serialize<S: Serializer>(unit: &OutputUnit, s: S) -> Result<S::Ok, S::Error> {
        s.serialize_str(unit.symbol())
    }

    pub fn deserialize<'de, D: Deserializer<'de>>(d: D) -> Result<OutputUnit, D::Error> {
        let text = String::deserialize(d)?;
        OutputUnit::from_symbol(&text).ok_or_else(|| D::Error::unknown_variant(&text, SYMBOLS))
    }
}
