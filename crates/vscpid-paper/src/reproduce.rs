//! The reproduction: the paper's two experiments (static: `paper-static`, Figures 3–4; dynamic:
//! `paper-dynamic`, Figures 5–6) × the two plant models (the paper's third-order model and the
//! two-chamber model) × PID, VSPID and VSCPID with the paper's gains (24)–(25): 12 runs, each
//! classified by `vscpid_sim::outcome`, the Theorem 1 check of each experiment, and the six
//! claims per model.
//!
//! [`reproduce`] runs everything (in parallel, rayon) and returns a [`Reproduction`];
//! [`reproduce_with`] lets a front end run each [`PlannedRun`] itself with its own observers
//! (CSV files, traces for plots) and collect what they gathered.
//!
//! ```
//! use vscpid_paper::reproduce::{reproduce, Options};
//!
//! // The 12 runs, shortened to 20 ms (the defaults are 3 s and 5 s).
//! let r = reproduce(&Options { duration_s: Some(0.02) }).unwrap();
//! assert_eq!(r.runs.len(), 12);
//! assert_eq!(r.claims.len(), 2); // one set of six claims per plant model
//! assert!(r.claims.iter().all(|c| c.len() == 6));
//! assert!(r.theorem1[0].is_ok());
//! ```

use std::sync::Arc;

use rayon::prelude::*;
use vscpid_sim::outcome::{ClassifiedRun, RunOutcome};
use vscpid_sim::scenario::PlantModelKind;
use vscpid_sim::{MetricNeeds, Observer, PreparedScenario, RunSummary, Scenario};

use crate::claims::all_claims;
use crate::theorem1::{theorem1, Theorem1};
use crate::verdict::{ClaimOutcome, ExperimentRuns, Law, RunResult};
use crate::PaperError;

/// One of the paper's experiments.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Experiment {
    /// The file-name key: `static`, `dynamic`.
    pub id: &'static str,
    /// The built-in scenario.
    pub builtin: &'static str,
    /// The paper's figure numbers `[trajectories, errors]`.
    pub figures: [u8; 2],
}

/// The two experiments, in report order.
pub const EXPERIMENTS: [Experiment; 2] = [
    Experiment {
        id: "static",
        builtin: "paper-static",
        figures: [3, 4],
    },
    Experiment {
        id: "dynamic",
        builtin: "paper-dynamic",
        figures: [5, 6],
    },
];

/// One of the plant models.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Model {
    /// The file-name key: `paper`, `twochamber`.
    pub id: &'static str,
    /// The model.
    pub kind: PlantModelKind,
}

/// The two plant models, in report order.
pub const MODELS: [Model; 2] = [
    Model {
        id: "paper",
        kind: PlantModelKind::Paper,
    },
    Model {
        id: "twochamber",
        kind: PlantModelKind::Twochamber,
    },
];

/// Options of the reproduction.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct Options {
    /// Shorten (or lengthen) every run to this duration (s); `None`: the built-ins' own.
    pub duration_s: Option<f64>,
}

/// Where one run sits in the grid: indices into [`EXPERIMENTS`] and [`MODELS`], and the law.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Hash)]
pub struct RunKey {
    /// Index into [`EXPERIMENTS`].
    pub experiment: usize,
    /// Index into [`MODELS`].
    pub model: usize,
    /// The law.
    pub law: Law,
}

impl RunKey {
    /// The experiment.
    pub fn experiment(&self) -> &'static Experiment {
        &EXPERIMENTS[self.experiment]
    }

    /// The plant model.
    pub fn model(&self) -> &'static Model {
        &MODELS[self.model]
    }

    /// `{experiment}_{model}_{law}`, e.g. `static_paper_pid`.
    pub fn stem(&self) -> String {
        format!(
            "{}_{}_{}",
            self.experiment().id,
            self.model().id,
            self.law.id()
        )
    }
}

/// One of the 12 runs, ready to go.
#[derive(Clone, Debug)]
pub struct PlannedRun {
    /// Where it sits.
    pub key: RunKey,
    /// Its scenario (the built-in with the plant model chosen).
    pub scenario: Scenario,
    /// The scenario prepared once (its laws, plants and reference built), shared read-only by
    /// the runs of its three laws.
    pub prepared: Arc<PreparedScenario>,
    /// The controller of `key.law` in `scenario.controllers`.
    pub controller_index: usize,
}

impl PlannedRun {
    /// Runs it with `observers` (every metric computed) and classifies it.
    ///
    /// # Errors
    /// [`PaperError::Sim`] when it cannot be run at all (a failed run is an outcome).
    pub fn run(&self, observers: &mut [&mut dyn Observer]) -> Result<ClassifiedRun, PaperError> {
        self.prepared
            .run_classified(self.controller_index, MetricNeeds::ALL, observers)
            .map_err(|source| PaperError::Sim {
                context: format!(
                    "scenario `{}`, controller {}",
                    self.scenario.name,
                    self.key.law.label()
                ),
                source,
            })
    }
}

