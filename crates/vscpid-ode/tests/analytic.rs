//! Integrators against analytic solutions, convergence orders, exact landing and errors.

use std::cell::RefCell;
use std::f64::consts::PI;

use vscpid_ode::{integrate_dopri5, integrate_rk4, rk4_step, Dopri5Config, OdeError, OdeSystem};

/// `x' = −λ x`, solution `x0·e^{−λt}`.
struct Decay(f64);
impl OdeSystem<1> for Decay {
    fn rhs(&self, _t: f64, x: &[f64; 1], dx: &mut [f64; 1]) {
        dx[0] = -self.0 * x[0];
    }
}

/// `x'' = −ω² x` as `(x, v)`, solution `x = cos ωt`, `v = −ω sin ωt` from `(1, 0)`.
struct Oscillator(f64);
impl OdeSystem<2> for Oscillator {
    fn rhs(&self, _t: f64, x: &[f64; 2], dx: &mut [f64; 2]) {
        dx[0] = x[1];
        dx[1] = -self.0 * self.0 * x[0];
    }
}

/// `x' = cos t`, solution `x0 + sin t`: exercises the time argument of every stage.
struct Forced;
impl OdeSystem<1> for Forced {
    fn rhs(&self, t: f64, _x: &[f64; 1], dx: &mut [f64; 1]) {
        dx[0] = t.cos();
    }
}

/// `(x0' = −x0, x1' = x1²)`: component 1 blows up at `t = 1` from `x1(0) = 1`.
struct BlowUp;
impl OdeSystem<2> for BlowUp {
    fn rhs(&self, _t: f64, x: &[f64; 2], dx: &mut [f64; 2]) {
        dx[0] = -x[0];
        dx[1] = x[1] * x[1];
    }
}

/// Records every time at which it is evaluated.
struct Recorder(RefCell<Vec<f64>>);
impl OdeSystem<1> for Recorder {
    fn rhs(&self, t: f64, _x: &[f64; 1], dx: &mut [f64; 1]) {
        self.0.borrow_mut().push(t);
        dx[0] = 0.0;
    }
}

fn oscillator_error(x: &[f64; 2], omega: f64, t: f64) -> f64 {
    let ex = x[0] - (omega * t).cos();
    let ev = x[1] + omega * (omega * t).sin();
    ex.abs().max(ev.abs() / omega)
}

/// Least-squares slope of `log(err)` against `log(h)`.
fn loglog_slope(h: &[f64], err: &[f64]) -> f64 {
    let n = h.len() as f64;
    let lx: Vec<f64> = h.iter().map(|v| v.ln()).collect();
    let ly: Vec<f64> = err.iter().map(|v| v.ln()).collect();
    let mx = lx.iter().sum::<f64>() / n;
    let my = ly.iter().sum::<f64>() / n;
    let sxy: f64 = lx.iter().zip(&ly).map(|(a, b)| (a - mx) * (b - my)).sum();
    let sxx: f64 = lx.iter().map(|a| (a - mx) * (a - mx)).sum();
    sxy / sxx
}

fn cfg(tol: f64) -> Dopri5Config {
    Dopri5Config::try_new(tol, tol, 0.0, f64::INFINITY, 1_000_000).unwrap()
}

#[test]
fn rk4_exponential_decay() {
    let mut x = [2.0];
    integrate_rk4(&Decay(3.0), 0.0, 2.0, 400, &mut x).unwrap();
    let exact = 2.0 * (-6.0f64).exp();
    // Global error of RK4 ~ C h⁴ with h = 5e-3: well below 1e-9.
    assert!((x[0] - exact).abs() < 1e-9, "{} vs {}", x[0], exact);
}

#[test]
fn rk4_single_step_matches_taylor_to_fifth_order() {
    // One RK4 step on x' = −x reproduces the Taylor polynomial of e^{−h} to degree 4.
    let h = 0.1;
    let mut x = [1.0];
    rk4_step(&Decay(1.0), 0.0, h, &mut x);
    let taylor4 = 1.0 - h + h * h / 2.0 - h.powi(3) / 6.0 + h.powi(4) / 24.0;
    assert!((x[0] - taylor4).abs() < 1e-15);
}

