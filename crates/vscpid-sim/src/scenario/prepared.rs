//! A scenario made ready to run: validated once, its reference (a CSV table read once), load,
//! plant schedule, controllers and metric settings built once, and reused by every run of it.

use std::borrow::Borrow;

use vscpid_plant::Plant;

use super::build::{ScenarioLaw, ScenarioPlants};
use super::schema::{SampleMode, Scenario};
use super::summary::RunSummary;
use crate::continuous::{run_continuous, ContinuousConfig};
use crate::disturbance::{Disturbance, LoadContext};
use crate::error::SimError;
use crate::metrics::{MetricNeeds, MetricsConfig};
use crate::observer::{Fanout, MetricsObserver, Observer, SampleRecord};
use crate::reference::{Reference, ReferenceSample};
use crate::run_config::{PlantPhase, RunConfig, RunStats};
use crate::runner::drive;
use crate::sensing::{AccelerationSource, PressureAcceleration, Sensing};
use crate::simulation::{Env, LoopCore, LoopOptions, Simulation};

/// A validated scenario with everything its runs share already built.
///
/// Runs take `&PreparedScenario`: each clones the pristine controller it runs (so every run
/// starts from the law's initial state) and builds its own sensor from `[sensing]` (so a seeded
/// noise sequence restarts). A prepared scenario is `Send + Sync`: Monte Carlo workers can share
/// one.
///
/// ```
/// use vscpid_sim::{builtin, MetricNeeds, PreparedScenario};
///
/// let prepared = PreparedScenario::new(&builtin("paper-dynamic")?)?;
/// for index in 0..prepared.controller_count() {
///     let summary = prepared.run(index, MetricNeeds::ALL, &mut [])?;
///     println!("{}: RMSE {:.3e} m", summary.controller, summary.metrics.rmse_m);
/// }
/// // Every run starts afresh: the same run twice gives the same bits.
/// let a = prepared.run(2, MetricNeeds::CORE, &mut [])?;
/// let b = prepared.run(2, MetricNeeds::CORE, &mut [])?;
/// assert_eq!(a.stats, b.stats);
/// assert_eq!(a.metrics.rmse_m.to_bits(), b.metrics.rmse_m.to_bits());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug)]
pub struct PreparedScenario {
    scenario: Scenario,
    reference: Reference,
    disturbance: Disturbance,
    plants: ScenarioPlants,
    laws: Vec<ScenarioLaw>,
    metrics: MetricsConfig,
    run_config: RunConfig,
    initial_load_n: f64,
}

impl PreparedScenario {
    /// Validates `scenario` (as [`Scenario::validate`], reading a CSV reference once) and builds
    /// what its runs share; the scenario is copied.
    ///
    /// # Errors
    /// [`SimError::Scenario`] for an invalid scenario.
    pub fn new(scenario: &Scenario) -> Result<Self, SimError> {
        let (reference, laws) = scenario.validated_parts()?;
        let plants = scenario.build_plants()?;
        let disturbance = scenario.build_disturbance();
        let metrics = scenario.metrics_config_for(&reference);
        let (initial_load_n, _) = disturbance.evaluate(&LoadContext::default());
        Ok(Self {
            scenario: scenario.clone(),
            reference,
            disturbance,
            plants,
            laws,
            metrics,
            run_config: scenario.run_config(),
            initial_load_n,
        })
    }

    /// The scenario this was prepared from.
    pub fn scenario(&self) -> &Scenario {
        &self.scenario
    }

    /// The number of controllers (`[[controllers]]` entries).
    pub fn controller_count(&self) -> usize {
        self.laws.len()
    }

    /// Controller `index` in its initial state, if it exists.
    pub fn law(&self, index: usize) -> Option<&ScenarioLaw> {
        self.laws.get(index)
    }

    /// The reference.
    pub fn reference(&self) -> &Reference {
        &self.reference
    }

    /// The load.
    pub fn disturbance(&self) -> &Disturbance {
        &self.disturbance
    }

    /// The true plant with its schedule.
    pub fn plants(&self) -> &ScenarioPlants {
        &self.plants
    }

    /// The run configuration.
    pub fn run_config(&self) -> &RunConfig {
        &self.run_config
    }

    /// The metric settings (all metric groups; a run narrows them to its [`MetricNeeds`]).
    pub fn metrics_config(&self) -> &MetricsConfig {
        &self.metrics
    }

