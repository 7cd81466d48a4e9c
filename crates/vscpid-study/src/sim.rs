//! The bridge to `vscpid-sim`: an [`Evaluator`] that runs a scenario's controllers on a drawn
//! [`Sample`] and classifies each run (`vscpid_sim::outcome`: a failed run's error cell is
//! `"{reason}: {detail}"` and it has no metric values), and the built-in robustness study of the
//! paper's dynamic experiment.

use rand::RngCore;
use vscpid_sim::batch::{run_classified_prepared, run_lockstep};
use vscpid_sim::disturbance::DisturbanceSpec;
use vscpid_sim::outcome::{ClassifiedRun, RunOutcome};
use vscpid_sim::reference::ReferenceSpec;
use vscpid_sim::scenario::PlantModelKind;
use vscpid_sim::sensing::SensingSpec;
use vscpid_sim::{MetricNeeds, Metrics, PreparedScenario, Scenario, SimError};

use crate::exec::Evaluator;
use crate::runs::ControllerOutcome;
use crate::sampling::{run_rng, LoadForce, Sample};
use crate::spec::{
    split_scenario, Distribution, LoadStepSpec, MonteCarloSpec, Parameters, SplitScenario,
};
use crate::StudyError;

/// Slot of the sensing-noise seed in the per-run stream (after the factors and the load).
const SLOT_NOISE_SEED: u64 = 9;

/// A metric a study can record; every one is "smaller is better".
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum MetricKind {
    /// `rmse`: root-mean-square tracking error (m).
    Rmse,
    /// `max_abs`: largest |e| (m).
    MaxAbs,
    /// `iae`: ∫|e| dt (m·s).
    Iae,
    /// `ise`: ∫e² dt (m²·s).
    Ise,
    /// `itae`: ∫t|e| dt (m·s²).
    Itae,
    /// `steady_state`: |mean e| over the last 10 % (m).
    SteadyState,
    /// `disturbance_peak`: largest |e| after the load step (m).
    DisturbancePeak,
    /// `recovery_time`: time to re-enter the tracking band after the load step (s; never = ∞).
    RecoveryTime,
    /// `settling_time`: settling time (s; never = ∞).
    SettlingTime,
    /// `phase_lag`: |phase lag| behind a sinusoidal reference (degrees).
    PhaseLag,
    /// `reversal_roughness`: error variation around velocity reversals (m/s).
    ReversalRoughness,
    /// `chattering`: Σ|Δu| per second (controller units/s).
    Chattering,
    /// `effort`: ∫|u| dt (controller units·s).
    Effort,
    /// `spool_at_stop`: fraction of the run with the spool at its stroke limit (-).
    SpoolAtStop,
    /// `spool_command_at_stop`: fraction of the run with the spool command at or beyond the
    /// stroke limit (-).
    SpoolCommandAtStop,
    /// `control_at_limit`: fraction of the run with `u` at the controller's output limits (-).
    ControlAtLimit,
}

impl MetricKind {
    /// Every metric with its name.
    pub const ALL: [(MetricKind, &'static str); 16] = [
        (MetricKind::Rmse, "rmse"),
        (MetricKind::MaxAbs, "max_abs"),
        (MetricKind::Iae, "iae"),
        (MetricKind::Ise, "ise"),
        (MetricKind::Itae, "itae"),
        (MetricKind::SteadyState, "steady_state"),
        (MetricKind::DisturbancePeak, "disturbance_peak"),
        (MetricKind::RecoveryTime, "recovery_time"),
        (MetricKind::SettlingTime, "settling_time"),
        (MetricKind::PhaseLag, "phase_lag"),
        (MetricKind::ReversalRoughness, "reversal_roughness"),
        (MetricKind::Chattering, "chattering"),
        (MetricKind::Effort, "effort"),
        (MetricKind::SpoolAtStop, "spool_at_stop"),
        (MetricKind::SpoolCommandAtStop, "spool_command_at_stop"),
        (MetricKind::ControlAtLimit, "control_at_limit"),
    ];

    /// The default metrics of a study.
    pub const DEFAULT: [MetricKind; 3] = [MetricKind::Rmse, MetricKind::MaxAbs, MetricKind::Iae];

    /// Parses a metric name; the error suggests a near name, or lists the known ones.
    pub fn parse(name: &str, field: &str) -> Result<Self, StudyError> {
        let names = Self::ALL.iter().map(|(_, n)| *n);
        Self::ALL
            .iter()
            .find(|(_, n)| *n == name)
            .map(|(k, _)| *k)
            .ok_or_else(|| {
                let allowed = match vscpid_output::suggest::did_you_mean(name, names.clone()) {
                    Some(near) => format!("a metric name; did you mean {near:?}?"),
                    None => format!("one of {}", names.collect::<Vec<_>>().join(", ")),
                };
                StudyError::invalid(field, format!("{name:?}"), allowed)
            })
    }

    /// The name.
    pub fn name(self) -> &'static str {
        Self::ALL
            .iter()
            .find(|(k, _)| *k == self)
            .map(|(_, n)| *n)
            .unwrap_or("?")
    }

