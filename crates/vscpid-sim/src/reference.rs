//! Reference trajectories `x1d(t)` with their derivatives `x2d`, `x3d`, `x3d'` (eq. (4), (9)).
//!
//! Every reference is evaluated at the controller's sample instants by the runner; each returns
//! position, velocity, acceleration and jerk. Analytic derivatives are used wherever the signal
//! has them; the tabulated (CSV) reference is interpolated by a natural cubic spline (see
//! [`TableReference`]).

use std::f64::consts::PI;
use std::path::Path;

use serde::{Deserialize, Serialize};
use vscpid_output::input::Limit;

use crate::check::{finite, invalid, non_neg, pos};
use crate::error::ScenarioError;
pub use crate::error::TableError;

/// A reference sample: `x1d`, `x2d = x1d'`, `x3d = x1d''` and `x3d' = x1d'''`.
#[derive(Clone, Copy, Debug, Default, PartialEq)]
pub struct ReferenceSample {
    /// Position `x1d` (m).
    pub position_m: f64,
    /// Velocity `x2d` (m/s).
    pub velocity_m_s: f64,
    /// Acceleration `x3d` (m/s²).
    pub acceleration_m_s2: f64,
    /// Jerk `x3d'` (m/s³).
    pub jerk_m_s3: f64,
}

impl ReferenceSample {
    /// A motionless sample at `position_m`.
    pub fn at_rest(position_m: f64) -> Self {
        Self {
            position_m,
            ..Self::default()
        }
    }
}

/// A reference trajectory, ready to evaluate.
#[derive(Clone, Debug, PartialEq)]
#[non_exhaustive]
pub enum Reference {
    /// `x1d = position_m` for all t.
    Constant {
        /// Position (m).
        position_m: f64,
    },
    /// An ideal set-point step: `initial_m` before `time_s`, `initial_m + height_m` from
    /// `time_s` on (inclusive). The derivatives are 0 everywhere (the Dirac impulses at the jump
    /// are dropped, as a set-point step in the paper's static test implies).
    Step {
        /// Step instant (s).
        time_s: f64,
        /// Value before the step (m).
        initial_m: f64,
        /// Step height (m), may be negative.
        height_m: f64,
    },
    /// A quintic minimum-jerk transition from `initial_m` to `initial_m + height_m` over
    /// `[start_s, start_s + duration_s]`: `x = x0 + H*(10τ³ - 15τ⁴ + 6τ⁵)`, `τ = (t - start)/T`,
    /// with zero velocity and acceleration at both ends; derivatives are analytic.
    SmoothStep {
        /// Start of the transition (s).
        start_s: f64,
        /// Length of the transition (s), `> 0`.
        duration_s: f64,
        /// Value before (m).
        initial_m: f64,
        /// Change (m).
        height_m: f64,
    },
    /// `x1d = offset_m + amplitude_m * sin(2π f t + phase_rad)` with analytic derivatives.
    Sinusoid {
        /// Offset (m).
        offset_m: f64,
        /// Amplitude `A` (m).
        amplitude_m: f64,
        /// Frequency `f` (Hz).
        frequency_hz: f64,
        /// Phase `φ` (rad).
        phase_rad: f64,
    },
    /// A tabulated trajectory (e.g. from a CSV file).
    Table(TableReference),
}

