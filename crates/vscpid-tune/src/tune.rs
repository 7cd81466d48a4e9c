//! [`tune`]: the search, the robust objective and the constraint handling.
//!
//! **Objective.** The chosen metric of each plant run, aggregated over the in-sample plants as
//! their mean, 90th percentile or worst case. Every candidate meets the same plants (common
//! random numbers).
//!
//! **Constraints.** A candidate is feasible when, on at least `required_fraction` of the
//! plants (all, by default), every enforced run constraint and the linearised margins of
//! that plant ([`crate::linear`], the worse direction of motion) hold, and the Theorem 1
//! conditions (VSCPID) hold for the design model. The optimiser minimises
//! `objective / objective(start)` over feasible candidates and `PENALTY·(1 + violation)`
//! over infeasible ones, where the violation is the mean over the plants of `ln(1 + s)` of
//! each constraint's relative shortfall `s`, summed over the constraints: every feasible
//! candidate beats every infeasible one, and among infeasible ones the cost falls towards the
//! feasible set however far away it is (the logarithm keeps a shortfall of 100 times the limit
//! from drowning the others, without flattening it).
//!
//! **Search.** Nelder–Mead (argmin) in the bounded internal coordinates of each key
//! (`vscpid_identify::params`: logarithmic when the lower bound is positive), from the start
//! and one vertex per key half a radian away, for a budget of evaluations; each evaluation
//! runs the plants in parallel. Deterministic: nothing random but the plants, drawn from the
//! seed.

use std::collections::BTreeMap;
use std::sync::atomic::{AtomicBool, Ordering};
use std::sync::Mutex;

use argmin::core::{CostFunction, Executor};
use argmin::solver::neldermead::NelderMead;
use rayon::prelude::*;
use vscpid_sim::outcome::{run_classified, RunOutcome};
use vscpid_sim::scenario::{ControllerSpec, Scenario};
use vscpid_study::sim::MetricKind;

use crate::constraints::{ConstraintObserver, Enforce, Limits, PlantLimits, RunConstraints, NAMES};
use crate::error::TuneError;
use crate::keys::TunedKeys;
use crate::linear::{LinearMargins, PlantResponse};
use crate::plants::{out_of_sample_seed, plants, PlantSpread};

/// Cost of an infeasible candidate (plus its violation).
pub const PENALTY: f64 = 1e6;

/// Theorem 1's relative margins `[C1, C2, C3]` of a scenario's VS controller (supplied by the
/// caller, so that tuning checks what `vscpid stability` prints).
pub type Theorem1Fn<'a> = dyn Fn(&Scenario, usize) -> Result<[f64; 3], String> + Sync + 'a;

/// How the metric is aggregated over the plants.
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub enum Aggregate {
    /// The mean.
    #[default]
    Mean,
    /// The 90th percentile.
    P90,
    /// The worst case.
    Worst,
}

impl Aggregate {
    /// From its name (`mean`, `p90`, `worst`).
    pub fn from_name(s: &str) -> Option<Self> {
        match s {
            "mean" => Some(Self::Mean),
            "p90" => Some(Self::P90),
            "worst" => Some(Self::Worst),
            _ => None,
        }
    }

    /// Its name.
    pub fn name(self) -> &'static str {
        match self {
            Self::Mean => "mean",
            Self::P90 => "p90",
            Self::Worst => "worst",
        }
    }

    fn of(self, v: &[f64]) -> f64 {
        if v.is_empty() {
            return f64::NAN;
        }
        match self {
            Self::Mean => v.iter().sum::<f64>() / v.len() as f64,
            Self::Worst => v.iter().fold(f64::NEG_INFINITY, |a, b| a.max(*b)),
            Self::P90 => {
                let mut s = v.to_vec();
                s.sort_by(f64::total_cmp);
                let r = 0.9 * (s.len() - 1) as f64;
                let (i, f) = (r.floor() as usize, r.fract());
                s[i] + f * (s[(i + 1).min(s.len() - 1)] - s[i])
            }
        }
    }
}

