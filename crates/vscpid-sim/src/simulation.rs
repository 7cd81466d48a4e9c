//! One closed loop, advanced one controller sample at a time: [`Simulation`].
//!
//! [`Simulation::step`] takes the next sample `k` (see [`crate::runner`] for the timing):
//! 1. for `k > 0`, the plant is integrated from `t_{k-1}` to `t_k = k*Ts` with `substeps` RK4
//!    steps under the spool command held since `t_{k-1}` (zero-order hold) and the load evaluated
//!    continuously inside the right-hand side;
//! 2. the plant schedule advances to the phase active at `t_k`; the true outputs are read, the
//!    reference is evaluated, the sensor measures (with `acceleration = "pressures"` the
//!    acceleration is then estimated from the measured pressures: [`LoopOptions`]), the
//!    controller computes `u_k`, and the spool command `xv_k = u_k * spool_m_per_unit` is held
//!    from `t_k`; with a delay of `d` samples ([`LoopOptions::delay_samples`]) the command held
//!    from `t_k` is `xv_{k-d}` instead (0, the valve closed, for `k < d`);
//! 3. the [`SampleRecord`] of `t_k` is returned.
//!
//! After the record of `t_k` is returned, [`Simulation::state`] is the plant state at `t_k`.
//! [`crate::runner::run`] is a loop over `step`, so a stepped loop and a run give the same bits.
//! Nothing is allocated by `step`.

use vscpid_control::{ControlLaw, ControlOutput, Fault, TrackingSignals};
use vscpid_ode::{integrate_rk4, OdeError, OdeSystem};
use vscpid_plant::{Plant, PlantInput, PlantOutputs};

use crate::disturbance::{Disturbance, LoadContext};
use crate::error::SimError;
use crate::observer::SampleRecord;
use crate::reference::{Reference, ReferenceSample};
use crate::run_config::{check_loop, PlantPhase, RunConfig, RunStats};
use crate::sensing::{PressureAcceleration, Sensing};

/// What a loop does around its sensor and controller (a scenario's `[sensing]` options).
///
/// The default (no delay, the sensor's acceleration) is the plain sampled-data loop.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct LoopOptions {
    /// Whole samples between a controller output and its application: the output computed at
    /// sample `k` is held from sample `k + delay_samples` on; before the first output arrives
    /// the applied spool command is 0 (valve closed).
    pub delay_samples: u32,
    /// When set, the acceleration given to the controller (and recorded as measured) is this
    /// design model's estimate from the measured pressures, velocity and position.
    pub pressure_acceleration: Option<PressureAcceleration>,
}

/// The spool commands computed but not yet applied: a ring of `d` commands (m), all 0 at the
/// start (the valve closed until the first output arrives).
#[derive(Clone, Debug)]
struct SpoolDelay {
    ring: Box<[f64]>,
    next: usize,
}

impl SpoolDelay {
    fn new(samples: u32) -> Option<Self> {
        (samples > 0).then(|| Self {
            ring: vec![0.0; samples as usize].into_boxed_slice(),
            next: 0,
        })
    }

    /// Stores the command computed now and returns the one computed `d` samples ago.
    #[inline]
    fn push(&mut self, spool_m: f64) -> f64 {
        let applied = std::mem::replace(&mut self.ring[self.next], spool_m);
        self.next += 1;
        if self.next == self.ring.len() {
            self.next = 0;
        }
        applied
    }
}

/// Where the load force comes from.
#[derive(Clone, Copy)]
enum Load<'a> {
    /// The scenario's disturbance, evaluated continuously.
    Disturbance(&'a Disturbance),
    /// A force (N) held constant by the caller, with zero rate.
    Held(f64),
}

/// The plant with the held spool command and the load: the ODE the integrator sees.
struct HeldInput<'a, P> {
    plant: &'a P,
    spool_m: f64,
    load: Load<'a>,
    /// The disturbance is evaluated at `min(t, load_time_cap_s)`: on a segment that ends at an
    /// ideal load step, the float before the step's instant (the load's left limit).
    load_time_cap_s: f64,
    /// The segment's end: a kink of the load there (a ramp's start or end) is taken from the
    /// left by the last RK4 stage (`LoadContext::segment_end_s`).
    segment_end_s: f64,
}

/// The largest float below `t` (for `t > 0`, finite).
fn prev_float(t: f64) -> f64 {
    f64::from_bits(t.to_bits() - 1)
}

