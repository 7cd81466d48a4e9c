//! The plant part: the scenario's true plant, integrated over each communication step.
//!
//! At `fmi2DoStep(t, h)` the state is integrated from `t` to `t + h` with
//! `rk4_substeps_per_step` equal RK4 steps whose last one ends exactly at `t + h`
//! ([`vscpid_ode::integrate_rk4`]), under the spool command held over the step (zero-order hold)
//! and the load `FL + FL' (τ - t)` (first-order hold from the inputs `load_force_n` and
//! `load_force_rate_n_per_s`; with `FL' = 0`, the default, a zero-order hold). The outputs are
//! evaluated from the state and the current inputs when they are read (`Plant::outputs`).
//!
//! **The load alone determines the motion.** The state remembers the load it was integrated
//! to (`FL + FL' h` at the end of a step). When the input `load_force_n` differs from it, the
//! load has jumped, and the state takes the jump the plant's physics gives
//! ([`Plant::apply_load_jump`], as `vscpid run` does for an ideal load step): for the paper
//! model, whose third-order state `[y, y', y'']` carries `FL` inside `y''`, `y''` jumps by
//! `-ΔFL/M` at fixed `(y, y', pL)`, so that the load pressure — the physical state — is
//! continuous; the two-chamber model's pressures are states already (no jump). A master that
//! sets only the load force, held between communication points, therefore gets the motion of
//! that piecewise-constant load exactly (up to the integrator), without the rate input. A
//! difference within `1e-9` of the load's magnitude (the rounding of a master's own ramp
//! values) is taken as continuity, not as a jump.

use vscpid_ode::{integrate_rk4, OdeError, OdeSystem};
use vscpid_plant::{
    PaperModel, PaperParams, Plant, PlantInput, PlantOutputs, TwoChamberModel, TwoChamberParams,
};
use vscpid_sim::scenario::PlantModelKind;
use vscpid_sim::ScenarioError;

use crate::log::CallError;
use crate::variable::{Params, Value};
use crate::vars::plant_vr;

/// The plant with its held inputs over one communication step.
struct HeldInputs<'a, P> {
    plant: &'a P,
    input: PlantInput,
    start_s: f64,
}

impl<P: Plant<N>, const N: usize> OdeSystem<N> for HeldInputs<'_, P> {
    fn rhs(&self, t: f64, x: &[f64; N], dx: &mut [f64; N]) {
        let mut input = self.input;
        input.load_force_n += self.input.load_force_rate_n_per_s * (t - self.start_s);
        self.plant.derivatives(t, x, &input, dx);
    }
}

/// A plant and its state.
#[derive(Clone, Debug)]
pub(crate) struct State<P, const N: usize> {
    plant: P,
    x: [f64; N],
    /// The load (N) the state `x` is current with.
    load_n: f64,
}

/// `true` when `new` differs from `held` by more than rounding (see the module docs).
fn is_jump(held: f64, new: f64) -> bool {
    (new - held).abs() > 1e-9 * held.abs().max(new.abs())
}

impl<P: Plant<N>, const N: usize> State<P, N> {
    /// The state under the load `load_n` (after the jump from the load it is current with).
    fn at_load(&self, load_n: f64) -> [f64; N] {
        let mut x = self.x;
        if is_jump(self.load_n, load_n) {
            self.plant.apply_load_jump(&mut x, load_n - self.load_n);
        }
        x
    }

    fn step(
        &mut self,
        t: f64,
        h: f64,
        substeps: usize,
        input: &PlantInput,
    ) -> Result<(), CallError> {
        let sys = HeldInputs {
            plant: &self.plant,
            input: *input,
            start_s: t,
        };
        let mut x = self.at_load(input.load_force_n);
        match integrate_rk4(&sys, t, t + h, substeps, &mut x) {
            Ok(()) => {
                self.x = x;
                self.load_n = input.load_force_n + input.load_force_rate_n_per_s * h;
                Ok(())
            }
            Err(OdeError::NonFinite { time_s, component }) => {
                Err(CallError::discard(format!(
                "fmi2DoStep({t}, {h}): the {} plant's state `{}` is not finite at t = {time_s} s \
                 (spool_command_m = {}, load_force_n = {}); the step was not taken",
                self.plant.name(),
                self.plant.state_names().get(component).copied().unwrap_or("?"),
                input.spool_command_m,
                input.load_force_n
            )))
            }
            Err(e) => Err(CallError::error(format!("fmi2DoStep({t}, {h}): {e}"))),
        }
    }
}