impl Reference {
    /// Evaluates the reference at `t_s`.
    pub fn sample(&self, t_s: f64) -> ReferenceSample {
        match self {
            Self::Constant { position_m } => ReferenceSample::at_rest(*position_m),
            Self::Step {
                time_s,
                initial_m,
                height_m,
            } => {
                if t_s >= *time_s {
                    ReferenceSample::at_rest(initial_m + height_m)
                } else {
                    ReferenceSample::at_rest(*initial_m)
                }
            }
            Self::SmoothStep {
                start_s,
                duration_s,
                initial_m,
                height_m,
            } => {
                let tau = (t_s - start_s) / duration_s;
                if tau <= 0.0 {
                    ReferenceSample::at_rest(*initial_m)
                } else if tau >= 1.0 {
                    ReferenceSample::at_rest(initial_m + height_m)
                } else {
                    let d = *duration_s;
                    let t2 = tau * tau;
                    let t3 = t2 * tau;
                    let one = 1.0 - tau;
                    ReferenceSample {
                        position_m: initial_m + height_m * t3 * (10.0 - 15.0 * tau + 6.0 * t2),
                        velocity_m_s: height_m * 30.0 * t2 * one * one / d,
                        acceleration_m_s2: height_m * 60.0 * tau * one * (1.0 - 2.0 * tau)
                            / (d * d),
                        jerk_m_s3: height_m * 60.0 * (1.0 - 6.0 * tau + 6.0 * t2) / (d * d * d),
                    }
                }
            }
            Self::Sinusoid {
                offset_m,
                amplitude_m,
                frequency_hz,
                phase_rad,
            } => {
                let w = 2.0 * PI * frequency_hz;
                let (s, c) = libm::sincos(w * t_s + phase_rad);
                ReferenceSample {
                    position_m: offset_m + amplitude_m * s,
                    velocity_m_s: amplitude_m * w * c,
                    acceleration_m_s2: -amplitude_m * w * w * s,
                    jerk_m_s3: -amplitude_m * w * w * w * c,
                }
            }
            Self::Table(table) => table.sample(t_s),
        }
    }

    /// The frequency of a sinusoidal reference (for the phase-lag metric), `None` otherwise.
    pub fn sinusoid_frequency_hz(&self) -> Option<f64> {
        match self {
            Self::Sinusoid {
                frequency_hz,
                amplitude_m,
                ..
            } if *amplitude_m != 0.0 => Some(*frequency_hz),
            _ => None,
        }
    }

    /// The lowest and highest position the reference takes over `[0, duration_s]`, exactly: a
    /// step's two levels, a smooth step's end values, a sinusoid's crests inside the window, a
    /// table's spline at its knots and at the zeros of its velocity inside each interval.
    pub fn position_range(&self, duration_s: f64) -> (f64, f64) {
        let span = |a: f64, b: f64| (a.min(b), a.max(b));
        match self {
            Self::Constant { position_m } => (*position_m, *position_m),
            Self::Step {
                time_s,
                initial_m,
                height_m,
            } => {
                if *time_s <= duration_s {
                    span(*initial_m, initial_m + height_m)
                } else {
                    (*initial_m, *initial_m)
                }
            }
            // The quintic is monotone from its start to its end value.
            Self::SmoothStep { initial_m, .. } => {
                span(*initial_m, self.sample(duration_s).position_m)
            }
            Self::Sinusoid {
                offset_m,
                amplitude_m,
                frequency_hz,
                phase_rad,
            } => {
                let a = amplitude_m.abs();
                if *frequency_hz * duration_s >= 1.0 {
                    return (offset_m - a, offset_m + a);
                }
                let (mut lo, mut hi) = span(
                    self.sample(0.0).position_m,
                    self.sample(duration_s).position_m,
                );
                if *frequency_hz > 0.0 {
                    // Crests where 2πft + φ = π/2 + kπ: with less than one period in the
                    // window at most three fall inside it, from the first k with t >= 0
                    // (the phase reduced to [0, 2π) first, so that k stays small).
                    let w = 2.0 * PI * frequency_hz;
                    let phase = phase_rad.rem_euclid(2.0 * PI);
                    let k0 = ((phase - 0.5 * PI) / PI).ceil();
                    for j in 0..4 {
                        let t = (0.5 * PI + (k0 + f64::from(j)) * PI - phase) / w;
                        if t >= 0.0 && t <= duration_s {
                            let y = self.sample(t).position_m;
                            lo = lo.min(y);
                            hi = hi.max(y);
                        }
                    }
                }
                (lo, hi)
            }
            Self::Table(table) => table.position_range(duration_s),
        }
    }

    /// `(time_s, initial_m, final_m)` for step-like references (step, smooth step), for the
    /// step-response metrics; `None` otherwise.
    pub fn step_info(&self) -> Option<(f64, f64, f64)> {
        match self {
            Self::Step {
                time_s,
                initial_m,
                height_m,
            } if *height_m != 0.0 => Some((*time_s, *initial_m, initial_m + height_m)),
            Self::SmoothStep {
                start_s,
                initial_m,
                height_m,
                ..
            } if *height_m != 0.0 => Some((*start_s, *initial_m, initial_m + height_m)),
            _ => None,
        }
    }
}

