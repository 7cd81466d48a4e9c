//! Proves that the hot paths allocate nothing per step, with a counting global allocator.
//!
//! * one control-law update (every law, `f64` and `f32`): zero allocations;
//! * one RK4 step and one `integrate_rk4` sample interval of each plant: zero allocations;
//! * a closed loop (law + plant + RK4) over N and 2N samples: zero allocations;
//! * the simulator's runner on a built-in scenario with a non-allocating observer, over N and
//!   2N samples: the allocation count is the same (set-up allocates, the steps do not).
//!
//! This is the only file of the workspace with `unsafe` code: the one `unsafe impl GlobalAlloc`
//! that forwards to [`System`] and counts. The crate's `[lints]` sets `unsafe_code = "deny"`
//! rather than inheriting the workspace's `forbid`, because `forbid` cannot be lifted here
//! (see the crate docs).
//!
//! The counter is per thread (a `thread_local!` `Cell`), so the test harness's other threads
//! (and other tests running in parallel) do not disturb a measurement.
#![allow(unsafe_code)]

use std::alloc::{GlobalAlloc, Layout, System};
use std::cell::Cell;

use vscpid_bench::{
    laws, laws_as_in_scenarios, paper_model, reproduction_scenarios, signal_cycle,
    two_chamber_model, Held, SAMPLE_PERIOD_S,
};
use vscpid_control::{Real, TrackingSignals};
use vscpid_ode::{integrate_rk4, rk4_step};
use vscpid_plant::{Plant, PlantInput};
use vscpid_sim::{run_scenario, Observer, SampleRecord, Scenario};

/// Counts allocations (alloc, alloc_zeroed and realloc) made by the current thread.
struct Counting;

thread_local! {
    static ALLOCS: Cell<u64> = const { Cell::new(0) };
}

fn bump() {
    // `try_with`: the TLS slot may already be gone while a thread is being torn down.
    let _ = ALLOCS.try_with(|c| c.set(c.get() + 1));
}

// SAFETY: every method forwards to `System` with the caller's arguments unchanged, so the
// `GlobalAlloc` contract is `System`'s; the counter itself never allocates (a const-initialised
// `Cell<u64>` in a thread-local).
unsafe impl GlobalAlloc for Counting {
    unsafe fn alloc(&self, layout: Layout) -> *mut u8 {
        bump();
        // SAFETY: forwarded unchanged, see above.
        unsafe { System.alloc(layout) }
    }
    unsafe fn alloc_zeroed(&self, layout: Layout) -> *mut u8 {
        bump();
        // SAFETY: forwarded unchanged, see above.
        unsafe { System.alloc_zeroed(layout) }
    }
    unsafe fn realloc(&self, ptr: *mut u8, layout: Layout, new_size: usize) -> *mut u8 {
        bump();
        // SAFETY: forwarded unchanged, see above.
        unsafe { System.realloc(ptr, layout, new_size) }
    }
    unsafe fn dealloc(&self, ptr: *mut u8, layout: Layout) {
        // SAFETY: forwarded unchanged, see above.
        unsafe { System.dealloc(ptr, layout) }
    }
}

#[global_allocator]
static GLOBAL: Counting = Counting;

/// Allocations made by this thread while running `f`.
fn allocations<R>(f: impl FnOnce() -> R) -> (u64, R) {
    let before = ALLOCS.with(Cell::get);
    let r = f();
    let after = ALLOCS.with(Cell::get);
    (after - before, r)
}

#[test]
fn the_counter_counts() {
    let (n, v) = allocations(|| std::hint::black_box(vec![1u8; 16]));
    assert_eq!(n, 1);
    drop(v);
}

fn laws_allocate_nothing<T: Real>() {
    let sig = signal_cycle::<T>();
    let dt = T::from_f64(SAMPLE_PERIOD_S);
    for mut law in laws::<T>().into_iter().chain(laws_as_in_scenarios::<T>()) {
        let (n, _) = allocations(|| {
            let mut acc = T::ZERO;
            for _ in 0..10 {
                for s in &sig {
                    acc += law.update(s, dt).u;
                }
            }
            std::hint::black_box(acc)
        });
        assert_eq!(
            n,
            0,
            "{} ({}) allocated",
            law.name(),
            core::any::type_name::<T>()
        );
    }
}

#[test]
fn control_law_updates_allocate_nothing() {
    laws_allocate_nothing::<f64>();
    laws_allocate_nothing::<f32>();
}

