//! The loop part: the whole scenario (reference, disturbance, sensing, plant and one
//! controller) advanced by the library's stepper, [`vscpid_sim::ScenarioSimulation`].
//!
//! After initialization the outputs are the record of sample 0; `fmi2DoStep(t, h)` takes the
//! samples up to `t + h`, which must be a sample instant (`h` a multiple of the scenario's sample
//! period), and the outputs are that sample's record: the row of `vscpid run`'s CSV at `t + h`.

use std::sync::Arc;

use vscpid_sim::observer::{ColumnUnit, SampleRecord, TABLE_COLUMNS};
use vscpid_sim::SimError;
use vscpid_sim::{PreparedScenario, ScenarioSimulation};

use crate::log::CallError;
use crate::variable::{Causality, Value, VarType, Variability, Variable};

/// The value reference of the first loop output (`time_s`).
pub const FIRST_OUTPUT_VR: u32 = 101;

/// The loop part's outputs: the columns of `vscpid run`'s CSV ([`TABLE_COLUMNS`]), value
/// references 101, 102, …, the controller's output and its terms in `unit`.
pub(crate) fn io(unit: &'static str) -> Vec<Variable> {
    TABLE_COLUMNS
        .iter()
        .zip(FIRST_OUTPUT_VR..)
        .map(|(c, vr)| Variable {
            vr,
            name: c.name.into(),
            description: c.description.into(),
            ty: VarType::Real {
                unit: match c.unit {
                    ColumnUnit::Si(u) => u,
                    ColumnUnit::ControllerOutput => unit,
                },
            },
            causality: Causality::Output,
            variability: Variability::Discrete,
            start: None,
            depends_on: Vec::new(),
        })
        .collect()
}

/// The value of column `index` of `r` (the order of [`TABLE_COLUMNS`]; `NaN` pressures for a
/// plant without chambers).
fn column(r: &SampleRecord, index: usize) -> Option<f64> {
    let values = r.values();
    let pressures = r.pressures().unwrap_or([f64::NAN; 2]);
    values.iter().chain(&pressures).nth(index).copied()
}

/// A running loop: the stepper and the record of the last sample taken.
#[derive(Clone, Debug)]
pub(crate) struct LoopCore {
    sim: ScenarioSimulation<Arc<PreparedScenario>>,
    last: SampleRecord,
}

fn sim_error(e: SimError) -> CallError {
    CallError::error(e.to_string())
}

impl LoopCore {
    /// Controller `index` of `prepared`, with sample 0 taken.
    pub(crate) fn new(prepared: Arc<PreparedScenario>, index: usize) -> Result<Self, CallError> {
        let mut sim = ScenarioSimulation::new(prepared, index).map_err(sim_error)?;
        let last = sim.step().map_err(sim_error)?;
        Ok(Self { sim, last })
    }

    /// The number of samples taken.
    pub(crate) fn samples_taken(&self) -> u64 {
        self.sim.next_sample()
    }

    /// The sample period (s).
    fn period_s(&self) -> f64 {
        self.sim.prepared().run_config().sample_period_s()
    }

    /// Takes samples until `samples_taken() == n` (replaying a serialized state).
    pub(crate) fn advance_to(&mut self, n: u64) -> Result<(), CallError> {
        while self.sim.next_sample() < n {
            self.last = self.sim.step().map_err(sim_error)?;
        }
        Ok(())
    }

    /// `fmi2DoStep(t, h)`.
    pub(crate) fn step(&mut self, t: f64, h: f64) -> Result<(), CallError> {
        let ts = self.period_s();
        let here = self.last.step;
        let tol = 1e-6 * ts;
        if (t - self.last.time_s).abs() > tol {
            return Err(CallError::error(format!(
                "fmi2DoStep: currentCommunicationPoint = {t} s is not the loop's time {} s \
                 (sample {here})",
                self.last.time_s
            )));
        }
        let end = t + h;
        let target = (end / ts).round();
        if !(h > 0.0 && (end - target * ts).abs() <= tol && target > here as f64) {
            return Err(CallError::error(format!(
                "fmi2DoStep: communicationStepSize = {h} s must be a positive multiple of the \
                 scenario's sample period {ts} s (sample.rate_hz = {}): the loop advances whole \
                 controller samples",
                1.0 / ts
            )));
        }
        let target = target as u64;
        let last = self.sim.last_sample();
        if target > last {
            return Err(CallError::discard(format!(
                "fmi2DoStep: t + h = {end} s is past the scenario's last sample {} s \
                 (duration_s; set a stopTime in fmi2SetupExperiment to run longer)",
                last as f64 * ts
            )));
        }
        let saved = self.clone();
        match self.advance_to(target + 1) {
            Ok(()) => Ok(()),
            Err(e) => {
                // The step is not taken: the instance keeps the state before it (the master may
                // roll back further or stop; `fmi2Terminated` is then reported true).
                *self = saved;
                Err(CallError::discard(format!(
                    "fmi2DoStep({t}, {h}): {}; the step was not taken",
                    e.message
                )))
            }
        }
    }

    pub(crate) fn output_value(&self, vr: u32) -> Option<Value> {
        let i = vr.checked_sub(FIRST_OUTPUT_VR)? as usize;
        column(&self.last, i).map(Value::Real)
    }
}