/// The most rows a CSV reference may have: 10 million (1000 s at 10 kHz).
pub const MAX_TABLE_ROWS: usize = 10_000_000;

/// A tabulated reference `(time_s, position_m)` interpolated by a **natural cubic spline**
/// (second derivative 0 at both ends), so position, velocity and acceleration are continuous and
/// the jerk is piecewise constant. Before the first row / after the last row the end positions are
/// held with zero derivatives.
#[derive(Clone, Debug, PartialEq)]
pub struct TableReference {
    time_s: Vec<f64>,
    position_m: Vec<f64>,
    /// Second derivatives of the spline at the knots.
    second: Vec<f64>,
}

impl TableReference {
    /// Builds the spline; times must be finite and strictly increasing.
    pub fn try_new(time_s: Vec<f64>, position_m: Vec<f64>) -> Result<Self, TableError> {
        if time_s.len() != position_m.len() {
            return Err(TableError::LengthMismatch {
                time_rows: time_s.len(),
                position_rows: position_m.len(),
            });
        }
        let n = time_s.len();
        if n < 2 {
            return Err(TableError::TooShort(n));
        }
        for i in 0..n {
            if !time_s[i].is_finite() {
                return Err(TableError::NonFinite {
                    row: i + 1,
                    column: "time_s",
                    value: time_s[i],
                });
            }
            if !position_m[i].is_finite() {
                return Err(TableError::NonFinite {
                    row: i + 1,
                    column: "position_m",
                    value: position_m[i],
                });
            }
            if i > 0 && time_s[i] <= time_s[i - 1] {
                return Err(TableError::NotIncreasing {
                    row: i + 1,
                    time_s: time_s[i],
                });
            }
        }
        let (t, y) = (&time_s[..n], &position_m[..n]);
        // Natural spline: tridiagonal system for the interior second derivatives (Thomas).
        let mut m = vec![0.0; n];
        if n > 2 {
            let k = n - 2;
            let mut diag = vec![0.0; k];
            let mut rhs = vec![0.0; k];
            let mut upper = vec![0.0; k];
            for j in 0..k {
                let i = j + 1;
                let h0 = t[i] - t[i - 1];
                let h1 = t[i + 1] - t[i];
                diag[j] = 2.0 * (h0 + h1);
                upper[j] = h1;
                rhs[j] = 6.0 * ((y[i + 1] - y[i]) / h1 - (y[i] - y[i - 1]) / h0);
            }
            for j in 1..k {
                let lower = t[j + 1] - t[j];
                let w = lower / diag[j - 1];
                diag[j] -= w * upper[j - 1];
                rhs[j] -= w * rhs[j - 1];
            }
            m[k] = rhs[k - 1] / diag[k - 1];
            for j in (0..k - 1).rev() {
                m[j + 1] = (rhs[j] - upper[j] * m[j + 2]) / diag[j];
            }
        }
        // Finite knots can still give an overflowing spline (e.g. rows 1e-300 s apart): the
        // reference would then be NaN at run time; reject the table here instead.
        for i in 0..n - 1 {
            let h = t[i + 1] - t[i];
            let slope = (y[i + 1] - y[i]) / h;
            let jerk = (m[i + 1] - m[i]) / h;
            if !(h > 0.0 && slope.is_finite() && jerk.is_finite()) {
                return Err(TableError::IllConditioned { row: i + 1 });
            }
        }
        Ok(Self {
            time_s: t.to_vec(),
            position_m: y.to_vec(),
            second: m,
        })
    }