    /// The unit of the metric's values (as recorded in `runs.csv`): SI lengths and times,
    /// degrees, the controller's units for `u`, "fraction 0–1" for the saturation metrics.
    pub fn unit(self) -> &'static str {
        match self {
            MetricKind::Rmse
            | MetricKind::MaxAbs
            | MetricKind::SteadyState
            | MetricKind::DisturbancePeak => "m",
            MetricKind::Iae => "m·s",
            MetricKind::Ise => "m²·s",
            MetricKind::Itae => "m·s²",
            MetricKind::RecoveryTime | MetricKind::SettlingTime => "s",
            MetricKind::PhaseLag => "deg",
            MetricKind::ReversalRoughness => "m/s",
            MetricKind::Chattering => "controller units/s",
            MetricKind::Effort => "controller units·s",
            MetricKind::SpoolAtStop
            | MetricKind::SpoolCommandAtStop
            | MetricKind::ControlAtLimit => "fraction 0–1",
        }
    }

    /// The optional metric groups (beyond the always-computed core) that [`MetricKind::value`]
    /// reads for this metric.
    pub fn needs(self) -> MetricNeeds {
        let core = MetricNeeds::CORE;
        match self {
            MetricKind::Rmse | MetricKind::MaxAbs | MetricKind::Iae => core,
            MetricKind::Ise | MetricKind::Itae => MetricNeeds {
                error_integrals: true,
                ..core
            },
            MetricKind::SteadyState => MetricNeeds {
                steady_state: true,
                ..core
            },
            MetricKind::DisturbancePeak | MetricKind::RecoveryTime => MetricNeeds {
                disturbance: true,
                ..core
            },
            MetricKind::SettlingTime => MetricNeeds {
                settling: true,
                ..core
            },
            MetricKind::PhaseLag => MetricNeeds {
                phase_lag: true,
                ..core
            },
            MetricKind::ReversalRoughness => MetricNeeds {
                reversal_roughness: true,
                ..core
            },
            MetricKind::Chattering | MetricKind::Effort => MetricNeeds {
                control: true,
                ..core
            },
            MetricKind::SpoolAtStop
            | MetricKind::SpoolCommandAtStop
            | MetricKind::ControlAtLimit => MetricNeeds {
                saturation: true,
                ..core
            },
        }
    }

    /// The union of [`MetricKind::needs`] over `metrics`.
    pub fn needs_of(metrics: &[MetricKind]) -> MetricNeeds {
        metrics
            .iter()
            .fold(MetricNeeds::CORE, |n, m| n.union(m.needs()))
    }

    /// Why the metric is undefined for every run of `s`, judged from the scenario alone: the
    /// phase lag needs a sinusoid reference (it is measured at its frequency), the disturbance
    /// peak a load event within the run. `None` when it may be defined.
    pub fn undefined_for(self, s: &Scenario) -> Option<String> {
        match self {
            MetricKind::PhaseLag => {
                let kind = match s.reference {
                    ReferenceSpec::Sinusoid { .. } => return None,
                    ReferenceSpec::Constant { .. } => "constant (set-point)",
                    ReferenceSpec::Step { .. } => "step (set-point)",
                    ReferenceSpec::SmoothStep { .. } => "smooth_step (set-point)",
                    ReferenceSpec::Csv { .. } => "csv",
                    _ => "non-sinusoid",
                };
                Some(format!(
                    "metric phase_lag is undefined for a {kind} reference: it is measured at \
                     the frequency of a sinusoid reference (kind = \"sinusoid\")"
                ))
            }
            MetricKind::DisturbancePeak => {
                let first = s
                    .disturbance
                    .iter()
                    .map(DisturbanceSpec::start_time_s)
                    .fold(f64::INFINITY, f64::min);
                (first >= s.duration_s).then(|| {
                    format!(
                        "metric disturbance_peak is undefined: no load event before the end of \
                         the run (duration_s = {})",
                        s.duration_s
                    )
                })
            }
            MetricKind::SpoolAtStop | MetricKind::SpoolCommandAtStop => {
                let valve = &s.plant.twochamber;
                (s.plant.model != PlantModelKind::Twochamber || !valve.spool_saturation).then(
                    || {
                        format!(
                            "metric {} is undefined without a spool stroke limit: it needs \
                             [plant] model = \"twochamber\" with spool_saturation = true",
                            self.name()
                        )
                    },
                )
            }
            _ => None,
        }
    }

    /// The value from a run's metrics; `Err` when the metric is undefined for the scenario.
    pub fn value(self, m: &Metrics) -> Result<f64, String> {
        let undefined = |what: &str| Err(format!("metric {what} is undefined for this scenario"));
        Ok(match self {
            MetricKind::Rmse => m.rmse_m,
            MetricKind::MaxAbs => m.max_abs_error_m,
            MetricKind::Iae => m.iae_m_s,
            MetricKind::Ise => m.ise_m2_s,
            MetricKind::Itae => m.itae_m_s2,
            MetricKind::SteadyState => m.steady_state_error_m.abs(),
            MetricKind::DisturbancePeak => match m.disturbance_peak_error_m {
                Some(v) => v,
                None => return undefined("disturbance_peak"),
            },
            MetricKind::RecoveryTime => m.recovery_time_s.unwrap_or(f64::INFINITY),
            MetricKind::SettlingTime => m.settling_time_s.unwrap_or(f64::INFINITY),
            MetricKind::PhaseLag => match m.phase_lag_deg {
                Some(v) => v.abs(),
                None => return undefined("phase_lag"),
            },
            MetricKind::ReversalRoughness => match m.reversal_roughness_m_per_s {
                Some(v) => v,
                None => return undefined("reversal_roughness"),
            },
            MetricKind::Chattering => m.chattering_u_per_s,
            MetricKind::Effort => m.effort_abs_u_s,
            MetricKind::SpoolAtStop => match m.spool_at_stop_fraction {
                Some(v) => v,
                None => return undefined("spool_at_stop"),
            },
            MetricKind::SpoolCommandAtStop => match m.spool_command_at_stop_fraction {
                Some(v) => v,
                None => return undefined("spool_command_at_stop"),
            },
            MetricKind::ControlAtLimit => m.control_at_limit_fraction,
        })
    }
}