/// The plant part's model.
#[derive(Clone, Debug)]
pub(crate) enum PlantCore {
    Paper(State<PaperModel, 3>),
    TwoChamber(State<TwoChamberModel, 6>),
}

/// The inputs as a `PlantInput` from `(vr, value)` pairs.
pub(crate) fn plant_input(get: impl Fn(u32) -> f64) -> PlantInput {
    PlantInput {
        spool_command_m: get(plant_vr::SPOOL_COMMAND),
        load_force_n: get(plant_vr::LOAD_FORCE),
        load_force_rate_n_per_s: get(plant_vr::LOAD_FORCE_RATE),
    }
}

impl PlantCore {
    /// The plant of `p`, at rest at `initial_position_m` holding the input load.
    ///
    /// # Errors
    /// The scenario's validation error for the plant section (key path, value, range).
    pub(crate) fn build(p: &Params, input: &PlantInput) -> Result<Self, ScenarioError> {
        let s = &p.scenario;
        let y0 = s.initial_position_m;
        if !y0.is_finite() {
            return Err(ScenarioError::Invalid {
                path: "initial_position_m".into(),
                value: y0.to_string(),
                allowed: "finite".into(),
            });
        }
        Ok(match s.plant.model {
            PlantModelKind::Paper => {
                let params = PaperParams::try_new(s.plant.paper_spec()).map_err(|source| {
                    ScenarioError::Param {
                        section: "plant.paper".into(),
                        source,
                    }
                })?;
                let plant = PaperModel::new(params);
                let x = plant.rest_state(y0, input.load_force_n);
                Self::Paper(State {
                    plant,
                    x,
                    load_n: input.load_force_n,
                })
            }
            PlantModelKind::Twochamber => {
                let params = TwoChamberParams::try_new(s.plant.twochamber).map_err(|source| {
                    ScenarioError::Param {
                        section: "plant.twochamber".into(),
                        source,
                    }
                })?;
                let plant = TwoChamberModel::new(params);
                let x = plant.rest_state(y0, input.load_force_n);
                Self::TwoChamber(State {
                    plant,
                    x,
                    load_n: input.load_force_n,
                })
            }
        })
    }

    /// Integrates from `t` to `t + h`; on failure the state is unchanged.
    pub(crate) fn step(
        &mut self,
        t: f64,
        h: f64,
        substeps: usize,
        input: &PlantInput,
    ) -> Result<(), CallError> {
        match self {
            Self::Paper(s) => s.step(t, h, substeps, input),
            Self::TwoChamber(s) => s.step(t, h, substeps, input),
        }
    }

    /// The outputs under the current inputs (a load changed since the last step counts as
    /// its jump).
    pub(crate) fn outputs(&self, input: &PlantInput) -> PlantOutputs {
        match self {
            Self::Paper(s) => s.plant.outputs(&s.at_load(input.load_force_n), input),
            Self::TwoChamber(s) => s.plant.outputs(&s.at_load(input.load_force_n), input),
        }
    }

    /// The state vector followed by the load it is current with.
    pub(crate) fn state(&self) -> Vec<f64> {
        match self {
            Self::Paper(s) => s.x.iter().copied().chain([s.load_n]).collect(),
            Self::TwoChamber(s) => s.x.iter().copied().chain([s.load_n]).collect(),
        }
    }

    /// Replaces the state vector and its load (as [`PlantCore::state`] gives them; `false` if
    /// the length is wrong).
    pub(crate) fn set_state(&mut self, x: &[f64]) -> bool {
        fn set<P, const N: usize>(s: &mut State<P, N>, x: &[f64]) -> bool {
            let Some((load, state)) = x.split_last() else {
                return false;
            };
            if state.len() != N {
                return false;
            }
            s.x.copy_from_slice(state);
            s.load_n = *load;
            true
        }
        match self {
            Self::Paper(s) => set(s, x),
            Self::TwoChamber(s) => set(s, x),
        }
    }
}

/// The value of plant output `vr`.
pub(crate) fn output_value(o: &PlantOutputs, vr: u32) -> Option<Value> {
    use plant_vr::*;
    Some(Value::Real(match vr {
        POSITION => o.position_m,
        VELOCITY => o.velocity_m_s,
        ACCELERATION => o.acceleration_m_s2,
        LOAD_PRESSURE => o.load_pressure_pa,
        P1 => o.cap_pressure_pa.unwrap_or(f64::NAN),
        P2 => o.rod_pressure_pa.unwrap_or(f64::NAN),
        SPOOL_POSITION => o.spool_position_m,
        _ => return None,
    }))
}
