//! Lockstep batches: many independent runs of one model advanced together, for studies.
//!
//! A Monte Carlo study runs the same scenario thousands of times with drawn parameters. One run
//! is bound by the latency of the paper model's derivative chain (`docs/performance.md`), so a
//! core sits mostly idle; [`run_lockstep`] advances [`LANES`] runs at the same instants instead:
//! the plant states are held as structure-of-arrays (`x[component][lane]`) and integrated by
//! [`vscpid_ode::integrate_rk4_lanes`] over the model's [`vscpid_plant::PlantLanes`]
//! ([`vscpid_plant::PaperLanes`], [`vscpid_plant::TwoChamberLanes`]), branch-free `[f64; L]`
//! loops that the compiler vectorises and whose independent lanes overlap in the out-of-order
//! core. Per lane, with selects: the direction branch (chosen per sample interval), the pressure
//! floor, the load ramp (a load constant over a sample interval in every lane is evaluated once
//! for it); per-lane divergence marks a lane failed while the others go on. The reference is
//! evaluated once per instant for the whole batch. The rest of each sample comes in three
//! forms, from the most general to the fastest:
//! * lane by lane, the scalar loop's own code ([`crate::Simulation`]'s: sensing, controller,
//!   counters, record, metrics, outcome);
//! * when every lane runs VSCPID, or every lane VSPID, or every lane a PID (as a study batches
//!   its runs, one controller at a time), the lanes' laws update together in their lane form
//!   ([`vscpid_control::VscpidLanes`], [`vscpid_control::VspidLanes`],
//!   [`vscpid_control::PidLanes`]: each lane the scalar law's bits, with the branches as
//!   selects) between each lane's sensing and the rest of its sample;
//! * when, besides, the lanes' runs share their metrics' configuration but for the load event
//!   (as a study's runs do), the counters, outcome watch and metrics of every lane are updated
//!   together too (`metrics::MetricLanes`: every metric group)
//!   (`loop_lanes::LoopLanes`) and no record is built; with ideal sensing in every lane the laws'
//!   signals come from the lanes' kinematics ([`vscpid_plant::PlantLanes::kinematics`]) without
//!   a per-lane step at all. A lane whose `[sensing]` has a delay or the pressure-based
//!   acceleration ([`crate::LoopOptions`]) keeps its sample in the loop's own code (the first
//!   two forms), where those live.
//!
//! **Same bits.** Every lane gives exactly the result of [`PreparedScenario::run`] for that
//! scenario and controller (metrics, counters, failure time and message): the integration
//! performs each lane's scalar operations in the same order (see `PlantLanes`), and a test
//! compares the batch with the scalar runs bit for bit. So a study's output does not depend on
//! how its runs were grouped (threads, shards, batch or not).
//!
//! **When.** A batch needs one plant phase of the paper or the two-chamber model (two-chamber
//! lanes also the same model structure: valve dynamics kind, saturation, pressure floor, laminar
//! orifice, variable volumes, end stops), a load that is no load or one load step without an
//! integrator stop (ramped, the built-in scenarios' 1 ms), and the same timing and reference in
//! every lane; any sensing and controller. Anything else ([`lockstep_unsupported`] says why)
//! runs lane by lane on the scalar path, with the same results.

use vscpid_control::lanes::{OutputLanes, SignalLanes};
use vscpid_control::{PidLanes, VscpidLanes, VspidLanes};
use vscpid_ode::{integrate_rk4_lanes, LaneSystem};
use vscpid_plant::{PaperLanes, Plant, PlantLanes, PlantOutputs, TwoChamberLanes};

mod loop_lanes;

use crate::disturbance::{add_step, At, Disturbance};
use crate::error::SimError;
use crate::metrics::{MetricLanes, MetricNeeds};
use crate::observer::{MetricsObserver, Observer};
use crate::outcome::{classify, ClassifiedRun, OutcomeObserver};
use crate::runner::PlantPhase;
use crate::scenario::{PreparedScenario, RunSummary, ScenarioLaw, ScenarioPlants};
use crate::sensing::{Measured, SensingSpec};
use crate::simd::{LaneKernel, SimdPath};
use crate::simulation::LoopCore;
use loop_lanes::LoopLanes;

