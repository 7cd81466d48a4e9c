//! Measured records: what a bench logged, in SI units, checked.
//!
//! A record is a table with a time column, the valve input (the actual spool position
//! `spool_m`, or the valve command `spool_command_m` when the scenario's valve dynamics are to
//! be part of the model), an optional measured load force, and one or more measured outputs
//! (`position_m`, `velocity_m_per_s`, `p1_pa`, `p2_pa`). A [`ColumnMap`] renames and scales the
//! columns of a bench log (`position_m=x_mm*0.001`, `p1_pa=pA_bar*1e5`). Timestamps need not be
//! uniform: the input is held between the measured instants and the model is compared at them.

use std::collections::BTreeMap;
use std::fs::File;
use std::io::Read;
use std::path::Path;

use vscpid_plant::PlantOutputs;

use crate::error::{did_you_mean, IdentifyError};

/// The largest record file read (bytes).
pub const MAX_RECORD_BYTES: u64 = 512 << 20;
/// The most rows a record may have.
pub const MAX_RECORD_ROWS: usize = 10_000_000;
/// The fewest rows a record may have.
pub const MIN_RECORD_ROWS: usize = 20;

/// A measured output the model is compared with.
#[derive(Clone, Copy, Debug, PartialEq, Eq, PartialOrd, Ord, Hash)]
pub enum Signal {
    /// Piston position (m).
    Position,
    /// Piston velocity (m/s).
    Velocity,
    /// Cap-side chamber pressure `p1` (Pa).
    CapPressure,
    /// Rod-side chamber pressure `p2` (Pa).
    RodPressure,
}

impl Signal {
    /// Every signal, in column order.
    pub const ALL: [Signal; 4] = [
        Signal::Position,
        Signal::Velocity,
        Signal::CapPressure,
        Signal::RodPressure,
    ];

    /// The record column (and the name used in every output).
    pub fn column(self) -> &'static str {
        match self {
            Signal::Position => "position_m",
            Signal::Velocity => "velocity_m_per_s",
            Signal::CapPressure => "p1_pa",
            Signal::RodPressure => "p2_pa",
        }
    }

    /// The SI unit.
    pub fn unit(self) -> &'static str {
        match self {
            Signal::Position => "m",
            Signal::Velocity => "m/s",
            Signal::CapPressure | Signal::RodPressure => "Pa",
        }
    }

    /// The signal from a column name.
    pub fn from_column(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|s| s.column() == name)
    }

    /// The model's value of this signal, `None` where the model has no such output (the paper
    /// model has no chamber pressures).
    pub fn of(self, o: &PlantOutputs) -> Option<f64> {
        match self {
            Signal::Position => Some(o.position_m),
            Signal::Velocity => Some(o.velocity_m_s),
            Signal::CapPressure => o.cap_pressure_pa,
            Signal::RodPressure => o.rod_pressure_pa,
        }
    }
}

/// The column names a record understands.
pub const TIME_COLUMN: &str = "time_s";
/// The actual spool position (m).
pub const SPOOL_COLUMN: &str = "spool_m";
/// The valve command in spool travel (m).
pub const COMMAND_COLUMN: &str = "spool_command_m";
/// The measured load force (N), optional.
pub const LOAD_COLUMN: &str = "load_force_n";

/// Every canonical column.
pub fn canonical_columns() -> Vec<&'static str> {
    let mut v = vec![TIME_COLUMN, SPOOL_COLUMN, COMMAND_COLUMN, LOAD_COLUMN];
    v.extend(Signal::ALL.iter().map(|s| s.column()));
    v
}

/// Where each canonical column comes from: a source column and a factor to SI.
#[derive(Clone, Debug, Default, PartialEq)]
pub struct ColumnMap {
    entries: BTreeMap<String, (String, f64)>,
}

impl ColumnMap {
    /// Adds `canonical=source` or `canonical=source*factor` (`position_m=x_mm*0.001`).
    ///
    /// # Errors
    /// [`IdentifyError::Option`] for a malformed entry, an unknown canonical column (with the
    /// nearest name) or a factor that is not a finite non-zero number.
    pub fn parse_entry(&mut self, entry: &str) -> Result<(), IdentifyError> {
        let bad = |allowed: &str| IdentifyError::option("--column", entry, allowed);
        let (canonical, rhs) = entry
            .split_once('=')
            .ok_or_else(|| bad("CANONICAL=SOURCE or CANONICAL=SOURCE*FACTOR"))?;
        let (source, factor) = match rhs.rsplit_once('*') {
            Some((s, f)) => {
                let f: f64 = f
                    .trim()
                    .parse()
                    .map_err(|_| bad("the factor after `*` must be a number"))?;
                (s.trim(), f)
            }
            None => (rhs.trim(), 1.0),
        };
        self.insert(canonical.trim(), source, factor)
            .map_err(|e| match e {
                IdentifyError::Option { allowed, .. } => bad(&allowed),
                other => other,
            })
    }

