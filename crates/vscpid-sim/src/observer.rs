//! Observers: everything that records or evaluates a run, outside the numerics.
//!
//! The runner calls [`Observer::on_sample`] once per controller sample (including `t = 0` and
//! the final instant) and [`Observer::finish`] once at the end of a successful run.

use std::io::Write;

use vscpid_control::ControlOutput;
use vscpid_plant::PlantOutputs;

use crate::metrics::{Metrics, MetricsAccumulator, MetricsConfig, MetricsSample};
use crate::reference::ReferenceSample;
use crate::sensing::Measured;

/// Everything known at one controller sample.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct SampleRecord {
    /// Sample index `k`.
    pub step: u64,
    /// Sample instant `t_k = k*Ts` (s).
    pub time_s: f64,
    /// The reference at `t_k`.
    pub reference: ReferenceSample,
    /// The true plant outputs at `t_k` (under the spool command held up to `t_k`).
    pub plant: PlantOutputs,
    /// What the controller saw.
    pub measured: Measured,
    /// The controller output computed at `t_k` (held until `t_{k+1}`).
    pub control: ControlOutput<f64>,
    /// The spool command `xv = u * spool_m_per_unit` applied from `t_k` (m).
    pub spool_command_m: f64,
    /// The load force at `t_k` (N).
    pub load_force_n: f64,
}

impl SampleRecord {
    /// The tracking error `e1 = y - x1d` (m), from the true position.
    pub fn error_m(&self) -> f64 {
        self.plant.position_m - self.reference.position_m
    }
}

/// Receives the samples of a run.
pub trait Observer {
    /// Called once per controller sample, in time order.
    fn on_sample(&mut self, sample: &SampleRecord);
    /// Called once after the last sample of a successful run.
    fn finish(&mut self) {}
}

/// Keeps every sample in memory (for plots).
#[derive(Clone, Debug, Default)]
pub struct Recorder {
    /// The samples, in time order.
    pub records: Vec<SampleRecord>,
}

impl Recorder {
    /// An empty recorder; `capacity` samples are reserved up front.
    pub fn with_capacity(capacity: usize) -> Self {
        Self {
            records: Vec::with_capacity(capacity),
        }
    }
}

impl Observer for Recorder {
    fn on_sample(&mut self, sample: &SampleRecord) {
        self.records.push(*sample);
    }
}

/// Streams the metrics of [`crate::metrics`].
#[derive(Clone, Debug)]
pub struct MetricsObserver {
    acc: MetricsAccumulator,
}

impl MetricsObserver {
    /// A fresh observer.
    pub fn new(config: MetricsConfig) -> Self {
        Self {
            acc: MetricsAccumulator::new(config),
        }
    }

    /// The metrics so far.
    pub fn metrics(&self) -> Metrics {
        self.acc.finish()
    }
}

impl Observer for MetricsObserver {
    fn on_sample(&mut self, s: &SampleRecord) {
        self.acc.push(&MetricsSample {
            time_s: s.time_s,
            reference_m: s.reference.position_m,
            reference_velocity_m_s: s.reference.velocity_m_s,
            position_m: s.plant.position_m,
            control: s.control.u,
        });
    }
}

/// Writes one CSV row per sample.
///
/// Columns: `time_s,reference_m,reference_velocity_m_s,position_m,velocity_m_s,acceleration_m_s2,
/// error_m,control,pd_term,integral_term,switching_term,sliding_surface,spool_m,load_force_n,
/// load_pressure_pa,measured_position_m,measured_velocity_m_s,measured_acceleration_m_s2`,
/// then `p1_pa,p2_pa` when the first sample has chamber pressures. Numbers use Rust's shortest
/// round-trip formatting. The first I/O error stops writing and is returned by
/// [`CsvWriter::into_inner`].
#[derive(Debug)]
pub struct CsvWriter<W: Write> {
    out: W,
    header_done: bool,
    pressures: bool,
    error: Option<std::io::Error>,
}

impl<W: Write> CsvWriter<W> {
    /// A writer into `out` (wrap files in a `BufWriter`).
    pub fn new(out: W) -> Self {
        Self {
            out,
            header_done: false,
            pressures: false,
            error: None,
        }
    }

    /// Flushes and returns the sink, or the first I/O error.
    pub fn into_inner(mut self) -> Result<W, std::io::Error> {
        if let Some(e) = self.error.take() {
            return Err(e);
        }
        self.out.flush()?;
        Ok(self.out)
    }

    fn write_row(&mut self, s: &SampleRecord) -> std::io::Result<()> {
        if !self.header_done {
            self.pressures = s.plant.cap_pressure_pa.is_some() && s.plant.rod_pressure_pa.is_some();
            write!(
                self.out,
                "time_s,reference_m,reference_velocity_m_s,position_m,velocity_m_s,acceleration_m_s2,\
                 error_m,control,pd_term,integral_term,switching_term,sliding_surface,spool_m,\
                 load_force_n,load_pressure_pa,measured_position_m,measured_velocity_m_s,\
                 measured_acceleration_m_s2"
            )?;
            if self.pressures {
                write!(self.out, ",p1_pa,p2_pa")?;
            }
            writeln!(self.out)?;
            self.header_done = true;
        }
        let c = &s.control;
        write!(
            self.out,
            "{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{},{}",
            s.time_s,
            s.reference.position_m,
            s.reference.velocity_m_s,
            s.plant.position_m,
            s.plant.velocity_m_s,
            s.plant.acceleration_m_s2,
            s.error_m(),
            c.u,
            c.pd_term,
            c.integral_term,
            c.switching_term,
            c.s,
            s.spool_command_m,
            s.load_force_n,
            s.plant.load_pressure_pa,
            s.measured.position_m,
            s.measured.velocity_m_s,
            s.measured.acceleration_m_s2,
        )?;
        if self.pressures {
            write!(
                self.out,
                ",{},{}",
                s.plant.cap_pressure_pa.unwrap_or(f64::NAN),
                s.plant.rod_pressure_pa.unwrap_or(f64::NAN)
            )?;
        }
        writeln!(self.out)
    }
}

impl<W: Write> Observer for CsvWriter<W> {
    fn on_sample(&mut self, sample: &SampleRecord) {
        if self.error.is_none() {
            if let Err(e) = self.write_row(sample) {
                self.error = Some(e);
            }
        }
    }

    fn finish(&mut self) {
        if self.error.is_none() {
            if let Err(e) = self.out.flush() {
                self.error = Some(e);
            }
        }
    }
}

/// Forwards to one observer and then to a list (lets the runner add its own metrics observer).
pub struct Fanout<'a, 'b> {
    /// The first receiver.
    pub first: &'a mut dyn Observer,
    /// The others.
    pub rest: &'a mut [&'b mut dyn Observer],
}

impl Observer for Fanout<'_, '_> {
    fn on_sample(&mut self, sample: &SampleRecord) {
        self.first.on_sample(sample);
        for o in self.rest.iter_mut() {
            o.on_sample(sample);
        }
    }

    fn finish(&mut self) {
        self.first.finish();
        for o in self.rest.iter_mut() {
            o.finish();
        }
    }
}
