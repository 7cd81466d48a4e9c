//! The built-in scenarios: the paper's static (Figures 3-4) and dynamic (Figures 5-6)
//! experiments with the eq. (23) plant and the eq. (24)-(25) gains.

use vscpid_plant::ParameterScaling;

use super::schema::{
    ControllerSection, ControllerSpec, MetricsSection, PidSpec, PlantSection, SampleSpec, Scenario,
    VsSpec,
};
use crate::disturbance::DisturbanceSpec;
use crate::error::ScenarioError;
use crate::reference::ReferenceSpec;
use crate::sensing::SensingSpec;

impl Default for Scenario {
    fn default() -> Self {
        builtin_static()
    }
}

/// The names accepted by [`builtin`].
pub fn builtin_names() -> &'static [&'static str] {
    &["paper-static", "paper-dynamic"]
}

/// A built-in scenario by name.
///
/// # Errors
/// [`ScenarioError::UnknownBuiltin`] listing the known names.
pub fn builtin(name: &str) -> Result<Scenario, ScenarioError> {
    match name {
        "paper-static" => Ok(builtin_static()),
        "paper-dynamic" => Ok(builtin_dynamic()),
        _ => Err(ScenarioError::UnknownBuiltin {
            name: name.to_string(),
            known: builtin_names().join(", "),
        }),
    }
}

fn paper_controllers() -> Vec<ControllerSpec> {
    vec![
        ControllerSpec::Pid(PidSpec::default()),
        ControllerSpec::Vspid(VsSpec {
            name: "VSPID".into(),
            ..VsSpec::default()
        }),
        ControllerSpec::Vscpid(VsSpec {
            name: "VSCPID".into(),
            ..VsSpec::default()
        }),
    ]
}

fn paper_load_step() -> Vec<DisturbanceSpec> {
    // 2000 N ≈ 15 % of ps*A1 = 13.7 kN, at 1 s, with a 1 ms rise so that FL' is resolved.
    vec![DisturbanceSpec::LoadStep {
        time_s: 1.0,
        force_n: 2000.0,
        ramp_s: 1e-3,
    }]
}

fn builtin_static() -> Scenario {
    Scenario {
        name: "paper-static".into(),
        description: "Figures 3-4: 20 mm set-point step at t = 0, 2000 N load step at 1 s, \
                      paper model with eq. (23) parameters"
            .into(),
        duration_s: 2.0,
        initial_position_m: 0.0,
        allow_out_of_stroke: false,
        sample: SampleSpec::default(),
        plant: PlantSection::default(),
        uncertainty: ParameterScaling::default(),
        sensing: SensingSpec::default(),
        reference: ReferenceSpec::Step {
            time_s: 0.0,
            initial_m: 0.0,
            height_m: 0.02,
        },
        disturbance: paper_load_step(),
        controller: ControllerSection::default(),
        controllers: paper_controllers(),
        metrics: MetricsSection::default(),
        base_dir: None,
    }
}

fn builtin_dynamic() -> Scenario {
    Scenario {
        name: "paper-dynamic".into(),
        description: "Figures 5-6: x1d = 0.05 sin(2πt) m, 2000 N load step at 1 s, \
                      paper model with eq. (23) parameters"
            .into(),
        reference: ReferenceSpec::Sinusoid {
            offset_m: 0.0,
            amplitude_m: 0.05,
            frequency_hz: 1.0,
            phase_rad: 0.0,
        },
        ..builtin_static()
    }
}
