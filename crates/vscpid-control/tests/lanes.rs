//! The lane forms of the laws (`VscpidLanes`, `VspidLanes`, `PidLanes`) against the scalar laws:
//! every lane gives the scalar update's bits, over ordinary, huge, tiny and non-finite signals,
//! every switching function, per-lane gains and limits, and a bad `dt`; for the PID, which has a
//! state, over sequences of updates, with every derivative mode and anti-windup strategy.

use proptest::prelude::*;
use vscpid_control::lanes::{OutputLanes, SignalLanes};
use vscpid_control::{
    AntiWindup, ControlLaw, ControlOutput, DerivativeMode, OutputLimits, Pid, PidConfig, PidGains,
    PidLanes, Switching, TrackingSignals, VsGains, Vscpid, VscpidConfig, VscpidLanes, Vspid,
    VspidConfig, VspidLanes,
};

const L: usize = 8;

/// A signal value: ordinary, signed zeros, huge, tiny, or non-finite.
fn value() -> impl Strategy<Value = f64> + Clone {
    prop_oneof![
        8 => -1.0..1.0f64,
        2 => -1e4..1e4f64,
        1 => prop::num::f64::NORMAL,
        1 => prop::num::f64::SUBNORMAL,
        1 => Just(0.0),
        1 => Just(-0.0),
        1 => Just(f64::MAX),
        1 => Just(-f64::MAX),
        1 => Just(f64::NAN),
        1 => Just(f64::INFINITY),
        1 => Just(f64::NEG_INFINITY),
    ]
}

/// A non-negative gain, sometimes huge.
fn gain() -> impl Strategy<Value = f64> {
    prop_oneof![4 => 0.0..2000.0f64, 1 => Just(0.0), 1 => 0.0..f64::MAX]
}

/// A positive parameter (λ, widths), sometimes tiny or huge.
fn positive() -> impl Strategy<Value = f64> {
    prop_oneof![4 => 1e-3..1e3f64, 1 => Just(f64::MIN_POSITIVE), 1 => 1.0..f64::MAX]
}

fn gains() -> impl Strategy<Value = VsGains<f64>> {
    (gain(), gain(), positive(), positive(), gain()).prop_map(|(kp, kd, lambda1, lambda2, h)| {
        VsGains {
            kp,
            kd,
            lambda1,
            lambda2,
            h,
        }
    })
}

/// Limits `[lo, hi]` on both sides of 0, or both above or below it (so `clamp(NaN)` meets both
/// of its branches).
fn limits() -> impl Strategy<Value = OutputLimits<f64>> {
    prop_oneof![
        (0.0..100.0f64, 1e-3..100.0f64).prop_map(|(a, b)| (-a, b)),
        (1e-3..10.0f64, 1e-3..10.0f64).prop_map(|(a, w)| (a, a + w)),
        (1e-3..10.0f64, 1e-3..10.0f64).prop_map(|(a, w)| (-a - w, -a)),
        Just((-1e6, 1e6)),
    ]
    .prop_map(|(lo, hi)| OutputLimits::try_new(lo, hi).expect("lo < hi, finite"))
}

/// One switching kind for every lane, with per-lane widths.
fn switching() -> impl Strategy<Value = [Switching<f64>; L]> {
    let widths = || prop::array::uniform8(positive());
    prop_oneof![
        Just([Switching::Sign; L]),
        widths().prop_map(|w| w.map(|boundary_layer| Switching::Saturation { boundary_layer })),
        widths().prop_map(|w| w.map(|width| Switching::Tanh { width })),
        widths().prop_map(|w| w.map(|delta| Switching::Smooth { delta })),
    ]
}

/// The signals of every lane, each field drawn from `value`.
fn signals_of(
    value: impl Strategy<Value = f64> + Clone,
) -> impl Strategy<Value = [TrackingSignals<f64>; L]> {
    prop::array::uniform8(prop::array::uniform7(value)).prop_map(|lanes| {
        lanes.map(|v| TrackingSignals {
            reference_position: v[0],
            reference_velocity: v[1],
            reference_acceleration: v[2],
            reference_jerk: v[3],
            position: v[4],
            velocity: v[5],
            acceleration: v[6],
        })
    })
}

fn signals() -> impl Strategy<Value = [TrackingSignals<f64>; L]> {
    signals_of(value())
}

fn dt() -> impl Strategy<Value = f64> {
    prop_oneof![8 => 1e-5..1e-2f64, 1 => Just(0.0), 1 => Just(-1e-4), 1 => Just(f64::NAN)]
}

/// The bits of every field, so that `-0.0` and `0.0` differ and NaN equals NaN.
fn bits(o: &ControlOutput<f64>) -> ([u64; 6], bool, vscpid_control::Fault) {
    (
        [
            o.u.to_bits(),
            o.pd_term.to_bits(),
            o.integral_term.to_bits(),
            o.switching_term.to_bits(),
            o.equivalent_term.to_bits(),
            o.s.to_bits(),
        ],
        o.saturated,
        o.fault,
    )
}