    /// Maps `canonical` to `source` scaled by `factor`.
    ///
    /// # Errors
    /// [`IdentifyError::Option`] for an unknown canonical column, an empty source or a factor
    /// that is not finite and non-zero.
    pub fn insert(
        &mut self,
        canonical: &str,
        source: &str,
        factor: f64,
    ) -> Result<(), IdentifyError> {
        let known = canonical_columns();
        if !known.contains(&canonical) {
            return Err(IdentifyError::option(
                "--column",
                canonical,
                format!(
                    "a column of: {}{}",
                    known.join(", "),
                    did_you_mean(canonical, known.iter().copied())
                ),
            ));
        }
        if source.is_empty() {
            return Err(IdentifyError::option(
                "--column",
                canonical,
                "a source column name after `=`",
            ));
        }
        if !(factor.is_finite() && factor != 0.0) {
            return Err(IdentifyError::option(
                "--column",
                format!("{canonical}={source}*{factor}"),
                "a finite, non-zero factor",
            ));
        }
        self.entries
            .insert(canonical.to_string(), (source.to_string(), factor));
        Ok(())
    }

    /// The source column and factor of `canonical` (itself and 1 when not mapped).
    pub fn source(&self, canonical: &str) -> (String, f64) {
        self.entries
            .get(canonical)
            .cloned()
            .unwrap_or_else(|| (canonical.to_string(), 1.0))
    }

    /// The mapped entries, `canonical -> (source, factor)`.
    pub fn entries(&self) -> &BTreeMap<String, (String, f64)> {
        &self.entries
    }
}

/// One measured record in SI units, time strictly increasing, every value finite.
#[derive(Clone, Debug, PartialEq)]
pub struct Record {
    /// A name for messages and outputs (the file path for a CSV).
    pub name: String,
    /// Measurement instants (s), strictly increasing.
    pub time_s: Vec<f64>,
    /// The actual spool position (m), if logged.
    pub spool_m: Option<Vec<f64>>,
    /// The valve command (m of spool travel), if logged.
    pub spool_command_m: Option<Vec<f64>>,
    /// The load force (N), if logged (otherwise taken as 0).
    pub load_force_n: Option<Vec<f64>>,
    /// The measured outputs, in [`Signal::ALL`] order.
    pub outputs: Vec<(Signal, Vec<f64>)>,
    /// Whether rows are named as file lines (a CSV) or as rows (arrays).
    file_lines: bool,
}

impl Record {
    /// Reads a CSV record (header line, comma separated), with `map` applied.
    ///
    /// The file must be a regular file of at most [`MAX_RECORD_BYTES`] with at most
    /// [`MAX_RECORD_ROWS`] rows.
    ///
    /// # Errors
    /// [`IdentifyError::Data`] naming the file, and the line and column where one is at
    /// fault: not a regular file, too large, malformed CSV, a missing column (with the
    /// columns found and the nearest name), a value that is not a finite number, time not
    /// strictly increasing, too few rows.
    pub fn from_csv_path(path: &Path, map: &ColumnMap) -> Result<Self, IdentifyError> {
        let name = path.display().to_string();
        let meta = std::fs::metadata(path)
            .map_err(|e| IdentifyError::data(&name, None, format!("cannot read: {e}")))?;
        if !meta.is_file() {
            return Err(IdentifyError::data(
                &name,
                None,
                "not a regular file (a record must be a CSV file)",
            ));
        }
        if meta.len() > MAX_RECORD_BYTES {
            return Err(IdentifyError::data(
                &name,
                None,
                format!(
                    "{} bytes: a record may have at most {MAX_RECORD_BYTES} bytes",
                    meta.len()
                ),
            ));
        }
        let file = File::open(path)
            .map_err(|e| IdentifyError::data(&name, None, format!("cannot read: {e}")))?;
        Self::from_csv_reader(&name, file.take(MAX_RECORD_BYTES + 1), map)
    }