impl<P, const N: usize> OdeSystem<N> for HeldInput<'_, P>
where
    P: Plant<N>,
{
    #[inline(always)]
    fn rhs(&self, t: f64, x: &[f64; N], dx: &mut [f64; N]) {
        let mut input = PlantInput {
            spool_command_m: self.spool_m,
            ..PlantInput::default()
        };
        match self.load {
            Load::Disturbance(disturbance) => {
                let mut ctx = LoadContext {
                    time_s: t.min(self.load_time_cap_s),
                    segment_end_s: self.segment_end_s,
                    ..LoadContext::default()
                };
                if disturbance.needs_motion() {
                    let o = self.plant.outputs(x, &input);
                    ctx.velocity_m_s = o.velocity_m_s;
                    ctx.acceleration_m_s2 = o.acceleration_m_s2;
                }
                let (f, df) = disturbance.evaluate(&ctx);
                input.load_force_n = f;
                input.load_force_rate_n_per_s = df;
            }
            Load::Held(f) => input.load_force_n = f,
        }
        self.plant.derivatives(t, x, &input, dx);
    }
}

/// What a loop is made of and does not change: the plant schedule, the reference and the load.
pub(crate) struct Env<'a, P> {
    pub(crate) plants: &'a [PlantPhase<P>],
    pub(crate) reference: &'a Reference,
    pub(crate) disturbance: &'a Disturbance,
}

impl<P> Clone for Env<'_, P> {
    fn clone(&self) -> Self {
        *self
    }
}

impl<P> Copy for Env<'_, P> {}

/// A sample sensed, before the controller's update ([`LoopCore::sense`]): the measurement
/// (kept for the record) and what the controller is given.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Sensed {
    pub(crate) measured: crate::sensing::Measured,
    pub(crate) signals: TrackingSignals<f64>,
}

/// The state of one loop (everything that changes), apart from what it runs on ([`Env`]).
#[derive(Clone, Debug)]
pub(crate) struct LoopCore<C, const N: usize> {
    config: RunConfig,
    spool_m_per_unit: f64,
    ts: f64,
    last: u64,
    sensing: Sensing,
    controller: C,
    x: [f64; N],
    held: PlantInput,
    stats: RunStats,
    phase: usize,
    next: u64,
    finished: bool,
    failed: bool,
    load_override: Option<f64>,
    reference_override: Option<ReferenceSample>,
    delay: Option<SpoolDelay>,
    pressure_acceleration: Option<PressureAcceleration>,
}

