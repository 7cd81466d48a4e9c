//! # vscpid-bench
//!
//! Shared fixtures for the criterion benchmarks (`benches/`), the allocation test
//! (`tests/alloc_free.rs`) and the `vscpid bench` command of vscpid. Not published.
//!
//! * [`laws`]: the four control laws of `vscpid-control` with the paper's gains (eq. (24)–(25)),
//!   generic over `f32`/`f64`, and a cycle of varied [`TrackingSignals`] so that a benchmark
//!   exercises both signs of the sliding surface (and both SMC model sets), not one branch;
//! * [`Held`]: a plant with its input held over an interval (zero-order hold), as an
//!   [`OdeSystem`] for `rk4_step` / `integrate_rk4`; [`HeldLanes`]: the same for the lanes of a
//!   batch, as a [`LaneSystem`];
//! * [`paper_model`], [`two_chamber_model`]: the models with the built-in scenarios' parameters;
//! * [`reproduction_scenarios`], [`dynamic_vscpid`]: the scenarios that are timed;
//! * [`divider`]: the divider's throughput, and the divisions and square roots per right-hand
//!   side of each model (the floor of the lanes);
//! * [`PlantSide`]: the plant side of a lockstep batch alone, replayed from recorded runs (what a
//!   batched run costs without its per-sample part);
//! * [`measure`] (feature `criterion`, default): criterion settings and a thread-CPU-time clock
//!   (`VSCPID_BENCH_CLOCK=cpu`).
//!
//! ```
//! use vscpid_bench::{dynamic_vscpid, signal_cycle, vscpid};
//! use vscpid_control::ControlLaw;
//! use vscpid_sim::scenario::PlantModelKind;
//!
//! let s = dynamic_vscpid(PlantModelKind::Paper, 0.01);
//! assert_eq!(s.controllers.len(), 1);
//! let mut law = vscpid::<f64>();
//! let u: f64 = signal_cycle::<f64>().iter().map(|x| law.update(x, 1e-4).u).sum();
//! assert!(u.is_finite());
//! ```
//!
//! ## Why this crate does not inherit the workspace lints
//! The workspace sets `unsafe_code = "forbid"`. `forbid` cannot be lifted by an inner
//! `#[allow]` (rustc reports E0453, "allow(unsafe_code) incompatible with previous forbid"), and
//! the allocation test must implement `unsafe trait GlobalAlloc` to count allocations. This crate
//! therefore repeats the workspace lints in its own `[lints]` table with `unsafe_code = "deny"`,
//! and only `tests/alloc_free.rs` says `#![allow(unsafe_code)]`; everything else here is safe.

pub mod divider;
#[cfg(feature = "criterion")]
pub mod measure;
pub mod plant_side;

pub use plant_side::{paper_plant_of, two_chamber_plant_of, PlantSide, PlantSides};

use vscpid_control::{
    AntiWindup, ControlLaw, ControlOutput, DerivativeMode, NominalModel, OutputLimits, Pid,
    PidConfig, PidGains, Real, Rho, Smc, SmcConfig, SmcGains, Switching, TrackingSignals, VsGains,
    Vscpid, VscpidConfig, Vspid, VspidConfig,
};
use vscpid_ode::{LaneSystem, OdeSystem};
use vscpid_plant::{
    PaperModel, PaperParams, PaperParamsSpec, Plant, PlantInput, PlantLanes, TwoChamberModel,
    TwoChamberParams, TwoChamberSpec,
};
use vscpid_sim::scenario::PlantModelKind;
use vscpid_sim::{builtin, PreparedScenario, Scenario, SimError};

/// Controller sample period used by the fixtures (s): 1 kHz.
pub const SAMPLE_PERIOD_S: f64 = 1.0e-3;

/// A plant with its input held constant over an integration interval (zero-order hold).
#[derive(Clone, Copy, Debug)]
pub struct Held<'a, P: ?Sized> {
    /// The plant.
    pub plant: &'a P,
    /// The held input.
    pub input: PlantInput,
}

