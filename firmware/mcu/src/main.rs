//! The paper's dynamic experiment in closed loop on an emulated Cortex-M4F (QEMU `mps2-an386`),
//! printed over semihosting, with the cost of each law's update counted in instructions.
//!
//! Output (one `key=value` record per line, read by `host-check` and `check.sh`):
//! * `run law=… precision=… samples=… rmse_m=… max_abs_error_m=… y_m=… y_dot_m_s=…
//!   y_ddot_m_s2=… u=… faults=… diverged_at_s=…` per law and precision;
//! * `fault law=VSCPID precision=f32 sample=… u=… fault=…` for a NaN position sample;
//! * `calibration instructions_per_tick=…` and `cost what=… precision=… instructions_per_update=…`;
//! * `state_bytes …`: the size of each law's and the estimator's state.
//!
//! The counts need QEMU's `-icount shift=0` (one instruction per virtual nanosecond): SysTick,
//! clocked by the core clock, then advances once per fixed number of instructions, and a delay
//! loop of known length (`cortex_m::asm::delay(n)`: `n + 1` iterations of `subs; bne`) converts
//! ticks to instructions.
#![no_std]
#![no_main]

use core::hint::black_box;
use cortex_m::peripheral::syst::SystClkSource;
use cortex_m::peripheral::SYST;
use cortex_m_rt::entry;
use cortex_m_semihosting::{debug, hprintln};
use vscpid_control::{AbgConfig, AbgFilter, ControlLaw, Real, TrackingSignals};
use vscpid_firmware::{paper_law, run, LawKind, Summary, SAMPLES};

/// Samples of the closed-loop runs (the full 2 s unless `VSCPID_FW_SAMPLES` is set at build time).
const RUN_SAMPLES: usize = match option_env!("VSCPID_FW_SAMPLES") {
    Some(s) => parse_usize(s),
    None => SAMPLES,
};

const fn parse_usize(s: &str) -> usize {
    let b = s.as_bytes();
    let mut i = 0;
    let mut n = 0usize;
    while i < b.len() {
        assert!(b[i].is_ascii_digit(), "VSCPID_FW_SAMPLES must be a number");
        n = n * 10 + (b[i] - b'0') as usize;
        i += 1;
    }
    n
}

/// Signals recorded from the f64 VSCPID run, on which every law's update is timed.
const COST_SIGNALS: usize = 500;
/// Passes over the recorded signals per timing.
const COST_PASSES: usize = 4;

#[panic_handler]
fn panic(info: &core::panic::PanicInfo) -> ! {
    hprintln!("PANIC: {}", info);
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::wfi();
    }
}

fn fail(what: &str) -> ! {
    hprintln!("ERROR: {}", what);
    debug::exit(debug::EXIT_FAILURE);
    loop {
        cortex_m::asm::wfi();
    }
}

fn opt(x: Option<f64>) -> f64 {
    x.unwrap_or(f64::NAN)
}

fn print_summary(s: &Summary, precision: &str) {
    hprintln!(
        "run law={} precision={} samples={} rmse_m={:e} max_abs_error_m={:e} y_m={:e} y_dot_m_s={:e} y_ddot_m_s2={:e} u={:e} faults={} diverged_at_s={:e}",
        s.law.name(),
        precision,
        s.samples,
        s.rmse_m,
        s.max_abs_error_m,
        s.final_state[0],
        s.final_state[1],
        s.final_state[2],
        s.final_u,
        s.faults,
        opt(s.diverged_at_s)
    );
}

/// SysTick ticks taken by `f` (the counter counts down and wraps every 2^24 ticks).
fn ticks(mut f: impl FnMut()) -> u32 {
    let start = SYST::get_current();
    f();
    let end = SYST::get_current();
    start.wrapping_sub(end) & 0x00FF_FFFF
}

fn cost_of<T: Real>(kind: LawKind, signals: &[TrackingSignals<T>], baseline: u32) -> u32 {
    let mut law = match paper_law::<T>(kind) {
        Ok(l) => l,
        Err(_) => fail("law configuration"),
    };
    let dt = T::from_f64(vscpid_firmware::sample_period_s());
    let t = ticks(|| {
        for _ in 0..COST_PASSES {
            for s in signals {
                black_box(law.update(black_box(s), black_box(dt)));
            }
        }
    });
    t.saturating_sub(baseline)
}

fn estimator_cost<T: Real>(signals: &[TrackingSignals<T>], baseline: u32) -> u32 {
    let config = match AbgConfig::try_new(
        T::from_f64(vscpid_firmware::ESTIMATOR_BANDWIDTH_HZ),
        T::from_f64(vscpid_firmware::sample_period_s()),
    ) {
        Ok(c) => c,
        Err(_) => fail("estimator configuration"),
    };
    let mut est = AbgFilter::new(config);
    let t = ticks(|| {
        for _ in 0..COST_PASSES {
            for s in signals {
                let _ = black_box(est.update(black_box(s.position)));
            }
        }
    });
    t.saturating_sub(baseline)
}

fn baseline<T: Real>(signals: &[TrackingSignals<T>]) -> u32 {
    ticks(|| {
        for _ in 0..COST_PASSES {
            for s in signals {
                black_box(black_box(s));
            }
        }
    })
}