    /// Reads a CSV with a header row `time_s,position_m` (extra columns are an error) and at
    /// most [`MAX_TABLE_ROWS`] rows.
    pub fn from_csv_reader<R: std::io::Read>(reader: R) -> Result<Self, TableError> {
        let mut rdr = csv::ReaderBuilder::new()
            .trim(csv::Trim::All)
            .from_reader(reader);
        let headers = rdr
            .headers()
            .map_err(|e| TableError::Csv(e.to_string()))?
            .clone();
        let names: Vec<&str> = headers.iter().collect();
        if names != ["time_s", "position_m"] {
            // The line is not quoted: the path may name any file, whose content is not ours
            // to show.
            return Err(TableError::Csv(
                "the first line is not the header `time_s,position_m` (is this a CSV \
                 reference?)"
                    .into(),
            ));
        }
        let (mut t, mut y) = (Vec::new(), Vec::new());
        for (i, rec) in rdr.records().enumerate() {
            if i >= MAX_TABLE_ROWS {
                return Err(TableError::TooLong(MAX_TABLE_ROWS));
            }
            let rec = rec.map_err(|e| TableError::Csv(e.to_string()))?;
            let parse = |j: usize, name: &str| -> Result<f64, TableError> {
                let field = rec.get(j).unwrap_or("");
                field.parse::<f64>().map_err(|_| {
                    TableError::Csv(format!("row {}: {name} = `{field}` is not a number", i + 1))
                })
            };
            t.push(parse(0, "time_s")?);
            y.push(parse(1, "position_m")?);
        }
        Self::try_new(t, y)
    }

    /// Evaluates the spline at `t_s` (binary search; no allocation).
    pub fn sample(&self, t_s: f64) -> ReferenceSample {
        let (t, y, m) = (&self.time_s, &self.position_m, &self.second);
        let n = t.len();
        if t_s.is_nan() || t_s <= t[0] {
            return ReferenceSample::at_rest(y[0]);
        }
        if t_s >= t[n - 1] {
            return ReferenceSample::at_rest(y[n - 1]);
        }
        // Interval i with t[i] <= t_s < t[i+1].
        let i = t.partition_point(|&ti| ti <= t_s) - 1;
        let h = t[i + 1] - t[i];
        let a = (t[i + 1] - t_s) / h;
        let b = (t_s - t[i]) / h;
        let (m0, m1) = (m[i], m[i + 1]);
        let position_m =
            a * y[i] + b * y[i + 1] + ((a * a * a - a) * m0 + (b * b * b - b) * m1) * h * h / 6.0;
        let velocity_m_s = (y[i + 1] - y[i]) / h - (3.0 * a * a - 1.0) * h * m0 / 6.0
            + (3.0 * b * b - 1.0) * h * m1 / 6.0;
        let acceleration_m_s2 = a * m0 + b * m1;
        let jerk_m_s3 = (m1 - m0) / h;
        ReferenceSample {
            position_m,
            velocity_m_s,
            acceleration_m_s2,
            jerk_m_s3,
        }
    }

    /// The lowest and highest position of the spline over `[0, t_end_s]`: the values at both
    /// ends, at the knots inside, and where the velocity (a quadratic in each interval) is zero.
    pub fn position_range(&self, t_end_s: f64) -> (f64, f64) {
        let (t, y, m) = (&self.time_s, &self.position_m, &self.second);
        let (mut lo, mut hi) = (f64::INFINITY, f64::NEG_INFINITY);
        let mut take = |v: f64| {
            lo = lo.min(v);
            hi = hi.max(v);
        };
        take(self.sample(0.0).position_m);
        take(self.sample(t_end_s).position_m);
        for i in 0..t.len() - 1 {
            if t[i + 1] <= 0.0 {
                continue;
            }
            if t[i] >= t_end_s {
                break;
            }
            take(y[i]);
            // v(b) = A b² + B b + C on b = (t - t[i]) / h in (0, 1).
            let h = t[i + 1] - t[i];
            let (m0, m1) = (m[i], m[i + 1]);
            let a = 0.5 * h * (m1 - m0);
            let b = h * m0;
            let c = (y[i + 1] - y[i]) / h - h * (2.0 * m0 + m1) / 6.0;
            let roots: [f64; 2] = if a == 0.0 {
                [if b == 0.0 { f64::NAN } else { -c / b }, f64::NAN]
            } else {
                let d = b * b - 4.0 * a * c;
                if d < 0.0 {
                    [f64::NAN; 2]
                } else {
                    let r = d.sqrt();
                    [(-b - r) / (2.0 * a), (-b + r) / (2.0 * a)]
                }
            };
            for beta in roots {
                let ts = t[i] + beta * h;
                if beta > 0.0 && beta < 1.0 && ts > 0.0 && ts < t_end_s {
                    take(self.sample(ts).position_m);
                }
            }
        }
        (lo, hi)
    }