fn lanes_of(signals: &[TrackingSignals<f64>; L]) -> SignalLanes<f64, L> {
    let mut lanes = SignalLanes::zeros();
    for (i, s) in signals.iter().enumerate() {
        lanes.set(i, s);
        let field_bits = |t: TrackingSignals<f64>| {
            [
                t.reference_position,
                t.reference_velocity,
                t.reference_acceleration,
                t.reference_jerk,
                t.position,
                t.velocity,
                t.acceleration,
            ]
            .map(f64::to_bits)
        };
        assert_eq!(field_bits(lanes.lane(i)), field_bits(*s));
    }
    lanes
}

fn check(
    got: &OutputLanes<f64, L>,
    mut scalar: impl FnMut(usize) -> ControlOutput<f64>,
) -> Result<(), TestCaseError> {
    for i in 0..L {
        let want = scalar(i);
        prop_assert_eq!(bits(&got.lane(i)), bits(&want), "lane {}", i);
    }
    Ok(())
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(2000))]

    #[test]
    fn vscpid_lanes_equal_the_scalar_law(
        g in prop::array::uniform8(gains()),
        sw in switching(),
        lim in prop::array::uniform8(limits()),
        sig in signals(),
        dt in dt(),
    ) {
        let laws: [Vscpid<f64>; L] = core::array::from_fn(|i| {
            Vscpid::new(VscpidConfig::try_new(g[i], sw[i], lim[i]).expect("valid"))
        });
        let lanes = VscpidLanes::of(&laws).expect("one switching kind");
        let got = lanes.update(&lanes_of(&sig), dt);
        check(&got, |i| laws[i].clone().update(&sig[i], dt))?;
    }

    #[test]
    fn vspid_lanes_equal_the_scalar_law(
        g in prop::array::uniform8(gains()),
        sw in switching(),
        lim in prop::array::uniform8(limits()),
        sig in signals(),
        dt in dt(),
    ) {
        let laws: [Vspid<f64>; L] = core::array::from_fn(|i| {
            Vspid::new(VspidConfig::try_new(g[i], sw[i], lim[i]).expect("valid"))
        });
        let lanes = VspidLanes::of(&laws).expect("one switching kind");
        let got = lanes.update(&lanes_of(&sig), dt);
        check(&got, |i| laws[i].clone().update(&sig[i], dt))?;
    }
}

/// Hand-picked cases the random ones may miss: signals exactly on the surface (`s = ±0`), a
/// surface that saturates at `±BIG`, and outputs exactly at a limit.
#[test]
fn edge_cases_equal_the_scalar_law() {
    let gains = VsGains {
        kp: 1000.0,
        kd: 80.0,
        lambda1: 200.0,
        lambda2: 1.0,
        h: 2.0,
    };
    let limits = OutputLimits::try_new(-22.0, 22.0).unwrap();
    let at = |position: f64, velocity: f64, acceleration: f64| TrackingSignals {
        reference_position: 0.0,
        reference_velocity: 0.0,
        reference_acceleration: 0.0,
        reference_jerk: 0.0,
        position,
        velocity,
        acceleration,
    };
    let sig: [TrackingSignals<f64>; L] = [
        at(0.0, 0.0, 0.0),
        at(-0.0, -0.0, -0.0),
        at(0.01, -2.0, 0.0), // s = 200·0.01 − 2 = 0
        at(-0.02, 0.0, 0.0), // u = 20 + 2 = 22: at the limit, not beyond
        at(f64::MAX, f64::MAX, f64::MAX),
        at(-f64::MAX, 0.0, f64::MAX),
        at(1e-310, -1e-310, 0.0),
        at(0.5, 0.0, f64::NAN),
    ];
    for sw in [
        Switching::Sign,
        Switching::Saturation {
            boundary_layer: 0.5,
        },
        Switching::Tanh { width: 0.5 },
        Switching::Smooth { delta: 0.5 },
    ] {
        let vscpid: [Vscpid<f64>; L] = core::array::from_fn(|_| {
            Vscpid::new(VscpidConfig::try_new(gains, sw, limits).unwrap())
        });
        let got = VscpidLanes::of(&vscpid)
            .unwrap()
            .update(&lanes_of(&sig), 1e-4);
        for i in 0..L {
            let want = vscpid[i].clone().update(&sig[i], 1e-4);
            assert_eq!(bits(&got.lane(i)), bits(&want), "VSCPID {sw:?} lane {i}");
        }
        let vspid: [Vspid<f64>; L] =
            core::array::from_fn(|_| Vspid::new(VspidConfig::try_new(gains, sw, limits).unwrap()));
        let got = VspidLanes::of(&vspid)
            .unwrap()
            .update(&lanes_of(&sig), 1e-4);
        for i in 0..L {
            let want = vspid[i].clone().update(&sig[i], 1e-4);
            assert_eq!(bits(&got.lane(i)), bits(&want), "VSPID {sw:?} lane {i}");
        }
    }
}