    /// The sensor chain of a run, fresh.
    pub fn sensing(&self) -> Sensing {
        Sensing::from_spec(&self.scenario.sensing, self.run_config.sample_period_s())
    }

    /// What the loop of a run does around its sensor and controller (`[sensing]`'s
    /// `delay_samples` and `acceleration`; the pressure-based acceleration with the design
    /// model of the nominal `[plant.twochamber]` parameters, before `[uncertainty]`).
    pub fn loop_options(&self) -> LoopOptions {
        let sensing = &self.scenario.sensing;
        LoopOptions {
            delay_samples: sensing.delay_samples(),
            pressure_acceleration: (sensing.acceleration() == AccelerationSource::Pressures)
                .then(|| PressureAcceleration::from_spec(&self.scenario.plant.twochamber)),
        }
    }

    fn check_index(&self, index: usize) -> Result<&ScenarioLaw, SimError> {
        self.laws.get(index).ok_or(SimError::NoSuchController {
            index,
            count: self.laws.len(),
        })
    }

    pub(crate) fn x0<P: Plant<N>, const N: usize>(&self, plants: &[PlantPhase<P>]) -> [f64; N] {
        plants[0]
            .plant
            .rest_state(self.scenario.initial_position_m, self.initial_load_n)
    }

    /// Runs controller `index`, feeding `observers`; computes the core metrics and the optional
    /// groups in `needs` (the others are `NaN` / `None`).
    ///
    /// # Errors
    /// [`SimError::NoSuchController`], [`SimError::NonFinite`] when the plant blows up.
    pub fn run(
        &self,
        index: usize,
        needs: MetricNeeds,
        observers: &mut [&mut dyn Observer],
    ) -> Result<RunSummary, SimError> {
        let law = *self.check_index(index)?;
        let mut config = self.metrics;
        config.needs = needs;
        let mut metrics = MetricsObserver::new(config);
        let stats = {
            let mut fan = Fanout {
                first: &mut metrics,
                rest: observers,
            };
            let observers: &mut [&mut dyn Observer] = &mut [&mut fan];
            match &self.plants {
                ScenarioPlants::Paper(plants) => self.drive(plants, law, observers)?,
                ScenarioPlants::TwoChamber(plants) => self.drive(plants, law, observers)?,
            }
        };
        Ok(RunSummary {
            scenario: self.scenario.name.clone(),
            controller: self.scenario.controllers[index].name(),
            plant: self.plants.name(),
            metrics: metrics.metrics(),
            stats,
        })
    }

    fn drive<P: Plant<N>, const N: usize>(
        &self,
        plants: &[PlantPhase<P>],
        law: ScenarioLaw,
        observers: &mut [&mut dyn Observer],
    ) -> Result<RunStats, SimError> {
        let sample = &self.scenario.sample;
        if sample.mode == SampleMode::Continuous {
            let solver = ContinuousConfig {
                rtol: sample.rtol,
                atol: sample.atol,
                ..ContinuousConfig::default()
            };
            let mut law = law;
            return run_continuous(
                plants,
                self.x0(plants),
                &self.reference,
                &self.disturbance,
                &mut law,
                &self.run_config,
                &solver,
                observers,
            );
        }
        let mut sim = Simulation::new(
            plants,
            self.x0(plants),
            &self.reference,
            &self.disturbance,
            self.sensing(),
            law,
            self.run_config,
        )?
        .with_options(self.loop_options());
        drive(&mut sim, observers)
    }

    /// Runs every controller with all metrics (in parallel, as [`Self::run_all_with`]) and
    /// returns their summaries in controller order.
    ///
    /// # Errors
    /// The first run's error (in controller order).
    pub fn run_all(&self) -> Result<Vec<RunSummary>, SimError> {
        self.run_all_with(|p, i| p.run(i, MetricNeeds::ALL, &mut []))
            .into_iter()
            .collect()
    }

