//! The hot-path speed-ups must not change a number beyond rounding:
//!
//! * `PaperModel::derivatives` (constants hoisted into `new`, the latency-short evaluation
//!   order of its docs) equals eq. (3) written term by term with the public `load_pressure` and
//!   `coefficients` (the reference form): `x1' = x2` and `x2' = x3` bit for bit, `x3'` within
//!   the rounding of the two evaluation orders, `ε · S · (16 + 4 |pL|/Δ)` with `S` the sum of the
//!   magnitudes of eq. (3)'s terms and `Δ` the valve's pressure margin (both forms form `pL` with
//!   one rounding, and `Δ = ps − pL` magnifies its relative error by `|pL|/Δ`, up to about 100
//!   at the 1 % floor; `Kq ∝ √Δ` and `Kc ∝ 1/√Δ` pass half of it on);
//! * the PID's cached `exp(-dt/τ)` factors give the same outputs as factors recomputed at every
//!   update.

use vscpid_bench::paper_model;
use vscpid_plant::{
    Direction, PaperModel, PaperParams, PaperParamsSpec, Plant, PlantInput,
    PRESSURE_MARGIN_FLOOR_FRACTION,
};

/// Eq. (3) from the public building blocks, as `derivatives` was first written, and the sum of
/// the magnitudes of `x3'`'s terms (the scale of its rounding error).
fn reference(model: &PaperModel, x: &[f64; 3], input: &PlantInput) -> ([f64; 3], f64) {
    let s = model.params().spec();
    let (m, b, k) = (s.mass_kg, s.viscous_damping_n_s_per_m, s.stiffness_n_per_m);
    let u = input.spool_command_m;
    let fl = input.load_force_n;
    let c = model.coefficients(model.load_pressure(x, fl, Direction::from_spool(u)), u);
    let (g, a) = (c.gamma, c.area_m2);
    let terms = [
        -g * c.kc * k * x[0],
        -(g * c.kc * b + g * a * a + k / m) * x[1],
        -(g * c.kc * m + b / m) * x[2],
        g * a * c.kq * u,
        -g * c.kc * fl,
        -input.load_force_rate_n_per_s / m,
    ];
    let dx3 = -g * c.kc * k * x[0]
        - (g * c.kc * b + g * a * a + k / m) * x[1]
        - (g * c.kc * m + b / m) * x[2]
        + g * a * c.kq * u
        - g * c.kc * fl
        - input.load_force_rate_n_per_s / m;
    (
        [x[1], x[2], dx3],
        terms.iter().map(|t| t.abs()).sum::<f64>(),
    )
}

/// A small deterministic generator (xorshift64*), uniform in `[-1, 1)`.
struct Rng(u64);
impl Rng {
    fn next(&mut self) -> f64 {
        self.0 ^= self.0 >> 12;
        self.0 ^= self.0 << 25;
        self.0 ^= self.0 >> 27;
        let v = self.0.wrapping_mul(0x2545_f491_4f6c_dd1d);
        (v >> 11) as f64 / (1u64 << 52) as f64 - 1.0
    }
}

