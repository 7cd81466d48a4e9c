//! Nanoseconds per control-law update, every law, `f64` and `f32`.
//!
//! Two configurations of each law: `scenario` (as the built-in scenarios and `vscpid reproduce`
//! set it up) and `full` (the most expensive options: PID with filtered derivative and
//! back-calculation anti-windup, two `exp` per update; SMC with `tanh`).
//! Each iteration is one `update` on the next signal of a 64-sample cycle (both signs of the
//! sliding surface), through `black_box` so the compiler cannot hoist it.

use std::hint::black_box;

use criterion::measurement::Measurement;
use criterion::Criterion;
use vscpid_bench::{laws, laws_as_in_scenarios, signal_cycle, SIGNAL_CYCLE_LEN};
use vscpid_control::Real;

fn bench_type<T: Real, M: Measurement>(c: &mut Criterion<M>, ty: &str) {
    let sig = signal_cycle::<T>();
    let dt = T::from_f64(1.0e-3);
    let mut g = c.benchmark_group(format!("law_update_{ty}"));
    let sets = [
        ("scenario", laws_as_in_scenarios::<T>()),
        ("full", laws::<T>()),
    ];
    for (set, list) in sets {
        for mut law in list {
            let mut i = 0usize;
            g.bench_function(format!("{}/{set}", law.name()), |b| {
                b.iter(|| {
                    i = (i + 1) % SIGNAL_CYCLE_LEN;
                    black_box(law.update(black_box(&sig[i]), black_box(dt)))
                })
            });
        }
    }
    g.finish();
}

fn bench_laws<M: Measurement>(c: &mut Criterion<M>) {
    bench_type::<f64, M>(c, "f64");
    bench_type::<f32, M>(c, "f32");
}

vscpid_bench::bench_main!(|c| c, bench_laws);
