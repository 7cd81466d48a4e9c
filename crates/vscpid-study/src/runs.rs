//! `runs.csv`: one row per run, in index order.
//!
//! Columns: `index`, the seven factors (by `ParameterScaling` field name), then
//! `load_force_fraction`/`load_force_n` and `load_time_s` when the study draws a load step, then
//! for every controller `<controller>.<metric>` for each metric and `<controller>.error` (empty
//! when the run succeeded; a failed run has `NaN` metrics). Numbers are written in Rust's
//! shortest round-trip form, so reading a value back gives the same bits.

use std::io::{Read, Write};
use std::path::Path;

use crate::sampling::{LoadForce, Sample};
use vscpid_plant::ScalingFactor;

use crate::spec::MonteCarloSpec;
use crate::StudyError;

/// What one controller produced on one sample: its metric values in the study's metric order,
/// or the error that stopped the simulation.
pub type ControllerOutcome = Result<Vec<f64>, String>;

/// One row of `runs.csv`.
#[derive(Clone, Debug, PartialEq)]
pub struct RunRecord {
    /// The sample.
    pub sample: Sample,
    /// One outcome per controller, in the study's controller order.
    pub outcomes: Vec<ControllerOutcome>,
}

/// The header of `runs.csv`.
pub fn header(spec: &MonteCarloSpec, controllers: &[String], metrics: &[String]) -> Vec<String> {
    let mut h = vec!["index".to_string()];
    h.extend(ScalingFactor::ALL.iter().map(|f| f.name().to_string()));
    if let Some(ls) = &spec.load_step {
        h.push(
            if ls.force_fraction.is_some() {
                "load_force_fraction"
            } else {
                "load_force_n"
            }
            .into(),
        );
        h.push("load_time_s".into());
    }
    for c in controllers {
        for m in metrics {
            h.push(format!("{c}.{m}"));
        }
        h.push(format!("{c}.error"));
    }
    h
}

/// The cells of `sample` in a `runs.csv` row, after the index (shortest round-trip decimals):
/// the seven factors, then the load's force and time when the study draws a load step.
pub fn sample_cells(sample: &Sample) -> Vec<String> {
    let load = sample.load.map(|l| {
        let force = match l.force {
            LoadForce::FractionOfMax(x) | LoadForce::Newtons(x) => x,
        };
        [force, l.time_s]
    });
    sample
        .factors
        .iter()
        .chain(load.iter().flatten())
        .map(|x| x.to_string())
        .collect()
}

/// Streams rows to a CSV writer.
pub struct RunsWriter<W: Write> {
    csv: csv::Writer<W>,
    metrics: usize,
    fields: Vec<String>,
    /// The file written, named in every write error (a full disk names the file).
    path: std::path::PathBuf,
}

impl<W: Write> RunsWriter<W> {
    /// Writes `header` and returns the writer; write errors name `path` (the file `out` writes).
    pub fn new(out: W, path: &Path, header: &[String], metrics: usize) -> Result<Self, StudyError> {
        let mut csv = csv::WriterBuilder::new()
            .terminator(csv::Terminator::Any(b'\n'))
            .from_writer(out);
        csv.write_record(header).map_err(|e| csv_err(path, e))?;
        Ok(Self {
            csv,
            metrics,
            fields: Vec::with_capacity(header.len()),
            path: path.to_path_buf(),
        })
    }

    /// Appends one row.
    pub fn write(&mut self, r: &RunRecord) -> Result<(), StudyError> {
        let f = &mut self.fields;
        f.clear();
        f.push(r.sample.index.to_string());
        f.extend(sample_cells(&r.sample));
        for o in &r.outcomes {
            match o {
                Ok(v) => {
                    debug_assert_eq!(v.len(), self.metrics);
                    f.extend(v.iter().map(|x| x.to_string()));
                    f.push(String::new());
                }
                Err(e) => {
                    f.extend((0..self.metrics).map(|_| "NaN".to_string()));
                    // One line per row, whatever the message.
                    f.push(e.replace(['\n', '\r'], " "));
                }
            }
        }
        self.csv
            .write_record(&*f)
            .map_err(|e| csv_err(&self.path, e))
    }

    /// Writes a raw row (used by merge, which copies rows verbatim).
    pub fn write_raw(&mut self, row: &csv::StringRecord) -> Result<(), StudyError> {
        self.csv
            .write_record(row)
            .map_err(|e| csv_err(&self.path, e))
    }

    /// Flushes and returns the underlying writer.
    pub fn finish(self) -> Result<W, StudyError> {
        let path = self.path;
        self.csv
            .into_inner()
            .map_err(|e| StudyError::io("cannot write", path, e.into_error()))
    }
}

/// A write error of `path`: an I/O error keeps its cause (e.g. "No space left on device").
fn csv_err(path: &Path, e: csv::Error) -> StudyError {
    let source = match e.into_kind() {
        csv::ErrorKind::Io(io) => io,
        other => std::io::Error::other(format!("{other:?}")),
    };
    StudyError::io("cannot write", path, source)
}