/// The largest error of `x3'` as a fraction of its rounding bound (module docs) over random
/// states and inputs, a quarter of them with the load pressure near the margin's floor; and the
/// number of states whose margin was within 5 % of `ps_eff`.
fn check(model: &PaperModel) -> (f64, usize) {
    let s = *model.params().spec();
    let (m, b, k) = (s.mass_kg, s.viscous_damping_n_s_per_m, s.stiffness_n_per_m);
    let mut worst = 0.0f64;
    let mut near_floor = 0;
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    for i in 0..40_000 {
        let mut x = [0.1 * rng.next(), 0.5 * rng.next(), 50.0 * rng.next()];
        let input = PlantInput {
            // Every tenth sample exactly closed, to hit the `xv = 0` branch.
            spool_command_m: if i % 10 == 0 {
                0.0
            } else {
                2.0e-3 * rng.next()
            },
            load_force_n: 5.0e3 * rng.next(),
            load_force_rate_n_per_s: 1.0e6 * rng.next(),
        };
        let direction = Direction::from_spool(input.spool_command_m);
        let ps_eff = model.params().effective_supply_pa(direction);
        if i % 4 == 1 {
            // `pL` at a margin of 0.3 %..5 % of `ps_eff` (around the 1 % floor): `y''` from the
            // force balance `A1 pL` (extending) or `-A2 pL` (retracting).
            let pl = ps_eff * (1.0 - (0.0265 + 0.0235 * rng.next()));
            let force = match direction {
                Direction::Extension => s.cap_area_m2 * pl,
                Direction::Retraction => -s.rod_side_area_m2 * pl,
            };
            x[2] = (force - b * x[1] - k * x[0] - input.load_force_n) / m;
        }
        let mut dx = [0.0; 3];
        model.derivatives(0.0, &x, &input, &mut dx);
        let (r, scale) = reference(model, &x, &input);
        for j in 0..2 {
            assert_eq!(dx[j].to_bits(), r[j].to_bits(), "component {j}");
        }
        let pl = model.load_pressure(&x, input.load_force_n, direction);
        let margin = (ps_eff - pl).max(PRESSURE_MARGIN_FLOOR_FRACTION * ps_eff);
        if margin < 0.05 * ps_eff {
            near_floor += 1;
        }
        let bound = f64::EPSILON * scale * (16.0 + 4.0 * pl.abs() / margin);
        let ratio = (dx[2] - r[2]).abs() / bound;
        worst = worst.max(ratio);
        assert!(
            ratio <= 1.0,
            "x3' at x = {x:?}, input = {input:?}: {} vs {} (bound {bound:e})",
            dx[2],
            r[2]
        );
    }
    (worst, near_floor)
}

#[test]
fn derivatives_equal_the_reference_form_to_rounding() {
    let (mut worst, mut near) = check(&paper_model());
    // A non-zero return pressure and other parameters (the floor and both branches move).
    let spec = PaperParamsSpec {
        return_pressure_pa: 3.0e5,
        supply_pressure_pa: 1.2e7,
        mass_kg: 37.0,
        ..PaperParamsSpec::paper_eq23()
    };
    let (w, n) = check(&PaperModel::new(PaperParams::try_new(spec).expect("valid")));
    worst = worst.max(w);
    near += n;
    // The states near the floor were reached, and rounding differs, so some difference shows
    // (the check is not vacuous).
    assert!(near > 10_000, "{near} states near the floor");
    assert!(worst > 0.0, "{worst:e}");
    eprintln!("worst difference: {worst:.3} of the bound; {near} states near the floor");
}

/// The PID's cached `exp` factors (computed once per distinct `dt`) give the same outputs as
/// factors recomputed at every update (forced by re-setting the same configuration, which
/// invalidates the cache and re-bases the integral by `pd_old - pd_new = 0`).
#[test]
fn pid_cached_dt_factors_equal_recomputed_ones() {
    use vscpid_bench::{pid, signal_cycle};
    use vscpid_control::ControlLaw;
    let sig = signal_cycle::<f64>();
    let mut cached = pid::<f64>();
    let mut fresh = pid::<f64>();
    let cfg = *fresh.config();
    for k in 0..2000 {
        // Mostly constant dt, with a few changes (the cache must follow them).
        let dt = if k % 500 < 3 { 2.0e-3 } else { 1.0e-3 };
        fresh.set_config(cfg);
        let a = cached.update(&sig[k % sig.len()], dt);
        let b = fresh.update(&sig[k % sig.len()], dt);
        assert_eq!(a, b, "sample {k}");
    }
}