#[test]
fn rk4_oscillator_energy_and_phase() {
    let omega = 2.0 * PI;
    let mut x = [1.0, 0.0];
    // Ten periods, 1000 steps per period.
    integrate_rk4(&Oscillator(omega), 0.0, 10.0, 10_000, &mut x).unwrap();
    let energy = 0.5 * (x[1] * x[1] + omega * omega * x[0] * x[0]);
    let energy0 = 0.5 * omega * omega;
    assert!(
        (energy / energy0 - 1.0).abs() < 1e-9,
        "energy drift {}",
        energy / energy0 - 1.0
    );
    // Phase error: angle of (x, −v/ω) against 2π·10.
    let phase = (-x[1] / omega).atan2(x[0]);
    assert!(phase.abs() < 1e-8, "phase error {phase} rad");
    assert!(oscillator_error(&x, omega, 10.0) < 1e-8);
}

#[test]
fn rk4_time_dependent_rhs() {
    let mut x = [0.5];
    integrate_rk4(&Forced, 0.0, 3.0, 300, &mut x).unwrap();
    assert!((x[0] - (0.5 + 3.0f64.sin())).abs() < 1e-10);
}

#[test]
fn rk4_convergence_order_is_four() {
    let omega = 2.0 * PI;
    let steps = [50usize, 100, 200, 400, 800];
    let mut hs = Vec::new();
    let mut errs = Vec::new();
    for &n in &steps {
        let mut x = [1.0, 0.0];
        integrate_rk4(&Oscillator(omega), 0.0, 2.0, n, &mut x).unwrap();
        hs.push(2.0 / n as f64);
        errs.push(oscillator_error(&x, omega, 2.0));
    }
    let order = loglog_slope(&hs, &errs);
    eprintln!("RK4 observed order {order:.3}, errors {errs:?}");
    assert!(
        (order - 4.0).abs() < 0.3,
        "observed order {order}, errors {errs:?}"
    );
}

#[test]
fn rk4_lands_exactly_on_sample_instants() {
    // dt = 0.1 is not representable: accumulating it would drift (0.1·3 ≠ 0.3 in f64).
    let dt = 0.1;
    let sub = 7;
    let rec = Recorder(RefCell::new(Vec::new()));
    let mut x = [0.0];
    for k in 0..50u32 {
        let t0 = f64::from(k) * dt;
        let t1 = f64::from(k + 1) * dt;
        rec.0.borrow_mut().clear();
        integrate_rk4(&rec, t0, t1, sub, &mut x).unwrap();
        let times = rec.0.borrow();
        // Stages: t_j, t_j + h/2 (twice), t_{j+1}; the 4th stage of the last substep is t1 itself.
        assert_eq!(times.len(), 4 * sub);
        assert_eq!(times[0], t0);
        assert_eq!(*times.last().unwrap(), t1, "interval {k}");
        // Substep boundaries are t0 + j·(t1 − t0)/sub exactly (not accumulated).
        for j in 0..sub {
            let expect = t0 + (j as f64) * (t1 - t0) / (sub as f64);
            assert_eq!(times[4 * j], expect);
        }
    }
}

#[test]
fn rk4_reports_blow_up_time_and_component() {
    let mut x = [1.0, 1.0];
    let err = integrate_rk4(&BlowUp, 0.0, 2.0, 2000, &mut x).unwrap_err();
    match err {
        OdeError::NonFinite { time_s, component } => {
            assert_eq!(component, 1);
            // Exact blow-up at t = 1; RK4 with h = 1e-3 overflows within a few steps after it.
            eprintln!("RK4 blow-up reported at t = {time_s}");
            assert!(
                (1.0..1.05).contains(&time_s),
                "blow-up reported at {time_s}"
            );
            // The reported time is a substep boundary.
            let k = time_s / 1e-3;
            assert!((k - k.round()).abs() < 1e-9);
        }
        other => panic!("unexpected {other:?}"),
    }
}

