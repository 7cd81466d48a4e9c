//! Building the run-time objects of a scenario: the reference, the controllers (with the
//! control crate's validation mapped back to scenario keys), the true plants with their
//! friction-change schedule, the run configuration and the metric settings.

use vscpid_control::{
    AntiWindup, ConfigError, ControlLaw, DerivativeMode, Law, NominalModel, OutputLimits, Pid,
    PidConfig, PidGains, Smc, SmcConfig, SmcGains, Switching, Vscpid, VscpidConfig, Vspid,
    VspidConfig,
};
use vscpid_plant::{PaperModel, PaperParams, ParameterScaling, TwoChamberModel, TwoChamberParams};

use super::schema::{
    AntiWindupKind, ControllerSpec, DerivativeKind, PlantModelKind, Scenario, SwitchingKind,
};
use crate::check::invalid;
use crate::disturbance::Disturbance;
use crate::error::{ScenarioError, SimError};
use crate::metrics::MetricsConfig;
use crate::reference::Reference;
use crate::run_config::{PlantPhase, RunConfig};

fn switching(kind: SwitchingKind, width: f64) -> Switching<f64> {
    match kind {
        SwitchingKind::Sign => Switching::Sign,
        SwitchingKind::Saturation => Switching::Saturation {
            boundary_layer: width,
        },
        SwitchingKind::Tanh => Switching::Tanh { width },
        SwitchingKind::Smooth => Switching::Smooth { delta: width },
    }
}

/// The scenario key of a control-crate field (e.g. `gains.kp` -> `kp`), with that key's value
/// in `spec`: one entry per field the control crate's `try_new` functions name.
fn controller_key(spec: &ControllerSpec, field: &str) -> Option<(&'static str, f64)> {
    let switching_width = || match spec {
        ControllerSpec::Vspid(s) | ControllerSpec::Vscpid(s) => s.switching_width,
        ControllerSpec::Smc(s) => s.switching_width,
        ControllerSpec::Pid(_) => f64::NAN,
    };
    Some(match (spec, field) {
        (ControllerSpec::Pid(s), "gains.kp") => ("kp", s.kp),
        (ControllerSpec::Pid(s), "gains.ki") => ("ki", s.ki),
        (ControllerSpec::Pid(s), "gains.kd") => ("kd", s.kd),
        (ControllerSpec::Pid(s), "derivative.time_constant_s") => {
            ("derivative_time_constant_s", s.derivative_time_constant_s)
        }
        (ControllerSpec::Pid(s), "anti_windup.tracking_time_s") => {
            ("tracking_time_s", s.tracking_time_s)
        }
        (ControllerSpec::Vspid(s) | ControllerSpec::Vscpid(s), "gains.kp") => ("kp", s.kp),
        (ControllerSpec::Vspid(s) | ControllerSpec::Vscpid(s), "gains.kd") => ("kd", s.kd),
        (ControllerSpec::Vspid(s) | ControllerSpec::Vscpid(s), "gains.lambda1") => {
            ("lambda1", s.lambda1)
        }
        (ControllerSpec::Vspid(s) | ControllerSpec::Vscpid(s), "gains.lambda2") => {
            ("lambda2", s.lambda2)
        }
        (ControllerSpec::Vspid(s) | ControllerSpec::Vscpid(s), "gains.h") => ("h", s.h),
        (ControllerSpec::Smc(s), "gains.lambda1") => ("lambda1", s.lambda1),
        (ControllerSpec::Smc(s), "gains.lambda2") => ("lambda2", s.lambda2),
        (ControllerSpec::Smc(s), "gains.h") => ("h", s.h),
        (_, "switching.boundary_layer" | "switching.width" | "switching.delta") => {
            ("switching_width", switching_width())
        }
        _ => return None,
    })
}

