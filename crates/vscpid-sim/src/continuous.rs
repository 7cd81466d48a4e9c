//! The continuous-time reading of the loop: the control law inside the ODE right-hand side.
//!
//! The paper simulated "within MATLAB"; the common way is a controller evaluated inside the ODE
//! function handed to an adaptive solver (`ode45`). [`run_continuous`] does that with
//! [`vscpid_ode::integrate_dopri5`]: at every stage of every step, the plant outputs at the stage
//! state are measured ideally, the reference is evaluated at the stage time, and the law gives the
//! spool command used in that stage's derivative. There is no zero-order hold.
//!
//! **Output grid.** Records ([`SampleRecord`]) are taken on the fixed grid `t_k = k/rate_hz` of the
//! [`RunConfig`], so metrics and observers are those of a sampled run. The solver is restarted at
//! each `t_k` (and at each ideal load step, where the plant's
//! [`Plant::apply_load_jump`] is applied as in the sampled loop).
//!
//! **Controller state.** A law is `update(signals, dt)` with internal state (PID integral,
//! derivative filters, SMC memory). Inside `(t_k, t_{k+1})` each stage evaluates a *copy* of the
//! law as it was after the record at `t_k`, with `dt = Ts` of the output grid; the law itself
//! (its state) is advanced once per output instant by the record's `update`. So the stateless
//! part of a law (the PD part with measured rates, the switching term, every term of the paper's
//! PID with `Ki = 0`) is continuous, and the state is a sampled-data state on the output grid (its
//! contribution inside an interval is `O(Ts)`). With the paper's gains and measured rates, PID,
//! VSPID and VSCPID have no state, and this is the fully continuous reading.
//!
//! **Switching laws.** With `sign(s)` the right-hand side is discontinuous on `s = 0`; the error
//! estimate of a step across the surface does not shrink with the step, so the step control
//! rejects and shrinks steps there until the budget or the step-size floor is hit (see
//! `docs/scenarios.md` for what is measured); boundary-layer switching functions are smooth.

use vscpid_control::{ControlLaw, TrackingSignals};
use vscpid_ode::{integrate_dopri5, Dopri5Config, OdeError, OdeSystem};
use vscpid_plant::{Plant, PlantInput};

use crate::disturbance::{Disturbance, LoadContext};
use crate::error::SimError;
use crate::observer::{Observer, SampleRecord};
use crate::reference::Reference;
use crate::run_config::{check_loop, PlantPhase, RunConfig, RunStats};
use crate::sensing::Sensing;

/// The plant, the reference, the load and a copy of the law: the closed loop as one ODE.
struct LawInside<'a, P, C> {
    plant: &'a P,
    reference: &'a Reference,
    disturbance: &'a Disturbance,
    law: &'a C,
    ts: f64,
    spool_m_per_unit: f64,
    /// The disturbance is evaluated at `min(t, cap)` (left limit before an ideal step).
    load_time_cap_s: f64,
}

impl<P, C, const N: usize> OdeSystem<N> for LawInside<'_, P, C>
where
    P: Plant<N>,
    C: ControlLaw<f64> + Clone,
{
    fn rhs(&self, t: f64, x: &[f64; N], dx: &mut [f64; N]) {
        let input = closed_loop_input(
            self.plant,
            self.reference,
            self.disturbance,
            &mut self.law.clone(),
            self.ts,
            self.spool_m_per_unit,
            t,
            self.load_time_cap_s,
            x,
        )
        .0;
        self.plant.derivatives(t, x, &input, dx);
    }
}

/// The load at `t`, the plant outputs, the law's output and the resulting input.
#[allow(clippy::too_many_arguments)]
fn closed_loop_input<P, C, const N: usize>(
    plant: &P,
    reference: &Reference,
    disturbance: &Disturbance,
    law: &mut C,
    ts: f64,
    spool_m_per_unit: f64,
    t: f64,
    cap: f64,
    x: &[f64; N],
) -> (PlantInput, SampleRecord)
where
    P: Plant<N>,
    C: ControlLaw<f64>,
{
    let mut ctx = LoadContext {
        time_s: t.min(cap),
        ..LoadContext::default()
    };
    let zero = PlantInput::default();
    if disturbance.needs_motion() {
        let o = plant.outputs(x, &zero);
        ctx.velocity_m_s = o.velocity_m_s;
        ctx.acceleration_m_s2 = o.acceleration_m_s2;
    }
    let (f, df) = disturbance.evaluate(&ctx);
    let mut input = PlantInput {
        spool_command_m: 0.0,
        load_force_n: f,
        load_force_rate_n_per_s: df,
    };
    // The outputs before the spool is known (the paper model's `pL` depends on the direction,
    // the position, velocity and acceleration do not).
    let truth = plant.outputs(x, &input);
    let measured = Sensing::Ideal.measure(&truth);
    let r = reference.sample(t);
    let signals = TrackingSignals {
        reference_position: r.position_m,
        reference_velocity: r.velocity_m_s,
        reference_acceleration: r.acceleration_m_s2,
        reference_jerk: r.jerk_m_s3,
        position: measured.position_m,
        velocity: measured.velocity_m_s,
        acceleration: measured.acceleration_m_s2,
    };
    let out = law.update(&signals, ts);
    input.spool_command_m = out.u * spool_m_per_unit;
    let truth = plant.outputs(x, &input);
    let record = SampleRecord {
        step: 0,
        time_s: t,
        reference: r,
        plant: truth,
        measured,
        control: out,
        spool_command_m: input.spool_command_m,
        load_force_n: f,
    };
    (input, record)
}