/// The most runs one lockstep batch holds (the lanes of the widest [`SimdPath`]): a caller that
/// groups its runs for [`run_lockstep`] hands over this many at once. Each path batches its own
/// count ([`SimdPath::lanes`]: 16 with AVX2, 8 portable); the results do not depend on it
/// (every lane gives the bits of its run alone).
pub const LANES: usize = crate::simd::MAX_LANES;

/// Why the runs of `prepared` cannot be batched, or `None` when they can.
pub fn lockstep_unsupported(prepared: &PreparedScenario) -> Option<&'static str> {
    let phases = match prepared.plants() {
        ScenarioPlants::Paper(p) => p.len(),
        ScenarioPlants::TwoChamber(p) => p.len(),
    };
    if phases != 1 {
        return Some("a plant schedule with several phases");
    }
    match prepared.disturbance().single_step() {
        None => Some("a load other than none or one step without an integrator stop"),
        Some(_) => None,
    }
}

/// One run's classification on the scalar path ([`PreparedScenario::run`] with an
/// [`OutcomeObserver`], classified as [`crate::run_classified`] does).
///
/// # Errors
/// As [`classify`] (no such controller).
pub fn run_classified_prepared(
    prepared: &PreparedScenario,
    index: usize,
    needs: MetricNeeds,
) -> Result<ClassifiedRun, SimError> {
    let mut watch = OutcomeObserver::new(prepared.scenario());
    let result = prepared.run(index, needs, &mut [&mut watch]);
    classify(result, &watch)
}

/// Runs controller `lanes[j].1` of scenario `lanes[j].0` for every `j` and classifies each run:
/// the same results as [`run_classified_prepared`] lane by lane, computed in lockstep batches of
/// [`SimdPath::lanes`] consecutive entries where they can be (see the module docs), lane by lane
/// where not, on this process's [`SimdPath`] ([`crate::simd::simd_path`]).
pub fn run_lockstep(
    lanes: &[(&PreparedScenario, usize)],
    needs: MetricNeeds,
) -> Vec<Result<ClassifiedRun, SimError>> {
    run_lockstep_on(crate::simd::simd_path(), lanes, needs)
}

/// [`run_lockstep`] on `path` (the portable path where this CPU cannot run `path`): the same
/// results on every path, bit for bit.
pub fn run_lockstep_on(
    path: SimdPath,
    lanes: &[(&PreparedScenario, usize)],
    needs: MetricNeeds,
) -> Vec<Result<ClassifiedRun, SimError>> {
    crate::simd::run_on(path, Lockstep { lanes, needs })
}

/// [`run_lockstep`]'s work over `L` lanes, compiled for each [`SimdPath`].
struct Lockstep<'a, 'b> {
    lanes: &'a [(&'b PreparedScenario, usize)],
    needs: MetricNeeds,
}

impl LaneKernel for Lockstep<'_, '_> {
    type Output = Vec<Result<ClassifiedRun, SimError>>;

    #[inline(always)]
    fn run_lanes<const L: usize>(self) -> Self::Output {
        let mut out = Vec::with_capacity(self.lanes.len());
        for chunk in self.lanes.chunks(L) {
            if chunk.len() > 1 && compatible(chunk) {
                out.extend(batch::<L>(chunk, self.needs));
            } else {
                out.extend(lane_by_lane(chunk, self.needs));
            }
        }
        out
    }
}

/// Every lane batchable, of the same model, with a valid controller, and the same timing and
/// reference.
fn compatible(chunk: &[(&PreparedScenario, usize)]) -> bool {
    let (first, _) = chunk[0];
    let kind = |p: &PreparedScenario| core::mem::discriminant(p.plants());
    chunk.iter().all(|(p, i)| {
        lockstep_unsupported(p).is_none()
            && kind(p) == kind(first)
            && p.law(*i).is_some()
            && p.run_config() == first.run_config()
            && p.reference() == first.reference()
    })
}