/// What to tune and how.
#[derive(Clone, Debug)]
pub struct TuneOptions {
    /// The controller's name (default: the first controller).
    pub controller: Option<String>,
    /// The controller keys to tune.
    pub keys: Vec<String>,
    /// Bounds per key; defaults from the plant ([`crate::keys`]).
    pub bounds: BTreeMap<String, (f64, f64)>,
    /// The metric minimised.
    pub metric: MetricKind,
    /// Its aggregation over the plants.
    pub aggregate: Aggregate,
    /// In-sample plants (1 for the nominal spread).
    pub plants: usize,
    /// Plants on which the linearised margins are judged (the in-sample plants and more,
    /// drawn the same way; no run, so cheap); at least `plants`.
    pub margin_plants: usize,
    /// Out-of-sample plants of the final check.
    pub out_of_sample: usize,
    /// The plants' seed.
    pub seed: u64,
    /// The budget of candidate evaluations.
    pub evaluations: usize,
    /// The constraints' limits.
    pub limits: Limits,
    /// The fraction of in-sample plants on which every run constraint must hold.
    pub required_fraction: f64,
    /// Levels of the two-objective mode (tracking metric against control roughness): after
    /// the search, `pareto_levels − 1` further searches under roughness limits tightened in
    /// equal steps below the best candidate's (the ε-constraint method); 0 or 1: none.
    pub pareto_levels: usize,
}

impl Default for TuneOptions {
    fn default() -> Self {
        Self {
            controller: None,
            keys: Vec::new(),
            bounds: BTreeMap::new(),
            metric: MetricKind::Rmse,
            aggregate: Aggregate::Mean,
            plants: 64,
            margin_plants: 1024,
            out_of_sample: 200,
            seed: 1,
            evaluations: 60,
            limits: Limits::default(),
            required_fraction: 1.0,
            pareto_levels: 0,
        }
    }
}

/// One evaluated candidate.
#[derive(Clone, Debug, PartialEq)]
pub struct Evaluation {
    /// The tuned keys' values.
    pub values: Vec<f64>,
    /// The aggregated metric over the plants that completed.
    pub objective: f64,
    /// The fraction of plants on which each constraint of [`NAMES`] holds (Theorem 1: 1 or 0,
    /// one check of the design model; `NaN` where not applicable).
    pub pass_fraction: [f64; 8],
    /// Each constraint's worst relative margin over the plants.
    pub worst_margin: [f64; 8],
    /// Whether every enforced constraint holds.
    pub feasible: bool,
    /// The violation (0 when feasible).
    pub violation: f64,
    /// The linearised margins on the spread's nominal plant (the worse direction); the
    /// constraints take them on every plant.
    pub linear: Option<LinearMargins>,
    /// The fraction of plants on which every enforced constraint holds at once (0 when the
    /// enforced Theorem 1 fails).
    pub all_met_fraction: f64,
    /// The roughness limit it was judged under (spool strokes per second): the options' own,
    /// or a level of the two-objective mode.
    pub roughness_limit_strokes_per_s: f64,
    /// The mean roughness over the plants (m/s of spool command).
    pub mean_roughness_m_per_s: f64,
    /// The plants run.
    pub plants: usize,
}

impl Evaluation {
    /// The enforced constraint with the smallest worst margin (the one that binds), with it.
    pub fn binding(&self, enforce: &Enforce) -> Option<(&'static str, f64)> {
        let on = enforced(enforce);
        NAMES
            .iter()
            .zip(self.worst_margin)
            .zip(on)
            .filter(|((_, m), on)| *on && m.is_finite())
            .map(|((n, m), _)| (*n, m))
            .min_by(|a, b| a.1.total_cmp(&b.1))
    }
}

fn enforced(e: &Enforce) -> [bool; 8] {
    [
        e.spool,
        e.roughness,
        e.pressures,
        e.pressures,
        e.stroke,
        e.theorem1,
        e.margins,
        e.margins,
    ]
}

/// The outcome of [`tune`].
#[derive(Clone, Debug)]
pub struct TuneResult {
    /// The tuned keys.
    pub keys: TunedKeys,
    /// The start on the in-sample plants.
    pub start: Evaluation,
    /// The best feasible candidate on the in-sample plants.
    pub best: Evaluation,
    /// The start on the out-of-sample plants.
    pub start_out_of_sample: Evaluation,
    /// The best candidate on the out-of-sample plants.
    pub best_out_of_sample: Evaluation,
    /// Every evaluated candidate, in order (the start first).
    pub history: Vec<Evaluation>,
    /// Indices into `history` of the feasible candidates not dominated in (objective, mean
    /// roughness).
    pub pareto: Vec<usize>,
    /// The tuned scenario (the base with the best values).
    pub scenario: Scenario,
    /// The metric.
    pub metric: MetricKind,
    /// Its aggregation.
    pub aggregate: Aggregate,
    /// The constraints' limits.
    pub limits: Limits,
}