/// Reads `runs.csv` and checks its header and that indices run `first, first+1, …, end−1`.
/// Calls `row` for every record (with its index) in file order.
pub fn read_runs<R: Read>(
    input: R,
    path: &Path,
    expected_header: &[String],
    first: u64,
    end: u64,
    mut row: impl FnMut(u64, &csv::StringRecord) -> Result<(), StudyError>,
) -> Result<(), StudyError> {
    let err = |line: u64, message: String| StudyError::Runs {
        path: path.to_path_buf(),
        line,
        message,
    };
    let mut rdr = csv::ReaderBuilder::new()
        .has_headers(true)
        .from_reader(input);
    let header = rdr.headers().map_err(|e| err(1, e.to_string()))?.clone();
    if header.iter().ne(expected_header.iter().map(String::as_str)) {
        return Err(err(
            1,
            format!(
                "header does not match the study: expected {:?}, found {:?}",
                expected_header.join(","),
                header.iter().collect::<Vec<_>>().join(",")
            ),
        ));
    }
    let mut next = first;
    let mut rec = csv::StringRecord::new();
    let mut line = 1u64;
    loop {
        line += 1;
        match rdr.read_record(&mut rec) {
            Ok(false) => break,
            Ok(true) => {}
            Err(e) => return Err(err(line, e.to_string())),
        }
        let idx: u64 = rec
            .get(0)
            .and_then(|s| s.parse().ok())
            .ok_or_else(|| err(line, format!("bad run index {:?}", rec.get(0))))?;
        if idx != next || idx >= end {
            return Err(err(line, format!(
                "run index {idx} out of order: expected {next} (the file should hold runs {first}..{end})"
            )));
        }
        row(idx, &rec)?;
        next += 1;
    }
    if next != end {
        return Err(err(
            line,
            format!(
                "file ends after run {} but should hold runs {first}..{end}",
                next as i128 - 1
            ),
        ));
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;
    use crate::sampling::LoadDraw;

    #[test]
    fn rows_round_trip_bit_exactly() {
        let spec = MonteCarloSpec {
            load_step: Some(crate::spec::LoadStepSpec {
                force_fraction: Some(crate::spec::Distribution::Fixed { value: 0.1 }),
                force_n: None,
                time_s: crate::spec::Distribution::Fixed { value: 1.0 },
            }),
            ..Default::default()
        };
        let c = vec!["a".to_string(), "b".to_string()];
        let m = vec!["rmse".to_string()];
        let h = header(&spec, &c, &m);
        assert_eq!(h.last().unwrap(), "b.error");
        let x = 0.1f64 + 0.2; // 0.30000000000000004
        let rec = |i| RunRecord {
            sample: Sample {
                index: i,
                factors: [x, 1.0, 1.0 / 3.0, 1.0, 1.0, 1.0, 1.0],
                load: Some(LoadDraw {
                    force: LoadForce::FractionOfMax(0.25),
                    time_s: 1.0,
                }),
            },
            outcomes: vec![Ok(vec![1e-300 * x]), Err("blew up\nat t = 1".into())],
        };
        let mut w = RunsWriter::new(Vec::new(), Path::new("runs.csv"), &h, 1).unwrap();
        w.write(&rec(5)).unwrap();
        w.write(&rec(6)).unwrap();
        let bytes = w.finish().unwrap();
        let text = String::from_utf8(bytes.clone()).unwrap();
        assert!(text.contains("0.30000000000000004"), "{text}");
        let mut seen = Vec::new();
        read_runs(&bytes[..], Path::new("runs.csv"), &h, 5, 7, |i, r| {
            let v: f64 = r.get(1).unwrap().parse().unwrap();
            assert_eq!(v.to_bits(), x.to_bits());
            assert_eq!(r.get(10).unwrap().parse::<f64>().unwrap(), 1e-300 * x);
            assert!(r.get(11).unwrap().is_empty());
            assert_eq!(r.get(12).unwrap(), "NaN");
            assert_eq!(r.get(13).unwrap(), "blew up at t = 1");
            seen.push(i);
            Ok(())
        })
        .unwrap();
        assert_eq!(seen, vec![5, 6]);
        // Wrong range: the error names the line.
        let e = read_runs(&bytes[..], Path::new("runs.csv"), &h, 4, 7, |_, _| Ok(())).unwrap_err();
        assert!(e.to_string().contains("runs.csv:2"), "{e}");
        let e = read_runs(&bytes[..], Path::new("runs.csv"), &h, 5, 8, |_, _| Ok(())).unwrap_err();
        assert!(e.to_string().contains("should hold runs 5..8"), "{e}");
    }

    /// A sink that fails (a full disk) gives an error naming the file and the cause.
    #[test]
    fn a_failing_sink_names_the_file() {
        struct Full;
        impl Write for Full {
            fn write(&mut self, _: &[u8]) -> std::io::Result<usize> {
                Err(std::io::Error::from_raw_os_error(28)) // ENOSPC
            }
            fn flush(&mut self) -> std::io::Result<()> {
                Err(std::io::Error::from_raw_os_error(28))
            }
        }
        let h = vec!["index".to_string()];
        let path = Path::new("/some/study/runs.csv");
        let e = match RunsWriter::new(Full, path, &h, 0) {
            Ok(w) => w.finish().err().unwrap(),
            Err(e) => e,
        };
        let msg = e.to_string();
        assert!(
            msg.starts_with("cannot write /some/study/runs.csv: "),
            "{msg}"
        );
        assert!(msg.contains("No space left on device"), "{msg}");
    }
}