    /// Number of rows.
    pub fn len(&self) -> usize {
        self.time_s.len()
    }

    /// Always `false` (a table has at least two rows).
    pub fn is_empty(&self) -> bool {
        self.time_s.is_empty()
    }
}

/// How a reference is written in a scenario (`[reference] kind = ...`).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "kind", rename_all = "snake_case", deny_unknown_fields)]
#[non_exhaustive]
pub enum ReferenceSpec {
    /// `kind = "constant"`.
    Constant {
        /// Position (m).
        position_m: f64,
    },
    /// `kind = "step"`.
    Step {
        /// Step instant (s), `>= 0`; default 0.
        #[serde(default)]
        time_s: f64,
        /// Value before the step (m); default 0.
        #[serde(default)]
        initial_m: f64,
        /// Height (m).
        height_m: f64,
    },
    /// `kind = "smooth_step"` (quintic, minimum jerk).
    SmoothStep {
        /// Start (s), `>= 0`; default 0.
        #[serde(default)]
        start_s: f64,
        /// Duration (s), `> 0`.
        duration_s: f64,
        /// Value before (m); default 0.
        #[serde(default)]
        initial_m: f64,
        /// Height (m).
        height_m: f64,
    },
    /// `kind = "sinusoid"`: `offset + A sin(2πft + φ)`.
    Sinusoid {
        /// Offset (m); default 0.
        #[serde(default)]
        offset_m: f64,
        /// Amplitude (m).
        amplitude_m: f64,
        /// Frequency (Hz), `>= 0` and `< rate_hz / 2`.
        frequency_hz: f64,
        /// Phase (rad); default 0.
        #[serde(default)]
        phase_rad: f64,
    },
    /// `kind = "csv"`: a file with header `time_s,position_m`; a relative path is resolved
    /// against the scenario file's folder (or the working directory for a scenario from a string).
    Csv {
        /// Path of the CSV file.
        path: String,
    },
}

impl ReferenceSpec {
    /// Checks the values of `[reference]` for a controller sampled at `sample_rate_hz`; a CSV
    /// table is checked when it is read ([`ReferenceSpec::build`]).
    ///
    /// # Errors
    /// [`ScenarioError::Invalid`] naming `reference.<key>`.
    pub fn validate_values(&self, sample_rate_hz: f64) -> Result<(), ScenarioError> {
        match *self {
            Self::Constant { position_m } => finite("reference.position_m", position_m),
            Self::Step {
                time_s,
                initial_m,
                height_m,
            } => {
                non_neg("reference.time_s", time_s)?;
                finite("reference.initial_m", initial_m)?;
                finite("reference.height_m", height_m)
            }
            Self::SmoothStep {
                start_s,
                duration_s,
                initial_m,
                height_m,
            } => {
                non_neg("reference.start_s", start_s)?;
                pos("reference.duration_s", duration_s)?;
                finite("reference.initial_m", initial_m)?;
                finite("reference.height_m", height_m)
            }
            Self::Sinusoid {
                offset_m,
                amplitude_m,
                frequency_hz,
                phase_rad,
            } => {
                finite("reference.offset_m", offset_m)?;
                finite("reference.amplitude_m", amplitude_m)?;
                non_neg("reference.frequency_hz", frequency_hz)?;
                if frequency_hz >= 0.5 * sample_rate_hz {
                    return Err(invalid(
                        "reference.frequency_hz",
                        frequency_hz,
                        "finite, >= 0 and < sample.rate_hz / 2",
                    ));
                }
                finite("reference.phase_rad", phase_rad)
            }
            Self::Csv { .. } => Ok(()),
        }
    }