/// The load of every lane at one instant (the arithmetic of [`Disturbance::evaluate`] for a
/// single step, starting from the same `+0.0`).
struct LaneLoad<const L: usize> {
    /// `(time_s, ramp_s)` when every lane has the same: the branch is then on `t` alone.
    uniform: Option<(f64, f64)>,
    time_s: [f64; L],
    force_n: [f64; L],
    ramp_s: [f64; L],
    /// `0 + F` (the value after the ramp).
    after: [f64; L],
    /// `0 + F/ramp` (the rate on the ramp).
    rate: [f64; L],
}

impl<const L: usize> LaneLoad<L> {
    fn new(steps: &[(f64, f64, f64); L]) -> Self {
        let (t0, _, r0) = steps[0];
        let uniform = steps
            .iter()
            .all(|&(t, _, r)| t.to_bits() == t0.to_bits() && r.to_bits() == r0.to_bits())
            .then_some((t0, r0));
        Self {
            uniform,
            time_s: core::array::from_fn(|i| steps[i].0),
            force_n: core::array::from_fn(|i| steps[i].1),
            ramp_s: core::array::from_fn(|i| steps[i].2),
            after: core::array::from_fn(|i| 0.0 + steps[i].1),
            rate: core::array::from_fn(|i| 0.0 + steps[i].1 / steps[i].2),
        }
    }

    /// Writes `FL` and `FL'` of every lane at `at` (kinks at a segment's end from the left, as
    /// [`Disturbance::evaluate`]); `false` when `FL' = 0` in every lane (then `df` is zero).
    #[inline(always)]
    fn eval(&self, at: At, f: &mut [f64; L], df: &mut [f64; L]) -> bool {
        let t = at.time_s();
        match self.uniform {
            Some((time_s, ramp_s)) => {
                if at.reached(time_s) {
                    if ramp_s > 0.0 && at.before(time_s + ramp_s) {
                        for i in 0..L {
                            f[i] = 0.0 + self.force_n[i] * (t - time_s) / ramp_s;
                            df[i] = self.rate[i];
                        }
                        true
                    } else {
                        *f = self.after;
                        *df = [0.0; L];
                        false
                    }
                } else {
                    *f = [0.0; L];
                    *df = [0.0; L];
                    false
                }
            }
            None => {
                for i in 0..L {
                    let (mut fi, mut dfi) = (0.0, 0.0);
                    add_step(
                        at,
                        self.time_s[i],
                        self.force_n[i],
                        self.ramp_s[i],
                        &mut fi,
                        &mut dfi,
                    );
                    f[i] = fi;
                    df[i] = dfi;
                }
                true
            }
        }
    }

    /// `FL` of every lane over the sample interval `[t0, t1]` when the load is constant there in
    /// every lane, or `None`. Constant means a lane's interval lies wholly before its step or
    /// wholly after its ramp's end (by a margin far above `At`'s tolerance at a segment's end), so
    /// [`Self::eval`] gives the same `FL` at every RK4 stage and `FL' = +0`: the interval can be
    /// integrated with it held ([`HeldLoad`]), with the rate-free right-hand side (the same
    /// bits, see `PlantLanes::derivatives`).
    #[inline(always)]
    fn constant_over(&self, t0: f64, t1: f64) -> Option<[f64; L]> {
        let margin = 1e-9 * t1.abs().max(1.0);
        let constant =
            |time_s: f64, ramp_s: f64| t1 + margin < time_s || time_s + ramp_s < t0 - margin;
        let every_lane = match self.uniform {
            Some((time_s, ramp_s)) => constant(time_s, ramp_s),
            None => (0..L).all(|i| constant(self.time_s[i], self.ramp_s[i])),
        };
        if !every_lane {
            return None;
        }
        let mut f = [0.0; L];
        let mut df = [0.0; L];
        self.eval(At::new(t0, t1), &mut f, &mut df);
        Some(f)
    }
}