/// The control crate's error of controller `index` as a scenario error naming the key.
fn controller_error(
    index: usize,
    spec: &ControllerSpec,
    limits: (f64, f64),
    e: ConfigError,
) -> ScenarioError {
    let (path, value) = match e.field() {
        "limits" | "limits.min" => ("controller.min_u".to_string(), limits.0),
        "limits.max" => ("controller.max_u".to_string(), limits.1),
        field => match controller_key(spec, field) {
            Some((key, value)) => (format!("controllers[{index}].{key}"), value),
            // A field of the control crate without a scenario key of its own: named as the
            // control crate names it.
            None => (format!("controllers[{index}] ({field})"), f64::NAN),
        },
    };
    ScenarioError::Controller {
        path,
        value,
        source: e,
    }
}

/// A built, ready-to-run controller behind a box.
pub type BoxedLaw = Box<dyn ControlLaw<f64> + Send>;

/// A controller built from a `[[controllers]]` entry: the control crate's [`Law`] in `f64`,
/// by value (cloning a freshly built law gives a law in its initial state).
pub type ScenarioLaw = Law<f64>;

/// The true plant of a scenario with its schedule (a new phase at each friction change of the
/// two-chamber model), scaled by `[uncertainty]`.
#[derive(Clone, Debug)]
#[non_exhaustive]
pub enum ScenarioPlants {
    /// `model = "paper"`: one phase (a friction change is an equivalent force there).
    Paper(Vec<PlantPhase<PaperModel>>),
    /// `model = "twochamber"`: the base plant, then one phase per friction change.
    TwoChamber(Vec<PlantPhase<TwoChamberModel>>),
}

impl ScenarioPlants {
    /// The plant's name (`Plant::name` of the first phase).
    pub fn name(&self) -> &'static str {
        use vscpid_plant::Plant;
        match self {
            Self::Paper(p) => p[0].plant.name(),
            Self::TwoChamber(p) => p[0].plant.name(),
        }
    }
}

impl Scenario {
    /// Builds controller `index` with the scenario's limits and units, boxed.
    ///
    /// # Errors
    /// [`ScenarioError::Controller`] naming `controllers[i].key`, or [`ScenarioError::Invalid`]
    /// for an index out of range.
    pub fn build_controller(&self, index: usize) -> Result<BoxedLaw, ScenarioError> {
        Ok(Box::new(self.build_law(index)?))
    }

    /// Builds controller `index` with the scenario's limits and units.
    ///
    /// # Errors
    /// As [`Scenario::build_controller`].
    pub fn build_law(&self, index: usize) -> Result<ScenarioLaw, ScenarioError> {
        let spec = self
            .controllers
            .get(index)
            .ok_or_else(|| invalid("controllers", index, "an existing controller index"))?;
        let c = &self.controller;
        let limits =
            OutputLimits::try_new(c.min_u, c.max_u).map_err(|e| ScenarioError::Controller {
                path: "controller.min_u".into(),
                value: c.min_u,
                source: e,
            })?;
        let err = |e| controller_error(index, spec, (c.min_u, c.max_u), e);
        Ok(match spec {
            ControllerSpec::Pid(s) => {
                let derivative = match s.derivative {
                    DerivativeKind::MeasuredRate => DerivativeMode::MeasuredRate,
                    DerivativeKind::Filtered => DerivativeMode::Filtered {
                        time_constant_s: s.derivative_time_constant_s,
                    },
                    DerivativeKind::FilteredTustin => DerivativeMode::FilteredTustin {
                        time_constant_s: s.derivative_time_constant_s,
                    },
                };
                let aw = match s.anti_windup {
                    AntiWindupKind::None => AntiWindup::None,
                    AntiWindupKind::BackCalculation => AntiWindup::BackCalculation {
                        tracking_time_s: s.tracking_time_s,
                    },
                    AntiWindupKind::Conditional => AntiWindup::Conditional,
                };
                let cfg = PidConfig::try_new(
                    PidGains {
                        kp: s.kp,
                        ki: s.ki,
                        kd: s.kd,
                    },
                    derivative,
                    limits,
                    aw,
                )
                .and_then(|c| c.with_velocity_feedforward(s.velocity_feedforward))
                .map_err(err)?;
                ScenarioLaw::Pid(Pid::new(cfg))
            }
            ControllerSpec::Vspid(s) => {
                let cfg = VspidConfig::try_new(
                    s.gains(),
                    switching(s.switching, s.switching_width),
                    limits,
                )
                .map_err(err)?;
                ScenarioLaw::Vspid(Vspid::new(cfg))
            }
            ControllerSpec::Vscpid(s) => {
                let cfg = VscpidConfig::try_new(
                    s.gains(),
                    switching(s.switching, s.switching_width),
                    limits,
                )
                .map_err(err)?;
                ScenarioLaw::Vscpid(Vscpid::new(cfg))
            }
            ControllerSpec::Smc(s) => {
                let model = self
                    .nominal_model()
                    .map_err(|source| ScenarioError::Param {
                        section: self.plant.design_model_section().into(),
                        source,
                    })?;
                let cfg = SmcConfig::try_new(
                    SmcGains {
                        lambda1: s.lambda1,
                        lambda2: s.lambda2,
                        h: s.h,
                    },
                    model,
                    switching(s.switching, s.switching_width),
                    limits,
                )
                .map_err(err)?;
                ScenarioLaw::Smc(Smc::new(cfg))
            }
        })
    }

