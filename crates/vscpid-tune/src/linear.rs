//! Gain and phase margins of the loop linearised about mid-stroke, for each direction of motion.
//!
//! **Plant.** The scenario's own plant model, linearised numerically at rest at mid-stroke
//! (`x' = A x + B xv`), with Coulomb and static friction left out (a describing-function
//! effect, not a linear one) and the valve dynamics in. The orifice flows are not
//! differentiable at a closed spool (`Q ∝ xv·√Δp` takes the supply-to-cap branch for `xv > 0`
//! and the supply-to-rod branch for `xv < 0`), so the plant has one linearisation per
//! direction: every difference quotient is one-sided towards that direction (forward for
//! extension, backward for retraction, in every state coordinate and in the spool command,
//! about a command a hair's breadth towards that direction),
//! which picks that direction's flow gain and is exact to first order in the step for the
//! smooth coordinates. The frequency response from the spool command to the position is
//! `P(jω) = e₁ᵀ (jωI − A)⁻¹ B`. The margins reported are the worse of the two directions (an
//! asymmetric cylinder's retracting flow gain is larger by about `A1/A2` at equal pressure
//! drops).
//!
//! **Controller.** The law's linear part in metres of spool per metre of error, times the
//! output unit: PID `kp + ki/s + kd·s` (`kd·s/(τs + 1)` for a filtered derivative). VSCPID
//! `Kp + Kd·s + h·σ'(0)·(λ1 + λ2·s + s²)` and VSPID `h·σ'(0)·(λ1 + λ2·s + s²)`: the
//! switching term `h·σ(s)` of a continuous switching function (`saturation`, `tanh`,
//! `smooth` with width `w`: `σ'(0) = 1/w`) is linear inside its boundary layer, a gain `h/w`
//! on the sliding variable `s = λ1·e1 + λ2·e2 + e3`, i.e. position, velocity and acceleration
//! feedback (the acceleration part damps the hydraulic resonance, as pressure feedback does).
//! With `switching = "sign"` the switching term is a relay with no small-signal gain: VSCPID
//! keeps its PD part, VSPID (all switching) and SMC have no margins. The acceleration the VS
//! laws use (`[sensing] acceleration`, exact or from the chamber pressures) enters as `s²·P`;
//! the sensing filter's own dynamics are not in the model.
//!
//! **Sampling.** A sampled controller with zero-order hold and `d` samples of computation
//! and transport delay adds the delay `e^{−jωT(d + ½)}` (`T` the sample period; the hold's
//! half-sample delay), evaluated up to the Nyquist frequency `π/T`.
//!
//! The loop `L(jω)` closes with negative feedback. The phase margin is `180° + ∠L` at the
//! first gain crossover `|L| = 1`; the gain margin `−20·log10|L|` at the first phase crossover
//! `∠L = −180°` (unwrapped). The crossings are bracketed on the frequency grid and then found
//! by bisection on the exact response: the hydraulic resonance is often narrower than the
//! grid's spacing.

use std::f64::consts::PI;

use nalgebra::{Complex, DMatrix, DVector};
use rayon::prelude::*;
use vscpid_control::Direction;
use vscpid_plant::{Plant, PlantInput};
use vscpid_sim::scenario::{
    ControllerSpec, DerivativeKind, Scenario, ScenarioPlants, SwitchingKind,
};

/// The margins of a linearised loop.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct LinearMargins {
    /// The gain crossover (rad/s), `NaN` without one below Nyquist.
    pub crossover_rad_s: f64,
    /// The phase margin (degrees), `+inf` without a gain crossover.
    pub phase_margin_deg: f64,
    /// The phase crossover (rad/s), `NaN` without one below Nyquist.
    pub phase_crossover_rad_s: f64,
    /// The gain margin (dB), `+inf` without a phase crossover below Nyquist.
    pub gain_margin_db: f64,
}

impl LinearMargins {
    /// The worse of two loops' margins: the smaller phase margin with its crossover, the
    /// smaller gain margin with its phase crossover (a `NaN` margin counts as the worse).
    pub fn worse(a: Self, b: Self) -> Self {
        let lower = |x: f64, y: f64| x.is_nan() || (!y.is_nan() && x <= y);
        let (pm, wc) = if lower(a.phase_margin_deg, b.phase_margin_deg) {
            (a.phase_margin_deg, a.crossover_rad_s)
        } else {
            (b.phase_margin_deg, b.crossover_rad_s)
        };
        let (gm, wp) = if lower(a.gain_margin_db, b.gain_margin_db) {
            (a.gain_margin_db, a.phase_crossover_rad_s)
        } else {
            (b.gain_margin_db, b.phase_crossover_rad_s)
        };
        Self {
            crossover_rad_s: wc,
            phase_margin_deg: pm,
            phase_crossover_rad_s: wp,
            gain_margin_db: gm,
        }
    }
}