/// Nominal largest force the cylinder can push: supply pressure times cap-side area (N).
pub fn max_force_n(s: &Scenario) -> f64 {
    match s.plant.model {
        PlantModelKind::Paper => {
            let p = s.plant.paper_spec();
            p.supply_pressure_pa * p.cap_area_m2
        }
        PlantModelKind::Twochamber => {
            s.plant.twochamber.supply_pressure_pa * s.plant.twochamber.cap_area_m2
        }
    }
}

/// The scenario of one run: `[uncertainty]` set to the sample's factors (composed with the
/// scenario's own), the load step replaced by the drawn one, the sensing noise re-seeded from
/// `(seed, index)`.
pub fn scenario_for_sample(base: &Scenario, sample: &Sample, seed: u64) -> Scenario {
    let mut s = base.clone();
    s.uncertainty = base.uncertainty.compose(&sample.factors);
    if let Some(load) = sample.load {
        let ramp_s = base
            .disturbance
            .iter()
            .find_map(|d| match d {
                DisturbanceSpec::LoadStep { ramp_s, .. } => Some(*ramp_s),
                _ => None,
            })
            .unwrap_or(1e-3);
        let force_n = match load.force {
            LoadForce::FractionOfMax(x) => x * max_force_n(base),
            LoadForce::Newtons(x) => x,
        };
        s.disturbance
            .retain(|d| !matches!(d, DisturbanceSpec::LoadStep { .. }));
        s.disturbance.push(DisturbanceSpec::LoadStep {
            time_s: load.time_s,
            force_n,
            ramp_s,
        });
    }
    if let SensingSpec::Realistic { seed: noise, .. } = &mut s.sensing {
        *noise = run_rng(seed, sample.index, SLOT_NOISE_SEED).next_u64();
    }
    s
}