    /// Runs every controller in parallel on the current rayon pool and returns, in controller
    /// order, what `each(self, index)` returns for each. The scenario is shared read-only by
    /// the workers (its laws, plants and reference were built once, in [`Self::new`]); `each`
    /// makes the observers its run needs (a CSV writer, a column recorder) and calls
    /// [`Self::run`] or [`Self::run_classified`] with them. The results do not depend on the
    /// number of threads: every run starts from the pristine law and a fresh sensor.
    ///
    /// ```
    /// use vscpid_sim::{builtin, ColumnRecorder, MetricNeeds, PreparedScenario};
    ///
    /// let prepared = PreparedScenario::new(&builtin("paper-static")?)?;
    /// let runs = prepared.run_all_with(|p, i| {
    ///     let mut columns = ColumnRecorder::default();
    ///     let run = p.run_classified(i, MetricNeeds::CORE, &mut [&mut columns])?;
    ///     Ok::<_, vscpid_sim::SimError>((run, columns.columns[0].len()))
    /// });
    /// assert_eq!(runs.len(), prepared.controller_count());
    /// for (i, run) in runs.into_iter().enumerate() {
    ///     let (run, rows) = run?;
    ///     // The same as a run on this thread alone (`Debug` text: unread metrics are NaN).
    ///     let alone = prepared.run_classified(i, MetricNeeds::CORE, &mut [])?;
    ///     assert_eq!(format!("{run:?}"), format!("{alone:?}"));
    ///     if !run.outcome.is_failed() {
    ///         assert_eq!(rows, 20_001); // 2 s at 10 kHz, both ends included
    ///     }
    /// }
    /// # Ok::<(), Box<dyn std::error::Error>>(())
    /// ```
    pub fn run_all_with<T, F>(&self, each: F) -> Vec<T>
    where
        T: Send,
        F: Fn(&Self, usize) -> T + Sync,
    {
        use rayon::prelude::*;
        (0..self.controller_count())
            .into_par_iter()
            .map(|i| each(self, i))
            .collect()
    }

    /// A stepper of controller `index` borrowing this scenario; see [`ScenarioSimulation`].
    ///
    /// # Errors
    /// [`SimError::NoSuchController`].
    pub fn simulation(&self, index: usize) -> Result<ScenarioSimulation<&Self>, SimError> {
        ScenarioSimulation::new(self, index)
    }
}

#[derive(Clone, Debug)]
enum Core {
    Paper(LoopCore<ScenarioLaw, 3>),
    TwoChamber(LoopCore<ScenarioLaw, 6>),
}

/// Controller `index` of a prepared scenario in closed loop, advanced one sample at a time
/// (the loop of [`PreparedScenario::run`], step by step, same bits).
///
/// `R` is how the prepared scenario is held: `&PreparedScenario`
/// ([`PreparedScenario::simulation`]) or an owning handle such as
/// `Arc<PreparedScenario>` for a front end that keeps the stepper (an FMU instance, a Python
/// object).
///
/// ```
/// use std::sync::Arc;
/// use vscpid_sim::{builtin, PreparedScenario, ScenarioSimulation};
///
/// let prepared = Arc::new(PreparedScenario::new(&builtin("paper-dynamic")?)?);
/// let mut sim = ScenarioSimulation::new(Arc::clone(&prepared), 2)?; // VSCPID, owned
/// // A co-simulation master supplies the load: 500 N from the start.
/// sim.set_load_force_n(Some(500.0));
/// let first = sim.step()?;
/// assert_eq!((first.step, first.time_s, first.load_force_n), (0, 0.0, 500.0));
/// while sim.time_s() < 0.1 {
///     sim.step()?;
/// }
/// assert_eq!(sim.state().len(), 3); // the paper model's (y, y', y'')
/// assert!(!sim.is_finished());
/// # Ok::<(), Box<dyn std::error::Error>>(())
/// ```
#[derive(Clone, Debug)]
pub struct ScenarioSimulation<R> {
    prepared: R,
    index: usize,
    core: Core,
}

impl<R: Borrow<PreparedScenario>> ScenarioSimulation<R> {
    /// Controller `index` of `prepared` at `t = 0`, ready for its first step.
    ///
    /// # Errors
    /// [`SimError::NoSuchController`].
    pub fn new(prepared: R, index: usize) -> Result<Self, SimError> {
        let p: &PreparedScenario = prepared.borrow();
        let law = *p.check_index(index)?;
        if p.scenario.sample.mode == SampleMode::Continuous {
            return Err(SimError::Scenario(crate::error::ScenarioError::Invalid {
                path: "sample.mode".into(),
                value: "continuous".into(),
                allowed: "\"sampled\" for a stepped simulation (a continuous-mode scenario runs \
                          whole: PreparedScenario::run)"
                    .into(),
            }));
        }
        let core = match &p.plants {
            ScenarioPlants::Paper(plants) => Core::Paper(LoopCore::new(
                plants.len(),
                p.x0(plants),
                p.sensing(),
                law,
                p.run_config,
                p.loop_options(),
            )?),
            ScenarioPlants::TwoChamber(plants) => Core::TwoChamber(LoopCore::new(
                plants.len(),
                p.x0(plants),
                p.sensing(),
                law,
                p.run_config,
                p.loop_options(),
            )?),
        };
        Ok(Self {
            prepared,
            index,
            core,
        })
    }