impl<C, const N: usize> LoopCore<C, N>
where
    C: ControlLaw<f64>,
{
    pub(crate) fn new(
        plants_len: usize,
        x0: [f64; N],
        sensing: Sensing,
        controller: C,
        config: RunConfig,
        options: LoopOptions,
    ) -> Result<Self, SimError> {
        check_loop(plants_len, &config)?;
        Ok(Self {
            config,
            spool_m_per_unit: config.output_unit.spool_m_per_unit(),
            ts: config.sample_period_s(),
            last: config.last_sample(),
            sensing,
            controller,
            x: x0,
            held: PlantInput::default(),
            stats: RunStats::default(),
            phase: 0,
            next: 0,
            finished: false,
            failed: false,
            load_override: None,
            reference_override: None,
            delay: SpoolDelay::new(options.delay_samples),
            pressure_acceleration: options.pressure_acceleration,
        })
    }

    pub(crate) fn step<P: Plant<N>>(&mut self, env: Env<'_, P>) -> Result<SampleRecord, SimError> {
        if self.finished || self.failed {
            return Err(SimError::Finished {
                final_time_s: self.stats.final_time_s,
            });
        }
        let ts = self.ts;
        let k = self.next;
        let load = match self.load_override {
            Some(f) => Load::Held(f),
            None => Load::Disturbance(env.disturbance),
        };
        if k > 0 {
            let plant = &env.plants[self.phase].plant;
            let t_prev = (k - 1) as f64 * ts;
            let t = k as f64 * ts;
            if let Err(e) = self.integrate_interval(plant, load, t_prev, t) {
                self.failed = true;
                return Err(match e {
                    OdeError::NonFinite { time_s, component } => SimError::NonFinite {
                        plant: plant.name(),
                        state: plant.state_names().get(component).copied().unwrap_or("?"),
                        time_s,
                    },
                    other => SimError::Ode(other),
                });
            }
        }
        Ok(self.take_sample(env, load))
    }

    /// The part of [`LoopCore::step`] after the integration: plant schedule, reference, load,
    /// outputs, then [`LoopCore::finish_sample`]: the record of sample `self.next`.
    fn take_sample<P: Plant<N>>(&mut self, env: Env<'_, P>, load: Load<'_>) -> SampleRecord {
        let ts = self.ts;
        let k = self.next;
        let t = k as f64 * ts;
        while self.phase + 1 < env.plants.len()
            && env.plants[self.phase + 1].start_s <= t + 1e-9 * ts
        {
            self.phase += 1;
        }
        let plant = &env.plants[self.phase].plant;
        let reference_sample = match self.reference_override {
            Some(r) => r,
            None => env.reference.sample(t),
        };
        let (f, df) = match load {
            Load::Disturbance(disturbance) => {
                let mut ctx = LoadContext {
                    time_s: t,
                    ..LoadContext::default()
                };
                if disturbance.needs_motion() {
                    let o = plant.outputs(&self.x, &self.held);
                    ctx.velocity_m_s = o.velocity_m_s;
                    ctx.acceleration_m_s2 = o.acceleration_m_s2;
                }
                disturbance.evaluate(&ctx)
            }
            Load::Held(f) => (f, 0.0),
        };
        // The held input under the new load (`finish_sample` stores it).
        let input = PlantInput {
            load_force_n: f,
            load_force_rate_n_per_s: df,
            ..self.held
        };
        let truth = plant.outputs(&self.x, &input);
        self.finish_sample(&reference_sample, (f, df), &truth)
    }

    /// The rest of a sample once the load `(FL, FL')` at `t_k` and the true outputs `truth`
    /// (`Plant::outputs` at the state, under the held spool command and that load) are known:
    /// sensing ([`LoopCore::sense`]), controller, then counters and record
    /// ([`LoopCore::complete`]).
    fn finish_sample(
        &mut self,
        reference_sample: &ReferenceSample,
        load: (f64, f64),
        truth: &PlantOutputs,
    ) -> SampleRecord {
        let sensed = self.sense(reference_sample, load, truth);
        let out: ControlOutput<f64> = self.controller.update(&sensed.signals, self.ts);
        self.complete(reference_sample, load.0, truth, &sensed.measured, out)
    }

    /// The first part of [`LoopCore::finish_sample`]: the held load, the measurement and the
    /// controller's signals.
    #[inline]
    fn sense(
        &mut self,
        reference_sample: &ReferenceSample,
        (f, df): (f64, f64),
        truth: &PlantOutputs,
    ) -> Sensed {
        self.held.load_force_n = f;
        self.held.load_force_rate_n_per_s = df;
        let mut measured = self.sensing.measure(truth);
        if let Some(model) = &self.pressure_acceleration {
            measured.acceleration_m_s2 = model.of_measured(&measured);
        }
        let signals = TrackingSignals {
            reference_position: reference_sample.position_m,
            reference_velocity: reference_sample.velocity_m_s,
            reference_acceleration: reference_sample.acceleration_m_s2,
            reference_jerk: reference_sample.jerk_m_s3,
            position: measured.position_m,
            velocity: measured.velocity_m_s,
            acceleration: measured.acceleration_m_s2,
        };
        Sensed { measured, signals }
    }

    /// The last part of [`LoopCore::finish_sample`] once the controller has given `out` for the
    /// sensed signals: the held spool command, counters, the record (of the sample's reference,
    /// load force, true outputs and measurement).
    #[inline]
    pub(crate) fn complete(
        &mut self,
        reference: &ReferenceSample,
        load_force_n: f64,
        truth: &PlantOutputs,
        measured: &crate::sensing::Measured,
        out: ControlOutput<f64>,
    ) -> SampleRecord {
        let (k, t, spool) = self.advance(&out);
        SampleRecord {
            step: k,
            time_s: t,
            reference: *reference,
            plant: *truth,
            measured: *measured,
            control: out,
            spool_command_m: spool,
            load_force_n,
        }
    }

    /// The part of [`LoopCore::complete`] that changes the loop: counters, the held spool
    /// command, the next sample; returns the sample's index, instant and the spool command (m)
    /// applied from this sample on (the one computed `delay_samples` samples ago).
    #[inline]
    fn advance(&mut self, out: &ControlOutput<f64>) -> (u64, f64, f64) {
        let k = self.next;
        let t = k as f64 * self.ts;
        if out.fault != Fault::None {
            self.stats.controller_faults += 1;
        }
        if out.saturated {
            self.stats.control_at_limit_samples += 1;
        }
        let mut spool = out.u * self.spool_m_per_unit;
        if let Some(delay) = &mut self.delay {
            spool = delay.push(spool);
        }
        self.stats.max_abs_spool_command_m = self.stats.max_abs_spool_command_m.max(spool.abs());
        self.held.spool_command_m = spool;
        self.stats.samples += 1;
        self.stats.final_time_s = t;
        self.next = k + 1;
        if k == self.last {
            self.finished = true;
        }
        (k, t, spool)
    }

    /// For a lockstep batch ([`crate::batch`]): the plant state `x` at the next sample instant,
    /// integrated by the caller from the previous one with `rk4_steps` RK4 steps under
    /// [`LoopCore::held_spool_m`] and the scenario's load; then the sample, as
    /// [`LoopCore::step`] would take it, from the reference, the load `(FL, FL')` and the
    /// plant's true outputs at that instant, computed by the caller (the batch evaluates them
    /// for all lanes at once, with the bits of [`Disturbance::evaluate`] and [`Plant::outputs`]).
    /// Only for a loop with one plant phase, a load that needs no motion and no reference
    /// override (what a batch's loops are).
    pub(crate) fn step_with_outputs(
        &mut self,
        x: [f64; N],
        rk4_steps: u64,
        reference: &ReferenceSample,
        load: (f64, f64),
        truth: &PlantOutputs,
    ) -> SampleRecord {
        self.take_state(x, rk4_steps);
        self.finish_sample(reference, load, truth)
    }

    /// [`LoopCore::step_with_outputs`] up to the controller: for a batch whose lanes' laws
    /// update together ([`vscpid_control::VscpidLanes`]); [`LoopCore::complete`] finishes the
    /// sample with the lane's output.
    #[inline]
    pub(crate) fn sense_with_outputs(
        &mut self,
        x: [f64; N],
        rk4_steps: u64,
        reference: &ReferenceSample,
        load: (f64, f64),
        truth: &PlantOutputs,
    ) -> Sensed {
        self.take_state(x, rk4_steps);
        self.sense(reference, load, truth)
    }

    /// A batch's state `x` at the next sample, reached with `rk4_steps` RK4 steps.
    #[inline]
    fn take_state(&mut self, x: [f64; N], rk4_steps: u64) {
        debug_assert!(self.reference_override.is_none(), "a batch has no override");
        self.x = x;
        self.stats.rk4_steps += rk4_steps;
    }

    /// The spool command (m) held since the last sample.
    pub(crate) fn held_spool_m(&self) -> f64 {
        self.held.spool_command_m
    }

    /// Integrates the plant from `t_prev` to `t` under the held spool command: `substeps` RK4
    /// steps, or, when an ideal load step falls in `(t_prev, t]`, segments that stop at each
    /// step's instant (each with `ceil(substeps * length / Ts)` steps, at least 1), the load
    /// evaluated at its left limit on the segment ending there, and the plant's
    /// [`Plant::apply_load_jump`] applied at the instant. A step within `1e-9 Ts` of `t` is
    /// taken at `t` (so a step on a sample instant is felt by that sample's record).
    fn integrate_interval<P: Plant<N>>(
        &mut self,
        plant: &P,
        load: Load<'_>,
        t_prev: f64,
        t: f64,
    ) -> Result<(), OdeError> {
        let ts = self.ts;
        let substeps = self.config.substeps;
        let disturbance = match load {
            Load::Disturbance(d) => d,
            Load::Held(_) => {
                let sys = HeldInput {
                    plant,
                    spool_m: self.held.spool_command_m,
                    load,
                    load_time_cap_s: f64::INFINITY,
                    segment_end_s: t,
                };
                integrate_rk4(&sys, t_prev, t, substeps, &mut self.x)?;
                self.stats.rk4_steps += substeps as u64;
                return Ok(());
            }
        };
        let eps = 1e-9 * ts;
        let mut a = t_prev;
        // A step within `eps` after `t_prev` was taken by the previous interval (at `t_prev`).
        let mut after = if t_prev > 0.0 { t_prev + eps } else { t_prev };
        loop {
            let jump = disturbance.next_jump(after, t + eps);
            let (b, cap) = match jump {
                Some((tj, _)) if t - tj <= eps => (t, prev_float(tj)),
                Some((tj, _)) => (tj, prev_float(tj)),
                None => (t, f64::INFINITY),
            };
            let n = if a == t_prev && b == t {
                substeps
            } else {
                ((substeps as f64 * (b - a) / ts).ceil() as usize).max(1)
            };
            if b > a {
                let sys = HeldInput {
                    plant,
                    spool_m: self.held.spool_command_m,
                    load,
                    load_time_cap_s: cap,
                    segment_end_s: b,
                };
                integrate_rk4(&sys, a, b, n, &mut self.x)?;
                self.stats.rk4_steps += n as u64;
            }
            match jump {
                Some((tj, delta)) => {
                    plant.apply_load_jump(&mut self.x, delta);
                    a = b;
                    after = tj;
                    if b >= t {
                        return Ok(());
                    }
                }
                None => return Ok(()),
            }
        }
    }

    pub(crate) fn stats(&self) -> RunStats {
        RunStats {
            rhs_evaluations: 4 * self.stats.rk4_steps,
            ..self.stats
        }
    }

    pub(crate) fn is_finished(&self) -> bool {
        self.finished
    }

    pub(crate) fn has_failed(&self) -> bool {
        self.failed
    }

    pub(crate) fn state(&self) -> &[f64; N] {
        &self.x
    }

    pub(crate) fn time_s(&self) -> f64 {
        self.stats.final_time_s
    }

    pub(crate) fn next_sample(&self) -> u64 {
        self.next
    }

    pub(crate) fn last_sample(&self) -> u64 {
        self.last
    }

    pub(crate) fn config(&self) -> &RunConfig {
        &self.config
    }

    pub(crate) fn controller(&self) -> &C {
        &self.controller
    }

    pub(crate) fn controller_mut(&mut self) -> &mut C {
        &mut self.controller
    }

    pub(crate) fn set_load_force_n(&mut self, force_n: Option<f64>) {
        self.load_override = force_n;
    }

    pub(crate) fn set_reference(&mut self, sample: Option<ReferenceSample>) {
        self.reference_override = sample;
    }

    pub(crate) fn into_parts(self) -> (Sensing, C) {
        (self.sensing, self.controller)
    }
}