#[test]
fn rk4_rejects_bad_arguments() {
    let mut x = [1.0];
    assert_eq!(
        integrate_rk4(&Decay(1.0), 0.0, 1.0, 0, &mut x),
        Err(OdeError::InvalidConfig {
            field: "substeps",
            value: 0.0,
            allowed: ">= 1"
        })
    );
    assert_eq!(
        integrate_rk4(&Decay(1.0), 1.0, 0.0, 10, &mut x),
        Err(OdeError::InvalidInterval { t0: 1.0, t1: 0.0 })
    );
    assert!(matches!(
        integrate_rk4(&Decay(1.0), 0.0, f64::NAN, 10, &mut x),
        Err(OdeError::InvalidInterval { .. })
    ));
    // Empty interval is a no-op.
    integrate_rk4(&Decay(1.0), 1.0, 1.0, 10, &mut x).unwrap();
    assert_eq!(x, [1.0]);
}

#[test]
fn dopri5_meets_tolerance_on_oscillator() {
    let omega = 2.0 * PI;
    for tol in [1e-4, 1e-6, 1e-8, 1e-10] {
        let mut x = [1.0, 0.0];
        let stats = integrate_dopri5(&Oscillator(omega), 0.0, 5.0, &mut x, &cfg(tol)).unwrap();
        let err = oscillator_error(&x, omega, 5.0);
        eprintln!("DOPRI5 tol {tol:e}: error {err:.3e}, {stats:?}");
        assert!(err <= 10.0 * tol, "tol {tol}: error {err}, {stats:?}");
        // FSAL bookkeeping: 1 initial + 1 for hinit + 6 per attempted step.
        assert_eq!(stats.rhs_evals, 2 + 6 * (stats.steps + stats.rejected));
    }
}

#[test]
fn dopri5_time_dependent_rhs_and_decay() {
    let mut x = [0.0];
    integrate_dopri5(&Forced, 0.0, 10.0, &mut x, &cfg(1e-9)).unwrap();
    assert!((x[0] - 10.0f64.sin()).abs() < 1e-8);
    let mut y = [1.0];
    integrate_dopri5(&Decay(2.0), 0.0, 3.0, &mut y, &cfg(1e-10)).unwrap();
    assert!((y[0] - (-6.0f64).exp()).abs() < 1e-10);
}

#[test]
fn dopri5_observed_order_is_about_five() {
    // The error of an adaptive run mixes method and controller; to see the method's order, make
    // the controller irrelevant: a tolerance so loose that no step is rejected and
    // max_step = initial_step = h, so every step has length h (the last may absorb ≤ 1 %).
    let omega = 2.0 * PI;
    let mut hs = Vec::new();
    let mut errs = Vec::new();
    for n in [20usize, 40, 80, 160] {
        let h = 2.0 / n as f64;
        // Tolerance so loose no step is ever rejected; max_step = h caps every step at h.
        let c = Dopri5Config::try_new(0.5, 1e3, h, h, 100_000).unwrap();
        let mut x = [1.0, 0.0];
        let stats = integrate_dopri5(&Oscillator(omega), 0.0, 2.0, &mut x, &c).unwrap();
        assert_eq!(stats.rejected, 0);
        assert!(stats.steps == n || stats.steps == n - 1, "{n}: {stats:?}");
        hs.push(h);
        errs.push(oscillator_error(&x, omega, 2.0));
    }
    let order = loglog_slope(&hs, &errs);
    eprintln!("DOPRI5 observed order {order:.3}, errors {errs:?}");
    assert!(
        (order - 5.0).abs() < 0.4,
        "observed order {order}, errors {errs:?}"
    );
}

#[test]
fn dopri5_lands_exactly_on_t1() {
    let rec = Recorder(RefCell::new(Vec::new()));
    let mut x = [0.0];
    let t1 = 0.3; // 0.1 + 0.2 != 0.3 in f64
    integrate_dopri5(&rec, 0.1, t1, &mut x, &cfg(1e-6)).unwrap();
    let times = rec.0.borrow();
    assert_eq!(*times.last().unwrap(), t1);
    assert!(times.iter().all(|&t| t <= t1));
}

