//! A criterion [`Measurement`] of the benchmark thread's CPU time, and the shared criterion
//! settings.
//!
//! Criterion measures wall time. On a shared, loaded machine (this project's 2-core CI box runs
//! several builds at once) wall time includes the time the benchmark thread spends descheduled,
//! which inflated figures by 2-4x in our runs. `VSCPID_BENCH_CLOCK=cpu cargo bench -p
//! vscpid-bench` switches every benchmark to [`ThreadCpuTime`] (`clock_gettime(
//! CLOCK_THREAD_CPUTIME_ID)`, nanosecond resolution), which counts only the time the thread ran.
//! It still includes cache and frequency effects of the neighbours, and it excludes time blocked
//! on I/O (so `with_csv_files` then shows the formatting cost, not the disk).

use std::time::Duration;

use cpu_time::ThreadTime;
use criterion::measurement::{Measurement, ValueFormatter};
use criterion::{Criterion, Throughput};

/// CPU time of the calling thread.
#[derive(Clone, Copy, Debug, Default)]
pub struct ThreadCpuTime;

impl Measurement for ThreadCpuTime {
    type Intermediate = ThreadTime;
    type Value = Duration;

    fn start(&self) -> ThreadTime {
        ThreadTime::now()
    }
    fn end(&self, i: ThreadTime) -> Duration {
        i.elapsed()
    }
    fn add(&self, v1: &Duration, v2: &Duration) -> Duration {
        *v1 + *v2
    }
    fn zero(&self) -> Duration {
        Duration::ZERO
    }
    fn to_f64(&self, value: &Duration) -> f64 {
        value.as_nanos() as f64
    }
    fn formatter(&self) -> &dyn ValueFormatter {
        &NanosFormatter
    }
}

/// Formats nanoseconds like criterion's wall-time formatter (ns, µs, ms, s).
struct NanosFormatter;

impl ValueFormatter for NanosFormatter {
    fn scale_values(&self, typical: f64, values: &mut [f64]) -> &'static str {
        let (factor, unit) = if typical < 1e3 {
            (1.0, "ns")
        } else if typical < 1e6 {
            (1e-3, "µs")
        } else if typical < 1e9 {
            (1e-6, "ms")
        } else {
            (1e-9, "s")
        };
        for v in values {
            *v *= factor;
        }
        unit
    }

    fn scale_throughputs(&self, _typical: f64, t: &Throughput, values: &mut [f64]) -> &'static str {
        let per = match *t {
            Throughput::Bytes(n) | Throughput::BytesDecimal(n) | Throughput::Elements(n) => {
                n as f64
            }
        };
        for v in values {
            *v = per * 1e9 / *v;
        }
        "/s (cpu)"
    }

    fn scale_for_machines(&self, _values: &mut [f64]) -> &'static str {
        "ns"
    }
}

/// `true` when `VSCPID_BENCH_CLOCK=cpu`.
pub fn cpu_clock() -> bool {
    std::env::var_os("VSCPID_BENCH_CLOCK").is_some_and(|v| v == "cpu")
}

/// The project's criterion settings: few samples and short measurement times, so the whole
/// suite finishes in a couple of minutes on a 2-core machine.
pub fn configure<M: Measurement>(c: Criterion<M>) -> Criterion<M> {
    c.sample_size(20)
        .warm_up_time(Duration::from_millis(300))
        .measurement_time(Duration::from_millis(700))
}

/// Runs `f` with a criterion configured by [`configure`] (then `extra`), on the clock chosen by
/// [`cpu_clock`], honouring the command-line filters, and prints the summary.
#[macro_export]
macro_rules! bench_main {
    ($extra:expr, $($target:path),+ $(,)?) => {
        fn main() {
            if $crate::measure::cpu_clock() {
                let c = criterion::Criterion::default()
                    .with_measurement($crate::measure::ThreadCpuTime);
                let mut c = ($extra)($crate::measure::configure(c)).configure_from_args();
                $( $target(&mut c); )+
                c.final_summary();
            } else {
                let c = criterion::Criterion::default();
                let mut c = ($extra)($crate::measure::configure(c)).configure_from_args();
                $( $target(&mut c); )+
                c.final_summary();
            }
        }
    };
}