fn to_f32(s: &TrackingSignals<f64>) -> TrackingSignals<f32> {
    TrackingSignals {
        reference_position: s.reference_position as f32,
        reference_velocity: s.reference_velocity as f32,
        reference_acceleration: s.reference_acceleration as f32,
        reference_jerk: s.reference_jerk as f32,
        position: s.position as f32,
        velocity: s.velocity as f32,
        acceleration: s.acceleration as f32,
    }
}

#[entry]
fn main() -> ! {
    let Some(cp) = cortex_m::Peripherals::take() else {
        fail("core peripherals already taken")
    };
    let mut syst = cp.SYST;
    syst.set_clock_source(SystClkSource::Core);
    syst.set_reload(0x00FF_FFFF);
    syst.clear_current();
    syst.enable_counter();

    hprintln!(
        "vscpid-firmware on mps2-an386 (Cortex-M4F), {} samples per run",
        RUN_SAMPLES
    );
    let zero = TrackingSignals {
        reference_position: 0.0,
        reference_velocity: 0.0,
        reference_acceleration: 0.0,
        reference_jerk: 0.0,
        position: 0.0,
        velocity: 0.0,
        acceleration: 0.0,
    };
    let mut recorded = [zero; COST_SIGNALS];
    let stride = (RUN_SAMPLES / COST_SIGNALS).max(1);
    for kind in LawKind::ALL {
        let s = match run::<f32, _>(kind, RUN_SAMPLES, None, |_, _, _| {}) {
            Ok(s) => s,
            Err(_) => fail("setup"),
        };
        print_summary(&s, "f32");
        let s = match run::<f64, _>(kind, RUN_SAMPLES, None, |k, sig, _| {
            if kind == LawKind::Vscpid && k % stride == 0 && k / stride < COST_SIGNALS {
                recorded[k / stride] = *sig;
            }
        }) {
            Ok(s) => s,
            Err(_) => fail("setup"),
        };
        print_summary(&s, "f64");
    }

    // A NaN position at sample 1000 of a 2000-sample VSCPID run: the safe output on the target.
    let nan_at = 1000;
    let mut at = None;
    let s = match run::<f32, _>(LawKind::Vscpid, 2000, Some(nan_at), |k, _, out| {
        if k == nan_at {
            at = Some(*out);
        }
    }) {
        Ok(s) => s,
        Err(_) => fail("setup"),
    };
    match at {
        Some(out) => hprintln!(
            "fault law=VSCPID precision=f32 sample={} u={:e} fault={:?} faults={} diverged_at_s={:e} y_m={:e}",
            nan_at,
            out.u,
            out.fault,
            s.faults,
            opt(s.diverged_at_s),
            s.final_state[0]
        ),
        None => fail("fault sample not reached"),
    }

    // Calibration: the difference of two delay loops is exactly 2 * (n2 - n1) instructions.
    let (n1, n2) = (100_000u32, 1_100_000u32);
    let t1 = ticks(|| cortex_m::asm::delay(n1));
    let t2 = ticks(|| cortex_m::asm::delay(n2));
    if t2 <= t1 {
        fail("SysTick does not advance: run QEMU with -icount shift=0");
    }
    let per_tick = 2.0 * (n2 - n1) as f64 / (t2 - t1) as f64;
    hprintln!("calibration instructions_per_tick={:e}", per_tick);

    let updates = (COST_PASSES * COST_SIGNALS) as f64;
    let report = |what: &str, precision: &str, t: u32| {
        hprintln!(
            "cost what={} precision={} instructions_per_update={:.1}",
            what,
            precision,
            t as f64 * per_tick / updates
        );
    };
    let rec32: [TrackingSignals<f32>; COST_SIGNALS] =
        core::array::from_fn(|i| to_f32(&recorded[i]));
    let b32 = baseline(&rec32);
    let b64 = baseline(&recorded);
    for kind in LawKind::ALL {
        report(kind.name(), "f32", cost_of(kind, &rec32, b32));
        report(kind.name(), "f64", cost_of(kind, &recorded, b64));
    }
    report("estimator", "f32", estimator_cost(&rec32, b32));
    report("estimator", "f64", estimator_cost(&recorded, b64));

    hprintln!(
        "state_bytes Pid_f32={} Vspid_f32={} Vscpid_f32={} AbgFilter_f32={} Pid_f64={} Vscpid_f64={} AbgFilter_f64={}",
        core::mem::size_of::<vscpid_control::Pid<f32>>(),
        core::mem::size_of::<vscpid_control::Vspid<f32>>(),
        core::mem::size_of::<vscpid_control::Vscpid<f32>>(),
        core::mem::size_of::<AbgFilter<f32>>(),
        core::mem::size_of::<vscpid_control::Pid<f64>>(),
        core::mem::size_of::<vscpid_control::Vscpid<f64>>(),
        core::mem::size_of::<AbgFilter<f64>>()
    );
    hprintln!("done");
    debug::exit(debug::EXIT_SUCCESS);
    loop {
        cortex_m::asm::wfi();
    }
}