/// Frequency points of the response, log-spaced from 0.01 rad/s to Nyquist.
const POINTS: usize = 2000;

fn linearise<P: Plant<N>, const N: usize>(
    plant: &P,
    direction: Direction,
    position_m: f64,
) -> (DMatrix<f64>, DVector<f64>) {
    let x0 = plant.rest_state(position_m, 0.0);
    let f = |x: &[f64; N], u: f64| {
        let mut dx = [0.0; N];
        let input = PlantInput {
            spool_command_m: u,
            ..PlantInput::default()
        };
        plant.derivatives(0.0, x, &input, &mut dx);
        dx
    };
    let sign: f64 = direction.sign();
    // A command a hair's breadth towards the direction selects its branch where the model
    // picks it from the command (the paper's model) rather than from a spool state.
    let u0 = sign * 1e-15;
    let f0 = f(&x0, u0);
    let mut a = DMatrix::zeros(N, N);
    for j in 0..N {
        // A relative step, at least 1e-9 of the coordinate's unit (1 nm of spool).
        let h = sign * 1e-6 * x0[j].abs().max(1e-3);
        let mut up = x0;
        up[j] += h;
        let fu = f(&up, u0);
        for i in 0..N {
            a[(i, j)] = (fu[i] - f0[i]) / h;
        }
    }
    let hu = sign * 1e-9;
    let fu = f(&x0, u0 + hu);
    let b = DVector::from_iterator(N, (0..N).map(|i| (fu[i] - f0[i]) / hu));
    (a, b)
}

/// `P(jω)` of a linearised plant.
pub(crate) fn response(a: &DMatrix<f64>, b: &DVector<f64>, w: f64) -> Complex<f64> {
    let n = a.nrows();
    let m = DMatrix::from_fn(n, n, |i, j| {
        let diag = if i == j {
            Complex::new(0.0, w)
        } else {
            Complex::new(0.0, 0.0)
        };
        diag - Complex::new(a[(i, j)], 0.0)
    });
    let rhs = DVector::from_iterator(n, b.iter().map(|v| Complex::new(*v, 0.0)));
    m.lu()
        .solve(&rhs)
        .map_or(Complex::new(f64::NAN, f64::NAN), |x| x[0])
}

/// The slope `σ'(0)` of a continuous switching function (`None` for `sign`).
fn switching_slope(kind: SwitchingKind, width: f64) -> Option<f64> {
    match kind {
        SwitchingKind::Sign => None,
        SwitchingKind::Saturation | SwitchingKind::Tanh | SwitchingKind::Smooth => {
            Some(1.0 / width)
        }
    }
}

/// The controller's linear part `C(jω)` in metres of spool per metre of error, `None` for a
/// law without one (SMC, VSPID with `sign`).
pub(crate) fn controller(spec: &ControllerSpec, unit: f64, w: f64) -> Option<Complex<f64>> {
    let s = Complex::new(0.0, w);
    let zero = Complex::new(0.0, 0.0);
    let c = match spec {
        ControllerSpec::Pid(p) => {
            let d = match p.derivative {
                DerivativeKind::MeasuredRate => s * p.kd,
                _ => s * p.kd / (s * p.derivative_time_constant_s + 1.0),
            };
            Complex::new(p.kp, 0.0)
                + d
                + if p.ki > 0.0 {
                    Complex::new(p.ki, 0.0) / s
                } else {
                    zero
                }
        }
        ControllerSpec::Vscpid(v) => {
            let pd = Complex::new(v.kp, 0.0) + s * v.kd;
            let sw = switching_slope(v.switching, v.switching_width).map_or(zero, |k| {
                (s * s + s * v.lambda2 + Complex::new(v.lambda1, 0.0)) * (v.h * k)
            });
            pd + sw
        }
        ControllerSpec::Vspid(v) => {
            let k = switching_slope(v.switching, v.switching_width)?;
            (s * s + s * v.lambda2 + Complex::new(v.lambda1, 0.0)) * (v.h * k)
        }
        _ => return None,
    };
    Some(c * unit)
}

/// A scenario's plant linearised for both directions, with the loop's unit and delay.
pub(crate) struct Linearised {
    /// `(A, B)` for extension, retraction.
    pub(crate) ab: [(DMatrix<f64>, DVector<f64>); 2],
    pub(crate) unit: f64,
    pub(crate) delay_s: f64,
    pub(crate) sample_period_s: f64,
}

impl Linearised {
    fn of(scenario: &Scenario) -> Option<Self> {
        Self::at(scenario, 0.0)
    }