fn plant_steps_allocate_nothing<P: Plant<N>, const N: usize>(plant: &P, x0: [f64; N]) {
    let input = PlantInput {
        spool_command_m: 1.0e-4,
        load_force_n: 100.0,
        load_force_rate_n_per_s: 0.0,
    };
    let sys = Held { plant, input };
    let (n, _) = allocations(|| {
        let mut x = x0;
        let mut dx = [0.0; N];
        plant.derivatives(0.0, &x, &input, &mut dx);
        rk4_step(&sys, 0.0, 1.0e-5, &mut x);
        integrate_rk4(&sys, 0.0, SAMPLE_PERIOD_S, 100, &mut x).expect("finite");
        std::hint::black_box((x, dx))
    });
    assert_eq!(n, 0, "{}: a step allocated", plant.name());
}

#[test]
fn plant_derivatives_and_rk4_steps_allocate_nothing() {
    let paper = paper_model();
    plant_steps_allocate_nothing(&paper, paper.rest_state(0.0, 0.0));
    let two = two_chamber_model();
    plant_steps_allocate_nothing(&two, two.rest_state(0.0, 0.0));
}

/// A hand-written closed loop (no simulator): VSCPID in mm of spool on the paper model,
/// tracking a 0.05 m, 1 Hz sine, 10 RK4 substeps per 1 ms sample.
fn closed_loop(samples: usize) -> f64 {
    let plant = paper_model();
    let mut law = laws::<f64>()[2];
    let mut x = plant.rest_state(0.0, 0.0);
    let w = 2.0 * core::f64::consts::PI;
    for k in 0..samples {
        let t0 = k as f64 * SAMPLE_PERIOD_S;
        let ph = w * t0;
        let a = 0.05;
        let sig = TrackingSignals {
            reference_position: a * ph.sin(),
            reference_velocity: a * w * ph.cos(),
            reference_acceleration: -a * w * w * ph.sin(),
            reference_jerk: -a * w * w * w * ph.cos(),
            position: x[0],
            velocity: x[1],
            acceleration: x[2],
        };
        let u_mm = law.update(&sig, SAMPLE_PERIOD_S).u;
        let input = PlantInput {
            spool_command_m: u_mm * 1.0e-3,
            ..PlantInput::default()
        };
        let sys = Held {
            plant: &plant,
            input,
        };
        integrate_rk4(&sys, t0, t0 + SAMPLE_PERIOD_S, 10, &mut x).expect("finite");
    }
    x[0]
}

#[test]
fn hand_written_closed_loop_allocates_nothing() {
    let (n1, y1) = allocations(|| closed_loop(500));
    let (n2, y2) = allocations(|| closed_loop(1000));
    assert!(y1.is_finite() && y2.is_finite());
    assert_eq!((n1, n2), (0, 0));
}

/// A non-allocating observer: folds every sample into a checksum.
#[derive(Default)]
struct Checksum {
    samples: u64,
    sum: f64,
}

impl Observer for Checksum {
    fn on_sample(&mut self, r: &SampleRecord) {
        self.samples += 1;
        self.sum += r.plant.position_m + r.control.u;
    }
}

/// Allocations of one `run_scenario` of `scenario` shortened to `samples` samples.
fn run_allocations(scenario: &Scenario, controller: usize, samples: usize) -> (u64, u64) {
    let mut s = scenario.clone();
    s.duration_s = samples as f64 / s.sample.rate_hz;
    let mut obs = Checksum::default();
    let (n, r) = allocations(|| {
        let mut list: [&mut dyn Observer; 1] = [&mut obs];
        run_scenario(&s, controller, &mut list)
    });
    let summary = r.expect("run");
    assert_eq!(summary.stats.samples, obs.samples);
    assert!(obs.sum.is_finite());
    (n, obs.samples)
}

#[test]
fn simulator_allocations_do_not_grow_with_steps() {
    // Every reproduction scenario (both experiments, both plant models), every controller, over
    // N and 2N samples (0.3 s, 0.6 s) and over the full 2 s, which also crosses the load step
    // at 1 s: the three counts must be equal (the set-up allocates, the steps do not).
    let n = 3000;
    for (label, s) in reproduction_scenarios() {
        for c in 0..s.controllers.len() {
            let (a1, k1) = run_allocations(&s, c, n);
            let (a2, k2) = run_allocations(&s, c, 2 * n);
            let full = (s.duration_s * s.sample.rate_hz).round() as usize;
            let (a3, k3) = run_allocations(&s, c, full);
            assert!(k2 > k1 && k3 > k2);
            assert_eq!(
                (a1, a2, a3),
                (a1, a1, a1),
                "{label} controller {c}: allocations grow with steps ({k1}, {k2}, {k3} samples)"
            );
        }
    }
}