/// `L` plants of a lockstep batch under their held spool commands (set with
/// `PlantLanes::hold_spool`) and constant loads `load_n` (zero rate), as a [`LaneSystem`] for
/// `rk4_step_lanes` / `integrate_rk4_lanes`.
#[derive(Clone, Copy, Debug)]
pub struct HeldLanes<'a, B, const L: usize> {
    /// The lanes.
    pub lanes: &'a B,
    /// The load force of each lane (N).
    pub load_n: [f64; L],
}

impl<B: PlantLanes<N, L>, const N: usize, const L: usize> LaneSystem<N, L> for HeldLanes<'_, B, L> {
    #[inline(always)]
    fn rhs(&self, _t: f64, x: &[[f64; L]; N], dx: &mut [[f64; L]; N]) {
        self.lanes.derivatives(x, &self.load_n, None, dx);
    }
}

impl<P: Plant<N> + ?Sized, const N: usize> OdeSystem<N> for Held<'_, P> {
    #[inline]
    fn rhs(&self, t: f64, x: &[f64; N], dx: &mut [f64; N]) {
        self.plant.derivatives(t, x, &self.input, dx);
    }
}

/// The paper's model with the parameters of eq. (23).
pub fn paper_model() -> PaperModel {
    PaperModel::new(PaperParams::try_new(PaperParamsSpec::paper_eq23()).expect("eq. (23) is valid"))
}

/// The two-chamber model with its defaults matched to the paper (`TwoChamberSpec::paper_defaults`).
pub fn two_chamber_model() -> TwoChamberModel {
    TwoChamberModel::new(
        TwoChamberParams::try_new(TwoChamberSpec::paper_defaults()).expect("defaults are valid"),
    )
}

/// The 2 experiments × 2 plant models of `vscpid reproduce` (each scenario holds the three
/// controllers PID, VSPID, VSCPID: 12 runs in all), as `(label, scenario)`.
pub fn reproduction_scenarios() -> Vec<(String, Scenario)> {
    let mut out = Vec::new();
    for name in ["paper-static", "paper-dynamic"] {
        for (model, tag) in [
            (PlantModelKind::Paper, "paper"),
            (PlantModelKind::Twochamber, "twochamber"),
        ] {
            let mut s = builtin(name).expect("built-in scenario");
            s.plant.model = model;
            out.push((format!("{name}/{tag}"), s));
        }
    }
    out
}

/// `paper-dynamic` on `model`, its VSCPID controller only, `duration_s` long: the run that
/// `vscpid bench` times.
pub fn dynamic_vscpid(model: PlantModelKind, duration_s: f64) -> Scenario {
    let mut s = builtin("paper-dynamic").expect("built-in scenario");
    s.plant.model = model;
    s.duration_s = duration_s;
    let idx = s
        .controllers
        .iter()
        .position(|c| c.name() == "VSCPID")
        .unwrap_or(s.controllers.len() - 1);
    s.controllers = vec![s.controllers[idx].clone()];
    s
}

/// The study runs `vscpid bench` times batched: `paper-dynamic` on `model`, `duration_s` long,
/// with [`STUDY_PLANTS`] plants that differ as a study's draws do (mass `±40 %`, bulk modulus
/// `±20 %`), every controller.
///
/// # Errors
/// A scenario that does not validate (not the case for the built-in one).
pub fn study_plants(
    model: PlantModelKind,
    duration_s: f64,
) -> Result<Vec<PreparedScenario>, SimError> {
    (0..STUDY_PLANTS)
        .map(|j| {
            let mut s = builtin("paper-dynamic").expect("built-in scenario");
            s.duration_s = duration_s;
            s.plant.model = model;
            let f = j as f64 / (STUDY_PLANTS - 1) as f64 - 0.5;
            s.uncertainty.mass = 1.0 + 0.8 * f;
            s.uncertainty.bulk_modulus = 1.0 - 0.4 * f;
            PreparedScenario::new(&s)
        })
        .collect()
}

/// The number of plants of [`study_plants`]: one lockstep batch.
pub const STUDY_PLANTS: usize = vscpid_sim::batch::LANES;