/// Runs selected controllers of a scenario on each sample.
#[derive(Clone, Debug)]
pub struct SimEvaluator {
    base: Scenario,
    seed: u64,
    controllers: Vec<(usize, String)>,
    metrics: Vec<MetricKind>,
    /// The metric groups `metrics` read; the others are not computed.
    needs: MetricNeeds,
    /// Whether [`Evaluator::evaluate_many`] uses lockstep batches (default `true`).
    batched: bool,
}

/// Every entry of `list` (the TOML array at `path`) is distinct.
fn reject_duplicates(path: &str, list: &[String]) -> Result<(), StudyError> {
    for (j, n) in list.iter().enumerate() {
        if let Some(i) = list[..j].iter().position(|m| m == n) {
            return Err(StudyError::invalid(
                format!("{path}[{j}]"),
                format!("{n:?}"),
                format!("an entry not already listed (it repeats {path}[{i}])"),
            ));
        }
    }
    Ok(())
}

impl SimEvaluator {
    /// An evaluator for `base` with the controllers and metrics chosen by `spec` (defaults: every
    /// controller, [`MetricKind::DEFAULT`]). `seed` re-seeds the sensing noise per run.
    pub fn new(base: Scenario, spec: &MonteCarloSpec, seed: u64) -> Result<Self, StudyError> {
        base.validate()
            .map_err(|e| StudyError::Setup(e.to_string()))?;
        let names: Vec<String> = base.controllers.iter().map(|c| c.name()).collect();
        let controllers: Vec<(usize, String)> = match &spec.controllers {
            None => names.iter().cloned().enumerate().collect(),
            Some(list) if list.is_empty() => {
                return Err(StudyError::invalid(
                    "montecarlo.controllers",
                    "[]",
                    "name at least one controller",
                ))
            }
            Some(list) => list
                .iter()
                .map(|n| {
                    names
                        .iter()
                        .position(|m| m == n)
                        .map(|i| (i, n.clone()))
                        .ok_or_else(|| {
                            StudyError::invalid(
                                "montecarlo.controllers",
                                format!("{n:?}"),
                                format!("one of the scenario's controllers: {}", names.join(", ")),
                            )
                        })
                })
                .collect::<Result<_, _>>()?,
        };
        let metrics = match &spec.metrics {
            None => MetricKind::DEFAULT.to_vec(),
            Some(list) if list.is_empty() => {
                return Err(StudyError::invalid(
                    "montecarlo.metrics",
                    "[]",
                    "name at least one metric",
                ))
            }
            Some(list) => list
                .iter()
                .map(|m| MetricKind::parse(m, "montecarlo.metrics"))
                .collect::<Result<_, _>>()?,
        };
        if let Some(list) = &spec.controllers {
            reject_duplicates("montecarlo.controllers", list)?;
        }
        if let Some(list) = &spec.metrics {
            reject_duplicates("montecarlo.metrics", list)?;
        }
        if controllers.is_empty() {
            return Err(StudyError::Setup("the scenario has no controller".into()));
        }
        let needs = MetricKind::needs_of(&metrics);
        Ok(Self {
            base,
            seed,
            controllers,
            metrics,
            needs,
            batched: true,
        })
    }

    /// With `false`, [`Evaluator::evaluate_many`] simulates each run on its own (for timing the
    /// lockstep batches against the scalar loop; the outcomes are the same either way).
    #[must_use]
    pub fn batched(mut self, batched: bool) -> Self {
        self.batched = batched;
        self
    }

    /// The base scenario.
    pub fn base(&self) -> &Scenario {
        &self.base
    }
}

impl Evaluator for SimEvaluator {
    fn controllers(&self) -> Vec<String> {
        self.controllers.iter().map(|(_, n)| n.clone()).collect()
    }
    fn metrics(&self) -> Vec<String> {
        self.metrics.iter().map(|m| m.name().to_string()).collect()
    }
    fn evaluate(&self, sample: &Sample) -> Vec<ControllerOutcome> {
        let s = scenario_for_sample(&self.base, sample, self.seed);
        // Prepared once for all its controllers (what `run_classified` does per run).
        let prepared = match PreparedScenario::new(&s) {
            Ok(p) => p,
            Err(e) => return vec![Err(e.to_string()); self.controllers.len()],
        };
        self.controllers
            .iter()
            .map(|(ci, _)| self.outcome(&s, run_classified_prepared(&prepared, *ci, self.needs)))
            .collect()
    }