/// The plants of a batch under their held spool commands and loads: the ODE the lanes see.
struct LaneLoop<B, const L: usize> {
    plants: B,
    load: LaneLoad<L>,
    /// The end of the sample interval being integrated (see `LoadContext::segment_end_s`).
    segment_end_s: f64,
}

impl<B, const N: usize, const L: usize> LaneSystem<N, L> for LaneLoop<B, L>
where
    B: PlantLanes<N, L>,
{
    #[inline(always)]
    fn rhs(&self, t: f64, x: &[[f64; L]; N], dx: &mut [[f64; L]; N]) {
        let mut f = [0.0; L];
        let mut df = [0.0; L];
        let rate = self
            .load
            .eval(At::new(t, self.segment_end_s), &mut f, &mut df);
        self.plants.derivatives(x, &f, rate.then_some(&df), dx);
    }
}

/// The plants of a batch under their held spool commands and a load that is constant over the
/// sample interval ([`LaneLoad::constant_over`]): `FL' = 0`, the rate-free right-hand side.
struct HeldLoad<'a, B, const L: usize> {
    plants: &'a B,
    load_n: [f64; L],
}

impl<B, const N: usize, const L: usize> LaneSystem<N, L> for HeldLoad<'_, B, L>
where
    B: PlantLanes<N, L>,
{
    #[inline(always)]
    fn rhs(&self, _t: f64, x: &[[f64; L]; N], dx: &mut [[f64; L]; N]) {
        self.plants.derivatives(x, &self.load_n, None, dx);
    }
}

/// The lanes' control laws updated together, when every lane's law is VSCPID or every lane's
/// is VSPID with one switching kind, or every lane's is a PID with one derivative mode and one
/// anti-windup kind; otherwise each lane's `LoopCore` updates its own law. A PID's state is then
/// held here, not by the lane's `LoopCore`, whose law is not used.
enum LaneLaws<const L: usize> {
    Vscpid(VscpidLanes<f64, L>),
    Vspid(VspidLanes<f64, L>),
    Pid(PidLanes<f64, L>),
}

impl<const L: usize> LaneLaws<L> {
    /// The lane form of `laws` (`L` of them, padding included), if they have one.
    fn of(laws: &[ScenarioLaw; L]) -> Option<Self> {
        /// `f` of every lane's law, if `Some` for each.
        fn each<T: Copy, const L: usize>(
            laws: &[ScenarioLaw; L],
            f: impl Fn(&ScenarioLaw) -> Option<T>,
        ) -> Option<[T; L]> {
            let mut out = [f(&laws[0])?; L];
            for (o, law) in out.iter_mut().zip(laws) {
                *o = f(law)?;
            }
            Some(out)
        }
        let vscpid = |l: &ScenarioLaw| match l {
            ScenarioLaw::Vscpid(v) => Some(*v),
            _ => None,
        };
        let vspid = |l: &ScenarioLaw| match l {
            ScenarioLaw::Vspid(v) => Some(*v),
            _ => None,
        };
        let pid = |l: &ScenarioLaw| match l {
            ScenarioLaw::Pid(v) => Some(*v),
            _ => None,
        };
        if let Some(laws) = each(laws, vscpid) {
            return VscpidLanes::of(&laws).map(Self::Vscpid);
        }
        if let Some(laws) = each(laws, vspid) {
            return VspidLanes::of(&laws).map(Self::Vspid);
        }
        each(laws, pid).and_then(|laws| PidLanes::of(&laws).map(Self::Pid))
    }

    /// Every lane's update (the scalar laws' bits).
    #[inline(always)]
    fn update(&mut self, signals: &SignalLanes<f64, L>, dt: f64) -> OutputLanes<f64, L> {
        match self {
            Self::Vscpid(l) => l.update(signals, dt),
            Self::Vspid(l) => l.update(signals, dt),
            Self::Pid(l) => l.update(signals, dt),
        }
    }
}

