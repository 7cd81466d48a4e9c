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
    /// The controller output computed at `t_k` (applied from `t_{k+d}` with a delay of `d`
    /// samples, at once without one).
    pub control: ControlOutput<f64>,
    /// The spool command `xv = u * spool_m_per_unit` applied from `t_k` (m): of this sample's
    /// output, or with a delay of `d` samples of the output of `t_{k-d}` (0 for `k < d`).
    pub spool_command_m: f64,
    /// The load force at `t_k` (N).
    pub load_force_n: f64,
}

/// The unit of a column of a run's table.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum ColumnUnit {
    /// An SI unit, as the FMUs' unit definitions name it (`m`, `m/s`, `m/s2`, `N`, `Pa`, `s`).
    Si(&'static str),
    /// The controller's output unit (`[sample] output_unit`: m or mm of spool).
    ControllerOutput,
}

/// One column of a run's table: its name, its unit and what it holds.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub struct Column {
    /// The column's name (the CSV header).
    pub name: &'static str,
    /// Its unit.
    pub unit: ColumnUnit,
    /// What it holds.
    pub description: &'static str,
}

const fn col(name: &'static str, unit: &'static str, description: &'static str) -> Column {
    Column {
        name,
        unit: ColumnUnit::Si(unit),
        description,
    }
}

const fn col_u(name: &'static str, description: &'static str) -> Column {
    Column {
        name,
        unit: ColumnUnit::ControllerOutput,
        description,
    }
}

/// Every column of a run's table, in order: the [`COLUMNS`] of every run, then the chamber
/// pressures ([`SampleRecord::PRESSURE_COLUMNS`]) of a plant that reports them. The values are
/// [`SampleRecord::values`] and [`SampleRecord::pressures`], in the same order.
pub const TABLE_COLUMNS: [Column; 20] = [
    col("time_s", "s", "Sample instant"),
    col("reference_m", "m", "Reference position x1d"),
    col("reference_velocity_m_s", "m/s", "Reference velocity"),
    col("position_m", "m", "True piston position y"),
    col("velocity_m_s", "m/s", "True piston velocity"),
    col("acceleration_m_s2", "m/s2", "True piston acceleration"),
    col("error_m", "m", "Tracking error e1 = y - x1d"),
    col_u("control", "Control output u (held until the next sample)"),
    col_u("pd_term", "Linear part of u"),
    col_u("integral_term", "Integral part of u (PID)"),
    col_u("switching_term", "Variable structure part of u"),
    col("sliding_surface", "m/s2", "Sliding surface s, eq. (5)"),
    col("spool_m", "m", "Spool command xv = u * spool_m_per_unit"),
    col("load_force_n", "N", "Load force FL"),
    col("load_pressure_pa", "Pa", "Load pressure pL"),
    col("measured_position_m", "m", "Position the controller saw"),
    col(
        "measured_velocity_m_s",
        "m/s",
        "Velocity the controller saw",
    ),
    col(
        "measured_acceleration_m_s2",
        "m/s2",
        "Acceleration the controller saw",
    ),
    col("p1_pa", "Pa", "Cap-side pressure p1"),
    col("p2_pa", "Pa", "Rod-side pressure p2"),
];

/// The names of the first `N` of [`TABLE_COLUMNS`].
const fn names<const N: usize>() -> [&'static str; N] {
    let mut out = [""; N];
    let mut i = 0;
    while i < N {
        out[i] = TABLE_COLUMNS[i].name;
        i += 1;
    }
    out
}

/// The columns of a run's table ([`CsvWriter`]'s header, [`ColumnRecorder`]'s names), in
/// order, without the chamber pressures ([`SampleRecord::PRESSURE_COLUMNS`]).
pub const COLUMNS: [&str; 18] = names::<18>();

impl SampleRecord {
    /// The chamber-pressure columns, after [`COLUMNS`] for a plant that reports them.
    pub const PRESSURE_COLUMNS: [&str; 2] = [TABLE_COLUMNS[18].name, TABLE_COLUMNS[19].name];

    /// The tracking error `e1 = y - x1d` (m), from the true position.
    pub fn error_m(&self) -> f64 {
        self.plant.position_m - self.reference.position_m
    }