    /// The runs of `samples` in lockstep batches of [`vscpid_sim::batch::LANES`] per controller
    /// where the scenario allows it ([`vscpid_sim::batch`]: the paper model with no load or one
    /// ramped step), else one by one: the same outcomes as [`Evaluator::evaluate`], bit for bit.
    fn evaluate_many(&self, samples: &[Sample]) -> Vec<Vec<ControllerOutcome>> {
        if !self.batched {
            return samples.iter().map(|s| self.evaluate(s)).collect();
        }
        let prepared: Vec<Result<PreparedScenario, String>> = samples
            .iter()
            .map(|sample| {
                PreparedScenario::new(&scenario_for_sample(&self.base, sample, self.seed))
                    .map_err(|e| e.to_string())
            })
            .collect();
        let ok: Vec<&PreparedScenario> = prepared.iter().filter_map(|p| p.as_ref().ok()).collect();
        let mut per_controller = Vec::with_capacity(self.controllers.len());
        for (ci, _) in &self.controllers {
            let lanes: Vec<(&PreparedScenario, usize)> = ok.iter().map(|p| (*p, *ci)).collect();
            let mut runs = run_lockstep(&lanes, self.needs).into_iter();
            let column: Vec<ControllerOutcome> = prepared
                .iter()
                .map(|p| match p {
                    Ok(p) => self.outcome(p.scenario(), runs.next().expect("one result per lane")),
                    Err(e) => Err(e.clone()),
                })
                .collect();
            per_controller.push(column);
        }
        (0..samples.len())
            .map(|j| per_controller.iter().map(|c| c[j].clone()).collect())
            .collect()
    }
}

impl SimEvaluator {
    /// The record of one classified run: one classification for every front end, a failed run
    /// has no metric values.
    fn outcome(&self, s: &Scenario, r: Result<ClassifiedRun, SimError>) -> ControllerOutcome {
        let r = r.map_err(|e| e.to_string())?;
        match (&r.outcome, &r.summary) {
            (RunOutcome::Completed, Some(summary)) => self
                .metrics
                .iter()
                .map(|m| {
                    // The scenario's reason when it has one (e.g. the drawn load step lies
                    // after the end of the run).
                    m.value(&summary.metrics)
                        .map_err(|e| m.undefined_for(s).unwrap_or(e))
                })
                .collect(),
            (RunOutcome::Completed, None) => Err("no result".into()),
            (failed, _) => Err(failed.to_record()),
        }
    }
}

/// A scenario file parsed for a study: the simulator's scenario and the `[montecarlo]` section.
#[derive(Clone, Debug)]
pub struct StudyScenario {
    /// The scenario (without `[montecarlo]`).
    pub scenario: Scenario,
    /// The section (default: nothing uncertain).
    pub montecarlo: MonteCarloSpec,
    /// Canonical text of the whole file, identifying the study.
    pub canonical: String,
}

/// Worker threads allowed per core: a thread count above `THREADS_PER_CORE` times the
/// machine's cores ([`max_threads`]) is refused by every command and function that takes one
/// (more threads than that only add switching: the work is CPU-bound).
pub const THREADS_PER_CORE: usize = 4;

/// The most worker threads accepted on this machine: [`THREADS_PER_CORE`] per available core
/// (`std::thread::available_parallelism`, 1 if unknown). `0` always means one per core.
pub fn max_threads() -> usize {
    THREADS_PER_CORE * std::thread::available_parallelism().map_or(1, |n| n.get())
}

impl StudyScenario {
    /// The options of a run of this study: `runs` and `seed` default to the `[montecarlo]`
    /// section's (`seed` then to 1), as `vscpid montecarlo` and `vscpid.montecarlo` document.
    ///
    /// # Errors
    /// No run count given anywhere, `runs = 0`, or `threads` above [`max_threads`].
    pub fn run_options(
        &self,
        runs: Option<u64>,
        seed: Option<u64>,
        threads: usize,
        shard: crate::Shard,
    ) -> Result<crate::RunOptions, StudyError> {
        let runs = runs.or(self.montecarlo.runs).ok_or_else(|| {
            StudyError::invalid(
                "runs",
                "none given",
                "a number of runs >= 1: give one (`--runs N`, `runs=N`) or set `runs` in the \
                 scenario's [montecarlo] section",
            )
        })?;
        if runs == 0 {
            return Err(StudyError::invalid(
                "runs",
                runs,
                "must be >= 1 (`--runs N`, `runs=N` or `runs` in [montecarlo])",
            ));
        }
        let max = max_threads();
        if threads > max {
            return Err(StudyError::invalid(
                "threads",
                threads,
                format!(
                    "must be in 0..={max} (0 = one per core; at most {THREADS_PER_CORE} per \
                     core on this machine)"
                ),
            ));
        }
        Ok(crate::RunOptions {
            seed: seed.or(self.montecarlo.seed).unwrap_or(1),
            runs,
            threads,
            shard,
        })
    }
}

