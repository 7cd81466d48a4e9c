//! Validation of a whole scenario: the sections in file order, then the cross-section checks
//! (scaled plants, the estimator bandwidth against the sample rate, the controllers with the
//! shared limits). Each error names the key path, the value and the allowed range.

use vscpid_plant::{PaperParams, ParameterScaling, ScalingFactor, TwoChamberParams};

use super::build::ScenarioLaw;
use super::schema::{ControllerSpec, PlantModelKind, Scenario};
use crate::check::{finite, invalid, non_neg, pos};
use crate::disturbance::DisturbanceSpec;
use crate::error::ScenarioError;
use crate::reference::Reference;
use crate::sensing::{AccelerationSource, SensingSpec};

impl SensingSpec {
    /// Checks `[sensing]` for a controller sampled at `sample_rate_hz`.
    ///
    /// # Errors
    /// [`ScenarioError::Invalid`] naming `sensing.<key>`.
    pub fn validate(&self, sample_rate_hz: f64) -> Result<(), ScenarioError> {
        let d = self.delay_samples();
        if d > Self::MAX_DELAY_SAMPLES {
            return Err(invalid(
                "sensing.delay_samples",
                d,
                "an integer in [0, 1000] (controller samples)",
            ));
        }
        if let SensingSpec::Realistic {
            pressure_sensing: false,
            acceleration: AccelerationSource::Pressures,
            ..
        } = *self
        {
            return Err(invalid(
                "sensing.acceleration",
                "\"pressures\"",
                "\"differentiate\" unless sensing.pressure_sensing = true (the estimate needs \
                 the measured chamber pressures)",
            ));
        }
        if let SensingSpec::Realistic {
            position_noise_std_m,
            position_resolution_m,
            estimator_bandwidth_hz,
            pressure_noise_std_pa,
            ..
        } = *self
        {
            non_neg("sensing.position_noise_std_m", position_noise_std_m)?;
            non_neg("sensing.position_resolution_m", position_resolution_m)?;
            non_neg("sensing.pressure_noise_std_pa", pressure_noise_std_pa)?;
            let b = estimator_bandwidth_hz;
            if !(b.is_finite() && b > 0.0 && b < 0.5 * sample_rate_hz) {
                return Err(invalid(
                    "sensing.estimator_bandwidth_hz",
                    b,
                    "finite, > 0 and < sample.rate_hz / 2",
                ));
            }
        }
        Ok(())
    }
}

/// Checks the `[uncertainty]` factors (the stiffness, damping, leakage and friction may be 0).
fn validate_uncertainty(u: &ParameterScaling) -> Result<(), ScenarioError> {
    for f in ScalingFactor::ALL {
        let key = format!("uncertainty.{}", f.name());
        if f.zero_allowed() {
            non_neg(&key, u.get(f))?;
        } else {
            pos(&key, u.get(f))?;
        }
    }
    Ok(())
}

/// A name safe for file names: lower case, `[a-z0-9_-]`, every other character as `-`; `run`
/// when nothing is left. Output files of a controller are named from
/// `file_stem(&controller.name())`, so [`Scenario::validate`] requires these to be distinct.
pub fn file_stem(name: &str) -> String {
    let s: String = name
        .trim()
        .to_lowercase()
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '_' || c == '-' {
                c
            } else {
                '-'
            }
        })
        .collect();
    if s.is_empty() {
        "run".into()
    } else {
        s
    }
}

impl Scenario {
    /// Controller display names are unique and map to distinct file stems.
    fn check_unique_names(&self) -> Result<(), ScenarioError> {
        let names: Vec<(String, String)> = self
            .controllers
            .iter()
            .map(|c| {
                let n = c.name();
                let stem = file_stem(&n);
                (n, stem)
            })
            .collect();
        for (j, (name_j, stem_j)) in names.iter().enumerate() {
            for (i, (name_i, stem_i)) in names[..j].iter().enumerate() {
                let why = if name_i == name_j {
                    "have the same name".to_string()
                } else if stem_i == stem_j {
                    format!("both map to the file stem `{stem_j}`")
                } else {
                    continue;
                };
                return Err(ScenarioError::DuplicateController {
                    first: i,
                    first_name: name_i.clone(),
                    second: j,
                    second_name: name_j.clone(),
                    why,
                });
            }
        }
        Ok(())
    }