    /// The SMC's nominal model: the design model ([`super::PlantSection::design_model`],
    /// unscaled) at `pL = 0`, one set per direction, with `ρ4` converted to controller units
    /// (`ρ4 * spool_m_per_unit`).
    ///
    /// # Errors
    /// The plant crate's [`vscpid_plant::ParamError`].
    pub fn nominal_model(&self) -> Result<NominalModel<f64>, vscpid_plant::ParamError> {
        let model = PaperModel::new(PaperParams::try_new(self.plant.design_model().0)?);
        let k = self.controller.output_unit.spool_m_per_unit();
        let rho = |spool: f64| model.rho(&model.coefficients(0.0, spool), k);
        // Kc ∝ |xv|: evaluated at (practically) zero spool opening, the linearisation about the
        // null; the sign selects the branch of eq. (1).
        Ok(NominalModel {
            extension: rho(0.0),
            retraction: rho(-f64::MIN_POSITIVE),
        })
    }

    /// The metric settings for this scenario (step info, first load event, sinusoid frequency).
    ///
    /// # Errors
    /// [`ScenarioError::Table`] when the CSV reference cannot be read.
    pub fn metrics_config(&self) -> Result<MetricsConfig, ScenarioError> {
        Ok(self.metrics_config_for(&self.build_reference()?))
    }

    /// The metric settings for this scenario with its reference already built.
    pub(crate) fn metrics_config_for(&self, reference: &Reference) -> MetricsConfig {
        let rc = self.run_config();
        let mut cfg = MetricsConfig::new(
            rc.last_sample() as f64 * rc.sample_period_s(),
            rc.sample_period_s(),
        );
        cfg.step = reference.step_info();
        cfg.settling_fraction = self.metrics.settling_fraction;
        cfg.tracking_band_m = self.metrics.tracking_band_m;
        cfg.reversal_window_s = self.metrics.reversal_window_s;
        cfg.phase_skip_s = self.metrics.phase_skip_s;
        cfg.sinusoid_frequency_hz = reference.sinusoid_frequency_hz();
        cfg.disturbance_time_s = self
            .disturbance
            .iter()
            .map(|d| d.start_time_s())
            .reduce(f64::min);
        let valve = &self.plant.twochamber;
        cfg.spool_stroke_m = (self.plant.model == PlantModelKind::Twochamber
            && valve.spool_saturation)
            .then_some(valve.spool_stroke_m);
        cfg
    }

    /// The run configuration (rates, output unit).
    pub fn run_config(&self) -> RunConfig {
        RunConfig {
            sample_rate_hz: self.sample.rate_hz,
            substeps: self.sample.substeps,
            duration_s: self.duration_s,
            output_unit: self.controller.output_unit,
        }
    }

    /// The reference, ready to evaluate (reads the CSV file for `kind = "csv"`, a relative path
    /// against [`Scenario::base_dir`]).
    ///
    /// # Errors
    /// [`ScenarioError::Table`] when the CSV cannot be read or is malformed.
    pub fn build_reference(&self) -> Result<Reference, ScenarioError> {
        self.reference.build(self.base_dir.as_deref())
    }