/// Parses a study scenario file's text: `[montecarlo]` is taken out and parsed here, the rest
/// goes to `vscpid-sim`'s own parser (so its `deny_unknown_fields` still catches typos).
pub fn parse_study_scenario(
    text: &str,
    what: &str,
    base_dir: Option<&std::path::Path>,
) -> Result<StudyScenario, StudyError> {
    let SplitScenario {
        scenario,
        montecarlo,
        mut canonical,
    } = split_scenario(text, what)?;
    // The simulator parses the user's own text with the `[montecarlo]` tables blanked out, so
    // that its errors give the file's line numbers; when blanking is not exact (an inline
    // `montecarlo = {…}`, or a section split oddly), the re-serialised scenario part.
    let blanked = blank_montecarlo_tables(text);
    let rest = match blanked.parse::<toml::Table>() {
        Ok(t) if t == scenario => blanked,
        _ => toml::to_string(&scenario).map_err(|e| StudyError::Parse {
            what: what.into(),
            message: e.to_string(),
        })?,
    };
    let sc = Scenario::from_toml_str_in(&rest, base_dir).map_err(|e| StudyError::Parse {
        what: what.into(),
        message: e.to_string(),
    })?;
    // What the runs read belongs to the study's identity: a CSV reference's contents (edited
    // between shards, `merge` must refuse the mix) enter the canonical text and so the hash.
    if let Some(path) = sc.reference.csv_path(sc.base_dir.as_deref()) {
        let bytes =
            vscpid_output::input::read(&path, vscpid_output::input::Limit::TABLE, "CSV reference")?;
        canonical.push_str(&format!(
            "\n# reference CSV contents: {} bytes, FNV-1a {}\n",
            bytes.len(),
            crate::spec::scenario_hash(&bytes)
        ));
    }
    Ok(StudyScenario {
        scenario: sc,
        montecarlo: montecarlo.unwrap_or_default(),
        canonical,
    })
}

/// `text` with every line of the `[montecarlo]` and `[montecarlo.*]` tables made empty (the
/// line count is kept).
fn blank_montecarlo_tables(text: &str) -> String {
    let mut inside = false;
    let mut out = String::with_capacity(text.len());
    for line in text.lines() {
        let t = line.trim_start();
        if t.starts_with('[') {
            let name = t.trim_start_matches('[').trim_start();
            inside = name.starts_with("montecarlo]")
                || name.starts_with("montecarlo.")
                || name.starts_with("montecarlo ]");
        }
        if !inside {
            out.push_str(line);
        }
        out.push('\n');
    }
    out
}

/// The `[montecarlo]` section of the built-in robustness study: `βe ±20 %`, `ps ±10 %`,
/// `M ±50 %` (uniform), and a load step at 1 s of `U(0, 0.3)·ps·A1`.
pub fn robustness_spec() -> MonteCarloSpec {
    let u = |low: f64, high: f64| Some(Distribution::Uniform { low, high });
    MonteCarloSpec {
        parameters: Parameters {
            bulk_modulus: u(0.8, 1.2),
            supply_pressure: u(0.9, 1.1),
            mass: u(0.5, 1.5),
            ..Parameters::default()
        },
        load_step: Some(LoadStepSpec {
            force_fraction: u(0.0, 0.3),
            force_n: None,
            time_s: Distribution::Fixed { value: 1.0 },
        }),
        ..MonteCarloSpec::default()
    }
}

/// RK4 substeps per sample of the built-in robustness study (see [`robustness_scenario_toml`]).
pub const ROBUSTNESS_SUBSTEPS: usize = 1;