    /// The file a `kind = "csv"` reference reads (a relative path resolved against `base_dir`
    /// when given); `None` for the other kinds.
    pub fn csv_path(&self, base_dir: Option<&Path>) -> Option<std::path::PathBuf> {
        let Self::Csv { path } = self else {
            return None;
        };
        let p = Path::new(path);
        Some(match (base_dir, p.is_relative()) {
            (Some(base), true) => base.join(p),
            _ => p.to_path_buf(),
        })
    }

    /// The reference, ready to evaluate. For `kind = "csv"` this reads the file (a relative path
    /// resolved against `base_dir` when given); the other kinds are built from their values.
    ///
    /// # Errors
    /// [`ScenarioError::Table`] when the CSV cannot be read or is malformed.
    pub fn build(&self, base_dir: Option<&Path>) -> Result<Reference, ScenarioError> {
        Ok(match self {
            Self::Constant { position_m } => Reference::Constant {
                position_m: *position_m,
            },
            Self::Step {
                time_s,
                initial_m,
                height_m,
            } => Reference::Step {
                time_s: *time_s,
                initial_m: *initial_m,
                height_m: *height_m,
            },
            Self::SmoothStep {
                start_s,
                duration_s,
                initial_m,
                height_m,
            } => Reference::SmoothStep {
                start_s: *start_s,
                duration_s: *duration_s,
                initial_m: *initial_m,
                height_m: *height_m,
            },
            Self::Sinusoid {
                offset_m,
                amplitude_m,
                frequency_hz,
                phase_rad,
            } => Reference::Sinusoid {
                offset_m: *offset_m,
                amplitude_m: *amplitude_m,
                frequency_hz: *frequency_hz,
                phase_rad: *phase_rad,
            },
            Self::Csv { .. } => {
                let full = self.csv_path(base_dir).unwrap_or_default();
                let file = vscpid_output::input::open(&full, Limit::TABLE, "CSV reference")
                    .map_err(|source| ScenarioError::File {
                        key: "reference.path",
                        source,
                    })?;
                let table = TableReference::from_csv_reader(file).map_err(|source| {
                    ScenarioError::Table {
                        path: full.display().to_string(),
                        source,
                    }
                })?;
                Reference::Table(table)
            }
        })
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn num_diff(r: &Reference, t: f64) -> [f64; 3] {
        let h = 1e-5;
        let (a, b) = (r.sample(t - h), r.sample(t + h));
        [
            (b.position_m - a.position_m) / (2.0 * h),
            (b.velocity_m_s - a.velocity_m_s) / (2.0 * h),
            (b.acceleration_m_s2 - a.acceleration_m_s2) / (2.0 * h),
        ]
    }

    #[test]
    fn sinusoid_derivatives_are_analytic() {
        let r = Reference::Sinusoid {
            offset_m: 0.1,
            amplitude_m: 0.05,
            frequency_hz: 1.0,
            phase_rad: 0.3,
        };
        let s = r.sample(0.0);
        let w = 2.0 * PI;
        assert!((s.position_m - (0.1 + 0.05 * 0.3f64.sin())).abs() < 1e-15);
        assert!((s.velocity_m_s - 0.05 * w * 0.3f64.cos()).abs() < 1e-15);
        assert!((s.jerk_m_s3 + 0.05 * w.powi(3) * 0.3f64.cos()).abs() < 1e-12);
        let d = num_diff(&r, 0.37);
        let s = r.sample(0.37);
        assert!((d[0] - s.velocity_m_s).abs() < 1e-6);
        assert!((d[1] - s.acceleration_m_s2).abs() < 1e-5);
        assert!((d[2] - s.jerk_m_s3).abs() < 1e-3);
    }

    #[test]
    fn smooth_step_ends_and_derivatives() {
        let r = Reference::SmoothStep {
            start_s: 0.5,
            duration_s: 0.4,
            initial_m: 0.01,
            height_m: 0.02,
        };
        assert_eq!(r.sample(0.5).position_m, 0.01);
        assert_eq!(r.sample(0.9).position_m, 0.03);
        // Midpoint: half the height, peak velocity 15/8 H/T, zero acceleration.
        let m = r.sample(0.7);
        assert!((m.position_m - 0.02).abs() < 1e-15);
        assert!((m.velocity_m_s - 15.0 / 8.0 * 0.02 / 0.4).abs() < 1e-14);
        assert!(m.acceleration_m_s2.abs() < 1e-12);
        let d = num_diff(&r, 0.61);
        let s = r.sample(0.61);
        assert!((d[0] - s.velocity_m_s).abs() < 1e-8);
        assert!((d[1] - s.acceleration_m_s2).abs() < 1e-6);
        assert!((d[2] - s.jerk_m_s3).abs() < 1e-4);
    }

    #[test]
    fn step_is_inclusive_at_its_time() {
        let r = Reference::Step {
            time_s: 0.1,
            initial_m: 0.0,
            height_m: 0.02,
        };
        assert_eq!(r.sample(0.0999).position_m, 0.0);
        assert_eq!(r.sample(0.1).position_m, 0.02);
        assert_eq!(r.step_info(), Some((0.1, 0.0, 0.02)));
    }

    #[test]
    fn spline_is_exact_for_a_line_and_close_for_a_sine() {
        let t: Vec<f64> = (0..11).map(|k| k as f64 * 0.1).collect();
        let y: Vec<f64> = t.iter().map(|t| 0.01 + 0.2 * t).collect();
        let s = TableReference::try_new(t, y).unwrap();
        let v = s.sample(0.437);
        assert!((v.position_m - (0.01 + 0.2 * 0.437)).abs() < 1e-15);
        assert!((v.velocity_m_s - 0.2).abs() < 1e-13 && v.acceleration_m_s2.abs() < 1e-11);
        let t: Vec<f64> = (0..=200).map(|k| k as f64 * 0.01).collect();
        let y: Vec<f64> = t.iter().map(|t| (2.0 * PI * t).sin()).collect();
        let s = TableReference::try_new(t, y).unwrap();
        let v = s.sample(1.234);
        let w = 2.0 * PI;
        assert!((v.position_m - (w * 1.234).sin()).abs() < 1e-6);
        assert!((v.velocity_m_s - w * (w * 1.234).cos()).abs() < 1e-3);
        assert!((v.acceleration_m_s2 + w * w * (w * 1.234).sin()).abs() < 2e-2);
        // Held outside the table.
        assert_eq!(
            s.sample(5.0),
            ReferenceSample::at_rest(s.sample(2.0).position_m)
        );
    }

    #[test]
    fn table_errors() {
        assert_eq!(
            TableReference::try_new(vec![0.0], vec![0.0]),
            Err(TableError::TooShort(1))
        );
        assert!(matches!(
            TableReference::try_new(vec![0.0, 0.0], vec![0.0, 1.0]),
            Err(TableError::NotIncreasing { row: 2, .. })
        ));
        let csv = "time_s,position_m\n0,0\n0.5,x\n";
        assert!(matches!(
            TableReference::from_csv_reader(csv.as_bytes()),
            Err(TableError::Csv(_))
        ));
        assert_eq!(
            TableReference::try_new(vec![0.0, 1.0, 2.0], vec![0.0, 1.0]),
            Err(TableError::LengthMismatch {
                time_rows: 3,
                position_rows: 2
            })
        );
        // Finite, increasing, but 1e-300 s apart: the slope (1e300) is finite, the jerk is not.
        assert_eq!(
            TableReference::try_new(vec![0.0, 1e-300, 1.0], vec![0.0, 1.0, 0.0]),
            Err(TableError::IllConditioned { row: 1 })
        );
        let e = TableReference::try_new(vec![0.0, 5e-324], vec![0.0, 1.0]).unwrap_err();
        assert_eq!(e, TableError::IllConditioned { row: 1 });
        assert!(e.to_string().contains("row 1"));
        let csv = "t,y\n0,0\n1,1\n";
        assert!(TableReference::from_csv_reader(csv.as_bytes()).is_err());
        let csv = "time_s,position_m\n0,0\n1,0.01\n2,0\n";
        assert_eq!(
            TableReference::from_csv_reader(csv.as_bytes())
                .unwrap()
                .len(),
            3
        );
    }
}