    /// Reads a CSV record from `reader` (see [`Record::from_csv_path`]).
    ///
    /// # Errors
    /// As [`Record::from_csv_path`].
    pub fn from_csv_reader<R: Read>(
        name: &str,
        reader: R,
        map: &ColumnMap,
    ) -> Result<Self, IdentifyError> {
        let mut rdr = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .comment(Some(b'#'))
            .from_reader(reader);
        let headers: Vec<String> = rdr
            .headers()
            .map_err(|e| {
                IdentifyError::data(name, Some(1), format!("cannot read the header: {e}"))
            })?
            .iter()
            .map(str::to_string)
            .collect();
        let mut columns: Vec<Vec<f64>> = vec![Vec::new(); headers.len()];
        let mut lines: Vec<u64> = Vec::new();
        for rec in rdr.records() {
            let rec = rec.map_err(|e| {
                let line = e.position().map(|p| p.line());
                IdentifyError::data(name, line, format!("malformed CSV: {e}"))
            })?;
            let line = rec.position().map_or(0, |p| p.line());
            if lines.len() >= MAX_RECORD_ROWS {
                return Err(IdentifyError::data(
                    name,
                    Some(line),
                    format!("more than {MAX_RECORD_ROWS} rows"),
                ));
            }
            if rec.len() != headers.len() {
                return Err(IdentifyError::data(
                    name,
                    Some(line),
                    format!("{} fields, the header has {}", rec.len(), headers.len()),
                ));
            }
            for (c, field) in rec.iter().enumerate() {
                let v: f64 = field.parse().map_err(|_| {
                    IdentifyError::data(
                        name,
                        Some(line),
                        format!("column `{}`: `{}` is not a number", headers[c], clip(field)),
                    )
                })?;
                columns[c].push(v);
            }
            lines.push(line);
        }
        let named: Vec<(String, Vec<f64>)> = headers.into_iter().zip(columns).collect();
        Self::build(name, named, map, Some(&lines))
    }

    /// A record from named columns (arrays from Python, say), with `map` applied. Rows are
    /// named by their 0-based index in messages.
    ///
    /// # Errors
    /// As [`Record::from_csv_path`], naming rows instead of lines.
    pub fn from_columns(
        name: &str,
        columns: Vec<(String, Vec<f64>)>,
        map: &ColumnMap,
    ) -> Result<Self, IdentifyError> {
        if let Some((c, _)) = columns.iter().find(|(_, v)| v.len() != columns[0].1.len()) {
            return Err(IdentifyError::data(
                name,
                None,
                format!(
                    "column `{c}` has a different length from column `{}`",
                    columns[0].0
                ),
            ));
        }
        Self::build(name, columns, map, None)
    }