/// The built-in robustness study: the paper's dynamic experiment (`builtin("paper-dynamic")`)
/// on the two-chamber model, with [`robustness_spec`]. Returned as the text of a study scenario
/// file (so that it can be written out, edited and rerun with `vscpid montecarlo`).
pub fn robustness_scenario_toml() -> Result<String, StudyError> {
    let mut s =
        vscpid_sim::builtin("paper-dynamic").map_err(|e| StudyError::Setup(e.to_string()))?;
    s.name = "robustness-dynamic-twochamber".into();
    s.description =
        "Robustness study: paper-dynamic on the two-chamber model, βe ±20 %, ps ±10 %, \
                     M ±50 %, load step 0-30 % of ps·A1 at 1 s"
            .into();
    s.plant.model = PlantModelKind::Twochamber;
    // One RK4 step per 100 µs sample (the scenario's 4 cost 3× more CPU): the study's metrics
    // change by at most 0.6 % in the mean and 2 % in any single run against 16 substeps,
    // against 8 % between the controllers it compares (convergence check in
    // `docs/robustness.md`). `paper-dynamic` itself, and `vscpid reproduce`, keep 4.
    s.sample.substeps = ROBUSTNESS_SUBSTEPS;
    let mut text = s.to_toml_string();
    #[derive(serde::Serialize)]
    struct Wrap {
        montecarlo: MonteCarloSpec,
    }
    text.push('\n');
    text.push_str(
        &toml::to_string(&Wrap {
            montecarlo: robustness_spec(),
        })
        .map_err(|e| StudyError::Setup(e.to_string()))?,
    );
    Ok(text)
}

#[cfg(test)]
mod tests {
    use super::*;
    use vscpid_sim::run_scenario_with_metrics;

    #[test]
    fn robustness_scenario_parses_back() {
        let text = robustness_scenario_toml().unwrap();
        let st = parse_study_scenario(&text, "robustness", None).unwrap();
        assert_eq!(st.montecarlo, robustness_spec());
        assert_eq!(st.scenario.plant.model, PlantModelKind::Twochamber);
        assert!(max_force_n(&st.scenario) > 1e4);
        // The study's own fidelity; the built-in scenario it starts from keeps its default.
        assert_eq!(st.scenario.sample.substeps, ROBUSTNESS_SUBSTEPS);
        let base = vscpid_sim::builtin("paper-dynamic").unwrap();
        assert_eq!(base.sample.substeps, 4);
        assert_eq!(base.sample.rate_hz, st.scenario.sample.rate_hz);
    }

    #[test]
    fn unknown_scenario_keys_still_fail_in_the_simulator() {
        let e = parse_study_scenario("duration_z = 1.0\n[montecarlo]\nruns = 2\n", "x.toml", None)
            .unwrap_err();
        assert!(e.to_string().contains("duration_z"), "{e}");
        // The simulator's errors give the lines of the user's file, [montecarlo] and all.
        let text = "name = \"x\"\n[montecarlo]\nruns = 2\n[montecarlo.parameters]\n\
                    mass = { distribution = \"uniform\", low = 0.9, high = 1.1 }\n\
                    [[controllers]]\nkind = \"pid\"\nkpp = 1.0\n";
        let e = parse_study_scenario(text, "x.toml", None).unwrap_err();
        // The key's own line (8), not its table's header.
        assert!(
            e.to_string()
                .contains("controllers[0].kpp (line 8, column 1): unknown field `kpp`"),
            "{e}"
        );
    }

    #[test]
    fn sample_scenario_applies_factors_and_load() {
        let st = parse_study_scenario(&robustness_scenario_toml().unwrap(), "r", None).unwrap();
        let sample = Sample {
            index: 3,
            factors: [1.1, 0.95, 1.4, 1.0, 1.0, 1.0, 1.0],
            load: Some(crate::sampling::LoadDraw {
                force: LoadForce::FractionOfMax(0.2),
                time_s: 1.0,
            }),
        };
        let s = scenario_for_sample(&st.scenario, &sample, 1);
        assert_eq!(s.uncertainty.mass, 1.4);
        assert_eq!(s.uncertainty.supply_pressure, 0.95);
        let steps: Vec<_> = s
            .disturbance
            .iter()
            .filter(|d| matches!(d, DisturbanceSpec::LoadStep { .. }))
            .collect();
        assert_eq!(steps.len(), 1);
        if let DisturbanceSpec::LoadStep { force_n, .. } = steps[0] {
            assert!((force_n - 0.2 * max_force_n(&st.scenario)).abs() < 1e-9);
        }
    }