#[test]
fn dopri5_reports_blow_up_near_t_equals_one() {
    let mut x = [1.0, 1.0];
    let err = integrate_dopri5(&BlowUp, 0.0, 2.0, &mut x, &cfg(1e-8)).unwrap_err();
    let t = match err {
        OdeError::StepSizeUnderflow { time_s, .. } => time_s,
        OdeError::TooManySteps { time_s, .. } => time_s,
        OdeError::NonFinite { time_s, component } => {
            assert_eq!(component, 1);
            time_s
        }
        other => panic!("unexpected {other:?}"),
    };
    eprintln!("DOPRI5 blow-up: {err}");
    assert!((t - 1.0).abs() < 1e-3, "stopped at {t}");
}

#[test]
fn dopri5_too_many_steps() {
    let c = Dopri5Config::try_new(1e-10, 1e-10, 0.0, f64::INFINITY, 5).unwrap();
    let mut x = [1.0, 0.0];
    let err = integrate_dopri5(&Oscillator(2.0 * PI), 0.0, 10.0, &mut x, &c).unwrap_err();
    assert!(
        matches!(err, OdeError::TooManySteps { steps: 5, .. }),
        "{err:?}"
    );
}

#[test]
fn dopri5_config_errors() {
    let inf = f64::INFINITY;
    let field = |r: Result<Dopri5Config, OdeError>| match r {
        Err(OdeError::InvalidConfig { field, .. }) => field,
        other => panic!("expected InvalidConfig, got {other:?}"),
    };
    assert_eq!(
        field(Dopri5Config::try_new(-1e-6, 1e-6, 0.0, inf, 10)),
        "rtol"
    );
    assert_eq!(
        field(Dopri5Config::try_new(f64::NAN, 1e-6, 0.0, inf, 10)),
        "rtol"
    );
    assert_eq!(
        field(Dopri5Config::try_new(1.0, 1e-6, 0.0, inf, 10)),
        "rtol"
    );
    assert_eq!(
        field(Dopri5Config::try_new(1e-6, -1.0, 0.0, inf, 10)),
        "atol"
    );
    assert_eq!(field(Dopri5Config::try_new(0.0, 0.0, 0.0, inf, 10)), "atol");
    assert_eq!(
        field(Dopri5Config::try_new(1e-6, 1e-6, -1.0, inf, 10)),
        "initial_step_s"
    );
    assert_eq!(
        field(Dopri5Config::try_new(1e-6, 1e-6, inf, inf, 10)),
        "initial_step_s"
    );
    assert_eq!(
        field(Dopri5Config::try_new(1e-6, 1e-6, 0.0, 0.0, 10)),
        "max_step_s"
    );
    assert_eq!(
        field(Dopri5Config::try_new(1e-6, 1e-6, 0.0, f64::NAN, 10)),
        "max_step_s"
    );
    assert_eq!(
        field(Dopri5Config::try_new(1e-6, 1e-6, 0.0, inf, 0)),
        "max_steps"
    );
    let ok = Dopri5Config::try_new(1e-6, 1e-8, 1e-3, 0.1, 10).unwrap();
    assert_eq!(
        (
            ok.rtol(),
            ok.atol(),
            ok.initial_step_s(),
            ok.max_step_s(),
            ok.max_steps()
        ),
        (1e-6, 1e-8, 1e-3, 0.1, 10)
    );
    let mut x = [1.0];
    assert_eq!(
        integrate_dopri5(&Decay(1.0), 2.0, 1.0, &mut x, &ok),
        Err(OdeError::InvalidInterval { t0: 2.0, t1: 1.0 })
    );
}

#[test]
fn error_messages_say_where() {
    let e = OdeError::NonFinite {
        time_s: 1.5,
        component: 2,
    };
    assert_eq!(
        e.to_string(),
        "state component 2 is not finite after the step ending at t = 1.5 s"
    );
}