    /// The prepared scenario.
    pub fn prepared(&self) -> &PreparedScenario {
        self.prepared.borrow()
    }

    /// The controller index.
    pub fn controller_index(&self) -> usize {
        self.index
    }

    /// Takes the next controller sample (integrating up to it first) and returns its record;
    /// see [`Simulation::step`].
    ///
    /// # Errors
    /// As [`Simulation::step`].
    pub fn step(&mut self) -> Result<SampleRecord, SimError> {
        let p: &PreparedScenario = self.prepared.borrow();
        match (&mut self.core, &p.plants) {
            (Core::Paper(core), ScenarioPlants::Paper(plants)) => core.step(Env {
                plants,
                reference: &p.reference,
                disturbance: &p.disturbance,
            }),
            (Core::TwoChamber(core), ScenarioPlants::TwoChamber(plants)) => core.step(Env {
                plants,
                reference: &p.reference,
                disturbance: &p.disturbance,
            }),
            // `core` is made from `plants` in `new` and neither changes kind afterwards.
            _ => unreachable!("the loop state matches the plant kind it was made for"),
        }
    }

    /// `true` once the last sample has been taken.
    pub fn is_finished(&self) -> bool {
        match &self.core {
            Core::Paper(c) => c.is_finished(),
            Core::TwoChamber(c) => c.is_finished(),
        }
    }

    /// `true` once a step has failed.
    pub fn has_failed(&self) -> bool {
        match &self.core {
            Core::Paper(c) => c.has_failed(),
            Core::TwoChamber(c) => c.has_failed(),
        }
    }

    /// The plant state at [`ScenarioSimulation::time_s`] (3 states for the paper model, 6 for
    /// the two-chamber model, named by `Plant::state_names`).
    pub fn state(&self) -> &[f64] {
        match &self.core {
            Core::Paper(c) => c.state(),
            Core::TwoChamber(c) => c.state(),
        }
    }

    /// The instant of the last sample taken (s); 0 before the first step.
    pub fn time_s(&self) -> f64 {
        match &self.core {
            Core::Paper(c) => c.time_s(),
            Core::TwoChamber(c) => c.time_s(),
        }
    }

    /// The index of the next sample (the number taken so far).
    pub fn next_sample(&self) -> u64 {
        match &self.core {
            Core::Paper(c) => c.next_sample(),
            Core::TwoChamber(c) => c.next_sample(),
        }
    }

    /// The index `K` of the last sample.
    pub fn last_sample(&self) -> u64 {
        match &self.core {
            Core::Paper(c) => c.last_sample(),
            Core::TwoChamber(c) => c.last_sample(),
        }
    }

    /// The counters so far.
    pub fn stats(&self) -> RunStats {
        match &self.core {
            Core::Paper(c) => c.stats(),
            Core::TwoChamber(c) => c.stats(),
        }
    }

    /// The controller.
    pub fn controller(&self) -> &ScenarioLaw {
        match &self.core {
            Core::Paper(c) => c.controller(),
            Core::TwoChamber(c) => c.controller(),
        }
    }

    /// The controller, mutably.
    pub fn controller_mut(&mut self) -> &mut ScenarioLaw {
        match &mut self.core {
            Core::Paper(c) => c.controller_mut(),
            Core::TwoChamber(c) => c.controller_mut(),
        }
    }

    /// Replaces the load with `force_n` (N, held, zero rate) from the next step on; `None`
    /// returns to the scenario's `[[disturbance]]`. See [`Simulation::set_load_force_n`].
    pub fn set_load_force_n(&mut self, force_n: Option<f64>) {
        match &mut self.core {
            Core::Paper(c) => c.set_load_force_n(force_n),
            Core::TwoChamber(c) => c.set_load_force_n(force_n),
        }
    }

    /// Replaces the reference with `sample` for the next samples; `None` returns to the
    /// scenario's `[reference]`.
    pub fn set_reference(&mut self, sample: Option<ReferenceSample>) {
        match &mut self.core {
            Core::Paper(c) => c.set_reference(sample),
            Core::TwoChamber(c) => c.set_reference(sample),
        }
    }
}