/// Plants with their linearised responses (computed once, reused by every candidate).
struct PlantSet {
    scenarios: Vec<Scenario>,
    responses: Vec<Option<PlantResponse>>,
    /// Plants judged on their linearised margins alone (cheap: no run).
    margin_only: Vec<PlantResponse>,
}

impl PlantSet {
    fn new(scenarios: Vec<Scenario>, margin_only: &[Scenario]) -> Self {
        let responses = PlantResponse::of_all(&scenarios);
        Self {
            scenarios,
            responses,
            margin_only: PlantResponse::of_all(margin_only)
                .into_iter()
                .flatten()
                .collect(),
        }
    }
}

struct Evaluator<'a> {
    keys: &'a TunedKeys,
    /// The spread's nominal plant (the identified estimates, or the base).
    center: &'a Scenario,
    center_response: Option<PlantResponse>,
    plants: &'a PlantSet,
    options: &'a TuneOptions,
    theorem1: Option<&'a Theorem1Fn<'a>>,
    vs_law: bool,
    /// The caller's cancel flag ([`tune_with_cancel`]).
    cancel: &'a AtomicBool,
}

/// The delay (whole samples) between a sample and the application of its output:
/// `[sensing] delay_samples`.
pub fn delay_samples(s: &Scenario) -> u32 {
    s.sensing.delay_samples()
}