/// One closed loop of a plant `P` (state of dimension `N`) and a controller `C`, advanced one
/// controller sample at a time.
///
/// It borrows what does not change during a run (the plant schedule, the reference, the load)
/// and owns what does (plant state, held input, sensor, controller, counters). Build it with
/// [`Simulation::new`], from a [`crate::ClosedLoop`] builder, or from a prepared scenario
/// ([`crate::PreparedScenario::simulation`]).
///
/// ```
/// use vscpid_control::{OutputLimits, Pid, PidConfig, PidGains, DerivativeMode, AntiWindup};
/// use vscpid_plant::{PaperModel, PaperParams, PaperParamsSpec};
/// use vscpid_sim::{ClosedLoop, Recorder, Reference};
///
/// let plant = PaperModel::new(PaperParams::try_new(PaperParamsSpec::default())?);
/// let pid = Pid::new(PidConfig::try_new(
///     PidGains { kp: 1000.0, ki: 0.0, kd: 80.0 }, // eq. (24)
///     DerivativeMode::MeasuredRate,
///     OutputLimits::try_new(-1e6, 1e6)?,
///     AntiWindup::Conditional,
/// )?);
/// let setup = ClosedLoop::builder()
///     .plant(plant)
///     .controller(pid)
///     .reference(Reference::Step { time_s: 0.0, initial_m: 0.0, height_m: 0.02 })
///     .duration_s(0.5);
///
/// // Stepped sample by sample ...
/// let mut sim = setup.simulation()?;
/// let mut stepped = Vec::new();
/// while !sim.is_finished() {
///     stepped.push(sim.step()?);
/// }
/// assert_eq!(sim.time_s(), 0.5);
/// assert_eq!(stepped.len(), 5001);
/// // ... it is the same loop, to the bit, as a run.
/// let mut recorder = Recorder::default();
/// setup.run(&mut [&mut recorder])?;
/// assert_eq!(stepped, recorder.records);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
pub struct Simulation<'a, P, C, const N: usize> {
    env: Env<'a, P>,
    core: LoopCore<C, N>,
}