    /// The load: the paper model takes a friction change as an equivalent force, the
    /// two-chamber model as a plant phase ([`Scenario::build_plants`]).
    pub fn build_disturbance(&self) -> Disturbance {
        Disturbance::from_specs(&self.disturbance, self.plant.model == PlantModelKind::Paper)
    }

    /// The true plant (scaled by `[uncertainty]`) with its friction-change schedule.
    ///
    /// # Errors
    /// [`SimError::Scenario`] with [`ScenarioError::Param`] when a scaled parameter set is out
    /// of range.
    pub fn build_plants(&self) -> Result<ScenarioPlants, SimError> {
        let u = self.uncertainty;
        let param = |section: &str, source| {
            SimError::Scenario(ScenarioError::Param {
                section: section.into(),
                source,
            })
        };
        Ok(match self.plant.model {
            PlantModelKind::Paper => {
                let params = PaperParams::try_new(self.plant.paper_spec().scaled(&u))
                    .map_err(|e| param("uncertainty (scaled plant.paper)", e))?;
                ScenarioPlants::Paper(vec![PlantPhase {
                    start_s: f64::NEG_INFINITY,
                    plant: PaperModel::new(params),
                }])
            }
            PlantModelKind::Twochamber => {
                let mut plants = Vec::new();
                let base = TwoChamberParams::try_new(self.plant.twochamber.scaled(&u))
                    .map_err(|e| param("uncertainty (scaled plant.twochamber)", e))?;
                plants.push(PlantPhase {
                    start_s: f64::NEG_INFINITY,
                    plant: TwoChamberModel::new(base),
                });
                for ev in Disturbance::friction_events(&self.disturbance) {
                    let s = ParameterScaling {
                        coulomb_friction: u.coulomb_friction * ev.factor,
                        ..u
                    };
                    let p = TwoChamberParams::try_new(self.plant.twochamber.scaled(&s))
                        .map_err(|e| param("disturbance (scaled plant.twochamber)", e))?;
                    plants.push(PlantPhase {
                        start_s: ev.time_s,
                        plant: TwoChamberModel::new(p),
                    });
                }
                ScenarioPlants::TwoChamber(plants)
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Every field the control crate rejects is named by a key the `[[controllers]]` entry has
    /// (a key of its own TOML), with the value written there.
    #[test]
    fn every_rejected_controller_field_names_a_scenario_key() {
        let cases: [(&str, &str, &str); 14] = [
            ("pid", "kp", "-1.0"),
            ("pid", "ki", "-1.0"),
            ("pid", "kd", "-1.0"),
            ("pid", "derivative_time_constant_s", "-1.0"),
            ("pid", "tracking_time_s", "-1.0"),
            ("vspid", "kp", "-1.0"),
            ("vspid", "lambda1", "-1.0"),
            ("vscpid", "kd", "-1.0"),
            ("vscpid", "lambda2", "-1.0"),
            ("vscpid", "h", "-1.0"),
            ("vscpid", "switching_width", "-1.0"),
            ("smc", "lambda1", "-1.0"),
            ("smc", "h", "-1.0"),
            ("smc", "switching_width", "-1.0"),
        ];
        for (kind, key, value) in cases {
            let extra = match (kind, key) {
                ("pid", "derivative_time_constant_s") => "derivative = \"filtered\"\n",
                ("pid", "tracking_time_s") => "anti_windup = \"back_calculation\"\n",
                (_, "switching_width") => "switching = \"tanh\"\n",
                _ => "",
            };
            let text = format!(
                "[[controllers]]\nkind = \"pid\"\n[[controllers]]\nkind = \"{kind}\"\n{extra}{key} = {value}\n"
            );
            let mut s: Scenario = toml::from_str(&text).unwrap();
            s.base_dir = None;
            let e = s.build_law(1).unwrap_err();
            let ScenarioError::Controller { path, value: v, .. } = &e else {
                panic!("{kind}.{key}: {e:?}");
            };
            assert_eq!(path, &format!("controllers[1].{key}"), "{e}");
            assert_eq!(*v, -1.0, "{e}");
            let written = toml::to_string(&s.controllers[1]).unwrap();
            assert!(
                written.contains(&format!("{key} = ")),
                "{key} not in\n{written}"
            );
        }
    }
}
