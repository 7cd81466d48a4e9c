//! Whole runs: one run of each paper experiment (each controller, paper model, default 10 kHz,
//! 4 substeps, 2 s), and the 12-run reproduction (2 experiments × 2 plant models × 3
//! controllers), in memory and writing one CSV per run into a temporary folder.
//!
//! Sample counts are small (10) and measurement times short so the whole suite stays within a
//! few minutes on a 2-core machine.

use std::fs::File;
use std::hint::black_box;
use std::io::BufWriter;

use criterion::measurement::Measurement;
use criterion::Criterion;
use vscpid_bench::reproduction_scenarios;
use vscpid_sim::{builtin, run_scenario, CsvWriter, Observer};

fn bench_experiments<M: Measurement>(c: &mut Criterion<M>) {
    let mut g = c.benchmark_group("paper_run");
    for name in ["paper-static", "paper-dynamic"] {
        let s = builtin(name).expect("built-in");
        for (i, ctrl) in s.controllers.iter().enumerate() {
            g.bench_function(format!("{name}/{}", ctrl.name()), |b| {
                b.iter(|| black_box(run_scenario(&s, i, &mut []).expect("run")))
            });
        }
    }
    g.finish();
}

fn bench_reproduction<M: Measurement>(c: &mut Criterion<M>) {
    let scenarios = reproduction_scenarios();
    let mut g = c.benchmark_group("reproduction_12_runs");
    g.sample_size(10);
    g.bench_function("in_memory", |b| {
        b.iter(|| {
            for (_, s) in &scenarios {
                for i in 0..s.controllers.len() {
                    black_box(run_scenario(s, i, &mut []).expect("run"));
                }
            }
        })
    });
    let dir = tempfile::tempdir().expect("temp dir");
    g.bench_function("with_csv_files", |b| {
        b.iter(|| {
            for (label, s) in &scenarios {
                for i in 0..s.controllers.len() {
                    let path = dir
                        .path()
                        .join(format!("{}-{i}.csv", label.replace('/', "-")));
                    let file = BufWriter::new(File::create(path).expect("create"));
                    let mut csv = CsvWriter::new(file);
                    {
                        let mut obs: [&mut dyn Observer; 1] = [&mut csv];
                        black_box(run_scenario(s, i, &mut obs).expect("run"));
                    }
                    csv.into_inner().expect("write");
                }
            }
        })
    });
    g.finish();
}

vscpid_bench::bench_main!(
    |c: criterion::Criterion<_>| {
        c.sample_size(10)
            .warm_up_time(std::time::Duration::from_millis(500))
            .measurement_time(std::time::Duration::from_secs(2))
    },
    bench_experiments,
    bench_reproduction
);