    #[test]
    fn every_study_metric_is_computed_by_its_lean_mode() {
        // The study's scenario, shortened, with a load step: every metric is defined.
        let st = parse_study_scenario(&robustness_scenario_toml().unwrap(), "r", None).unwrap();
        let sample = Sample {
            index: 0,
            factors: [1.1, 0.95, 1.4, 1.0, 1.0, 1.0, 1.0],
            load: Some(crate::sampling::LoadDraw {
                force: LoadForce::FractionOfMax(0.2),
                time_s: 1.0,
            }),
        };
        let s = scenario_for_sample(&st.scenario, &sample, 1);
        for ci in 0..s.controllers.len() {
            let full = vscpid_sim::run_scenario(&s, ci, &mut []).unwrap();
            for (kind, name) in MetricKind::ALL {
                let needs = kind.needs();
                let lean = run_scenario_with_metrics(&s, ci, needs, &mut []).unwrap();
                let want = kind.value(&full.metrics).unwrap();
                let got = kind.value(&lean.metrics).unwrap();
                assert_eq!(got.to_bits(), want.to_bits(), "{name}, controller {ci}");
                // The metric really depends on its group: without it, it is blank.
                if needs != MetricNeeds::CORE {
                    let core =
                        run_scenario_with_metrics(&s, ci, MetricNeeds::CORE, &mut []).unwrap();
                    assert!(
                        kind.value(&core.metrics).map_or(true, |v| !v.is_finite()),
                        "{name} is computed without its group"
                    );
                }
            }
        }
        // The evaluator takes the union of its metrics' needs.
        let mut spec = st.montecarlo.clone();
        spec.metrics = Some(vec!["rmse".into(), "phase_lag".into(), "effort".into()]);
        let ev = SimEvaluator::new(st.scenario.clone(), &spec, 1).unwrap();
        assert_eq!(
            ev.needs,
            MetricNeeds {
                phase_lag: true,
                control: true,
                ..MetricNeeds::CORE
            }
        );
        let ev = SimEvaluator::new(st.scenario.clone(), &st.montecarlo, 1).unwrap();
        assert_eq!(ev.needs, MetricNeeds::CORE);
    }

    #[test]
    fn batched_evaluation_equals_one_by_one() {
        // The robustness study's draws on the paper model (batched), shortened, with a noisy
        // sensor in some runs and every metric: `evaluate_many` gives `evaluate`'s outcomes.
        let mut base = vscpid_sim::builtin("paper-dynamic").unwrap();
        base.duration_s = 0.3;
        let mut spec = robustness_spec();
        spec.load_step.as_mut().unwrap().time_s = Distribution::Uniform {
            low: 0.1,
            high: 0.2,
        };
        spec.metrics = Some(MetricKind::ALL.iter().map(|(_, n)| n.to_string()).collect());
        let sampler = crate::sampling::Sampler::new(spec.clone(), 5);
        let samples: Vec<Sample> = (0..11).map(|i| sampler.sample(i)).collect();
        for sensing in [
            SensingSpec::default(),
            SensingSpec::Realistic {
                position_noise_std_m: 1e-6,
                position_resolution_m: 1e-6,
                estimator_bandwidth_hz: 200.0,
                pressure_sensing: false,
                pressure_noise_std_pa: 1e4,
                seed: 0,
                delay_samples: 0,
                acceleration: vscpid_sim::sensing::AccelerationSource::Differentiate,
            },
        ] {
            let mut s = base.clone();
            s.sensing = sensing;
            let ev = SimEvaluator::new(s, &spec, 3).unwrap();
            let many = ev.evaluate_many(&samples);
            for (sample, got) in samples.iter().zip(&many) {
                let want = ev.evaluate(sample);
                assert_eq!(
                    format!("{got:?}"),
                    format!("{want:?}"),
                    "run {}",
                    sample.index
                );
            }
        }
    }

    #[test]
    fn unknown_metric_and_controller_are_errors() {
        let st = parse_study_scenario(&robustness_scenario_toml().unwrap(), "r", None).unwrap();
        let mut spec = st.montecarlo.clone();
        spec.metrics = Some(vec!["rmse".into(), "rsme".into()]);
        let e = SimEvaluator::new(st.scenario.clone(), &spec, 1).unwrap_err();
        assert!(
            e.to_string().contains("montecarlo.metrics") && e.to_string().contains("rsme"),
            "{e}"
        );
        let mut spec = st.montecarlo.clone();
        spec.controllers = Some(vec!["LQR".into()]);
        let e = SimEvaluator::new(st.scenario.clone(), &spec, 1).unwrap_err();
        assert!(e.to_string().contains("VSCPID"), "{e}");
    }
}