    /// Checks every value; the error names the key path, the value and the allowed range.
    ///
    /// # Errors
    /// The first problem found, as a [`ScenarioError`].
    pub fn validate(&self) -> Result<(), ScenarioError> {
        self.validated_parts().map(|_| ())
    }

    /// The half-stroke the piston may travel from mid-stroke and the key that sets it: the
    /// two-chamber plant's `stroke_m / 2`, the paper model's `divergence_bound_m`.
    pub fn stroke_bound(&self) -> (f64, &'static str) {
        match self.plant.model {
            PlantModelKind::Paper => (
                self.plant.paper_spec().divergence_bound_m,
                "plant.paper.divergence_bound_m",
            ),
            PlantModelKind::Twochamber => (
                0.5 * self.plant.twochamber.stroke_m,
                "plant.twochamber.stroke_m / 2",
            ),
        }
    }

    /// Where `reference` leaves the stroke over the run, as the value and the allowed range of
    /// an error message (`None` inside it). Refused by validation unless
    /// `allow_out_of_stroke = true`; the CLI prints it as a warning then.
    pub fn out_of_stroke(&self, reference: &Reference) -> Option<(String, String)> {
        let (bound, key) = self.stroke_bound();
        let (lo, hi) = reference.position_range(self.duration_s);
        if lo >= -bound && hi <= bound {
            return None;
        }
        Some((
            format!(
                "a trajectory from {} m to {} m",
                vscpid_output::suggest::short_num(lo),
                vscpid_output::suggest::short_num(hi)
            ),
            format!(
                "positions inside the stroke, |x| <= {key} = {} m; set allow_out_of_stroke = \
                 true at the top of the scenario to run it anyway",
                vscpid_output::suggest::short_num(bound)
            ),
        ))
    }

