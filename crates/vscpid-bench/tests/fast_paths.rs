//! The hot-path speed-ups must not change a single number:
//!
//! * `PaperModel::derivatives` (constants hoisted into `new`) equals, bit for bit, eq. (3)
//!   written with the public `load_pressure` and `coefficients` (the reference form);
//! * the PID's cached `exp(-dt/τ)` factors give the same outputs as factors recomputed at every
//!   update.

use vscpid_bench::paper_model;
use vscpid_plant::{Direction, PaperModel, PaperParams, PaperParamsSpec, Plant, PlantInput};

/// Eq. (3) from the public building blocks, as `derivatives` was first written.
fn reference(model: &PaperModel, x: &[f64; 3], input: &PlantInput) -> [f64; 3] {
    let s = model.params().spec();
    let (m, b, k) = (s.mass_kg, s.viscous_damping_n_s_per_m, s.stiffness_n_per_m);
    let u = input.spool_command_m;
    let fl = input.load_force_n;
    let c = model.coefficients(model.load_pressure(x, fl, Direction::from_spool(u)), u);
    let (g, a) = (c.gamma, c.area_m2);
    [
        x[1],
        x[2],
        -g * c.kc * k * x[0]
            - (g * c.kc * b + g * a * a + k / m) * x[1]
            - (g * c.kc * m + b / m) * x[2]
            + g * a * c.kq * u
            - g * c.kc * fl
            - input.load_force_rate_n_per_s / m,
    ]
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

fn check(model: &PaperModel) {
    let mut rng = Rng(0x9e37_79b9_7f4a_7c15);
    for i in 0..20_000 {
        let x = [0.1 * rng.next(), 0.5 * rng.next(), 50.0 * rng.next()];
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
        let mut dx = [0.0; 3];
        model.derivatives(0.0, &x, &input, &mut dx);
        let r = reference(model, &x, &input);
        for j in 0..3 {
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

#[test]
fn derivatives_equal_the_reference_form_bit_for_bit() {
    check(&paper_model());
    // A non-zero return pressure and other parameters (the floor and both branches move).
    let spec = PaperParamsSpec {
        return_pressure_pa: 3.0e5,
        supply_pressure_pa: 1.2e7,
        mass_kg: 37.0,
        ..PaperParamsSpec::paper_eq23()
    };
    check(&PaperModel::new(PaperParams::try_new(spec).expect("valid")));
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