/// Solver settings of the continuous reading (`[sample] mode = "continuous"`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct ContinuousConfig {
    /// DOPRI5 relative tolerance.
    pub rtol: f64,
    /// DOPRI5 absolute tolerance (state units).
    pub atol: f64,
    /// Largest solver step (s).
    pub max_step_s: f64,
    /// Budget of attempted steps per output interval.
    pub max_steps_per_interval: usize,
}

impl Default for ContinuousConfig {
    fn default() -> Self {
        Self {
            rtol: 1e-8,
            atol: 1e-12,
            max_step_s: f64::INFINITY,
            max_steps_per_interval: 100_000,
        }
    }
}

/// Runs the loop in the continuous reading (module docs) from `x0`, recording on the output grid
/// of `config` (`substeps` is not used), with ideal sensing.
///
/// # Errors
/// [`SimError::InvalidConfig`] for a bad `config` or `solver` setting, [`SimError::NonFinite`]
/// when the state blows up, [`SimError::Ode`] when the solver gives up (step-size underflow or
/// the step budget, e.g. on a `sign(s)` switching surface).
#[allow(clippy::too_many_arguments)]
pub fn run_continuous<P, C, const N: usize>(
    plants: &[PlantPhase<P>],
    x0: [f64; N],
    reference: &Reference,
    disturbance: &Disturbance,
    controller: &mut C,
    config: &RunConfig,
    solver: &ContinuousConfig,
    observers: &mut [&mut dyn Observer],
) -> Result<RunStats, SimError>
where
    P: Plant<N>,
    C: ControlLaw<f64> + Clone,
{
    check_loop(plants.len(), config)?;
    let cfg = Dopri5Config::try_new(
        solver.rtol,
        solver.atol,
        0.0,
        solver.max_step_s,
        solver.max_steps_per_interval,
    )
    .map_err(SimError::Ode)?;
    let ts = config.sample_period_s();
    let unit = config.output_unit.spool_m_per_unit();
    let last = config.last_sample();
    let eps = 1e-9 * ts;
    let mut x = x0;
    let mut stats = RunStats::default();
    let mut phase = 0;
    for k in 0..=last {
        let t = k as f64 * ts;
        if k > 0 {
            let plant = &plants[phase].plant;
            let t_prev = (k - 1) as f64 * ts;
            let mut a = t_prev;
            let mut after = if t_prev > 0.0 { t_prev + eps } else { t_prev };
            loop {
                let jump = disturbance.next_jump(after, t + eps);
                let (b, cap) = match jump {
                    Some((tj, _)) if t - tj <= eps => (t, f64::from_bits(tj.to_bits() - 1)),
                    Some((tj, _)) => (tj, f64::from_bits(tj.to_bits() - 1)),
                    None => (t, f64::INFINITY),
                };
                if b > a {
                    let sys = LawInside {
                        plant,
                        reference,
                        disturbance,
                        law: &*controller,
                        ts,
                        spool_m_per_unit: unit,
                        load_time_cap_s: cap,
                    };
                    let s = integrate_dopri5(&sys, a, b, &mut x, &cfg).map_err(|e| match e {
                        OdeError::NonFinite { time_s, component } => SimError::NonFinite {
                            plant: plant.name(),
                            state: plant.state_names().get(component).copied().unwrap_or("?"),
                            time_s,
                        },
                        other => SimError::Ode(other),
                    })?;
                    stats.rhs_evaluations += s.rhs_evals as u64;
                }
                match jump {
                    Some((tj, delta)) => {
                        plant.apply_load_jump(&mut x, delta);
                        a = b;
                        after = tj;
                        if b >= t {
                            break;
                        }
                    }
                    None => break,
                }
            }
        }
        while phase + 1 < plants.len() && plants[phase + 1].start_s <= t + eps {
            phase += 1;
        }
        let (_, mut record) = closed_loop_input(
            &plants[phase].plant,
            reference,
            disturbance,
            controller,
            ts,
            unit,
            t,
            f64::INFINITY,
            &x,
        );
        record.step = k;
        if record.control.fault != vscpid_control::Fault::None {
            stats.controller_faults += 1;
        }
        if record.control.saturated {
            stats.control_at_limit_samples += 1;
        }
        stats.max_abs_spool_command_m = stats
            .max_abs_spool_command_m
            .max(record.spool_command_m.abs());
        stats.samples += 1;
        stats.final_time_s = t;
        for o in observers.iter_mut() {
            o.on_sample(&record);
        }
    }
    for o in observers.iter_mut() {
        o.finish();
    }
    Ok(stats)
}
