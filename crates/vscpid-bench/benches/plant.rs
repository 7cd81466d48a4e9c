//! One plant derivative evaluation and one RK4 step, for each model.
//!
//! The state cycles through a few operating points (both spool signs, so both branches of the
//! paper model), held fixed per iteration; the RK4 step is 10 µs (the default substep).

use std::hint::black_box;

use criterion::measurement::Measurement;
use criterion::Criterion;
use vscpid_bench::{paper_model, two_chamber_model, Held};
use vscpid_ode::rk4_step;
use vscpid_plant::{Plant, PlantInput};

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
}

vscpid_bench::bench_main!(|c| c, bench_plants);