/// The scenario of `experiment` on `model`.
///
/// # Errors
/// An invalid `opts.duration_s`.
pub fn scenario(
    experiment: &Experiment,
    model: &Model,
    opts: &Options,
) -> Result<Scenario, PaperError> {
    let mut s = vscpid_sim::builtin(experiment.builtin)?;
    s.plant.model = model.kind;
    if let Some(d) = opts.duration_s {
        if !(d.is_finite() && d > 0.0) {
            return Err(PaperError::Invalid {
                field: "duration_s",
                value: d.to_string(),
                allowed: "finite and > 0",
            });
        }
        s.duration_s = d;
    }
    Ok(s)
}

/// The 12 runs, experiments × models × laws in that nesting order.
///
/// # Errors
/// As [`scenario`]; [`PaperError::MissingLaw`] if a built-in lacks a law.
pub fn plan(opts: &Options) -> Result<Vec<PlannedRun>, PaperError> {
    plan_for(&scenarios(opts)?)
}

/// The scenarios of the grid, `[experiment][model]` (what [`Reproduction::scenarios`] holds).
///
/// # Errors
/// As [`scenario`].
pub fn scenarios(opts: &Options) -> Result<Vec<Vec<Scenario>>, PaperError> {
    EXPERIMENTS
        .iter()
        .map(|e| MODELS.iter().map(|m| scenario(e, m, opts)).collect())
        .collect()
}

/// The 12 runs of a grid of scenarios `[experiment][model]` (e.g. [`scenarios`] edited by a
/// reading of `crate::claim_map`), in [`plan`] order.
///
/// # Errors
/// [`PaperError::Sim`] for a scenario that does not validate, [`PaperError::MissingLaw`] if a
/// scenario lacks a law; [`PaperError::Invalid`] for a grid
/// that is not 2 × 2.
pub fn plan_for(grid: &[Vec<Scenario>]) -> Result<Vec<PlannedRun>, PaperError> {
    if grid.len() != EXPERIMENTS.len() || grid.iter().any(|r| r.len() != MODELS.len()) {
        return Err(PaperError::Invalid {
            field: "scenarios",
            value: format!("{} rows", grid.len()),
            allowed: "[experiment][model]: 2 × 2",
        });
    }
    let mut runs = Vec::with_capacity(12);
    for (ei, row) in grid.iter().enumerate() {
        for (mi, s) in row.iter().enumerate() {
            let prepared =
                Arc::new(PreparedScenario::new(s).map_err(|source| PaperError::Sim {
                    context: format!("scenario `{}`", s.name),
                    source,
                })?);
            for law in Law::ALL {
                let controller_index = s
                    .controllers
                    .iter()
                    .position(|c| Law::of(c) == Some(law))
                    .ok_or_else(|| PaperError::MissingLaw {
                    scenario: s.name.clone(),
                    law: law.label(),
                })?;
                runs.push(PlannedRun {
                    key: RunKey {
                        experiment: ei,
                        model: mi,
                        law,
                    },
                    scenario: s.clone(),
                    prepared: Arc::clone(&prepared),
                    controller_index,
                });
            }
        }
    }
    Ok(runs)
}

/// One run of the reproduction.
#[derive(Clone, Debug, PartialEq)]
pub struct ReproducedRun {
    /// Where it sits.
    pub key: RunKey,
    /// Its classification.
    pub outcome: RunOutcome,
    /// Its metrics and counters, when it reached its end (also when it failed by leaving its
    /// bound or by a controller fault).
    pub summary: Option<RunSummary>,
}

impl ReproducedRun {
    /// `ok`, or `failed: {detail}` (the `status` column of `metrics.csv`).
    pub fn status(&self) -> String {
        match &self.outcome {
            RunOutcome::Completed => "ok".into(),
            RunOutcome::Failed { detail, .. } => format!("failed: {detail}"),
        }
    }

    /// The run as the claims see it.
    pub fn result(&self) -> RunResult {
        RunResult::from_run(&self.outcome, self.summary.as_ref().map(|s| &s.metrics))
    }
}

/// Everything the reproduction found.
#[derive(Clone, Debug)]
pub struct Reproduction {
    /// The scenarios, `[experiment][model]`.
    pub scenarios: Vec<Vec<Scenario>>,
    /// The 12 runs, in [`plan`] order.
    pub runs: Vec<ReproducedRun>,
    /// Theorem 1 for each experiment's VSCPID gains (the paper model's scenario).
    pub theorem1: Vec<Result<Theorem1, PaperError>>,
    /// The six claims per model, in [`MODELS`] order.
    pub claims: Vec<Vec<ClaimOutcome>>,
}

