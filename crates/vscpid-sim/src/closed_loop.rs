//! A library user's closed loop: any [`Plant`] with any [`ControlLaw`], with defaults for
//! everything else, in a handful of lines ([`ClosedLoop::builder`]).

use vscpid_control::{ControlLaw, OutputUnit};
use vscpid_plant::Plant;

use crate::disturbance::{Disturbance, LoadContext};
use crate::error::SimError;
use crate::metrics::{Metrics, MetricsConfig};
use crate::observer::{Fanout, MetricsObserver, Observer};
use crate::reference::Reference;
use crate::run_config::{PlantPhase, RunConfig, RunStats};
use crate::runner::drive;
use crate::sensing::Sensing;
use crate::simulation::Simulation;

/// The entry point of [`ClosedLoopBuilder`].
///
/// ```
/// use vscpid_control::{OutputLimits, Switching, Vscpid, VscpidConfig, VsGains};
/// use vscpid_plant::{PaperModel, PaperParams, PaperParamsSpec};
/// use vscpid_sim::{ClosedLoop, Reference};
///
/// // The paper's plant (eq. (23)) and VSCPID with the gains of eq. (24)-(25).
/// let plant = PaperModel::new(PaperParams::try_new(PaperParamsSpec::default())?);
/// let gains = VsGains { kp: 1000.0, kd: 80.0, lambda1: 200.0, lambda2: 1.0, h: 2.0 };
/// let law = Vscpid::new(VscpidConfig::try_new(
///     gains,
///     Switching::Sign,
///     OutputLimits::try_new(-1e6, 1e6)?,
/// )?);
/// let result = ClosedLoop::builder()
///     .plant(plant)
///     .controller(law)
///     .reference(Reference::Sinusoid {
///         offset_m: 0.0,
///         amplitude_m: 0.05,
///         frequency_hz: 1.0,
///         phase_rad: 0.0,
///     })
///     .duration_s(1.0)
///     .run(&mut [])?;
/// assert_eq!(result.stats.samples, 10_001); // 10 kHz by default
/// assert!(result.metrics.rmse_m < 1e-3, "{}", result.metrics.rmse_m);
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Copy, Debug)]
pub struct ClosedLoop;

impl ClosedLoop {
    /// A builder with the defaults: 10 kHz, 4 RK4 substeps per sample, 1 s, `u` in mm of
    /// spool, reference constant at 0 m, no load, ideal sensing, plant at rest at 0 m. Give it
    /// a plant and a controller, then [`ClosedLoopBuilder::run`] it.
    pub fn builder() -> ClosedLoopBuilder<NoPlant, NoController> {
        ClosedLoopBuilder {
            plants: Vec::new(),
            controller: NoController,
            reference: Reference::Constant { position_m: 0.0 },
            disturbance: Disturbance::none(),
            sensing: Sensing::Ideal,
            config: RunConfig {
                sample_rate_hz: 10_000.0,
                substeps: 4,
                duration_s: 1.0,
                output_unit: OutputUnit::Millimetre,
            },
            initial_position_m: 0.0,
            metrics: None,
        }
    }
}

/// No plant given yet (a [`ClosedLoopBuilder`] cannot run without one).
#[derive(Clone, Copy, Debug)]
pub struct NoPlant;

/// No controller given yet (a [`ClosedLoopBuilder`] cannot run without one).
#[derive(Clone, Copy, Debug)]
pub struct NoController;

/// What [`ClosedLoopBuilder::run`] returns.
#[derive(Clone, Debug, PartialEq)]
pub struct LoopResult {
    /// The counters.
    pub stats: RunStats,
    /// The metrics of the run.
    pub metrics: Metrics,
}

/// A closed loop being put together; see [`ClosedLoop::builder`].
#[derive(Clone, Debug)]
pub struct ClosedLoopBuilder<P, C> {
    plants: Vec<PlantPhase<P>>,
    controller: C,
    reference: Reference,
    disturbance: Disturbance,
    sensing: Sensing,
    config: RunConfig,
    initial_position_m: f64,
    metrics: Option<MetricsConfig>,
}

impl<P, C> ClosedLoopBuilder<P, C> {
    /// The plant (replaces any plant and plant changes given before).
    pub fn plant<Q>(self, plant: Q) -> ClosedLoopBuilder<Q, C> {
        ClosedLoopBuilder {
            plants: vec![PlantPhase {
                start_s: f64::NEG_INFINITY,
                plant,
            }],
            controller: self.controller,
            reference: self.reference,
            disturbance: self.disturbance,
            sensing: self.sensing,
            config: self.config,
            initial_position_m: self.initial_position_m,
            metrics: self.metrics,
        }
    }

    /// The controller.
    pub fn controller<L>(self, law: L) -> ClosedLoopBuilder<P, L> {
        ClosedLoopBuilder {
            plants: self.plants,
            controller: law,
            reference: self.reference,
            disturbance: self.disturbance,
            sensing: self.sensing,
            config: self.config,
            initial_position_m: self.initial_position_m,
            metrics: self.metrics,
        }
    }