    /// Linearised at rest at `position_m` (0: mid-stroke).
    pub(crate) fn at(scenario: &Scenario, position_m: f64) -> Option<Self> {
        let mut s = scenario.clone();
        s.plant.twochamber.coulomb_friction_n = 0.0;
        s.plant.twochamber.static_friction_n = 0.0;
        s.disturbance.clear();
        let plants = s.build_plants().ok()?;
        let lin = |d: Direction| match &plants {
            ScenarioPlants::TwoChamber(p) => Some(linearise(&p[0].plant, d, position_m)),
            ScenarioPlants::Paper(p) => Some(linearise(&p[0].plant, d, position_m)),
            _ => None,
        };
        let ts = 1.0 / s.sample.rate_hz;
        Some(Self {
            ab: [lin(Direction::Extension)?, lin(Direction::Retraction)?],
            unit: s.controller.output_unit.spool_m_per_unit(),
            delay_s: ts * (f64::from(s.sensing.delay_samples()) + 0.5),
            sample_period_s: ts,
        })
    }
}

/// A plant's linearised frequency response from the spool command to the position, for both
/// directions, on 2000 log-spaced frequencies up to the scenario's Nyquist frequency.
/// It does not depend on the controller: one is computed per plant and reused for every
/// candidate.
#[derive(Clone, Debug)]
pub struct PlantResponse {
    w: Vec<f64>,
    /// Extension, retraction.
    p: [Vec<Complex<f64>>; 2],
    /// `(A, B)` for extension, retraction: the crossings are refined on the exact response.
    ab: [(DMatrix<f64>, DVector<f64>); 2],
    unit: f64,
    delay_s: f64,
}

impl PlantResponse {
    /// The response of `scenario`'s plant, with its sample period, `[sensing] delay_samples`
    /// and output unit; `None` for a plant model this module does not know.
    pub fn of(scenario: &Scenario) -> Option<Self> {
        Self::at(scenario, 0.0)
    }

    /// The response of `scenario`'s plant linearised at rest at `position_m` (0: mid-stroke).
    pub fn at(scenario: &Scenario, position_m: f64) -> Option<Self> {
        let lin = Linearised::at(scenario, position_m)?;
        let (w0, w1) = (1e-2f64, PI / lin.sample_period_s);
        let w: Vec<f64> = (0..=POINTS)
            .map(|k| w0 * (w1 / w0).powf(k as f64 / POINTS as f64))
            .collect();
        let p = lin
            .ab
            .each_ref()
            .map(|(a, b)| w.iter().map(|&w| response(a, b, w)).collect());
        Some(Self {
            w,
            p,
            ab: lin.ab,
            unit: lin.unit,
            delay_s: lin.delay_s,
        })
    }

    /// The responses of many plants, in parallel.
    pub fn of_all(scenarios: &[Scenario]) -> Vec<Option<Self>> {
        scenarios.par_iter().map(Self::of).collect()
    }

    /// The frequencies (rad/s) of the response, log-spaced up to Nyquist.
    pub fn frequencies_rad_s(&self) -> &[f64] {
        &self.w
    }

    /// The plant's `P(jω)` (metres of position per metre of spool command) in `direction` at
    /// [`Self::frequencies_rad_s`].
    pub fn plant_in(&self, direction: Direction) -> &[Complex<f64>] {
        &self.p[usize::from(direction == Direction::Retraction)]
    }

    /// The open loop `L(jω) = C(jω)·P(jω)·e^{−jωT(d+½)}` of `spec` in `direction` at
    /// [`Self::frequencies_rad_s`], `None` for a law without a linear part.
    pub fn open_loop_in(
        &self,
        spec: &ControllerSpec,
        direction: Direction,
    ) -> Option<Vec<Complex<f64>>> {
        let p = &self.p[usize::from(direction == Direction::Retraction)];
        self.w
            .iter()
            .zip(p)
            .map(|(&w, &pw)| {
                Some(
                    controller(spec, self.unit, w)?
                        * pw
                        * Complex::from_polar(1.0, -w * self.delay_s),
                )
            })
            .collect()
    }