impl Evaluator<'_> {
    fn evaluate(&self, values: &[f64], plants: &PlantSet) -> Result<Evaluation, TuneError> {
        let o = self.options;
        let l = &o.limits;
        let idx = self.keys.controller;
        let runs: Vec<(RunConstraints, f64, PlantLimits, Option<LinearMargins>)> = plants
            .scenarios
            .par_iter()
            .zip(&plants.responses)
            .map(|(p, resp)| -> Result<_, TuneError> {
                // Checked before each plant's run: a set flag ends the evaluation (and the
                // search, which fails with it) within one run.
                if self.cancel.load(Ordering::Relaxed) {
                    return Err(TuneError::Cancelled);
                }
                let s = self.keys.apply(p, values)?;
                let linear = resp.as_ref().and_then(|r| r.margins(&s.controllers[idx]));
                let pl = PlantLimits::of(&s);
                let mut obs = ConstraintObserver::new(pl.spool_stroke_m);
                let r = run_classified(&s, idx, o.metric.needs(), &mut [&mut obs])?;
                let completed = r.outcome == RunOutcome::Completed;
                let metric = r
                    .summary
                    .as_ref()
                    .filter(|_| completed)
                    .and_then(|sum| o.metric.value(&sum.metrics).ok())
                    .filter(|v| v.is_finite())
                    .unwrap_or(f64::NAN);
                Ok((obs.result(completed), metric, pl, linear))
            })
            .collect::<Result<_, _>>()?;
        let n = runs.len() as f64;
        let mut pass = [0.0; 8];
        let mut worst = [f64::INFINITY; 8];
        let mut shortfall = [0.0; 8];
        let mut tally = |c: usize, m: f64, n: f64| {
            if m >= 0.0 {
                pass[c] += 1.0 / n;
            }
            worst[c] = worst[c].min(m);
            shortfall[c] += (-m).clamp(0.0, 1e6).ln_1p() / n;
        };
        // The linearised margins' relative margins (gain, phase) of a loop.
        let relative = |lm: &LinearMargins| {
            let gm = (lm.gain_margin_db - l.gain_margin_db) / l.gain_margin_db.max(1e-9);
            let pm = (lm.phase_margin_deg - l.phase_margin_deg) / l.phase_margin_deg.max(1e-9);
            [gm, pm].map(|m| if m.is_nan() { -1.0 } else { m })
        };
        // The candidate on the spread's nominal plant: its controller (the same on every
        // plant), Theorem 1 and the reported margins.
        let center = self.keys.apply(self.center, values)?;
        let spec = &center.controllers[idx];
        let extra: Vec<[f64; 2]> = plants
            .margin_only
            .par_iter()
            .filter_map(|r| r.margins(spec))
            .map(|lm| relative(&lm))
            .collect();
        let with_margins = runs.iter().filter(|r| r.3.is_some()).count() + extra.len();
        let n_margins = with_margins as f64;
        let on = enforced(&l.enforce);
        let mut all_met = 0.0;
        for (rc, _, pl, lm) in &runs {
            let mut plant_ok = true;
            for (c, m) in rc.margins(l, pl).into_iter().enumerate() {
                tally(c, m, n);
                plant_ok &= !on[c] || m >= 0.0;
            }
            // The linearised margins of this plant.
            if let Some(lm) = lm {
                for (c, m) in [6, 7].into_iter().zip(relative(lm)) {
                    tally(c, m, n_margins);
                    plant_ok &= !on[c] || m >= 0.0;
                }
            }
            if plant_ok {
                all_met += 1.0 / n;
            }
        }
        for m in &extra {
            tally(6, m[0], n_margins);
            tally(7, m[1], n_margins);
        }
        let linear_applies = with_margins > 0;
        // Theorem 1 (VSCPID), on the nominal plant.
        if self.vs_law {
            if let Some(th) = self.theorem1 {
                let m = th(&center, idx)
                    .map(|m| m.iter().fold(f64::INFINITY, |a, b| a.min(*b)))
                    .unwrap_or(f64::NEG_INFINITY);
                let m = if m.is_nan() {
                    f64::NEG_INFINITY
                } else {
                    m - l.theorem1_margin
                };
                pass[5] = if m >= 0.0 { 1.0 } else { 0.0 };
                worst[5] = m;
                shortfall[5] = (-m).clamp(0.0, 1e6).ln_1p();
            }
        }
        if !(self.vs_law && self.theorem1.is_some()) {
            pass[5] = f64::NAN;
            worst[5] = f64::NAN;
        }
        if !linear_applies {
            for c in [6, 7] {
                pass[c] = f64::NAN;
                worst[c] = f64::NAN;
            }
        }
        // The linearised margins of the spread's nominal plant, as reported.
        let linear = match &self.center_response {
            Some(r) => r.margins(spec),
            None => None,
        };
        if on[5] && pass[5] == 0.0 {
            all_met = 0.0;
        }
        let mut feasible = true;
        let mut violation = 0.0;
        for c in 0..8 {
            if !on[c] || pass[c].is_nan() {
                continue;
            }
            // Theorem 1 is one check of the design model; the others hold per plant.
            let need = if c == 5 { 1.0 } else { o.required_fraction };
            if pass[c] + 1e-12 < need {
                feasible = false;
                violation += shortfall[c].max(1e-6);
            }
        }
        let metrics: Vec<f64> = runs.iter().map(|r| r.1).filter(|v| v.is_finite()).collect();
        Ok(Evaluation {
            values: values.to_vec(),
            objective: o.aggregate.of(&metrics),
            pass_fraction: pass,
            worst_margin: worst,
            feasible,
            violation: if feasible { 0.0 } else { violation },
            linear,
            all_met_fraction: all_met,
            roughness_limit_strokes_per_s: l.roughness_strokes_per_s,
            mean_roughness_m_per_s: runs.iter().map(|r| r.0.roughness_m_per_s).sum::<f64>() / n,
            plants: runs.len(),
        })
    }
}

struct Cost<'a, 'b> {
    ev: &'a Evaluator<'b>,
    scale: f64,
    history: &'a Mutex<Vec<Evaluation>>,
    progress: &'a (dyn Fn(&str) + Sync),
    budget: usize,
}

impl CostFunction for Cost<'_, '_> {
    type Param = Vec<f64>;
    type Output = f64;