/// The two-chamber right-hand side as first written: everything recomputed from the spec at
/// every call, `hypot` in the orifice.
fn two_chamber_reference(
    model: &vscpid_plant::TwoChamberModel,
    x: &[f64; 6],
    input: &PlantInput,
) -> ([f64; 6], [f64; 6]) {
    use vscpid_plant::ValveDynamics;
    let s = model.params().spec();
    let (y, v) = (x[0], x[1]);
    // Chamber pressures from the oil states: identity above the floor band, the floor below
    // it, `floor + b u³ (2 − u)` in between (docs/model.md).
    let band = 1.0e4;
    let law = |q: f64| {
        let a = q - s.pressure_floor_pa;
        if !s.pressure_floor || a >= band {
            q
        } else if a <= -band {
            s.pressure_floor_pa
        } else {
            let u = 0.5 * (a / band + 1.0);
            s.pressure_floor_pa + band * u * u * u * (2.0 - u)
        }
    };
    let (p1, p2) = (law(x[2]), law(x[3]));
    let limit = |u: f64| {
        if s.spool_saturation {
            u.clamp(-s.spool_stroke_m, s.spool_stroke_m)
        } else {
            u
        }
    };
    let command = limit(input.spool_command_m);
    let (dxv, dxv_dot) = match s.valve_dynamics {
        ValveDynamics::None => (0.0, 0.0),
        ValveDynamics::FirstOrder { time_constant_s } => ((command - x[4]) / time_constant_s, 0.0),
        ValveDynamics::SecondOrder {
            natural_frequency_rad_s: w,
            damping_ratio: z,
        } => {
            let accel = w * w * (command - x[4]) - 2.0 * z * w * x[5];
            let xmax = s.spool_stroke_m;
            if s.spool_saturation && x[4] >= xmax && x[5] > 0.0 {
                (0.0, -w * x[5] + accel.min(0.0))
            } else if s.spool_saturation && x[4] <= -xmax && x[5] < 0.0 {
                (0.0, -w * x[5] + accel.max(0.0))
            } else {
                (x[5], accel)
            }
        }
    };
    let xv = match s.valve_dynamics {
        ValveDynamics::None => limit(input.spool_command_m),
        _ => limit(x[4]),
    };
    let sq = |dp: f64| {
        let k = (2.0 / s.oil_density_kg_per_m3).sqrt();
        let pl = s.laminar_pressure_pa;
        if pl > 0.0 {
            let r = libm::hypot(pl, dp);
            if r == 0.0 {
                0.0
            } else {
                k * dp / r.sqrt()
            }
        } else {
            k * dp.signum() * dp.abs().sqrt()
        }
    };
    let k = s.discharge_coefficient * s.area_gradient_m * xv;
    let (ps, pt) = (s.supply_pressure_pa, s.tank_pressure_pa);
    let (q1, q2) = if xv >= 0.0 {
        (k * sq(ps - p1), k * sq(p2 - pt))
    } else {
        (k * sq(p1 - pt), k * sq(ps - p2))
    };
    let qli = s.internal_leakage_m3_per_s_pa * (p1 - p2);
    let qle1 = s.external_leakage_m3_per_s_pa * p1;
    let qle2 = s.external_leakage_m3_per_s_pa * p2;
    let yv = if s.variable_volumes {
        y
    } else {
        s.volume_freeze_position_m
    };
    let dead1 = s.cap_volume_m3 - s.cap_area_m2 * s.stroke_m / 2.0;
    let dead2 = s.rod_side_volume_m3 - s.rod_side_area_m2 * s.stroke_m / 2.0;
    let v1 = (s.cap_volume_m3 + s.cap_area_m2 * yv).max(0.5 * dead1);
    let v2 = (s.rod_side_volume_m3 - s.rod_side_area_m2 * yv).max(0.5 * dead2);
    let (a1, a2, be) = (s.cap_area_m2, s.rod_side_area_m2, s.bulk_modulus_pa);
    let in1 = [q1, a1 * v, qli, qle1];
    let in2 = [q2, a2 * v, qli, qle2];
    // Liquid enters at `ρ(p)`: the inflows carry `exp((p − s)/βe)` (1 where `p = s`).
    let (k1, k2) = (libm::exp((p1 - x[2]) / be), libm::exp((p2 - x[3]) / be));
    let dp1 = if p1 == x[2] {
        be / v1 * (q1 - a1 * v - qli - qle1)
    } else {
        be / v1 * (k1 * (q1 - qli - qle1) - a1 * v)
    };
    let dp2 = if p2 == x[3] {
        be / v2 * (-q2 + a2 * v + qli - qle2)
    } else {
        be / v2 * (k2 * (-q2 + qli - qle2) + a2 * v)
    };
    let stribeck = (v / s.stribeck_velocity_m_s).powi(2);
    let level =
        s.coulomb_friction_n + (s.static_friction_n - s.coulomb_friction_n) * libm::exp(-stribeck);
    let friction =
        s.viscous_damping_n_s_per_m * v + level * libm::tanh(v / s.friction_smoothing_velocity_m_s);
    let half = s.stroke_m / 2.0;
    let (ks, cs) = (s.end_stop_stiffness_n_per_m, s.end_stop_damping_n_s_per_m);
    let stop = if !s.end_stops {
        0.0
    } else if y > half {
        -(ks * (y - half) + cs * v).max(0.0)
    } else if y < -half {
        (ks * (-half - y) - cs * v).max(0.0)
    } else {
        0.0
    };
    let force = p1 * a1 - p2 * a2 - friction - s.stiffness_n_per_m * y - input.load_force_n + stop;
    let dx = [v, force / s.mass_kg, dp1, dp2, dxv, dxv_dot];
    // The scale of each component: the sum of the magnitudes of its terms (the orifice's
    // rounding is relative to the flows, not to their difference).
    let sum = |t: &[f64]| t.iter().map(|a| a.abs()).sum::<f64>();
    let scale = [
        v.abs(),
        dx[1].abs(),
        be / v1 * k1.max(1.0) * sum(&in1),
        be / v2 * k2.max(1.0) * sum(&in2),
        dxv.abs(),
        dxv_dot.abs(),
    ];
    (dx, scale)
}

