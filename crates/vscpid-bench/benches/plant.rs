//! One plant derivative evaluation and one RK4 step, for each model; and one RK4 step of 8 lanes
//! in lockstep (`PaperLanes`, `TwoChamberLanes`, as a batched study integrates), against the
//! same 8 steps one lane at a time.
//!
//! The state cycles through a few operating points (both spool signs, so both branches of the
//! paper model), held fixed per iteration; the RK4 step is 10 µs (the default substep). The lane
//! steps use the studies' step sizes: 25 µs for the paper model (`paper-dynamic`'s 4 substeps at
//! 10 kHz), 100 µs for the two-chamber model (the robustness study's 1 substep). Divided by 8,
//! they give the integration's cost per run and RK4 step of a study, without the per-sample work
//! (controller, outputs, sensing, metrics): a floor of the study's time.

use std::hint::black_box;

use criterion::measurement::Measurement;
use criterion::Criterion;
use vscpid_bench::divider::{divisions, square_roots};
use vscpid_bench::{paper_model, two_chamber_model, Held, HeldLanes};
use vscpid_ode::{rk4_step, rk4_step_lanes};
use vscpid_plant::{PaperLanes, Plant, PlantInput, PlantLanes, TwoChamberLanes};

const LANES: usize = 8;

/// One RK4 step of `h_s` for `LANES` models in lockstep and the same steps lane by lane, from
/// the operating points of `states`/`inputs()` (lane `j` at point `j % 4`).
fn bench_lanes<B, M: Measurement, const N: usize>(
    c: &mut Criterion<M>,
    name: &str,
    models: &[B::Model; LANES],
    states: &[[f64; N]; 4],
    h_s: f64,
) where
    B: PlantLanes<N, LANES>,
{
    let ins = inputs();
    let mut lanes = B::try_new(models).expect("one structure");
    lanes.hold_spool(&core::array::from_fn(|j| ins[j % 4].spool_command_m));
    let sys = HeldLanes {
        lanes: &lanes,
        load_n: core::array::from_fn(|j| ins[j % 4].load_force_n),
    };
    let x0: [[f64; LANES]; N] =
        core::array::from_fn(|c| core::array::from_fn(|j| states[j % 4][c]));
    let mut g = c.benchmark_group(format!("lanes_{name}"));
    g.bench_function("rk4_step_8_lanes_lockstep", |b| {
        b.iter(|| {
            let mut x = x0;
            rk4_step_lanes(&sys, black_box(0.0), black_box(h_s), &mut x);
            black_box(x)
        })
    });
    g.bench_function("rk4_step_8_lanes_one_by_one", |b| {
        b.iter(|| {
            let mut out = [[0.0; N]; LANES];
            for (j, o) in out.iter_mut().enumerate() {
                let sys = Held {
                    plant: &models[j],
                    input: ins[j % 4],
                };
                *o = states[j % 4];
                rk4_step(&sys, black_box(0.0), black_box(h_s), o);
            }
            black_box(out)
        })
    });
    g.finish();
}

fn inputs() -> [PlantInput; 4] {
    let mk = |u: f64, fl: f64| PlantInput {
        spool_command_m: u,
        load_force_n: fl,
        load_force_rate_n_per_s: 0.0,
    };
    [
        mk(1.0e-3, 0.0),
        mk(-1.0e-3, 0.0),
        mk(2.0e-4, 500.0),
        mk(-5.0e-4, 500.0),
    ]
}

fn bench_model<P: Plant<N>, M: Measurement, const N: usize>(
    c: &mut Criterion<M>,
    plant: &P,
    states: &[[f64; N]; 4],
) {
    let ins = inputs();
    let mut g = c.benchmark_group(format!("plant_{}", plant.name()));
    let mut i = 0usize;
    g.bench_function("derivatives", |b| {
        b.iter(|| {
            i = (i + 1) & 3;
            let mut dx = [0.0; N];
            plant.derivatives(
                black_box(0.0),
                black_box(&states[i]),
                black_box(&ins[i]),
                &mut dx,
            );
            black_box(dx)
        })
    });
    g.bench_function("rk4_step_10us", |b| {
        b.iter(|| {
            i = (i + 1) & 3;
            let sys = Held {
                plant,
                input: ins[i],
            };
            let mut x = states[i];
            rk4_step(&sys, black_box(0.0), black_box(1.0e-5), &mut x);
            black_box(x)
        })
    });
    g.finish();
}

/// The divider's throughput on this machine (`vscpid_bench::divider`): 1000 rounds of one
/// division (or one square root) in each of 16 independent lanes, per lane and operation =
/// time / 16 000. Every lane model's right-hand side needs a fixed count of these
/// (`DividerOps`), which no reordering that keeps its bits removes: a floor of its cost per lane.
fn bench_divider<M: Measurement>(c: &mut Criterion<M>) {
    let mut g = c.benchmark_group("divider_16_lanes_x1000");
    g.bench_function("division", |b| b.iter(|| divisions(1000)));
    g.bench_function("square_root", |b| b.iter(|| square_roots(1000)));
    g.finish();
}

fn bench_plants<M: Measurement>(c: &mut Criterion<M>) {
    let paper = paper_model();
    let s = [
        [0.0, 0.0, 0.0],
        [0.01, 0.05, 1.0],
        [-0.02, -0.1, -3.0],
        [0.03, 0.2, 0.5],
    ];
    bench_model(c, &paper, &s);
    let two = two_chamber_model();
    let r0 = two.rest_state(0.0, 0.0);
    let r1 = two.rest_state(0.02, 500.0);
    let moving = |mut r: [f64; 6], v: f64| {
        r[1] = v;
        r
    };
    let s6 = [r0, moving(r1, 0.05), moving(r0, -0.1), moving(r1, 0.2)];
    bench_model(c, &two, &s6);
    bench_lanes::<PaperLanes<LANES>, M, 3>(c, "paper", &[paper; LANES], &s, 25e-6);
    bench_lanes::<TwoChamberLanes<LANES>, M, 6>(c, "twochamber", &[two; LANES], &s6, 100e-6);
}

vscpid_bench::bench_main!(|c| c, bench_plants, bench_divider);