    fn cost(&self, q: &Vec<f64>) -> Result<f64, argmin::core::Error> {
        let values: Vec<f64> = self
            .ev
            .keys
            .params
            .iter()
            .zip(q)
            .map(|(p, q)| p.from_internal(*q))
            .collect();
        let mut h = self.history.lock().expect("no panic while held");
        if h.len() >= self.budget {
            // Out of budget: a constant the simplex will not move towards.
            return Ok(f64::INFINITY);
        }
        drop(h);
        let e = self
            .ev
            .evaluate(&values, self.ev.plants)
            .map_err(|e| argmin::core::Error::msg(e.to_string()))?;
        let cost = if e.feasible && e.objective.is_finite() {
            e.objective / self.scale
        } else {
            PENALTY * (1.0 + e.violation)
        };
        h = self.history.lock().expect("no panic while held");
        h.push(e);
        let best = h
            .iter()
            .filter(|e| e.feasible)
            .map(|e| e.objective)
            .fold(f64::INFINITY, f64::min);
        (self.progress)(&format!(
            "evaluation {}/{}: best feasible {}",
            h.len(),
            self.budget,
            if best.is_finite() {
                format!("{best:.4e}")
            } else {
                "none yet".into()
            }
        ));
        Ok(cost)
    }
}

/// Tunes `options.keys` of one controller of `base` over the plants of `spread`, then checks
/// the start and the result on fresh out-of-sample plants.
///
/// # Errors
/// [`TuneError`] for bad keys, bounds or options (before anything runs), and
/// [`TuneError::Infeasible`] naming the closest candidate and its binding constraint when no
/// candidate meets every constraint.
pub fn tune(
    base: &Scenario,
    spread: &PlantSpread,
    options: &TuneOptions,
    theorem1: Option<&Theorem1Fn<'_>>,
    progress: &(dyn Fn(&str) + Sync),
) -> Result<TuneResult, TuneError> {
    tune_with_cancel(
        base,
        spread,
        options,
        theorem1,
        progress,
        &AtomicBool::new(false),
    )
}

/// [`tune`] that stops early once `cancel` is set (from another thread, a signal handler,
/// …): no plant run starts after that (each candidate is one run per plant, so the call
/// returns within about one run) and the result is [`TuneError::Cancelled`].
///
/// # Errors
/// As [`tune`], and [`TuneError::Cancelled`].
pub fn tune_with_cancel(
    base: &Scenario,
    spread: &PlantSpread,
    options: &TuneOptions,
    theorem1: Option<&Theorem1Fn<'_>>,
    progress: &(dyn Fn(&str) + Sync),
    cancel: &AtomicBool,
) -> Result<TuneResult, TuneError> {
    let r = tune_inner(base, spread, options, theorem1, progress, cancel);
    // A cancelled search fails inside the optimiser with the evaluation's error as text:
    // the flag says what it was.
    if cancel.load(Ordering::Relaxed) {
        return Err(TuneError::Cancelled);
    }
    r
}

