//! [`identify`]: from measured records to estimates with their uncertainty, fit quality and
//! an identifiability report.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, AtomicUsize, Ordering};

use rayon::prelude::*;
use vscpid_plant::ValveDynamics;
use vscpid_sim::scenario::{PlantModelKind, Scenario};

use crate::error::IdentifyError;
use crate::fit::{initial_sigma, minimise, screened_starts, Progress, StartOutcome};
use crate::model::{model_signals, working_scenario, Compared, FitModel};
use crate::params::ParameterSpace;
use crate::record::{Record, Signal};
use crate::replay::{replay, InputKind, PreparedRecord};
use crate::report::{Finding, ParameterEstimate, RecordComparison, SignalFit};
use crate::stats::{covariance, fit_percent, rmse, whiteness};

/// The length of record (s) on which several starts are screened and given their short runs.
pub const SCREENING_S: f64 = 2.0;

/// The optimiser's evaluation budget per parameter of each start's screening run.
pub const SCREENING_PATIENCE: usize = 3;

/// Which record column drives the model.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum InputChoice {
    /// The valve command when the records have `spool_command_m` and the scenario's plant has
    /// valve dynamics; otherwise the measured spool `spool_m` (or the command, when that is
    /// all the records have).
    #[default]
    Auto,
    /// The measured spool position `spool_m` (the valve dynamics bypassed).
    Spool,
    /// The valve command `spool_command_m` through the scenario's valve dynamics.
    Command,
}

/// What to fit and how.
#[derive(Clone, Debug, PartialEq)]
pub struct IdentifyOptions {
    /// The scenario keys to estimate.
    pub fit: Vec<String>,
    /// Bounds `key -> (lo, hi)`; default `[start/100, 100·start]` (see [`crate::params`]).
    pub bounds: BTreeMap<String, (f64, f64)>,
    /// Start values `key -> value`; default the scenario's values.
    pub start: BTreeMap<String, f64>,
    /// The number of starts, `>= 1` (default 4: the output-error cost of an underdamped
    /// hydraulic resonance has local minima a few tens of percent from the truth in the bulk
    /// modulus).
    pub starts: usize,
    /// The seed of the spread of starts.
    pub seed: u64,
    /// The input column.
    pub input: InputChoice,
    /// Known noise standard deviations per signal (SI); the others are estimated.
    pub noise: BTreeMap<Signal, f64>,
    /// Re-anchoring interval of the fit's cost (s); `0` = pure simulation.
    pub anchor_interval_s: f64,
    /// The largest integration step (s); default the scenario's `1/(rate_hz·substeps)`.
    pub max_step_s: Option<f64>,
    /// The optimiser's evaluation budget per parameter and start.
    pub patience: usize,
}

impl Default for IdentifyOptions {
    fn default() -> Self {
        Self {
            fit: Vec::new(),
            bounds: BTreeMap::new(),
            start: BTreeMap::new(),
            starts: 4,
            seed: 1,
            input: InputChoice::Auto,
            noise: BTreeMap::new(),
            anchor_interval_s: 1.0,
            max_step_s: None,
            patience: 30,
        }
    }
}

impl IdentifyOptions {
    /// Checks the options' ranges.
    ///
    /// # Errors
    /// [`IdentifyError::Option`] naming the option.
    pub fn validate(&self) -> Result<(), IdentifyError> {
        if !(1..=1000).contains(&self.starts) {
            return Err(IdentifyError::option("starts", self.starts, "in [1, 1000]"));
        }
        if !(self.anchor_interval_s.is_finite() && self.anchor_interval_s >= 0.0) {
            return Err(IdentifyError::option(
                "anchor_interval_s",
                self.anchor_interval_s,
                "finite and >= 0 (0: no re-anchoring)",
            ));
        }
        if let Some(h) = self.max_step_s {
            if !(h.is_finite() && h > 0.0) {
                return Err(IdentifyError::option("max_step_s", h, "finite and > 0"));
            }
        }
        if !(1..=10_000).contains(&self.patience) {
            return Err(IdentifyError::option(
                "patience",
                self.patience,
                "in [1, 10000]",
            ));
        }
        for (s, v) in &self.noise {
            if !(v.is_finite() && *v > 0.0) {
                return Err(IdentifyError::option(
                    &format!("noise {}", s.column()),
                    v,
                    "a finite standard deviation > 0",
                ));
            }
        }
        Ok(())
    }
}