/// Lanes of different switching kinds have no lane form (the batch then runs the scalar law).
#[test]
fn mixed_switching_kinds_have_no_lane_form() {
    let limits = OutputLimits::try_new(-1.0, 1.0).unwrap();
    let gains = VsGains::paper();
    let laws: [Vscpid<f64>; L] = core::array::from_fn(|i| {
        let sw = if i == 5 {
            Switching::Tanh { width: 1.0 }
        } else {
            Switching::Sign
        };
        Vscpid::new(VscpidConfig::try_new(gains, sw, limits).unwrap())
    });
    assert!(VscpidLanes::of(&laws).is_none());
    let same: [Vscpid<f64>; L] = core::array::from_fn(|_| laws[0]);
    assert!(VscpidLanes::of(&same).is_some());
}

/// One derivative mode kind for every lane, with per-lane time constants.
fn derivative() -> impl Strategy<Value = [DerivativeMode<f64>; L]> {
    let taus = || prop::array::uniform8(positive());
    prop_oneof![
        Just([DerivativeMode::MeasuredRate; L]),
        taus().prop_map(|t| t.map(|time_constant_s| DerivativeMode::Filtered { time_constant_s })),
        taus().prop_map(
            |t| t.map(|time_constant_s| DerivativeMode::FilteredTustin { time_constant_s })
        ),
    ]
}

/// One anti-windup kind for every lane, with per-lane tracking times.
fn anti_windup() -> impl Strategy<Value = [AntiWindup<f64>; L]> {
    prop_oneof![
        Just([AntiWindup::None; L]),
        Just([AntiWindup::Conditional; L]),
        prop::array::uniform8(positive())
            .prop_map(|t| t.map(|tracking_time_s| AntiWindup::BackCalculation { tracking_time_s })),
    ]
}

/// Small signals most of the time (so that integrals, filters and limits interact over a
/// sequence), the hostile values of `value()` now and then.
fn pid_signals() -> impl Strategy<Value = [TrackingSignals<f64>; L]> {
    signals_of(prop_oneof![12 => -0.05..0.05f64, 1 => value()])
}

/// The sample period of one update: mostly the same, sometimes another or a bad one (a `dt`
/// change recomputes the filter and tracking factors).
fn pid_dt() -> impl Strategy<Value = f64> {
    prop_oneof![12 => Just(1e-4), 2 => 1e-5..1e-2f64, 1 => Just(0.0), 1 => Just(f64::NAN)]
}

proptest! {
    #![proptest_config(ProptestConfig::with_cases(1000))]

    #[test]
    fn pid_lanes_equal_the_scalar_law_update_after_update(
        kp in prop::array::uniform8(gain()),
        ki in prop::array::uniform8(gain()),
        kd in prop::array::uniform8(gain()),
        kff in prop::array::uniform8(prop_oneof![Just(0.0), gain()]),
        d in derivative(),
        aw in anti_windup(),
        lim in prop::array::uniform8(limits()),
        steps in prop::collection::vec((pid_signals(), pid_dt()), 1..24),
        warm_up in 0usize..3,
    ) {
        let mut laws: [Pid<f64>; L] = core::array::from_fn(|i| {
            let gains = PidGains { kp: kp[i], ki: ki[i], kd: kd[i] };
            let cfg = PidConfig::try_new(gains, d[i], lim[i], aw[i]).expect("valid");
            Pid::new(cfg.with_velocity_feedforward(kff[i]).expect("valid"))
        });
        // Lanes made from laws that have already run carry their states.
        for (sig, dt) in steps.iter().take(warm_up) {
            for (law, s) in laws.iter_mut().zip(sig) {
                law.update(s, *dt);
            }
        }
        let mut lanes = PidLanes::of(&laws).expect("one kind of each");
        for (sig, dt) in &steps {
            let got = lanes.update(&lanes_of(sig), *dt);
            check(&got, |i| laws[i].update(&sig[i], *dt))?;
        }
    }
}

/// Lanes whose derivative modes or anti-windup strategies differ have no lane form.
#[test]
fn mixed_pid_kinds_have_no_lane_form() {
    let limits = OutputLimits::try_new(-1.0, 1.0).unwrap();
    let gains = PidGains {
        kp: 1000.0,
        ki: 10.0,
        kd: 80.0,
    };
    let pid = |d, aw| Pid::new(PidConfig::try_new(gains, d, limits, aw).unwrap());
    let base = pid(DerivativeMode::MeasuredRate, AntiWindup::Conditional);
    let mut laws = [base; L];
    assert!(PidLanes::of(&laws).is_some());
    laws[3] = pid(
        DerivativeMode::Filtered {
            time_constant_s: 1e-3,
        },
        AntiWindup::Conditional,
    );
    assert!(PidLanes::of(&laws).is_none());
    laws[3] = pid(DerivativeMode::MeasuredRate, AntiWindup::None);
    assert!(PidLanes::of(&laws).is_none());
}