fn check_two_chamber(model: &vscpid_plant::TwoChamberModel) -> f64 {
    let s = *model.params().spec();
    let mut rng = Rng(0x0123_4567_89ab_cdef);
    let mut worst = 0.0f64;
    for i in 0..20_000 {
        let ps = s.supply_pressure_pa;
        let x = [
            0.1 * rng.next(),
            0.5 * rng.next(),
            ps * (0.5 + 0.6 * rng.next()),
            ps * (0.5 + 0.6 * rng.next()),
            if i % 7 == 0 { 0.0 } else { 2.5e-3 * rng.next() },
            0.5 * rng.next(),
        ];
        let input = PlantInput {
            spool_command_m: if i % 10 == 0 {
                0.0
            } else {
                2.5e-3 * rng.next()
            },
            load_force_n: 5.0e3 * rng.next(),
            load_force_rate_n_per_s: 1.0e6 * rng.next(),
        };
        let mut dx = [0.0; 6];
        model.derivatives(0.0, &x, &input, &mut dx);
        let (r, scale) = two_chamber_reference(model, &x, &input);
        for j in 0..6 {
            if j == 2 || j == 3 {
                // Only the orifice's `sqrt(p_lam² + Δp²)` differs from `hypot`.
                let rel = if scale[j] == 0.0 {
                    (dx[j] - r[j]).abs()
                } else {
                    (dx[j] - r[j]).abs() / scale[j]
                };
                worst = worst.max(rel);
                assert!(
                    rel <= 1e-12,
                    "component {j} at x = {x:?}, input = {input:?}: {} vs {}",
                    dx[j],
                    r[j]
                );
            } else {
                assert_eq!(
                    dx[j].to_bits(),
                    r[j].to_bits(),
                    "component {j} at x = {x:?}, input = {input:?}: {} vs {}",
                    dx[j],
                    r[j]
                );
            }
        }
    }
    worst
}

