//! Reference trajectories `x1d(t)` with their derivatives `x2d`, `x3d`, `x3d'` (eq. (4), (9)).
//!
//! Every reference is evaluated at the controller's sample instants by the runner; each returns
//! position, velocity, acceleration and jerk. Analytic derivatives are used wherever the signal
//! has them; the tabulated (CSV) reference is interpolated by a natural cubic spline (see
//! [`TableReference`]).

use std::f64::consts::PI;

use serde::{Deserialize, Serialize};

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
                let (s, c) = (w * t_s + phase_rad).sin_cos();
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

/// Why a table could not become a reference.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TableError {
    /// Fewer than two rows.
    #[error("the reference table needs at least 2 rows, got {0}")]
    TooShort(usize),
    /// A non-finite value.
    #[error("row {row}: {column} = {value} is not finite")]
    NonFinite {
        /// 1-based data row.
        row: usize,
        /// Column name.
        column: &'static str,
        /// The value.
        value: f64,
    },
    /// Times not strictly increasing.
    #[error("row {row}: time_s = {time_s} does not increase (allowed: strictly increasing)")]
    NotIncreasing {
        /// 1-based data row.
        row: usize,
        /// The offending time.
        time_s: f64,
    },
    /// A malformed CSV file.
    #[error("reading the reference CSV: {0}")]
    Csv(String),
}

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
        let n = time_s.len().min(position_m.len());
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
        Ok(Self {
            time_s: t.to_vec(),
            position_m: y.to_vec(),
            second: m,
        })
    }

    /// Reads a CSV with a header row `time_s,position_m` (extra columns are an error).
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
            return Err(TableError::Csv(format!(
                "expected the header `time_s,position_m`, got `{}`",
                names.join(",")
            )));
        }
        let (mut t, mut y) = (Vec::new(), Vec::new());
        for (i, rec) in rdr.records().enumerate() {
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
        /// Step instant (s), `>= 0`.
        time_s: f64,
        /// Value before the step (m).
        initial_m: f64,
        /// Height (m).
        height_m: f64,
    },
    /// `kind = "smooth_step"` (quintic, minimum jerk).
    SmoothStep {
        /// Start (s), `>= 0`.
        start_s: f64,
        /// Duration (s), `> 0`.
        duration_s: f64,
        /// Value before (m).
        initial_m: f64,
        /// Height (m).
        height_m: f64,
    },
    /// `kind = "sinusoid"`: `offset + A sin(2πft + φ)`.
    Sinusoid {
        /// Offset (m).
        offset_m: f64,
        /// Amplitude (m).
        amplitude_m: f64,
        /// Frequency (Hz), `>= 0`.
        frequency_hz: f64,
        /// Phase (rad).
        phase_rad: f64,
    },
    /// `kind = "csv"`: a file with header `time_s,position_m`; a relative path is resolved
    /// against the scenario file's folder (or the working directory for a scenario from a string).
    Csv {
        /// Path of the CSV file.
        path: String,
    },
}
