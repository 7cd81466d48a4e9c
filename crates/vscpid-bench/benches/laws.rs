//! Nanoseconds per control-law update, every law, `f64` and `f32`.
//!
//! Each iteration is one `update` on the next signal of a 64-sample cycle (both signs of the
//! sliding surface), through `black_box` so the compiler cannot hoist it.

// `criterion_group!` generates an undocumented public function.
#![allow(missing_docs)]

use std::hint::black_box;
use std::time::Duration;

use criterion::{criterion_group, criterion_main, Criterion};
use vscpid_bench::{laws, signal_cycle, SIGNAL_CYCLE_LEN};
use vscpid_control::Real;

fn bench_type<T: Real>(c: &mut Criterion, ty: &str) {
    let sig = signal_cycle::<T>();
    let dt = T::from_f64(1.0e-3);
    let mut g = c.benchmark_group(format!("law_update_{ty}"));
    for mut law in laws::<T>() {
        let mut i = 0usize;
        g.bench_function(law.name(), |b| {
            b.iter(|| {
                i = (i + 1) % SIGNAL_CYCLE_LEN;
                black_box(law.update(black_box(&sig[i]), black_box(dt)))
            })
        });
    }
    g.finish();
}

fn bench_laws(c: &mut Criterion) {
    bench_type::<f64>(c, "f64");
    bench_type::<f32>(c, "f32");
}

criterion_group! {
    name = benches;
    config = Criterion::default()
        .sample_size(20)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_millis(700));
    targets = bench_laws
}
criterion_main!(benches);