fn tune_inner(
    base: &Scenario,
    spread: &PlantSpread,
    options: &TuneOptions,
    theorem1: Option<&Theorem1Fn<'_>>,
    progress: &(dyn Fn(&str) + Sync),
    cancel: &AtomicBool,
) -> Result<TuneResult, TuneError> {
    let o = options;
    if !(1..=100_000).contains(&o.plants) {
        return Err(TuneError::option("--plants", o.plants, "in [1, 100000]"));
    }
    if o.pareto_levels > 100 {
        return Err(TuneError::option(
            "--pareto",
            o.pareto_levels,
            "in [0, 100]",
        ));
    }
    if o.margin_plants > 100_000 {
        return Err(TuneError::option(
            "--margin-plants",
            o.margin_plants,
            "in [0, 100000]",
        ));
    }
    if o.out_of_sample > 100_000 {
        return Err(TuneError::option(
            "--out-of-sample",
            o.out_of_sample,
            "in [0, 100000]",
        ));
    }
    if !(2..=100_000).contains(&o.evaluations) {
        return Err(TuneError::option(
            "--evaluations",
            o.evaluations,
            "in [2, 100000]",
        ));
    }
    if !(o.required_fraction > 0.0 && o.required_fraction <= 1.0) {
        return Err(TuneError::option(
            "--required-fraction",
            o.required_fraction,
            "in (0, 1]",
        ));
    }
    let l = &o.limits;
    for (name, v) in [
        ("--spool-at-stop", l.spool_at_stop_fraction),
        ("--roughness", l.roughness_strokes_per_s),
        ("--pressure-margin", l.pressure_floor_margin),
        ("--max-pressure", l.max_pressure_fraction),
        ("--gain-margin", l.gain_margin_db),
        ("--phase-margin", l.phase_margin_deg),
    ] {
        if !(v.is_finite() && v >= 0.0) {
            return Err(TuneError::option(name, v, "a finite value >= 0"));
        }
    }
    if !(l.theorem1_margin.is_finite() && (0.0..1.0).contains(&l.theorem1_margin)) {
        return Err(TuneError::option(
            "--min-margin",
            l.theorem1_margin,
            "in [0, 1)",
        ));
    }
    base.validate()?;
    let mut keys = TunedKeys::new(base, o.controller.as_deref(), &o.keys, &o.bounds)?;
    if let Some(why) = o.metric.undefined_for(base) {
        return Err(TuneError::option("--metric", o.metric.name(), why));
    }
    // Theorem 1 is the VSCPID law's theorem.
    let vs_law = matches!(base.controllers[keys.controller], ControllerSpec::Vscpid(_));
    let center = crate::plants::center(base, spread)?;
    if vs_law && l.enforce.theorem1 && !o.bounds.contains_key("h") {
        if let Some(th) = theorem1 {
            raise_h_to_theorem1(&mut keys, &center, th, l.theorem1_margin)?;
        }
    }
    // The in-sample plants, and for the margins alone (no run, a product of precomputed
    // responses) `margin_plants` in all: the margins fail in the spread's tails.
    let mut drawn = plants(base, spread, o.plants.max(o.margin_plants), o.seed)?;
    let margin_only = if matches!(spread, PlantSpread::Nominal) {
        Vec::new()
    } else {
        drawn.split_off(o.plants.min(drawn.len()))
    };
    drawn.truncate(o.plants);
    let in_sample = PlantSet::new(drawn, &margin_only);
    let ev = Evaluator {
        keys: &keys,
        center: &center,
        center_response: PlantResponse::of(&center),
        plants: &in_sample,
        options: o,
        theorem1,
        vs_law,
        cancel,
    };
    let start_values = keys.starts();
    let start = ev.evaluate(&start_values, &in_sample)?;
    progress(&format!(
        "start: {} {} = {:.4e} on {} plants, {}",
        o.aggregate.name(),
        o.metric.name(),
        start.objective,
        start.plants,
        if start.feasible {
            "feasible"
        } else {
            "infeasible"
        }
    ));
    let scale = if start.objective.is_finite() && start.objective > 0.0 {
        start.objective
    } else {
        1.0
    };
    let cost_of = |e: &Evaluation| {
        if e.feasible && e.objective.is_finite() {
            e.objective / scale
        } else {
            PENALTY * (1.0 + e.violation)
        }
    };
    // The search starts from the better of the start (clamped into the bounds: a derived
    // bound may exclude the scenario's own value, which is still reported as the start) and
    // the plant-derived design of the keys.
    let clamped: Vec<f64> = keys
        .params
        .iter()
        .zip(&start_values)
        .map(|(p, v)| v.clamp(p.lower, p.upper))
        .collect();
    let kp_design = largest_p_gain(&in_sample, l.gain_margin_db);
    let design: Vec<f64> = keys
        .params
        .iter()
        .zip(&keys.design)
        .map(|(p, v)| {
            let v = match (p.key.as_str(), kp_design) {
                ("kp", Some(k)) => 0.9 * k,
                // The design is a P loop (with feedforward): other feedback at its lower bound.
                ("ki" | "kd", _) => p.lower,
                _ => *v,
            };
            v.clamp(p.lower, p.upper)
        })
        .collect();
    let mut history = vec![start.clone()];
    let mut from = if clamped == start_values {
        (cost_of(&start), clamped)
    } else {
        let e = ev.evaluate(&clamped, &in_sample)?;
        let c = cost_of(&e);
        history.push(e);
        (c, clamped)
    };
    if design != from.1 {
        let e = ev.evaluate(&design, &in_sample)?;
        let c = cost_of(&e);
        progress(&format!(
            "plant-derived design: {} {} = {:.4e}, {}",
            o.aggregate.name(),
            o.metric.name(),
            e.objective,
            if e.feasible { "feasible" } else { "infeasible" }
        ));
        history.push(e);
        if c < from.0 {
            from = (c, design);
        }
    }
    let history = Mutex::new(history);
    let q0: Vec<f64> = keys
        .params
        .iter()
        .zip(&from.1)
        .map(|(p, v)| p.to_internal(*v))
        .collect();
    // A search of `budget` evaluations in all (the history's length included).
    let run_search = |ev: &Evaluator<'_>, q0: &[f64], budget: usize| -> Result<(), TuneError> {
        let mut simplex = vec![q0.to_vec()];
        for i in 0..q0.len() {
            let mut v = q0.to_vec();
            // Towards the middle of the bounds from a start near a bound.
            v[i] += if (q0[i] - 2.0 * std::f64::consts::PI) > 0.5 {
                -0.5
            } else {
                0.5
            };
            simplex.push(v);
        }
        let cost = Cost {
            ev,
            scale,
            history: &history,
            progress,
            budget,
        };
        let solver = NelderMead::new(simplex)
            .with_sd_tolerance(1e-6)
            .map_err(|e| TuneError::option("search", "Nelder-Mead", e.to_string()))?;
        let _ = Executor::new(cost, solver)
            .configure(|s| s.max_iters(o.evaluations as u64))
            .run()
            .map_err(|e| TuneError::option("search", "Nelder-Mead", e.to_string()))?;
        Ok(())
    };
    run_search(&ev, &q0, o.evaluations)?;
    // The two-objective mode (ε-constraint): the search again under tighter roughness limits,
    // each from the previous level's best.
    if o.pareto_levels > 1 {
        let best_so_far = |h: &[Evaluation]| {
            h.iter()
                .filter(|e| e.feasible && e.objective.is_finite())
                .min_by(|a, b| a.objective.total_cmp(&b.objective))
                .cloned()
        };
        let first = best_so_far(&history.lock().expect("no panic while held"));
        if let Some(first) = first {
            let r_max = l.roughness_strokes_per_s * (1.0 - first.worst_margin[1]);
            let mut from = first.values.clone();
            for k in 1..o.pareto_levels {
                let eps = r_max * (1.0 - k as f64 / o.pareto_levels as f64);
                let mut level = o.clone();
                level.limits.roughness_strokes_per_s = eps;
                level.limits.enforce.roughness = true;
                progress(&format!(
                    "Pareto level {}/{}: roughness at most {eps:.3} strokes/s",
                    k + 1,
                    o.pareto_levels
                ));
                let lev = Evaluator {
                    options: &level,
                    center_response: ev.center_response.clone(),
                    ..ev
                };
                let q: Vec<f64> = keys
                    .params
                    .iter()
                    .zip(&from)
                    .map(|(p, v)| p.to_internal(*v))
                    .collect();
                let n0 = history.lock().expect("no panic while held").len();
                run_search(&lev, &q, n0 + o.evaluations)?;
                let h = history.lock().expect("no panic while held");
                if let Some(b) = best_so_far(&h[n0..]) {
                    from = b.values;
                }
            }
        }
    }
    let history = history.into_inner().expect("no panic while held");
    let best = history
        .iter()
        .filter(|e| e.feasible && e.objective.is_finite())
        .min_by(|a, b| a.objective.total_cmp(&b.objective))
        .cloned();
    let Some(best) = best else {
        let closest = history
            .iter()
            .min_by(|a, b| a.violation.total_cmp(&b.violation))
            .expect("the start is in the history");
        let (name, m) = closest.binding(&l.enforce).unwrap_or(("?", f64::NAN));
        let values: Vec<String> = keys
            .params
            .iter()
            .zip(&closest.values)
            .map(|(p, v)| format!("{} = {v:.6e}", p.key))
            .collect();
        let violated: Vec<String> = NAMES
            .iter()
            .zip(closest.pass_fraction)
            .zip(enforced(&l.enforce))
            .filter(|((_, f), on)| *on && f.is_finite() && *f < o.required_fraction)
            .map(|((n, f), _)| format!("{n} (met on {:.0} % of the plants)", 100.0 * f))
            .collect();
        return Err(TuneError::Infeasible(format!(
            "no candidate of {} meets every constraint; the closest is {} with {} violated, the binding one {name} at a relative margin of {m:+.3}: relax that limit, widen the bounds, or tune other keys",
            history.len(),
            values.join(", "),
            if violated.is_empty() { "nothing".to_string() } else { violated.join(", ") }
        )));
    };
    let pareto = pareto_front(&history);
    let oos = plants(
        base,
        spread,
        o.out_of_sample.max(1),
        out_of_sample_seed(o.seed),
    )?;
    let oos = PlantSet::new(
        if o.out_of_sample == 0 {
            Vec::new()
        } else {
            oos
        },
        &[],
    );
    let (start_out_of_sample, best_out_of_sample) = if oos.scenarios.is_empty() {
        (start.clone(), best.clone())
    } else {
        progress(&format!(
            "out-of-sample check on {} plants",
            oos.scenarios.len()
        ));
        (
            ev.evaluate(&start_values, &oos)?,
            ev.evaluate(&best.values, &oos)?,
        )
    };
    let scenario = keys.apply(base, &best.values)?;
    Ok(TuneResult {
        keys,
        start,
        best,
        start_out_of_sample,
        best_out_of_sample,
        history,
        pareto,
        scenario,
        metric: o.metric,
        aggregate: o.aggregate,
        limits: o.limits,
    })
}