    /// The values of the [`COLUMNS`], in order.
    pub fn values(&self) -> [f64; 18] {
        let c = &self.control;
        [
            self.time_s,
            self.reference.position_m,
            self.reference.velocity_m_s,
            self.plant.position_m,
            self.plant.velocity_m_s,
            self.plant.acceleration_m_s2,
            self.error_m(),
            c.u,
            c.pd_term,
            c.integral_term,
            c.switching_term,
            c.s,
            self.spool_command_m,
            self.load_force_n,
            self.plant.load_pressure_pa,
            self.measured.position_m,
            self.measured.velocity_m_s,
            self.measured.acceleration_m_s2,
        ]
    }

    /// The chamber pressures `[p1, p2]` (Pa) of a plant that reports both, else `None`.
    pub fn pressures(&self) -> Option<[f64; 2]> {
        Some([self.plant.cap_pressure_pa?, self.plant.rod_pressure_pa?])
    }
}

/// Keeps every column of the run's table as a vector of `f64` (the same names and values as
/// [`CsvWriter`]'s file, without the decimal round trip): for front ends that hand arrays on.
#[derive(Clone, Debug, Default)]
pub struct ColumnRecorder {
    /// Column names: [`COLUMNS`], then [`SampleRecord::PRESSURE_COLUMNS`] when the first
    /// sample has both pressures. Empty before the first sample.
    pub names: Vec<&'static str>,
    /// One vector per name, one value per sample.
    pub columns: Vec<Vec<f64>>,
}

impl Observer for ColumnRecorder {
    fn on_sample(&mut self, sample: &SampleRecord) {
        if self.names.is_empty() {
            self.names.extend(COLUMNS);
            if sample.pressures().is_some() {
                self.names.extend(SampleRecord::PRESSURE_COLUMNS);
            }
            self.columns = vec![Vec::new(); self.names.len()];
        }
        let values = sample.values();
        let pressures = sample.pressures().unwrap_or([f64::NAN; 2]);
        let all = values.iter().chain(pressures.iter());
        for (col, v) in self.columns.iter_mut().zip(all) {
            col.push(*v);
        }
    }
}

/// Receives the samples of a run.
pub trait Observer {
    /// Called once per controller sample, in time order.
    fn on_sample(&mut self, sample: &SampleRecord);
    /// Called once after the last sample of a successful run.
    fn finish(&mut self) {}
    /// Whether the run should stop: [`crate::drive`] asks every
    /// [`INTERRUPT_CHECK_SAMPLES`] samples and ends the run with [`crate::SimError::Interrupted`]
    /// when an observer says so (a front end's Ctrl-C). Never, by default.
    fn interrupted(&self) -> bool {
        false
    }
}

/// The most samples a run records per controller by default, in the CLI's per-sample CSVs
/// (`--csv-every`, `--no-csv-limit`) and in Python's `vscpid.run`: 10 million (a 1-hour run at
/// 2.8 kHz; about 3.3 GB of CSV). [`crate::RunConfig::samples`]
/// counts a scenario's; the front ends check it before anything runs.
pub const MAX_RECORDED_SAMPLES: u64 = 10_000_000;

/// How often (in controller samples) [`crate::drive`] asks its observers whether to stop.
pub const INTERRUPT_CHECK_SAMPLES: u64 = 1024;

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
            spool_position_m: s.plant.spool_position_m,
            spool_command_m: s.spool_command_m,
            control_at_limit: s.control.saturated,
        });
    }
}

/// Writes one CSV row per sample.
///
/// Columns: [`COLUMNS`] (`time_s,reference_m,reference_velocity_m_s,position_m,velocity_m_s,
/// acceleration_m_s2,error_m,control,pd_term,integral_term,switching_term,sliding_surface,
/// spool_m,load_force_n,load_pressure_pa,measured_position_m,measured_velocity_m_s,
/// measured_acceleration_m_s2`), then `p1_pa,p2_pa` when the first sample has chamber pressures.
///
/// Numbers are the **shortest decimal that parses back to the same `f64`** (the `ryu`
/// algorithm, bit-exact round trip with Rust's, Python's or C's parser), in plain or exponent
/// notation (`0.02`, `-1.5e-7`, `2e20`); integral values drop ryu's `.0` (`0`, `-0`, `2000`),
/// non-finite values are `NaN`, `inf`, `-inf`. Each row is formatted into an internal buffer
/// and handed to `out` with one `write_all` (wrap files in a `BufWriter`). The first I/O error
/// stops writing and is returned by [`CsvWriter::into_inner`].
#[derive(Debug)]
pub struct CsvWriter<W: Write> {
    out: W,
    header_done: bool,
    pressures: bool,
    line: Vec<u8>,
    error: Option<std::io::Error>,
    every: u64,
    /// The latest sample that decimation skipped (written by `finish`, so the file ends at
    /// the run's last instant).
    skipped: Option<SampleRecord>,
}