/// One of the four laws, boxed in an enum so a benchmark can iterate over them.
#[derive(Clone, Copy, Debug)]
pub enum AnyLaw<T> {
    /// Traditional PID (eq. (24) gains and a small `Ki`, see [`pid`]).
    Pid(Pid<T>),
    /// VSPID, eq. (26).
    Vspid(Vspid<T>),
    /// VSCPID, eq. (8).
    Vscpid(Vscpid<T>),
    /// Classic SMC with the equivalent control of eq. (7).
    Smc(Smc<T>),
}

impl<T: Real> AnyLaw<T> {
    /// A short identifier.
    pub fn name(&self) -> &'static str {
        match self {
            AnyLaw::Pid(_) => "pid",
            AnyLaw::Vspid(_) => "vspid",
            AnyLaw::Vscpid(_) => "vscpid",
            AnyLaw::Smc(_) => "smc",
        }
    }

    /// One update of the wrapped law.
    #[inline]
    pub fn update(&mut self, s: &TrackingSignals<T>, dt: T) -> ControlOutput<T> {
        match self {
            AnyLaw::Pid(l) => l.update(s, dt),
            AnyLaw::Vspid(l) => l.update(s, dt),
            AnyLaw::Vscpid(l) => l.update(s, dt),
            AnyLaw::Smc(l) => l.update(s, dt),
        }
    }
}

fn t<T: Real>(v: f64) -> T {
    T::from_f64(v)
}

/// The PID baseline: eq. (24) `Kp = 1000`, `Kd = 80` (u in mm of spool), `Ki = 100`, filtered
/// derivative (τ = 1 ms), ±10 mm limits, back-calculation anti-windup: the most expensive
/// configuration of [`Pid`], so the figure is an upper bound.
pub fn pid<T: Real>() -> Pid<T> {
    let cfg = PidConfig::try_new(
        PidGains {
            kp: t(1000.0),
            ki: t(100.0),
            kd: t(80.0),
        },
        DerivativeMode::Filtered {
            time_constant_s: t(1.0e-3),
        },
        OutputLimits::symmetric(t(10.0)).expect("valid limits"),
        AntiWindup::BackCalculation {
            tracking_time_s: t(0.05),
        },
    )
    .expect("valid PID");
    Pid::new(cfg)
}

/// VSPID, eq. (26), with the paper's gains (24)–(25), `sign` switching, ±10 mm limits.
pub fn vspid<T: Real>() -> Vspid<T> {
    let cfg = VspidConfig::try_new(
        VsGains {
            kp: t(1000.0),
            kd: t(80.0),
            lambda1: t(200.0),
            lambda2: t(1.0),
            h: t(2.0),
        },
        Switching::Sign,
        OutputLimits::symmetric(t(10.0)).expect("valid limits"),
    )
    .expect("valid VSPID");
    Vspid::new(cfg)
}

/// VSCPID, eq. (8), with the paper's gains (24)–(25), `sign` switching, ±10 mm limits.
pub fn vscpid<T: Real>() -> Vscpid<T> {
    let cfg = VscpidConfig::try_new(
        VsGains {
            kp: t(1000.0),
            kd: t(80.0),
            lambda1: t(200.0),
            lambda2: t(1.0),
            h: t(2.0),
        },
        Switching::Sign,
        OutputLimits::symmetric(t(10.0)).expect("valid limits"),
    )
    .expect("valid VSCPID");
    Vscpid::new(cfg)
}

/// SMC with the nominal model of eq. (3) at `pL = 0` and 1 mm of spool, `u` in mm, `tanh`
/// switching (the most expensive switching function).
pub fn smc<T: Real>() -> Smc<T> {
    let model = paper_model();
    let rho = |spool_m: f64| {
        let c = model.coefficients(0.0, spool_m);
        // u in mm of spool.
        let r = model.rho(&c, 1.0e-3);
        Rho {
            rho1: t(r.rho1),
            rho2: t(r.rho2),
            rho3: t(r.rho3),
            rho4: t(r.rho4),
        }
    };
    let cfg = SmcConfig::try_new(
        SmcGains {
            lambda1: t(200.0),
            lambda2: t(1.0),
            h: t(2.0),
        },
        NominalModel {
            extension: rho(1.0e-3),
            retraction: rho(-1.0e-3),
        },
        Switching::tanh(t(0.5)).expect("valid width"),
        OutputLimits::symmetric(t(10.0)).expect("valid limits"),
    )
    .expect("valid SMC");
    Smc::new(cfg)
}