    fn build(
        name: &str,
        named: Vec<(String, Vec<f64>)>,
        map: &ColumnMap,
        lines: Option<&[u64]>,
    ) -> Result<Self, IdentifyError> {
        let where_ = |row: usize| -> (Option<u64>, String) {
            match lines {
                Some(l) => (l.get(row).copied(), String::new()),
                None => (None, format!("row {row}: ")),
            }
        };
        let found: Vec<&str> = named.iter().map(|(n, _)| n.as_str()).collect();
        let take = |canonical: &str| -> Result<Option<Vec<f64>>, IdentifyError> {
            let (source, factor) = map.source(canonical);
            let Some((_, values)) = named.iter().find(|(n, _)| *n == source) else {
                return Ok(None);
            };
            let mut out = Vec::with_capacity(values.len());
            for (row, &v) in values.iter().enumerate() {
                let si = v * factor;
                if !si.is_finite() {
                    let (line, prefix) = where_(row);
                    return Err(IdentifyError::data(
                        name,
                        line,
                        format!(
                            "{prefix}column `{source}` = {v}: every value must be a finite number"
                        ),
                    ));
                }
                out.push(si);
            }
            Ok(Some(out))
        };
        let missing = |canonical: &str, what: &str| {
            let (source, _) = map.source(canonical);
            IdentifyError::data(
                name,
                Some(1),
                format!(
                    "no column `{source}` ({what}){}; the columns are: {}. Map a column with --column {canonical}=NAME[*FACTOR]",
                    did_you_mean(&source, found.iter().copied()),
                    found.join(", ")
                ),
            )
        };
        let time_s = take(TIME_COLUMN)?
            .ok_or_else(|| missing(TIME_COLUMN, "the measurement instants in s"))?;
        if time_s.len() < MIN_RECORD_ROWS {
            return Err(IdentifyError::data(
                name,
                None,
                format!(
                    "{} rows: a record needs at least {MIN_RECORD_ROWS}",
                    time_s.len()
                ),
            ));
        }
        for row in 1..time_s.len() {
            if time_s[row] <= time_s[row - 1] {
                let (line, prefix) = where_(row);
                return Err(IdentifyError::data(
                    name,
                    line,
                    format!(
                        "{prefix}time_s = {} after {}: time must increase strictly",
                        time_s[row],
                        time_s[row - 1]
                    ),
                ));
            }
        }
        let spool_m = take(SPOOL_COLUMN)?;
        let spool_command_m = take(COMMAND_COLUMN)?;
        if spool_m.is_none() && spool_command_m.is_none() {
            return Err(missing(
                SPOOL_COLUMN,
                "the valve input: the spool position, or `spool_command_m` for the valve command",
            ));
        }
        let load_force_n = take(LOAD_COLUMN)?;
        let mut outputs = Vec::new();
        for s in Signal::ALL {
            if let Some(v) = take(s.column())? {
                outputs.push((s, v));
            }
        }
        // A column spelt close to a missing canonical name is a typo, not an extra column.
        let used: Vec<String> = canonical_columns()
            .iter()
            .map(|c| map.source(c).0)
            .collect();
        for c in canonical_columns() {
            let (source, _) = map.source(c);
            if found.contains(&source.as_str()) {
                continue;
            }
            let unused = found
                .iter()
                .copied()
                .filter(|f| !used.iter().any(|u| u == f));
            if let Some(near) = crate::error::closest(&source, unused) {
                return Err(IdentifyError::data(
                    name,
                    Some(1),
                    format!(
                        "column `{near}` looks like a misspelt `{source}`: rename it, or map it with --column {c}={near}"
                    ),
                ));
            }
        }
        if outputs.is_empty() {
            return Err(missing(
                Signal::Position.column(),
                "a measured output: position_m, velocity_m_per_s, p1_pa or p2_pa",
            ));
        }
        Ok(Self {
            name: name.to_string(),
            time_s,
            spool_m,
            spool_command_m,
            load_force_n,
            outputs,
            file_lines: lines.is_some(),
        })
    }

    /// The first `seconds` of the record (at least [`MIN_RECORD_ROWS`] samples; all of it when
    /// shorter).
    pub fn truncated(&self, seconds: f64) -> Self {
        let t0 = self.time_s[0];
        let n = self
            .time_s
            .iter()
            .take_while(|t| **t - t0 <= seconds)
            .count()
            .max(MIN_RECORD_ROWS)
            .min(self.len());
        let cut = |v: &Vec<f64>| v[..n].to_vec();
        Self {
            name: self.name.clone(),
            time_s: cut(&self.time_s),
            spool_m: self.spool_m.as_ref().map(cut),
            spool_command_m: self.spool_command_m.as_ref().map(cut),
            load_force_n: self.load_force_n.as_ref().map(cut),
            outputs: self.outputs.iter().map(|(s, v)| (*s, cut(v))).collect(),
            file_lines: self.file_lines,
        }
    }

    /// The number of samples.
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    /// Whether the record has no samples (never, once built).
    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }

    /// The record's length (s).
    pub fn duration_s(&self) -> f64 {
        self.time_s[self.len() - 1] - self.time_s[0]
    }

    /// The median sampling interval (s).
    pub fn median_interval_s(&self) -> f64 {
        let mut d: Vec<f64> = self.time_s.windows(2).map(|w| w[1] - w[0]).collect();
        d.sort_by(f64::total_cmp);
        d[d.len() / 2]
    }

    /// The measured values of `signal`, if logged.
    pub fn output(&self, signal: Signal) -> Option<&[f64]> {
        self.outputs
            .iter()
            .find(|(s, _)| *s == signal)
            .map(|(_, v)| v.as_slice())
    }

    /// Whether rows are file lines (a CSV) in messages.
    pub fn rows_are_lines(&self) -> bool {
        self.file_lines
    }
}

/// The first 40 characters of a field, for messages.
fn clip(field: &str) -> String {
    let mut s: String = field.chars().take(40).collect();
    if field.chars().count() > 40 {
        s.push('…');
    }
    s
}

#[cfg(test)]
mod tests {
    use super::*;