    /// The margins of the loop closed by `spec` in `direction`, `None` for a law without a
    /// linear part.
    pub fn margins_in(&self, spec: &ControllerSpec, direction: Direction) -> Option<LinearMargins> {
        let p = &self.p[usize::from(direction == Direction::Retraction)];
        let mut prev: Option<(f64, f64, f64)> = None; // (w, |L|, unwrapped phase)
        let mut out = LinearMargins {
            crossover_rad_s: f64::NAN,
            phase_margin_deg: f64::INFINITY,
            phase_crossover_rad_s: f64::NAN,
            gain_margin_db: f64::INFINITY,
        };
        let mut offset = 0.0;
        let mut last_raw = f64::NAN;
        for (&w, &pw) in self.w.iter().zip(p) {
            let l =
                controller(spec, self.unit, w)? * pw * Complex::from_polar(1.0, -w * self.delay_s);
            let raw = l.arg();
            if last_raw.is_finite() {
                let d = raw - last_raw;
                if d > PI {
                    offset -= 2.0 * PI;
                } else if d < -PI {
                    offset += 2.0 * PI;
                }
            }
            last_raw = raw;
            let phase = raw + offset;
            let mag = l.norm();
            if let Some((pw, pm, pp)) = prev {
                if out.crossover_rad_s.is_nan() && pm >= 1.0 && mag < 1.0 {
                    let (wc, l) = self.refine(spec, direction, (pw, pp), (w, phase), |l, _| {
                        l.norm() >= 1.0
                    })?;
                    out.crossover_rad_s = wc;
                    out.phase_margin_deg = 180.0 + l.1.to_degrees();
                }
                if out.phase_crossover_rad_s.is_nan() && pp > -PI && phase <= -PI {
                    let (wp, l) =
                        self.refine(spec, direction, (pw, pp), (w, phase), |_, ph| ph > -PI)?;
                    out.phase_crossover_rad_s = wp;
                    out.gain_margin_db = -20.0 * l.0.log10();
                }
            }
            prev = Some((w, mag, phase));
        }
        Some(out)
    }

    /// The crossing between grid points `lo` and `hi` (each `(ω, unwrapped phase)`), by
    /// bisection in `log ω` on the exact `L(jω)` (a lightly damped hydraulic resonance is
    /// narrower than the grid's spacing: interpolating between grid points would miss its
    /// peak by up to a few dB). `before(L, phase)` holds on the `lo` side. Returns the
    /// crossing and `(|L|, unwrapped phase)` there.
    fn refine(
        &self,
        spec: &ControllerSpec,
        direction: Direction,
        (mut w0, mut ph0): (f64, f64),
        (mut w1, mut ph1): (f64, f64),
        before: impl Fn(Complex<f64>, f64) -> bool,
    ) -> Option<(f64, (f64, f64))> {
        let (a, b) = &self.ab[usize::from(direction == Direction::Retraction)];
        let eval = |w: f64, near: f64| -> Option<(Complex<f64>, f64)> {
            let l = controller(spec, self.unit, w)?
                * response(a, b, w)
                * Complex::from_polar(1.0, -w * self.delay_s);
            // The unwrapped phase: the branch nearest the phase interpolated between the
            // bracketing grid points.
            let raw = l.arg();
            let k = ((near - raw) / (2.0 * PI)).round();
            Some((l, raw + 2.0 * PI * k))
        };
        let mut last = None;
        for _ in 0..40 {
            let w = (w0 * w1).sqrt();
            let (l, ph) = eval(w, 0.5 * (ph0 + ph1))?;
            last = Some((w, (l.norm(), ph)));
            if before(l, ph) {
                (w0, ph0) = (w, ph);
            } else {
                (w1, ph1) = (w, ph);
            }
            if w1 / w0 - 1.0 < 1e-9 {
                break;
            }
        }
        last
    }

    /// The worse of the two directions' margins ([`LinearMargins::worse`]).
    pub fn margins(&self, spec: &ControllerSpec) -> Option<LinearMargins> {
        Some(LinearMargins::worse(
            self.margins_in(spec, Direction::Extension)?,
            self.margins_in(spec, Direction::Retraction)?,
        ))
    }
}

/// The open loop `L(jω) = C(jω)·P(jω)·e^{−jωT(d+½)}` of controller `index` of `scenario` in
/// one direction of motion at `w_rad_s`, `None` for a law without a linear part or a plant
/// model this module does not know.
pub fn open_loop(
    scenario: &Scenario,
    index: usize,
    direction: Direction,
    w_rad_s: f64,
) -> Option<Complex<f64>> {
    let lin = Linearised::of(scenario)?;
    let spec = scenario.controllers.get(index)?;
    let (a, b) = &lin.ab[usize::from(direction == Direction::Retraction)];
    Some(
        controller(spec, lin.unit, w_rad_s)?
            * response(a, b, w_rad_s)
            * Complex::from_polar(1.0, -w_rad_s * lin.delay_s),
    )
}

/// The margins of controller `index` of `scenario` (the worse direction), `None` for a law
/// without a linear part or a plant model this module does not know.
pub fn margins(scenario: &Scenario, index: usize) -> Option<LinearMargins> {
    PlantResponse::of(scenario)?.margins(scenario.controllers.get(index)?)
}

/// The margins of controller `index` of `scenario` in one direction of motion.
pub fn margins_in(
    scenario: &Scenario,
    index: usize,
    direction: Direction,
) -> Option<LinearMargins> {
    PlantResponse::of(scenario)?.margins_in(scenario.controllers.get(index)?, direction)
}