    /// Switches to `plant` at the first sample instant `>= start_s` (a plant schedule, e.g. a
    /// friction change); changes are taken in time order.
    pub fn plant_change(mut self, start_s: f64, plant: P) -> Self {
        self.plants.push(PlantPhase { start_s, plant });
        self.plants[1..].sort_by(|a, b| a.start_s.total_cmp(&b.start_s));
        self
    }

    /// The reference trajectory (default: constant at 0 m).
    pub fn reference(mut self, reference: Reference) -> Self {
        self.reference = reference;
        self
    }

    /// The load (default: none).
    pub fn disturbance(mut self, disturbance: Disturbance) -> Self {
        self.disturbance = disturbance;
        self
    }

    /// The sensor chain (default: [`Sensing::Ideal`]).
    pub fn sensing(mut self, sensing: Sensing) -> Self {
        self.sensing = sensing;
        self
    }

    /// The controller sample rate (Hz; default 10 kHz).
    pub fn rate_hz(mut self, rate_hz: f64) -> Self {
        self.config.sample_rate_hz = rate_hz;
        self
    }

    /// RK4 steps per sample period (default 4).
    pub fn substeps(mut self, substeps: usize) -> Self {
        self.config.substeps = substeps;
        self
    }

    /// The run length (s; default 1).
    pub fn duration_s(mut self, duration_s: f64) -> Self {
        self.config.duration_s = duration_s;
        self
    }

    /// What one unit of controller output is in spool travel (default mm).
    pub fn output_unit(mut self, unit: OutputUnit) -> Self {
        self.config.output_unit = unit;
        self
    }

    /// The initial piston position (m; default 0); the plant starts at rest there, holding the
    /// load at `t = 0`.
    pub fn initial_position_m(mut self, position_m: f64) -> Self {
        self.initial_position_m = position_m;
        self
    }

    /// The metric settings (default: [`MetricsConfig::new`] for the run, with the reference's
    /// step or sinusoid frequency).
    pub fn metrics_config(mut self, config: MetricsConfig) -> Self {
        self.metrics = Some(config);
        self
    }

    /// The run configuration as set so far.
    pub fn run_config(&self) -> RunConfig {
        self.config
    }

    fn default_metrics(&self) -> MetricsConfig {
        let ts = self.config.sample_period_s();
        let mut cfg = MetricsConfig::new(self.config.last_sample() as f64 * ts, ts);
        cfg.step = self.reference.step_info();
        cfg.sinusoid_frequency_hz = self.reference.sinusoid_frequency_hz();
        cfg
    }
}

impl<P, C> ClosedLoopBuilder<P, C>
where
    C: ControlLaw<f64>,
{
    fn x0<const N: usize>(&self) -> Result<[f64; N], SimError>
    where
        P: Plant<N>,
    {
        let first = self.plants.first().ok_or(SimError::InvalidConfig {
            field: "plants",
            value: 0.0,
            allowed: "at least one plant",
        })?;
        let (f0, _) = self.disturbance.evaluate(&LoadContext::default());
        Ok(first.plant.rest_state(self.initial_position_m, f0))
    }

    /// Runs the loop to its end, feeding `observers`, and returns its counters and metrics.
    ///
    /// # Errors
    /// [`SimError::InvalidConfig`] for a bad rate, substep count or duration,
    /// [`SimError::NonFinite`] when the plant state blows up.
    pub fn run<const N: usize>(
        self,
        observers: &mut [&mut dyn Observer],
    ) -> Result<LoopResult, SimError>
    where
        P: Plant<N>,
    {
        let x0 = self.x0()?;
        let metrics_config = self.metrics.unwrap_or_else(|| self.default_metrics());
        let mut metrics = MetricsObserver::new(metrics_config);
        let mut sim = Simulation::new(
            &self.plants,
            x0,
            &self.reference,
            &self.disturbance,
            self.sensing,
            self.controller,
            self.config,
        )?;
        let stats = {
            let mut fan = Fanout {
                first: &mut metrics,
                rest: observers,
            };
            drive(&mut sim, &mut [&mut fan])?
        };
        Ok(LoopResult {
            stats,
            metrics: metrics.metrics(),
        })
    }

    /// The loop as a [`Simulation`] to step (the builder keeps the plant, reference and load it
    /// borrows; the controller and sensor are cloned).
    ///
    /// # Errors
    /// As [`ClosedLoopBuilder::run`] for the configuration.
    pub fn simulation<const N: usize>(&self) -> Result<Simulation<'_, P, C, N>, SimError>
    where
        P: Plant<N>,
        C: Clone,
    {
        Simulation::new(
            &self.plants,
            self.x0()?,
            &self.reference,
            &self.disturbance,
            self.sensing.clone(),
            self.controller.clone(),
            self.config,
        )
    }
}