/// One lane's scenario parts.
struct Lane<'a, P> {
    prepared: &'a PreparedScenario,
    index: usize,
    plants: &'a [PlantPhase<P>],
    disturbance: &'a Disturbance,
}

/// A lockstep batch of `1..=L` compatible lanes: of the paper or the two-chamber model.
#[inline(always)]
fn batch<const L: usize>(
    chunk: &[(&PreparedScenario, usize)],
    needs: MetricNeeds,
) -> Vec<Result<ClassifiedRun, SimError>> {
    match chunk[0].0.plants() {
        ScenarioPlants::Paper(_) => {
            batch_of::<PaperLanes<L>, 3, L>(chunk, needs, |p| match p.plants() {
                ScenarioPlants::Paper(plants) => Some(plants),
                ScenarioPlants::TwoChamber(_) => None,
            })
        }
        ScenarioPlants::TwoChamber(_) => {
            batch_of::<TwoChamberLanes<L>, 6, L>(chunk, needs, |p| match p.plants() {
                ScenarioPlants::TwoChamber(plants) => Some(plants),
                ScenarioPlants::Paper(_) => None,
            })
        }
    }
}

/// Every lane of `chunk` on the scalar path.
fn lane_by_lane(
    chunk: &[(&PreparedScenario, usize)],
    needs: MetricNeeds,
) -> Vec<Result<ClassifiedRun, SimError>> {
    chunk
        .iter()
        .map(|(p, i)| run_classified_prepared(p, *i, needs))
        .collect()
}

