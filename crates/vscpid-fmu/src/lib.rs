//! # vscpid-fmu
//!
//! FMI 2.0 Co-Simulation FMUs of vscpid: the scenario's plant, one of its controllers, or the
//! whole closed loop, from **one generic shared library** configured by the FMU's
//! `resources/` (the scenario, the part and the controller; see [`config`]).
//!
//! * [`FmuConfig`]: what an FMU is; [`FmuConfig::model_description`] is its
//!   `modelDescription.xml`, [`FmuConfig::resource_files`] its `resources/`;
//! * [`Instance`]: one instance as safe Rust (the state machine, variables, steps, state
//!   snapshots); the C API (`fmi2Instantiate`, `fmi2DoStep`, …, in the private `ffi` module,
//!   the only place with `unsafe`) is a thin layer over it;
//! * [`vars`]: the variables and their stable value references; [`units`]: their units.
//!
//! What a communication step does for each part: [`plant`] (RK4 substeps landing on the step's
//! end), [`controller`] (one law update with `dt = h`), [`looped`] (the library's stepper,
//! whole controller samples). `docs/fmu.md` is the user's guide.
//!
//! ```
//! use vscpid_fmu::{FmuConfig, Instance, Part};
//! use vscpid_fmu::variable::Value;
//!
//! let scenario = vscpid_sim::builtin("paper-static")?;
//! let config = FmuConfig::new(&scenario, Part::Plant, None)?;
//! assert!(config.model_description().contains("fmiVersion=\"2.0\""));
//! let mut fmu = Instance::new(config);
//! fmu.enter_initialization()?;
//! fmu.exit_initialization()?;
//! fmu.set(1, Value::Real(1e-4))?; // spool_command_m: 0.1 mm open, extending
//! for k in 0..100 {
//!     fmu.do_step(k as f64 * 1e-4, 1e-4)?;
//! }
//! let Value::Real(v) = fmu.get(12, "Real")? else { unreachable!() }; // velocity_m_s
//! assert!(v > 0.0);
//! # Ok::<(), Box<dyn std::error::Error>>(())
//! ```

pub mod config;
pub mod controller;
mod ffi;
pub mod instance;
pub mod log;
pub mod looped;
pub mod package;
pub mod plant;
pub mod units;
pub mod variable;
pub mod vars;
mod xml;

pub use config::{path_from_uri, FmuConfig, FmuError, Part};
pub use instance::{Instance, Mode};
pub use log::{CallError, Status};

impl FmuConfig {
    /// The variables of this FMU at their start values.
    pub fn variables(&self) -> vars::VarTable {
        vars::VarTable::new(self, &self.initial_params())
    }

    /// `modelDescription.xml`.
    pub fn model_description(&self) -> String {
        xml::render(self, &self.variables())
    }
}

/// The `modelDescription.xml` of `part` of `scenario` (`controller`: a controller's display
/// name for the controller and loop parts, `None` for the default; see [`FmuConfig::new`]).
///
/// # Errors
/// As [`FmuConfig::new`].
pub fn model_description(
    scenario: &vscpid_sim::Scenario,
    part: Part,
    controller: Option<&str>,
) -> Result<String, FmuError> {
    Ok(FmuConfig::new(scenario, part, controller)?.model_description())
}