    fn csv(text: &str) -> Result<Record, IdentifyError> {
        Record::from_csv_reader("r.csv", text.as_bytes(), &ColumnMap::default())
    }

    fn rows(n: usize, f: impl Fn(usize) -> String) -> String {
        (0..n).map(|i| f(i) + "\n").collect()
    }

    #[test]
    fn a_bench_log_in_mm_and_bar_loads_through_the_column_map() {
        let text = format!(
            "t,valve_mm,x_mm,pA_bar\n{}",
            rows(30, |i| format!(
                "{},{},{},{}",
                i as f64 * 1e-3,
                0.1,
                i as f64,
                50.0
            ))
        );
        let mut map = ColumnMap::default();
        for e in [
            "time_s=t",
            "spool_m=valve_mm*0.001",
            "position_m=x_mm*0.001",
            "p1_pa=pA_bar*1e5",
        ] {
            map.parse_entry(e).unwrap();
        }
        let r = Record::from_csv_reader("bench.csv", text.as_bytes(), &map).unwrap();
        assert_eq!(r.len(), 30);
        assert!((r.output(Signal::Position).unwrap()[5] - 0.005).abs() < 1e-15);
        assert!((r.output(Signal::CapPressure).unwrap()[0] - 5e6).abs() < 1e-6);
        assert!((r.spool_m.as_ref().unwrap()[0] - 1e-4).abs() < 1e-18);
    }

    #[test]
    fn a_missing_column_is_named_with_the_nearest_one() {
        let text = format!(
            "tme_s,spool_m,position_m\n{}",
            rows(30, |i| format!("{i},0,0"))
        );
        let e = csv(&text).unwrap_err().to_string();
        assert!(e.contains("r.csv"), "{e}");
        assert!(e.contains("no column `time_s`"), "{e}");
        assert!(e.contains("did you mean `tme_s`"), "{e}");
        // An optional column spelt close to its name is a typo, not an extra column.
        let text = format!(
            "time_s,spool_m,position_m,p1_pa,p2_bar\n{}",
            rows(30, |i| format!("{i},0,0,0,0"))
        );
        let e = csv(&text).unwrap_err().to_string();
        assert!(e.contains("`p2_bar` looks like a misspelt `p2_pa`"), "{e}");
    }

    #[test]
    fn non_monotonic_time_names_its_line() {
        let mut text = String::from("time_s,spool_m,position_m\n");
        for i in 0..30 {
            let t = if i == 12 { 10.0 } else { i as f64 };
            text += &format!("{t},0,0\n");
        }
        let e = csv(&text).unwrap_err().to_string();
        // Row 12 (t = 10 after t = 11) is on line 14: the header is line 1, row 0 line 2.
        assert!(e.contains("line 14"), "{e}");
        assert!(e.contains("time must increase strictly"), "{e}");
    }

    #[test]
    fn nan_names_its_line_and_column() {
        let mut text = String::from("time_s,spool_m,position_m\n");
        for i in 0..30 {
            let y = if i == 7 {
                "NaN".to_string()
            } else {
                "0".to_string()
            };
            text += &format!("{i},0,{y}\n");
        }
        let e = csv(&text).unwrap_err().to_string();
        assert!(e.contains("r.csv, line 9"), "{e}");
        assert!(e.contains("column `position_m` = NaN"), "{e}");
    }

    #[test]
    fn a_record_without_an_input_or_output_is_refused() {
        let text = format!("time_s,position_m\n{}", rows(30, |i| format!("{i},0")));
        assert!(csv(&text)
            .unwrap_err()
            .to_string()
            .contains("the valve input"));
        let text = format!("time_s,spool_m\n{}", rows(30, |i| format!("{i},0")));
        assert!(csv(&text)
            .unwrap_err()
            .to_string()
            .contains("a measured output"));
        let text = format!(
            "time_s,spool_m,position_m\n{}",
            rows(5, |i| format!("{i},0,0"))
        );
        assert!(csv(&text).unwrap_err().to_string().contains("at least 20"));
    }

    #[test]
    fn a_bad_column_entry_is_refused_with_a_suggestion() {
        let mut map = ColumnMap::default();
        let e = map.parse_entry("positon_m=x").unwrap_err().to_string();
        assert!(e.contains("did you mean `position_m`"), "{e}");
        assert!(map.parse_entry("position_m=x*abc").is_err());
        assert!(map.parse_entry("position_m=x*0").is_err());
        assert!(map.parse_entry("position_m").is_err());
    }
}