/// The two-chamber model's precomputed constants and `sqrt(p_lam² + Δp²)` orifice: every
/// component but the pressure rates is bit-identical to the straightforward form, the pressure
/// rates agree to 1e-12 relative to the size of their terms (observed: a few 1e-16), over
/// random states in and beyond the stroke, both spool signs, every valve-dynamics kind.
#[test]
fn two_chamber_derivatives_match_the_reference_form() {
    use vscpid_plant::{TwoChamberModel, TwoChamberParams, TwoChamberSpec, ValveDynamics};
    let model =
        |spec: TwoChamberSpec| TwoChamberModel::new(TwoChamberParams::try_new(spec).unwrap());
    let mut worst = check_two_chamber(&vscpid_bench::two_chamber_model());
    for spec in [
        TwoChamberSpec::paper_defaults(),
        TwoChamberSpec::all_effects_off(),
        TwoChamberSpec {
            valve_dynamics: ValveDynamics::FirstOrder {
                time_constant_s: 2.0e-3,
            },
            external_leakage_m3_per_s_pa: 1.0e-13,
            tank_pressure_pa: 3.0e5,
            pressure_floor_pa: 1.0e5,
            spool_saturation: false,
            ..TwoChamberSpec::paper_defaults()
        },
        TwoChamberSpec {
            laminar_pressure_pa: 2.0e4,
            variable_volumes: false,
            volume_freeze_position_m: 0.03,
            ..TwoChamberSpec::paper_defaults()
        },
    ] {
        worst = worst.max(check_two_chamber(&model(spec)));
    }
    assert!(worst < 1e-14, "{worst}");
}

/// The friction curve skips `exp` and `tanh` where their contribution rounds away: the same
/// bits as the straightforward `B v + (Fc + (Fs - Fc) exp(-(v/vs)²)) tanh(v/v_eps)` over a dense
/// velocity sweep, for several friction levels (including a power of two, zero and equal
/// `Fs = Fc`).
#[test]
fn two_chamber_friction_equals_the_straightforward_curve_bit_for_bit() {
    use vscpid_plant::{TwoChamberModel, TwoChamberParams, TwoChamberSpec};
    for (fc, fs, vs, veps) in [
        (100.0, 150.0, 0.01, 1.0e-3),
        (64.0, 1000.0, 0.003, 1.0e-4),
        (0.0, 0.0, 0.01, 1.0e-3),
        (0.0, 5.0, 0.01, 1.0e-3),
        (250.0, 250.0, 0.02, 2.0e-3),
        (1.0e-3, 3.0e4, 0.05, 1.0e-2),
    ] {
        let spec = TwoChamberSpec {
            coulomb_friction_n: fc,
            static_friction_n: fs,
            stribeck_velocity_m_s: vs,
            friction_smoothing_velocity_m_s: veps,
            ..TwoChamberSpec::paper_defaults()
        };
        let m = TwoChamberModel::new(TwoChamberParams::try_new(spec).unwrap());
        let s = m.params().spec();
        let mut v = -2.0f64;
        while v <= 2.0 {
            for w in [v, v + 1.0e-7, -0.0, 0.0] {
                let stribeck = (w / s.stribeck_velocity_m_s).powi(2);
                let level = s.coulomb_friction_n
                    + (s.static_friction_n - s.coulomb_friction_n) * libm::exp(-stribeck);
                let r = s.viscous_damping_n_s_per_m * w
                    + level * libm::tanh(w / s.friction_smoothing_velocity_m_s);
                let f = m.friction_force_n(w);
                assert_eq!(f.to_bits(), r.to_bits(), "v = {w}, Fc = {fc}: {f} vs {r}");
            }
            v += 3.3e-5;
        }
        assert!(m.friction_force_n(f64::NAN).is_nan());
    }
}