/// The noise level of a signal.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct NoiseLevel {
    /// The standard deviation (SI) the residuals were weighted with.
    pub sigma: f64,
    /// Whether it was estimated from the residuals (else given).
    pub estimated: bool,
}

/// The result of [`identify`].
#[derive(Clone, Debug)]
pub struct Identification {
    /// The user's scenario with the estimates written in and `[uncertainty]` reset: runnable by
    /// every other command.
    pub scenario: Scenario,
    /// The input column that drove the model.
    pub input: InputKind,
    /// The estimates, in `--fit` order.
    pub parameters: Vec<ParameterEstimate>,
    /// The correlation matrix of the estimates (`NaN` where not determined).
    pub correlation: Vec<Vec<f64>>,
    /// The noise level of each compared signal.
    pub noise: BTreeMap<Signal, NoiseLevel>,
    /// Every start's outcome, the user's start first (the others after their screening run).
    pub starts: Vec<StartOutcome>,
    /// The index in `starts` of the start the estimate comes from.
    pub best_start: usize,
    /// Per record and signal, fit and validation.
    pub fits: Vec<SignalFit>,
    /// Each record with the simulated signals.
    pub comparisons: Vec<RecordComparison>,
    /// The identifiability report.
    pub findings: Vec<Finding>,
    /// `s²` of the weighted residuals at the optimum.
    pub s2: f64,
    /// Degrees of freedom.
    pub dof: usize,
    /// Residuals in the fit.
    pub residual_count: usize,
    /// Model replays made.
    pub replays: usize,
    /// The integration step used (s).
    pub max_step_s: f64,
    /// The re-anchoring interval used (s).
    pub anchor_interval_s: f64,
}

fn choose_input(
    scenario: &Scenario,
    records: &[&Record],
    choice: InputChoice,
) -> Result<InputKind, IdentifyError> {
    let all_have = |k: InputKind| records.iter().all(|r| k.of(r).is_some());
    let has_valve_dynamics = scenario.plant.model == PlantModelKind::Twochamber
        && scenario.plant.twochamber.valve_dynamics != ValveDynamics::None;
    let kind = match choice {
        InputChoice::Spool => InputKind::Spool,
        InputChoice::Command => InputKind::Command,
        InputChoice::Auto => {
            if all_have(InputKind::Command) && (has_valve_dynamics || !all_have(InputKind::Spool)) {
                InputKind::Command
            } else {
                InputKind::Spool
            }
        }
    };
    if let Some(r) = records.iter().find(|r| kind.of(r).is_none()) {
        return Err(IdentifyError::data(
            &r.name,
            Some(1),
            format!(
                "no column `{}`: the model's input is {} (set the input with --input spool|command, or map a column with --column {}=NAME)",
                kind.column(),
                match kind {
                    InputKind::Spool => "the measured spool position",
                    InputKind::Command => "the valve command",
                },
                kind.column()
            ),
        ));
    }
    Ok(kind)
}

/// The slowest time constant (s) of the plant's valve dynamics, 0 without.
fn valve_time_constant_s(s: &Scenario) -> f64 {
    if s.plant.model != PlantModelKind::Twochamber {
        return 0.0;
    }
    match s.plant.twochamber.valve_dynamics {
        ValveDynamics::None => 0.0,
        ValveDynamics::FirstOrder { time_constant_s } => time_constant_s,
        ValveDynamics::SecondOrder {
            natural_frequency_rad_s,
            damping_ratio,
        } => 1.0 / (damping_ratio.max(0.05) * natural_frequency_rad_s),
    }
}

fn check_record_length(s: &Scenario, r: &Record) -> Result<(), IdentifyError> {
    let period = 2.0 * std::f64::consts::PI / crate::scales::PlantScales::of(s).hydraulic_rad_s;
    let slowest = period.max(valve_time_constant_s(s));
    if r.duration_s() < 20.0 * slowest {
        return Err(IdentifyError::data(
            &r.name,
            None,
            format!(
                "{:.4} s long: a record must span at least 20 of the model's slowest time constants ({:.4} s: the hydraulic period at mid-stroke or the valve's time constant), {:.3} s here",
                r.duration_s(),
                slowest,
                20.0 * slowest
            ),
        ));
    }
    Ok(())
}