/// A lockstep batch over lanes `B` (padded with copies of the first lane); `phases` gives a
/// lane's plant schedule (`Some` for every lane: checked by `compatible`).
#[inline(always)]
fn batch_of<B, const N: usize, const L: usize>(
    chunk: &[(&PreparedScenario, usize)],
    needs: MetricNeeds,
    phases: impl Fn(&PreparedScenario) -> Option<&[PlantPhase<B::Model>]>,
) -> Vec<Result<ClassifiedRun, SimError>>
where
    B: PlantLanes<N, L>,
{
    let mut lanes: Vec<Lane<'_, B::Model>> = Vec::with_capacity(L);
    for j in 0..L {
        let (p, index) = chunk[j.min(chunk.len() - 1)];
        let Some(plants) = phases(p) else {
            return lane_by_lane(chunk, needs);
        };
        lanes.push(Lane {
            prepared: p,
            index,
            plants,
            disturbance: p.disturbance(),
        });
    }
    let first = lanes[0].prepared;
    let config = *first.run_config();
    let reference = first.reference();
    let mut steps = [(0.0, 0.0, 0.0); L];
    for (step, lane) in steps.iter_mut().zip(&lanes) {
        match lane.disturbance.single_step() {
            Some(s) => *step = s,
            None => return lane_by_lane(chunk, needs),
        }
    }
    let models: [B::Model; L] = core::array::from_fn(|i| lanes[i].plants[0].plant.clone());
    let plants = match B::try_new(&models) {
        Ok(plants) => plants,
        // Lanes that cannot share a batch (different model structure).
        Err(_) => return lane_by_lane(chunk, needs),
    };
    let mut sys = LaneLoop {
        plants,
        load: LaneLoad::new(&steps),
        segment_end_s: f64::INFINITY,
    };
    let n = chunk.len();
    let mut cores: Vec<LoopCore<ScenarioLaw, N>> = Vec::with_capacity(n);
    let mut metrics = Vec::with_capacity(n);
    let mut metrics_configs = Vec::with_capacity(n);
    let mut watches = Vec::with_capacity(n);
    let mut x = [[0.0; L]; N];
    for (i, l) in lanes.iter().enumerate() {
        let x0: [f64; N] = l.prepared.x0(l.plants);
        for c in 0..N {
            x[c][i] = x0[c];
        }
        if i < n {
            let Some(&law) = l.prepared.law(l.index) else {
                return lane_by_lane(chunk, needs);
            };
            let options = l.prepared.loop_options();
            match LoopCore::new(
                l.plants.len(),
                x0,
                l.prepared.sensing(),
                law,
                config,
                options,
            ) {
                Ok(core) => cores.push(core),
                // The configuration is the prepared scenario's, validated; no lane is batched
                // if it were not.
                Err(_) => return lane_by_lane(chunk, needs),
            }
            let mut mc = *l.prepared.metrics_config();
            mc.needs = needs;
            metrics.push(MetricsObserver::new(mc));
            metrics_configs.push(mc);
            watches.push(OutcomeObserver::new(l.prepared.scenario()));
        }
    }
    let laws: Option<[ScenarioLaw; L]> = lanes
        .iter()
        .map(|l| l.prepared.law(l.index).copied())
        .collect::<Option<Vec<_>>>()
        .and_then(|v| v.try_into().ok());
    let mut lane_laws = laws.as_ref().and_then(LaneLaws::of);
    // With the laws in lane form and runs that share their metrics' configuration but for the
    // load event (`MetricLanes::try_new`), the rest of each sample is in lane form too and no
    // record is built.
    // A delay or the pressure-based acceleration (`LoopOptions`) is in the lanes' own loop code:
    // their samples end lane by lane.
    let loop_options = lanes
        .iter()
        .any(|l| l.prepared.scenario().sensing.has_loop_options());
    let metric_lanes = (lane_laws.is_some() && !loop_options)
        .then(|| MetricLanes::<L>::try_new(&metrics_configs))
        .flatten();
    let lane_tail = metric_lanes.is_some();
    let bounds: Vec<_> = watches.iter().map(OutcomeObserver::bound).collect();
    let mut loops = metric_lanes.map(|m| LoopLanes::<L>::new(&config, &bounds, m));
    let all_ideal = lanes
        .iter()
        .all(|l| matches!(l.prepared.scenario().sensing, SensingSpec::Ideal { .. }));
    let mut signals = SignalLanes::<f64, L>::zeros();
    // Each lane's measurement of the sample, between its sensing and its record (`sensed`;
    // only where records are built).
    let mut measured = vec![Measured::default(); n];
    let mut sensed = [false; L];
    let mut errors: Vec<Option<SimError>> = vec![None; n];
    let mut marks = [None; L];
    let mut truth = [PlantOutputs::default(); L];
    // Position, velocity, acceleration of every lane: all the lane-form tail reads of the
    // outputs with ideal sensing (`PlantLanes::kinematics`, the outputs' bits).
    let mut kinematics = [[0.0; L]; 3];
    // The saturation metrics read the spool position, which only the full outputs carry.
    let kinematics_only = lane_tail && all_ideal && !needs.saturation;
    let mut spool_position = [0.0; L];
    let ts = config.sample_period_s();
    let substeps = config.substeps;
    let mut alive = n;
    for k in 0..=config.last_sample() {
        let t = k as f64 * ts;
        let mut steps_taken = 0;
        if k > 0 {
            let mut spool = [0.0; L];
            match &loops {
                Some(loops) => spool[..n].copy_from_slice(&loops.held_spool_m()[..n]),
                None => {
                    for (i, core) in cores.iter().enumerate() {
                        spool[i] = core.held_spool_m();
                    }
                }
            }
            let pad = spool[0];
            spool[n..].fill(pad);
            sys.plants.hold_spool(&spool);
            let t_prev = (k - 1) as f64 * ts;
            sys.segment_end_s = t;
            // A load constant over the interval is taken once, not at every right-hand side
            // (a system of its own, so that neither integration carries a branch on it).
            let stepped = match sys.load.constant_over(t_prev, t) {
                Some(load_n) => {
                    let held = HeldLoad {
                        plants: &sys.plants,
                        load_n,
                    };
                    integrate_rk4_lanes(&held, t_prev, t, substeps, &mut x, &mut marks)
                }
                None => integrate_rk4_lanes(&sys, t_prev, t, substeps, &mut x, &mut marks),
            };
            if let Err(e) = stepped {
                for slot in errors.iter_mut().filter(|e| e.is_none()) {
                    *slot = Some(SimError::Ode(e));
                }
                break;
            }
            steps_taken = substeps as u64;
        }
        let r = reference.sample(t);
        // The load at `t` (as `Disturbance::evaluate` at a sample instant: no segment end) and
        // the outputs of every lane under it and the held spool commands.
        let mut f = [0.0; L];
        let mut df = [0.0; L];
        sys.load.eval(At::new(t, f64::INFINITY), &mut f, &mut df);
        if kinematics_only {
            sys.plants.kinematics(&x, &f, &mut kinematics);
        } else {
            sys.plants.outputs(&x, &f, &mut truth);
            if loops.is_some() {
                // The positions the lane-form tail reads.
                for (i, o) in truth.iter().enumerate() {
                    kinematics[0][i] = o.position_m;
                    spool_position[i] = o.spool_position_m;
                }
            }
        }
        for i in 0..n {
            if errors[i].is_some() {
                continue;
            }
            if let Some((time_s, c)) = marks[i] {
                let plant = &lanes[i].plants[0].plant;
                errors[i] = Some(SimError::NonFinite {
                    plant: plant.name(),
                    state: plant.state_names().get(c).copied().unwrap_or("?"),
                    time_s,
                });
                alive -= 1;
                continue;
            }
            if kinematics_only {
                // `LoopLanes::ideal_signals` below.
                continue;
            }
            let xi = core::array::from_fn(|c| x[c][i]);
            let load = (f[i], df[i]);
            if lane_laws.is_some() {
                let lane = cores[i].sense_with_outputs(xi, steps_taken, &r, load, &truth[i]);
                signals.set(i, &lane.signals);
                if !lane_tail {
                    measured[i] = lane.measured;
                    sensed[i] = true;
                }
            } else {
                let record = cores[i].step_with_outputs(xi, steps_taken, &r, load, &truth[i]);
                metrics[i].on_sample(&record);
                watches[i].on_sample(&record);
            }
        }
        if let Some(laws) = &mut lane_laws {
            // The lanes' laws together, then each lane's sample as `step_with_outputs` ends it
            // (a lane that failed above has no sensed sample).
            if kinematics_only {
                LoopLanes::ideal_signals(&r, &kinematics, &mut signals);
            }
            let out = laws.update(&signals, ts);
            if let Some(loops) = &mut loops {
                // What `complete` and the observers do with the record, without the record (a
                // failed lane's values go on meaningless and are never read).
                loops.complete(t, steps_taken, &r, (&kinematics[0], &spool_position), &out);
            } else {
                for i in 0..n {
                    if core::mem::take(&mut sensed[i]) {
                        let out = out.lane(i);
                        let record = cores[i].complete(&r, f[i], &truth[i], &measured[i], out);
                        metrics[i].on_sample(&record);
                        watches[i].on_sample(&record);
                    }
                }
            }
        }
        if alive == 0 {
            break;
        }
    }
    (0..n)
        .map(|i| {
            let result = match errors[i].take() {
                Some(e) => Err(e),
                None => {
                    metrics[i].finish();
                    watches[i].finish();
                    let (metrics, stats) = match &loops {
                        Some(loops) => {
                            watches[i] = loops.watch(i, bounds[i]);
                            (
                                loops.metrics(i, metrics_configs[i]).finish(),
                                loops.stats(i),
                            )
                        }
                        None => (metrics[i].metrics(), cores[i].stats()),
                    };
                    let p = lanes[i].prepared;
                    Ok(RunSummary {
                        scenario: p.scenario().name.clone(),
                        controller: p.scenario().controllers[lanes[i].index].name(),
                        plant: p.plants().name(),
                        metrics,
                        stats,
                    })
                }
            };
            classify(result, &watches[i])
        })
        .collect()
}
