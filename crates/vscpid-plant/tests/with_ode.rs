//! Cross-check with the workspace integrators (`vscpid-ode`): adaptive DOPRI5 through an
//! extend → retract cycle of the full default two-chamber model agrees with the private RK4.

mod common;

use vscpid_ode::{integrate_dopri5, Dopri5Config, OdeSystem};
use vscpid_plant::{Plant, PlantInput, TwoChamberModel, TwoChamberParams, TwoChamberSpec};

struct Driven<'a> {
    model: &'a TwoChamberModel,
    input: PlantInput,
}

impl OdeSystem<6> for Driven<'_> {
    fn rhs(&self, t: f64, x: &[f64; 6], dx: &mut [f64; 6]) {
        self.model.derivatives(t, x, &self.input, dx);
    }
}

#[test]
fn dopri5_and_rk4_agree_on_a_reversal() {
    let m =
        TwoChamberModel::new(TwoChamberParams::try_new(TwoChamberSpec::paper_defaults()).unwrap());
    let cfg = Dopri5Config::try_new(1e-9, 1e-12, 0.0, 1e-3, 1_000_000).unwrap();
    let x0 = m.rest_state(-0.03, 500.0);
    let (mut xa, mut xb) = (x0, x0);
    for (cmd, dur) in [(0.8e-3, 0.1), (-0.8e-3, 0.1)] {
        let input = PlantInput {
            spool_command_m: cmd,
            load_force_n: 500.0,
            load_force_rate_n_per_s: 0.0,
        };
        let stats = integrate_dopri5(&Driven { model: &m, input }, 0.0, dur, &mut xa, &cfg)
            .expect("dopri5");
        assert!(stats.steps < 200_000, "{stats:?}");
        common::rk4(&m, &mut xb, &input, 2e-6, dur);
    }
    assert!((xa[0] - xb[0]).abs() < 1e-7, "y {} vs {}", xa[0], xb[0]);
    assert!((xa[1] - xb[1]).abs() < 1e-5);
    assert!(
        (xa[2] - xb[2]).abs() < 1e-4 * 7e6 && (xa[3] - xb[3]).abs() < 1e-4 * 7e6,
        "{xa:?} {xb:?}"
    );
    assert!(xa[1] < 0.0, "retracting at the end");
}