/// Fits `options.fit` of `scenario`'s plant to the `fit` records and checks the result on the
/// `validate` records. `progress` is called after each stage (from the calling thread or a
/// worker of the current rayon pool).
///
/// # Errors
/// [`IdentifyError`] for an unusable record, option or key (before any replay), or when
/// no start reaches a finite cost.
pub fn identify(
    scenario: &Scenario,
    fit: &[Record],
    validate: &[Record],
    options: &IdentifyOptions,
    progress: &(dyn Fn(&Progress) + Sync),
) -> Result<Identification, IdentifyError> {
    identify_with_cancel(
        scenario,
        fit,
        validate,
        options,
        progress,
        &AtomicBool::new(false),
    )
}

/// [`identify`] that stops early once `cancel` is set (from another thread, a signal
/// handler, …): no model replay starts after that (each takes one simulation of the records,
/// so the call returns within about one replay) and the result is
/// [`IdentifyError::Cancelled`].
///
/// # Errors
/// As [`identify`], and [`IdentifyError::Cancelled`].
pub fn identify_with_cancel(
    scenario: &Scenario,
    fit: &[Record],
    validate: &[Record],
    options: &IdentifyOptions,
    progress: &(dyn Fn(&Progress) + Sync),
    cancel: &AtomicBool,
) -> Result<Identification, IdentifyError> {
    let stopped = || -> Result<(), IdentifyError> {
        if cancel.load(Ordering::Relaxed) {
            Err(IdentifyError::Cancelled)
        } else {
            Ok(())
        }
    };
    options.validate()?;
    if fit.is_empty() {
        return Err(IdentifyError::option(
            "--data",
            "none",
            "at least one fit record",
        ));
    }
    scenario.validate()?;
    let all: Vec<&Record> = fit.iter().chain(validate).collect();
    let input = choose_input(scenario, &all, options.input)?;
    if input == InputKind::Spool
        && scenario.plant.model == PlantModelKind::Twochamber
        && options.fit.iter().any(|k| k.contains(".valve_dynamics."))
    {
        let key = options
            .fit
            .iter()
            .find(|k| k.contains(".valve_dynamics."))
            .cloned()
            .unwrap_or_default();
        return Err(IdentifyError::key(
            &key,
            "the valve dynamics are bypassed when the measured spool position drives the model: log the valve command as spool_command_m (or pass --input command) to fit them",
        ));
    }
    let work = working_scenario(scenario, input);
    let space = ParameterSpace::new(&work, &options.fit, &options.bounds, &options.start)?;
    for r in &all {
        check_record_length(&work, r)?;
    }
    let max_step_s = options
        .max_step_s
        .unwrap_or(1.0 / (work.sample.rate_hz * work.sample.substeps as f64));
    let signals_of = |r: &Record| -> Compared {
        let model = model_signals(work.plant.model);
        Compared {
            signals: r
                .outputs
                .iter()
                .map(|(s, _)| *s)
                .filter(|s| model.contains(s))
                .collect(),
        }
    };
    let prepare = |r: &Record| {
        PreparedRecord::new(
            r,
            input,
            max_step_s,
            options.anchor_interval_s,
            work.initial_position_m,
        )
    };
    let model = FitModel {
        space,
        records: fit.to_vec(),
        prepared: fit.iter().map(prepare).collect(),
        compared: fit.iter().map(signals_of).collect(),
        anchored: options.anchor_interval_s > 0.0,
        cancel,
    };
    if model.compared.iter().all(|c| c.signals.is_empty()) {
        return Err(IdentifyError::data(
            &fit[0].name,
            None,
            "no measured signal the model outputs (the paper model outputs position_m and velocity_m_per_s)",
        ));
    }
    // The start must be a valid plant.
    model.plants_at(&model.space.starts())?;

    let replays = AtomicUsize::new(0);
    let mut sigma = initial_sigma(&model, &options.noise);
    let patience = options.patience;
    let user_start = model.space.starts();
    // Several starts are screened and given their short runs on the first SCREENING_S of
    // each record (ranking the starts needs no more); the best then runs on the whole data.
    let screen_model = if options.starts > 1 {
        model.truncated(
            SCREENING_S,
            input,
            max_step_s,
            options.anchor_interval_s,
            work.initial_position_m,
        )
    } else {
        model.clone()
    };
    let starts: Vec<Vec<f64>> = std::iter::once(user_start.clone())
        .chain(screened_starts(
            &screen_model,
            options.starts,
            options.seed,
            &sigma,
            &replays,
        ))
        .collect();
    let n_starts = starts.len();
    let done = AtomicUsize::new(0);
    // Every start gets a short run; the best is then run to convergence (a single start
    // runs to convergence at once).
    let screening = if n_starts > 1 {
        SCREENING_PATIENCE.min(patience)
    } else {
        patience
    };
    let mut outcomes: Vec<StartOutcome> = starts
        .par_iter()
        .map(|s| {
            let o = minimise(&screen_model, s, sigma, screening, &replays);
            let k = done.fetch_add(1, Ordering::Relaxed) + 1;
            progress(&Progress {
                stage: format!("start {k}/{n_starts}"),
                replays: replays.load(Ordering::Relaxed),
                best_cost: o.cost,
            });
            o
        })
        .collect();
    stopped()?;
    let failed_cost = 0.5 * crate::model::FAILED_RESIDUAL.powi(2);
    let best_index = outcomes
        .iter()
        .enumerate()
        .filter(|(_, o)| o.cost.is_finite() && o.cost < failed_cost * 0.5)
        .min_by(|a, b| a.1.cost.total_cmp(&b.1.cost))
        .map(|(i, _)| i)
        .ok_or_else(|| {
            IdentifyError::Fit(format!(
                "the model could not be simulated along any of {n_starts} start(s) (its state became non-finite): check the scenario's plant values and the record's units"
            ))
        })?;
    if n_starts > 1 {
        let b = &outcomes[best_index];
        let mut o = minimise(&model, &b.estimate, sigma, patience, &replays);
        o.start.clone_from(&b.start);
        o.evaluations += b.evaluations;
        progress(&Progress {
            stage: format!("best start ({}) to convergence", best_index + 1),
            replays: replays.load(Ordering::Relaxed),
            best_cost: o.cost,
        });
        outcomes[best_index] = o;
    }
    stopped()?;
    let best = outcomes[best_index].clone();
    let mut estimate = best.estimate.clone();
    // Noise re-estimation rounds.
    for round in 0..3 {
        let Some(raw) = model.raw_residuals(&estimate, model.anchored) else {
            break;
        };
        let rms = model.rms_per_signal(&raw);
        let mut change = 0.0f64;
        for s in Signal::ALL {
            let i = s as usize;
            if options.noise.contains_key(&s) || !rms[i].is_finite() || rms[i] <= 0.0 {
                continue;
            }
            change = change.max((rms[i] / sigma[i] - 1.0).abs());
            sigma[i] = rms[i];
        }
        if change < 0.02 {
            break;
        }
        let o = minimise(&model, &estimate, sigma, patience, &replays);
        progress(&Progress {
            stage: format!("noise round {}", round + 1),
            replays: replays.load(Ordering::Relaxed),
            best_cost: o.cost,
        });
        estimate = o.estimate;
    }

    stopped()?;
    let cov = covariance(&model, &estimate, &sigma);
    stopped()?;
    progress(&Progress {
        stage: "statistics".into(),
        replays: replays.load(Ordering::Relaxed),
        best_cost: 0.5 * cov.s2 * cov.dof as f64,
    });
    let se = cov.std_errors();
    let parameters: Vec<ParameterEstimate> = model
        .space
        .params()
        .iter()
        .enumerate()
        .map(|(i, p)| ParameterEstimate {
            key: p.key.clone(),
            unit: p.unit,
            start: p.start,
            estimate: estimate[i],
            std_error: se[i],
            ci95: (estimate[i] - cov.t95 * se[i], estimate[i] + cov.t95 * se[i]),
            at_bound: p.at_bound(estimate[i]),
            bounds: (p.lower, p.upper),
        })
        .collect();
    let correlation = cov.correlation();

    // Pure simulations at the estimate, fit and validation records.
    let plants = model.plants_at(&estimate)?;
    let spool_limit = match work.plant.model {
        PlantModelKind::Twochamber => work.plant.twochamber.spool_stroke_m,
        PlantModelKind::Paper => f64::INFINITY,
    };
    let floor = (work.plant.model == PlantModelKind::Twochamber).then_some(
        work.plant.twochamber.pressure_floor_pa + 0.01 * work.plant.twochamber.supply_pressure_pa,
    );
    let records: Vec<(&Record, bool)> = fit
        .iter()
        .map(|r| (r, false))
        .chain(validate.iter().map(|r| (r, true)))
        .collect();
    let comparisons: Vec<RecordComparison> = records
        .par_iter()
        .map(
            |(r, validation)| -> Result<RecordComparison, IdentifyError> {
                let prep = PreparedRecord::new(r, input, max_step_s, 0.0, work.initial_position_m);
                let cmp = signals_of(r);
                let mut sim: Vec<Vec<f64>> = vec![Vec::with_capacity(r.len()); cmp.signals.len()];
                let (mut p1, mut p2) = (Vec::new(), Vec::new());
                let mut at_floor = 0usize;
                replay(&plants, r, &prep, false, &mut |_, o| {
                    for (j, s) in cmp.signals.iter().enumerate() {
                        sim[j].push(s.of(o).unwrap_or(f64::NAN));
                    }
                    if let (Some(a), Some(b)) = (o.cap_pressure_pa, o.rod_pressure_pa) {
                        p1.push(a);
                        p2.push(b);
                        if floor.is_some_and(|f| a <= f || b <= f) {
                            at_floor += 1;
                        }
                    }
                })
                .map_err(|f| {
                    IdentifyError::Fit(format!(
                        "{}: the model at the estimate blows up at t = {} s",
                        r.name, f.time_s
                    ))
                })?;
                let u = input.of(r).unwrap_or(&[]);
                let saturated = u.iter().filter(|v| v.abs() >= 0.999 * spool_limit).count();
                Ok(RecordComparison {
                    record: r.name.clone(),
                    validation: *validation,
                    time_s: r.time_s.clone(),
                    input_m: u.to_vec(),
                    signals: cmp
                        .signals
                        .iter()
                        .zip(sim)
                        .map(|(s, m)| (*s, r.output(*s).unwrap_or(&[]).to_vec(), m))
                        .collect(),
                    model_pressures_pa: (!p1.is_empty()).then_some((p1, p2)),
                    spool_saturated_fraction: saturated as f64 / r.len() as f64,
                    pressure_floor_fraction: at_floor as f64 / r.len() as f64,
                })
            },
        )
        .collect::<Result<_, _>>()?;
    // Whiteness of the residuals the statistics assume: those of the fit's cost (with its
    // re-anchoring), record by record; fit percentages and RMSE of the pure simulation.
    let cost_residuals: Vec<Option<Vec<f64>>> = records
        .par_iter()
        .map(|(r, _)| {
            let single = FitModel {
                space: model.space.clone(),
                records: vec![(*r).clone()],
                prepared: vec![prepare(r)],
                compared: vec![signals_of(r)],
                anchored: model.anchored,
                cancel,
            };
            single.raw_residuals(&estimate, model.anchored)
        })
        .collect();
    let fits: Vec<SignalFit> = comparisons
        .iter()
        .zip(&cost_residuals)
        .flat_map(|(c, cost)| {
            let k = c.signals.len();
            c.signals.iter().enumerate().map(move |(j, (s, y, m))| {
                let res: Vec<f64> = match cost {
                    Some(r) => r.iter().skip(j).step_by(k).copied().collect(),
                    None => y.iter().zip(m).map(|(a, b)| a - b).collect(),
                };
                SignalFit {
                    record: c.record.clone(),
                    validation: c.validation,
                    signal: *s,
                    fit_percent: fit_percent(y, m),
                    rmse: rmse(y, m),
                    whiteness: whiteness(&res),
                }
            })
        })
        .collect();

    let mut noise = BTreeMap::new();
    for c in &model.compared {
        for s in &c.signals {
            noise.insert(
                *s,
                NoiseLevel {
                    sigma: sigma[*s as usize],
                    estimated: !options.noise.contains_key(s),
                },
            );
        }
    }
    let findings = crate::findings::findings(&crate::findings::Inputs {
        parameters: &parameters,
        correlation: &correlation,
        cov: &cov,
        fits: &fits,
        comparisons: &comparisons,
        records: &all,
        model_signals: model_signals(work.plant.model),
    });
    let mut identified = scenario.clone();
    identified.uncertainty = vscpid_plant::ParameterScaling::default();
    let written = ParameterSpace::new(
        &identified,
        &options.fit,
        &BTreeMap::new(),
        &BTreeMap::new(),
    )
    .and_then(|s| s.scenario_at(&estimate))?;
    let residual_count = model.residual_count();
    Ok(Identification {
        scenario: written,
        input,
        parameters,
        correlation,
        noise,
        starts: outcomes,
        best_start: best_index,
        fits,
        comparisons,
        findings,
        s2: cov.s2,
        dof: cov.dof,
        residual_count,
        replays: replays.load(Ordering::Relaxed),
        max_step_s,
        anchor_interval_s: options.anchor_interval_s,
    })
}