impl<W: Write> CsvWriter<W> {
    /// Keeps only every `n`-th sample (those whose step is a multiple of `n`, the first
    /// included) and the last one of a run that reaches its end; `n = 0` is taken as 1.
    /// Decimates the file, not the simulation: the metrics and the run are unchanged.
    pub fn every(mut self, n: u64) -> Self {
        self.every = n.max(1);
        self
    }

    /// A writer into `out` (wrap files in a `BufWriter`).
    pub fn new(out: W) -> Self {
        Self {
            out,
            header_done: false,
            pressures: false,
            line: Vec::with_capacity(512),
            error: None,
            every: 1,
            skipped: None,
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

    /// Appends `v` (shortest round trip, see the type's docs) and `sep` to the line.
    #[inline]
    fn push(&mut self, v: f64, sep: u8) {
        let mut buf = ryu::Buffer::new();
        let text = buf.format(v).as_bytes();
        let text = text.strip_suffix(b".0").unwrap_or(text);
        self.line.extend_from_slice(text);
        self.line.push(sep);
    }

    fn write_row(&mut self, s: &SampleRecord) -> std::io::Result<()> {
        self.line.clear();
        if !self.header_done {
            self.pressures = s.pressures().is_some();
            let mut names = COLUMNS.join(",");
            if self.pressures {
                names = format!("{names},{}", SampleRecord::PRESSURE_COLUMNS.join(","));
            }
            self.line.extend_from_slice(names.as_bytes());
            self.line.push(b'\n');
            self.header_done = true;
        }
        for v in s.values() {
            self.push(v, b',');
        }
        if self.pressures {
            for v in s.pressures().unwrap_or([f64::NAN; 2]) {
                self.push(v, b',');
            }
        }
        // The last separator becomes the line end.
        if let Some(last) = self.line.last_mut() {
            *last = b'\n';
        }
        self.out.write_all(&self.line)
    }
}

impl<W: Write> Observer for CsvWriter<W> {
    fn on_sample(&mut self, sample: &SampleRecord) {
        if self.error.is_some() {
            return;
        }
        if sample.step.is_multiple_of(self.every) {
            self.skipped = None;
            if let Err(e) = self.write_row(sample) {
                self.error = Some(e);
            }
        } else {
            self.skipped = Some(*sample);
        }
    }

    fn finish(&mut self) {
        if let Some(last) = self.skipped.take() {
            if self.error.is_none() {
                if let Err(e) = self.write_row(&last) {
                    self.error = Some(e);
                }
            }
        }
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

    fn interrupted(&self) -> bool {
        self.first.interrupted() || self.rest.iter().any(|o| o.interrupted())
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// Parses `text` back into rows of numbers.
    fn parse(text: &str) -> (Vec<String>, Vec<Vec<f64>>) {
        let mut lines = text.lines();
        let header = lines
            .next()
            .unwrap()
            .split(',')
            .map(str::to_string)
            .collect();
        let rows = lines
            .map(|l| l.split(',').map(|v| v.parse::<f64>().unwrap()).collect())
            .collect();
        (header, rows)
    }

    fn columns(s: &SampleRecord) -> Vec<f64> {
        let c = &s.control;
        let mut v = vec![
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
        ];
        if let (Some(p1), Some(p2)) = (s.plant.cap_pressure_pa, s.plant.rod_pressure_pa) {
            v.extend([p1, p2]);
        }
        v
    }

    /// Bit-for-bit equality (NaN payloads aside: every NaN prints as `NaN`).
    fn same_bits(a: f64, b: f64) -> bool {
        a.to_bits() == b.to_bits() || (a.is_nan() && b.is_nan())
    }

    #[test]
    fn csv_round_trips_every_recorded_value_bit_for_bit() {
        for (name, model) in [
            ("paper-dynamic", crate::scenario::PlantModelKind::Paper),
            ("paper-static", crate::scenario::PlantModelKind::Twochamber),
        ] {
            let mut s = crate::builtin(name).unwrap();
            s.plant.model = model;
            s.duration_s = 0.05;
            for controller in 0..s.controllers.len() {
                let mut rec = Recorder::default();
                let mut csv = CsvWriter::new(Vec::new());
                let mut cols = ColumnRecorder::default();
                crate::run_scenario(&s, controller, &mut [&mut rec, &mut csv, &mut cols]).unwrap();
                let text = String::from_utf8(csv.into_inner().unwrap()).unwrap();
                let (header, rows) = parse(&text);
                assert_eq!(rows.len(), rec.records.len());
                // The column recorder: the CSV's names, and its values without the round trip.
                assert_eq!(cols.names, header);
                for (k, row) in rows.iter().enumerate() {
                    for (col, got) in cols.columns.iter().zip(row) {
                        assert!(same_bits(col[k], *got), "{} vs {got:e} ({name})", col[k]);
                    }
                }
                for (row, r) in rows.iter().zip(&rec.records) {
                    let want = columns(r);
                    assert_eq!(row.len(), header.len());
                    assert_eq!(row.len(), want.len());
                    for (got, want) in row.iter().zip(&want) {
                        assert!(same_bits(*got, *want), "{got:e} vs {want:e} ({name})");
                    }
                }
            }
        }
    }

    #[test]
    fn decimation_keeps_every_nth_sample_and_the_last() {
        let mut s = crate::builtin("paper-static").unwrap();
        s.duration_s = 0.05;
        for every in [1u64, 7, 10, 1000] {
            let mut rec = Recorder::default();
            let mut csv = CsvWriter::new(Vec::new()).every(every);
            crate::run_scenario(&s, 0, &mut [&mut rec, &mut csv]).unwrap();
            let text = String::from_utf8(csv.into_inner().unwrap()).unwrap();
            let (_, rows) = parse(&text);
            let last = rec.records.last().unwrap().step;
            let want: Vec<&SampleRecord> = rec
                .records
                .iter()
                .filter(|r| r.step % every == 0 || r.step == last)
                .collect();
            assert_eq!(rows.len(), want.len(), "every {every}");
            for (row, r) in rows.iter().zip(want) {
                assert!(same_bits(row[0], r.time_s), "every {every}");
            }
            assert_eq!(rows.last().unwrap()[0], s.duration_s, "every {every}");
        }
    }

    #[test]
    fn csv_round_trips_extreme_values() {
        let specials = [
            0.0,
            -0.0,
            1.0,
            -2000.0,
            0.1,
            1e-7,
            -1.5e-300,
            f64::MIN_POSITIVE,
            f64::MIN_POSITIVE / 3.0, // subnormal
            f64::MAX,
            -f64::MAX,
            1e21,
            123_456_789_012_345_680.0,
            f64::EPSILON,
            f64::INFINITY,
            f64::NEG_INFINITY,
            f64::NAN,
        ];
        let mut csv = CsvWriter::new(Vec::new());
        let mut recs = Vec::new();
        for (k, &x) in specials.iter().enumerate() {
            let mut r = SampleRecord {
                step: k as u64,
                time_s: x,
                reference: ReferenceSample::default(),
                plant: PlantOutputs {
                    cap_pressure_pa: Some(-x),
                    rod_pressure_pa: Some(x * 0.5),
                    ..PlantOutputs::default()
                },
                measured: Measured::default(),
                control: ControlOutput::safe(vscpid_control::Fault::None),
                spool_command_m: x,
                load_force_n: -x,
            };
            r.plant.position_m = x;
            r.reference.position_m = x / 7.0;
            r.control.u = x * 3.0;
            r.control.s = -x;
            csv.on_sample(&r);
            recs.push(r);
        }
        csv.finish();
        let text = String::from_utf8(csv.into_inner().unwrap()).unwrap();
        assert!(text.starts_with("time_s,reference_m,reference_velocity_m_s,position_m,"));
        assert!(text.starts_with(&COLUMNS.join(",")));
        assert!(text.lines().next().unwrap().ends_with(",p1_pa,p2_pa"));
        let (header, rows) = parse(&text);
        assert_eq!(header.len(), 20);
        assert_eq!(rows.len(), recs.len());
        for (row, r) in rows.iter().zip(&recs) {
            for (got, want) in row.iter().zip(columns(r)) {
                assert!(same_bits(*got, want), "{got:e} vs {want:e}");
            }
        }
        // Integral values keep Display's short form; -0 keeps its sign.
        let second = text.lines().nth(2).unwrap();
        assert!(second.starts_with("-0,"), "{second}");
        assert!(text.lines().nth(1).unwrap().starts_with("0,"));
    }
}
