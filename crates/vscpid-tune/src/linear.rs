//! Gain and phase margins of the loop linearised about mid-stroke.
//!
//! **Plant.** The scenario's own plant model, linearised numerically at rest at mid-stroke
//! (`x' = A x + B xv`, central differences of [`vscpid_plant::Plant::derivatives`] in the
//! state), with Coulomb and static friction left out (a describing-function effect, not a
//! linear one) and the valve dynamics in. The rest state's chamber pressures are those of slow
//! extension, so `B` is the one-sided difference towards extension: the margins are those of
//! extending motion. (An asymmetric cylinder's retracting flow gain differs: on the paper's
//! plant the simulated slow retraction is 13 % slower; its margins are not computed.) The frequency response from the spool command to the position is
//! `P(jω) = e₁ᵀ (jωI − A)⁻¹ B`.
//!
//! **Controller.** The law's linear part in metres of spool per metre of error: PID
//! `kp + ki/s + kd·s` (`kd·s/(τs + 1)` for a filtered derivative), VSPID and VSCPID their PD
//! part `Kp + Kd·s` (the switching term `h·sign(s)` is left out), times the output unit. SMC
//! has no linear part to speak of: no margins.
//!
//! **Sampling.** A sampled controller with zero-order hold and `d` samples of computation
//! and transport delay adds the delay `e^{−jωT(d + ½)}` (`T` the sample period; the hold's
//! half-sample delay), evaluated up to the Nyquist frequency `π/T`.
//!
//! The loop `L(jω)` closes with negative feedback. The phase margin is `180° + ∠L` at the
//! first gain crossover `|L| = 1`; the gain margin `−20·log10|L|` at the first phase crossover
//! `∠L = −180°` (unwrapped).

use std::f64::consts::PI;

use nalgebra::{Complex, DMatrix, DVector};
use vscpid_plant::{Plant, PlantInput};
use vscpid_sim::scenario::{ControllerSpec, DerivativeKind, Scenario, ScenarioPlants};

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

fn linearise<P: Plant<N>, const N: usize>(plant: &P) -> (DMatrix<f64>, DVector<f64>) {
    let x0 = plant.rest_state(0.0, 0.0);
    let f = |x: &[f64; N], u: f64| {
        let mut dx = [0.0; N];
        let input = PlantInput {
            spool_command_m: u,
            ..PlantInput::default()
        };
        plant.derivatives(0.0, x, &input, &mut dx);
        dx
    };
    let mut a = DMatrix::zeros(N, N);
    for j in 0..N {
        let h = 1e-6 * x0[j].abs().max(1e-6);
        let (mut up, mut dn) = (x0, x0);
        up[j] += h;
        dn[j] -= h;
        let (fu, fd) = (f(&up, 0.0), f(&dn, 0.0));
        for i in 0..N {
            a[(i, j)] = (fu[i] - fd[i]) / (2.0 * h);
        }
    }
    // One-sided towards extension: the rest state's pressures are those of slow extension.
    let hu = 1e-7;
    let (fu, f0) = (f(&x0, hu), f(&x0, 0.0));
    let b = DVector::from_iterator(N, (0..N).map(|i| (fu[i] - f0[i]) / hu));
    (a, b)
}

/// `P(jω)` of a linearised plant.
fn response(a: &DMatrix<f64>, b: &DVector<f64>, w: f64) -> Complex<f64> {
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

/// The controller's linear part `C(jω)` in metres of spool per metre of error, `None` for a
/// law without one (SMC).
fn controller(spec: &ControllerSpec, unit: f64, w: f64) -> Option<Complex<f64>> {
    let s = Complex::new(0.0, w);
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
                    Complex::new(0.0, 0.0)
                }
        }
        ControllerSpec::Vspid(v) | ControllerSpec::Vscpid(v) => Complex::new(v.kp, 0.0) + s * v.kd,
        _ => return None,
    };
    Some(c * unit)
}

/// The margins of controller `index` of `scenario` with `delay_samples` samples of delay,
/// `None` for a law without a linear part or a plant model this module does not know.
pub fn margins(scenario: &Scenario, index: usize, delay_samples: u32) -> Option<LinearMargins> {
    let mut s = scenario.clone();
    s.plant.twochamber.coulomb_friction_n = 0.0;
    s.plant.twochamber.static_friction_n = 0.0;
    s.disturbance.clear();
    let plants = s.build_plants().ok()?;
    let (a, b) = match &plants {
        ScenarioPlants::TwoChamber(p) => linearise(&p[0].plant),
        ScenarioPlants::Paper(p) => linearise(&p[0].plant),
        _ => return None,
    };
    let spec = s.controllers.get(index)?;
    let unit = s.controller.output_unit.spool_m_per_unit();
    let ts = 1.0 / s.sample.rate_hz;
    let delay = ts * (delay_samples as f64 + 0.5);
    let nyquist = PI / ts;
    let n = 2000;
    let (w0, w1) = (1e-2f64, nyquist);
    let mut prev: Option<(f64, f64, f64)> = None; // (w, |L|, unwrapped phase)
    let mut out = LinearMargins {
        crossover_rad_s: f64::NAN,
        phase_margin_deg: f64::INFINITY,
        phase_crossover_rad_s: f64::NAN,
        gain_margin_db: f64::INFINITY,
    };
    let mut offset = 0.0;
    let mut last_raw = f64::NAN;
    for k in 0..=n {
        let w = w0 * (w1 / w0).powf(k as f64 / n as f64);
        let l =
            controller(spec, unit, w)? * response(&a, &b, w) * Complex::from_polar(1.0, -w * delay);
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
            let t = |a: f64, b: f64, target: f64| ((target - a) / (b - a)).clamp(0.0, 1.0);
            if out.crossover_rad_s.is_nan() && pm >= 1.0 && mag < 1.0 {
                let f = t(pm.ln(), mag.ln(), 0.0);
                out.crossover_rad_s = (pw.ln() + f * (w.ln() - pw.ln())).exp();
                out.phase_margin_deg = 180.0 + (pp + f * (phase - pp)).to_degrees();
            }
            if out.phase_crossover_rad_s.is_nan() && pp > -PI && phase <= -PI {
                let f = t(pp, phase, -PI);
                out.phase_crossover_rad_s = (pw.ln() + f * (w.ln() - pw.ln())).exp();
                let m = (pm.ln() + f * (mag.ln() - pm.ln())).exp();
                out.gain_margin_db = -20.0 * m.log10();
            }
        }
        prev = Some((w, mag, phase));
    }
    Some(out)
}