impl<'a, P, C, const N: usize> Simulation<'a, P, C, N>
where
    P: Plant<N>,
    C: ControlLaw<f64>,
{
    /// A loop at `t = 0` with plant state `x0`, ready for its first [`Simulation::step`].
    ///
    /// # Errors
    /// [`SimError::InvalidConfig`] for a bad [`RunConfig`] or an empty plant schedule.
    pub fn new(
        plants: &'a [PlantPhase<P>],
        x0: [f64; N],
        reference: &'a Reference,
        disturbance: &'a Disturbance,
        sensing: Sensing,
        controller: C,
        config: RunConfig,
    ) -> Result<Self, SimError> {
        Ok(Self {
            core: LoopCore::new(
                plants.len(),
                x0,
                sensing,
                controller,
                config,
                LoopOptions::default(),
            )?,
            env: Env {
                plants,
                reference,
                disturbance,
            },
        })
    }

    /// The same loop with `options` (a delay, the pressure-based acceleration); call it before
    /// the first step.
    pub fn with_options(mut self, options: LoopOptions) -> Self {
        self.core.delay = SpoolDelay::new(options.delay_samples);
        self.core.pressure_acceleration = options.pressure_acceleration;
        self
    }

    /// Takes the next controller sample (integrating up to it first) and returns its record.
    ///
    /// # Errors
    /// [`SimError::NonFinite`] naming the state and time when the plant state blows up (the
    /// loop then stays failed), [`SimError::Finished`] when called after the last sample or
    /// after a failure.
    pub fn step(&mut self) -> Result<SampleRecord, SimError> {
        self.core.step(self.env)
    }

    /// `true` once the last sample (`K = ceil(duration_s * rate_hz - 1e-9)`) has been taken.
    pub fn is_finished(&self) -> bool {
        self.core.is_finished()
    }

    /// `true` once a step has failed (the plant state is then not meaningful).
    pub fn has_failed(&self) -> bool {
        self.core.has_failed()
    }

    /// The plant state at [`Simulation::time_s`].
    pub fn state(&self) -> &[f64; N] {
        self.core.state()
    }

    /// The instant of the last sample taken (s); 0 before the first step.
    pub fn time_s(&self) -> f64 {
        self.core.time_s()
    }

    /// The index of the next sample `k` (the number of samples taken so far).
    pub fn next_sample(&self) -> u64 {
        self.core.next_sample()
    }

    /// The index `K` of the last sample.
    pub fn last_sample(&self) -> u64 {
        self.core.last_sample()
    }

    /// The timing and unit of the loop.
    pub fn config(&self) -> &RunConfig {
        self.core.config()
    }

    /// The counters so far.
    pub fn stats(&self) -> RunStats {
        self.core.stats()
    }

    /// The plant active at the last sample taken (the first phase before the first step).
    pub fn plant(&self) -> &P {
        &self.env.plants[self.core.phase].plant
    }

    /// The controller.
    pub fn controller(&self) -> &C {
        self.core.controller()
    }

    /// The controller, mutably (e.g. to change its configuration between samples).
    pub fn controller_mut(&mut self) -> &mut C {
        self.core.controller_mut()
    }

    /// Replaces the load with `force_n` (N, held constant, zero rate) from the next step on:
    /// over the integration interval it begins with and at the sample it ends with. `None`
    /// returns to the loop's own disturbance.
    pub fn set_load_force_n(&mut self, force_n: Option<f64>) {
        self.core.set_load_force_n(force_n);
    }

    /// Replaces the reference with `sample` for the next samples (until set again); `None`
    /// returns to the loop's own reference.
    pub fn set_reference(&mut self, sample: Option<ReferenceSample>) {
        self.core.set_reference(sample);
    }

    /// The sensor and the controller, as they are after the steps taken.
    pub fn into_parts(self) -> (Sensing, C) {
        self.core.into_parts()
    }
}

#[cfg(test)]
mod tests {
    use super::SpoolDelay;

    #[test]
    fn the_spool_delay_returns_each_command_d_pushes_later_after_zeros() {
        assert!(SpoolDelay::new(0).is_none());
        for d in 1..5 {
            let mut delay = SpoolDelay::new(d).unwrap();
            for k in 0..20 {
                let got = delay.push(k as f64 + 1.0);
                let want = if k < d { 0.0 } else { (k - d) as f64 + 1.0 };
                assert_eq!(got, want, "d = {d}, k = {k}");
            }
        }
    }
}