    /// Validates and keeps what validation had to build: the reference (a CSV table is read
    /// once, here) and every controller.
    pub(crate) fn validated_parts(&self) -> Result<(Reference, Vec<ScenarioLaw>), ScenarioError> {
        let d = self.duration_s;
        if !(d.is_finite() && d > 0.0 && d <= 3600.0) {
            return Err(invalid("duration_s", d, "in (0, 3600]"));
        }
        finite("initial_position_m", self.initial_position_m)?;
        self.sample.validate(d)?;
        let r = self.sample.rate_hz;
        // The design model is checked after the cylinder it may be derived from, so that an
        // invalid cylinder is reported under its own keys.
        TwoChamberParams::try_new(self.plant.twochamber).map_err(|source| {
            ScenarioError::Param {
                section: "plant.twochamber".into(),
                source,
            }
        })?;
        PaperParams::try_new(self.plant.design_model().0).map_err(|source| {
            ScenarioError::Param {
                section: self.plant.design_model_section().into(),
                source,
            }
        })?;
        // The start must lie inside the model's stroke: outside it a run is not "diverged", it
        // never was a cylinder.
        let y0 = self.initial_position_m;
        let (bound, key) = self.stroke_bound();
        if y0.abs() > bound {
            return Err(invalid(
                "initial_position_m",
                y0,
                &format!("|y0| <= {key} = {bound} m (inside the stroke)"),
            ));
        }
        let u = &self.uncertainty;
        validate_uncertainty(u)?;
        match self.plant.model {
            PlantModelKind::Paper => {
                PaperParams::try_new(self.plant.paper_spec().scaled(u)).map_err(|source| {
                    ScenarioError::Param {
                        section: "uncertainty (scaled plant.paper)".into(),
                        source,
                    }
                })?;
            }
            PlantModelKind::Twochamber => {
                TwoChamberParams::try_new(self.plant.twochamber.scaled(u)).map_err(|source| {
                    ScenarioError::Param {
                        section: "uncertainty (scaled plant.twochamber)".into(),
                        source,
                    }
                })?;
            }
        }
        self.sensing.validate(r)?;
        if self.sensing.acceleration() == AccelerationSource::Pressures
            && self.plant.model != PlantModelKind::Twochamber
        {
            return Err(invalid(
                "sensing.acceleration",
                "\"pressures\"",
                "\"differentiate\" unless plant.model = \"twochamber\" (the paper model has no \
                 chamber pressures)",
            ));
        }
        if self.sample.mode == super::schema::SampleMode::Continuous
            && self.sensing != SensingSpec::default()
        {
            return Err(invalid(
                "sample.mode",
                "continuous",
                "\"sampled\" unless [sensing] is ideal without delay_samples or acceleration \
                 (the continuous reading measures ideally, at once)",
            ));
        }
        self.reference.validate_values(r)?;
        let reference = self.build_reference()?;
        if !self.allow_out_of_stroke {
            if let Some((value, allowed)) = self.out_of_stroke(&reference) {
                return Err(ScenarioError::Invalid {
                    path: "reference".into(),
                    value,
                    allowed,
                });
            }
        }
        for (i, dist) in self.disturbance.iter().enumerate() {
            dist.validate_values(i)?;
            // A load the controller's sampling cannot resolve (aliased): rejected, as for the
            // reference.
            let fast = match *dist {
                DisturbanceSpec::Sinusoid { frequency_hz, .. } => {
                    Some(("frequency_hz", frequency_hz))
                }
                DisturbanceSpec::Random { bandwidth_hz, .. } => {
                    Some(("bandwidth_hz", bandwidth_hz))
                }
                _ => None,
            };
            if let Some((key, f)) = fast.filter(|(_, f)| *f >= 0.5 * r) {
                return Err(invalid(
                    &format!("disturbance[{i}].{key}"),
                    f,
                    "< sample.rate_hz / 2 (the Nyquist rate of the controller's sampling)",
                ));
            }
            if let DisturbanceSpec::FrictionChange { factor, .. } = *dist {
                if self.plant.model == PlantModelKind::Twochamber {
                    let scaled = ParameterScaling {
                        coulomb_friction: u.coulomb_friction * factor,
                        ..*u
                    };
                    TwoChamberParams::try_new(self.plant.twochamber.scaled(&scaled)).map_err(
                        |source| ScenarioError::Param {
                            section: format!("disturbance[{i}] (scaled plant.twochamber)"),
                            source,
                        },
                    )?;
                }
            }
        }
        self.check_rest_load()?;
        self.controller.limits()?;
        if self.controllers.is_empty() {
            return Err(invalid(
                "controllers",
                "[]",
                "at least one [[controllers]] entry",
            ));
        }
        self.check_unique_names()?;
        // Parameters the chosen mode does not use are still checked: a NaN time constant is an
        // error even where `derivative = "measured_rate"` ignores it.
        for (i, c) in self.controllers.iter().enumerate() {
            let key = |f: &str| format!("controllers[{i}].{f}");
            match c {
                ControllerSpec::Pid(s) => {
                    pos(
                        &key("derivative_time_constant_s"),
                        s.derivative_time_constant_s,
                    )?;
                    pos(&key("tracking_time_s"), s.tracking_time_s)?;
                }
                ControllerSpec::Vspid(s) | ControllerSpec::Vscpid(s) => {
                    pos(&key("switching_width"), s.switching_width)?;
                }
                ControllerSpec::Smc(s) => pos(&key("switching_width"), s.switching_width)?,
            }
        }
        let laws = (0..self.controllers.len())
            .map(|i| self.build_law(i))
            .collect::<Result<Vec<_>, _>>()?;
        self.metrics.validate()?;
        Ok((reference, laws))
    }

    /// The two-chamber plant starts at rest holding the load at `t = 0` with the valve closed:
    /// a load beyond what the supply can hold would start it with chamber pressures outside
    /// `[pressure_floor_pa, supply_pressure_pa]` (361 MPa against a 7 MPa supply), a state no
    /// cylinder reaches.
    fn check_rest_load(&self) -> Result<(), ScenarioError> {
        if self.plant.model != PlantModelKind::Twochamber {
            return Ok(());
        }
        let Ok(params) = TwoChamberParams::try_new(self.plant.twochamber.scaled(&self.uncertainty))
        else {
            return Ok(());
        };
        let plant = vscpid_plant::TwoChamberModel::new(params);
        let y0 = self.initial_position_m;
        let (load, _) = self
            .build_disturbance()
            .evaluate(&crate::disturbance::LoadContext::default());
        let (p1, p2) = plant.rest_pressures_pa(y0, load);
        let spec = plant.params().spec();
        let inside = |p: f64| p >= spec.pressure_floor_pa && p <= spec.supply_pressure_pa;
        if inside(p1) && inside(p2) {
            return Ok(());
        }
        let (min_n, max_n) = plant.rest_load_range_n(y0);
        Err(ScenarioError::RestLoad {
            load_n: load,
            position_m: y0,
            cap_pressure_pa: p1,
            rod_pressure_pa: p2,
            floor_pa: spec.pressure_floor_pa,
            supply_pa: spec.supply_pressure_pa,
            min_n,
            max_n,
        })
    }
}