/// The PID exactly as the built-in scenarios configure it: eq. (24) `Kp = 1000`, `Kd = 80`,
/// `Ki = 0`, measured-rate derivative, conditional integration, ±1e6 limits (no `exp` call).
pub fn pid_as_in_scenarios<T: Real>() -> Pid<T> {
    let cfg = PidConfig::try_new(
        PidGains {
            kp: t(1000.0),
            ki: t(0.0),
            kd: t(80.0),
        },
        DerivativeMode::MeasuredRate,
        OutputLimits::symmetric(t(1.0e6)).expect("valid limits"),
        AntiWindup::Conditional,
    )
    .expect("valid PID");
    Pid::new(cfg)
}

/// SMC as the built-in scenarios configure it (`sign` switching, ±1e6 limits).
pub fn smc_sign<T: Real>() -> Smc<T> {
    let s = smc::<T>();
    let c = s.config();
    Smc::new(
        SmcConfig::try_new(
            c.gains(),
            c.model(),
            Switching::Sign,
            OutputLimits::symmetric(t(1.0e6)).expect("valid limits"),
        )
        .expect("valid SMC"),
    )
}

/// The laws as the built-in scenarios and `vscpid reproduce` configure them (cheapest options:
/// measured-rate derivative, no `exp`/`tanh` per update).
pub fn laws_as_in_scenarios<T: Real>() -> [AnyLaw<T>; 4] {
    [
        AnyLaw::Pid(pid_as_in_scenarios()),
        AnyLaw::Vspid(vspid()),
        AnyLaw::Vscpid(vscpid()),
        AnyLaw::Smc(smc_sign()),
    ]
}

/// All four laws with the fixtures above (the most expensive options: PID with filtered
/// derivative and back-calculation, i.e. two `exp` per update; SMC with `tanh`).
pub fn laws<T: Real>() -> [AnyLaw<T>; 4] {
    [
        AnyLaw::Pid(pid()),
        AnyLaw::Vspid(vspid()),
        AnyLaw::Vscpid(vscpid()),
        AnyLaw::Smc(smc()),
    ]
}

/// Number of samples in [`signal_cycle`].
pub const SIGNAL_CYCLE_LEN: usize = 64;

/// A cycle of tracking signals along a 0.05 m, 1 Hz sinusoid with a small, sign-changing
/// error, so that benchmarks see both signs of `s` (and both SMC model sets) and do not measure
/// one perfectly predicted branch.
pub fn signal_cycle<T: Real>() -> [TrackingSignals<T>; SIGNAL_CYCLE_LEN] {
    core::array::from_fn(|i| {
        let w = 2.0 * core::f64::consts::PI;
        let ti = i as f64 / SIGNAL_CYCLE_LEN as f64;
        let (a, ph) = (0.05, w * ti);
        let err = 1.0e-4 * (7.0 * ph).sin();
        TrackingSignals {
            reference_position: t(a * ph.sin()),
            reference_velocity: t(a * w * ph.cos()),
            reference_acceleration: t(-a * w * w * ph.sin()),
            reference_jerk: t(-a * w * w * w * ph.cos()),
            position: t(a * ph.sin() + err),
            velocity: t(a * w * ph.cos() + 50.0 * err),
            acceleration: t(-a * w * w * ph.sin() - 1000.0 * err),
        }
    })
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn fixtures_build_and_produce_finite_outputs() {
        let sig = signal_cycle::<f64>();
        for mut law in laws::<f64>() {
            let mut pos = 0;
            let mut neg = 0;
            for s in &sig {
                let out = law.update(s, SAMPLE_PERIOD_S);
                assert!(out.u.is_finite(), "{}", law.name());
                if out.s > 0.0 {
                    pos += 1;
                } else if out.s < 0.0 {
                    neg += 1;
                }
            }
            if law.name() != "pid" {
                assert!(pos > 0 && neg > 0, "{}: s has one sign only", law.name());
            }
        }
        for mut law in laws::<f32>() {
            for s in &signal_cycle::<f32>() {
                assert!(law.update(s, 1.0e-3).u.is_finite());
            }
        }
    }
}