impl Reproduction {
    /// The three runs of `experiment` on `model` (indices), in law order.
    pub fn runs_of(&self, experiment: usize, model: usize) -> Vec<&ReproducedRun> {
        self.runs
            .iter()
            .filter(|r| r.key.experiment == experiment && r.key.model == model)
            .collect()
    }

    /// The failed runs.
    pub fn failed(&self) -> impl Iterator<Item = &ReproducedRun> {
        self.runs.iter().filter(|r| r.outcome.is_failed())
    }
}

/// Runs the 12 simulations in parallel and judges them.
///
/// # Errors
/// As [`plan`], and any run that cannot be run at all.
pub fn reproduce(opts: &Options) -> Result<Reproduction, PaperError> {
    reproduce_with(opts, |p: &PlannedRun| {
        Ok::<_, PaperError>((p.run(&mut [])?, ()))
    })
    .map(|(r, _)| r)
}

/// [`reproduce`] with each run done by `run` (in parallel): it calls [`PlannedRun::run`] with
/// its own observers and returns the classified run and whatever it collected (`T`), in plan
/// order beside the [`Reproduction`].
///
/// # Errors
/// As [`reproduce`], and the first error of `run`.
pub fn reproduce_with<T, E, F>(opts: &Options, run: F) -> Result<(Reproduction, Vec<T>), E>
where
    T: Send,
    E: From<PaperError> + Send,
    F: Fn(&PlannedRun) -> Result<(ClassifiedRun, T), E> + Sync,
{
    let planned = plan(opts)?;
    let done: Vec<Result<(ClassifiedRun, T), E>> = planned.par_iter().map(&run).collect();
    let mut runs = Vec::with_capacity(planned.len());
    let mut extra = Vec::with_capacity(planned.len());
    for (p, r) in planned.iter().zip(done) {
        let (c, t) = r?;
        runs.push(ReproducedRun {
            key: p.key,
            outcome: c.outcome,
            summary: c.summary,
        });
        extra.push(t);
    }
    let scenarios = scenarios(opts)?;
    let theorem1 = scenarios.iter().map(|row| theorem1(&row[0])).collect();
    let claims = judge(&scenarios, &runs)?;
    Ok((
        Reproduction {
            scenarios,
            runs,
            theorem1,
            claims,
        },
        extra,
    ))
}

/// The six claims per model (in [`MODELS`] order) of the runs of a grid of scenarios
/// `[experiment][model]`: the rules of `crate::claims` on what each run gave. [`reproduce`]
/// and `crate::claim_map` both judge through this.
///
/// # Errors
/// [`PaperError::MissingLaw`] when a run of the grid is missing; a scenario's reference that
/// cannot be built.
pub fn judge(
    grid: &[Vec<Scenario>],
    runs: &[ReproducedRun],
) -> Result<Vec<Vec<ClaimOutcome>>, PaperError> {
    (0..MODELS.len())
        .map(|mi| {
            let stat = experiment_runs(grid, runs, 0, mi)?;
            let dynamic = experiment_runs(grid, runs, 1, mi)?;
            Ok(all_claims(&stat, &dynamic))
        })
        .collect()
}

fn experiment_runs(
    grid: &[Vec<Scenario>],
    runs: &[ReproducedRun],
    experiment: usize,
    model: usize,
) -> Result<ExperimentRuns, PaperError> {
    let get = |law: Law| {
        runs.iter()
            .find(|r| r.key.experiment == experiment && r.key.model == model && r.key.law == law)
            .map(ReproducedRun::result)
            .ok_or_else(|| PaperError::MissingLaw {
                scenario: EXPERIMENTS[experiment].builtin.into(),
                law: law.label(),
            })
    };
    let height = grid[experiment][model]
        .build_reference()?
        .step_info()
        .map_or(0.0, |(_, initial, fin)| fin - initial);
    Ok(ExperimentRuns {
        pid: get(Law::Pid)?,
        vspid: get(Law::Vspid)?,
        vscpid: get(Law::Vscpid)?,
        setpoint_height_m: height,
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn the_plan_is_experiments_by_models_by_laws() {
        let p = plan(&Options::default()).unwrap();
        assert_eq!(p.len(), 12);
        assert_eq!(p[0].key.stem(), "static_paper_pid");
        assert_eq!(p[4].key.stem(), "static_twochamber_vspid");
        assert_eq!(p[11].key.stem(), "dynamic_twochamber_vscpid");
        for r in &p {
            assert_eq!(
                Law::of(&r.scenario.controllers[r.controller_index]),
                Some(r.key.law)
            );
            assert_eq!(r.scenario.plant.model, r.key.model().kind);
            assert_eq!(r.scenario.name, r.key.experiment().builtin);
        }
        let e = plan(&Options {
            duration_s: Some(f64::NAN),
        })
        .unwrap_err();
        assert!(e.to_string().contains("duration_s"), "{e}");
    }
}