/// The largest proportional gain (controller units) whose loop meets `gain_margin_db` on every
/// plant with a linear model: `10^((GM₁ − limit)/20)` from each plant's gain margin `GM₁` at
/// unit gain, the smallest over the plants.
fn largest_p_gain(plants: &PlantSet, gain_margin_db: f64) -> Option<f64> {
    let unit_p = ControllerSpec::Pid(vscpid_sim::scenario::PidSpec {
        kp: 1.0,
        ki: 0.0,
        kd: 0.0,
        ..Default::default()
    });
    plants
        .responses
        .iter()
        .flatten()
        .filter_map(|r| r.margins(&unit_p))
        .map(|m| 10f64.powf((m.gain_margin_db - gain_margin_db) / 20.0))
        .filter(|k| k.is_finite() && *k > 0.0)
        .reduce(f64::min)
}

/// Theorem 1's condition C3, `ρ4·h > ρ1α1 + ρ2α2 + ρ3α3 + α4 + α5`, involves `h` alone: its
/// relative margin `r = 1 − Σ/(ρ4·h)` at the start gives `h_min = h·(1 − r)`, the lower bound of
/// a tuned `h` (with `min_margin`: `h_min/(1 − min_margin)`). The other gains' conditions stay
/// constraints.
fn raise_h_to_theorem1(
    keys: &mut TunedKeys,
    center: &Scenario,
    theorem1: &Theorem1Fn<'_>,
    min_margin: f64,
) -> Result<(), TuneError> {
    let Some(i) = keys.params.iter().position(|p| p.key == "h") else {
        return Ok(());
    };
    let mut start = keys.starts();
    // Theorem 1 needs every gain positive: evaluate C3 with the other gains made so.
    for (p, v) in keys.params.iter().zip(start.iter_mut()) {
        if *v <= 0.0 {
            *v = p.upper * 1e-3;
        }
    }
    let h = start[i];
    let Ok(m) = theorem1(&keys.apply(center, &start)?, keys.controller) else {
        return Ok(());
    };
    let h_min = h * (1.0 - m[2]) / (1.0 - min_margin) * (1.0 + 1e-9);
    if !(h_min.is_finite() && h_min > 0.0) {
        return Ok(());
    }
    let p = &mut keys.params[i];
    p.lower = h_min;
    p.upper = p.upper.max(10.0 * h_min);
    p.log_scale = true;
    Ok(())
}

/// Indices of the feasible candidates not dominated in (objective, mean roughness), sorted by
/// objective.
fn pareto_front(h: &[Evaluation]) -> Vec<usize> {
    let mut idx: Vec<usize> = (0..h.len())
        .filter(|&i| h[i].feasible && h[i].objective.is_finite())
        .collect();
    idx.sort_by(|&a, &b| h[a].objective.total_cmp(&h[b].objective));
    let mut front = Vec::new();
    let mut best_rough = f64::INFINITY;
    for i in idx {
        if h[i].mean_roughness_m_per_s < best_rough {
            best_rough = h[i].mean_roughness_m_per_s;
            front.push(i);
        }
    }
    front
}
