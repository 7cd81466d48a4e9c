//! The `[montecarlo]` section of a scenario file: which parameters are uncertain, how they are
//! distributed, and which load steps are drawn.
//!
//! The section lives in the same TOML file as the scenario. [`split_scenario`] takes it out, so
//! the simulator's own (`deny_unknown_fields`) scenario parser never sees it.

use serde::{Deserialize, Serialize};
use vscpid_plant::ScalingFactor;

use crate::StudyError;

/// A one-dimensional distribution. Written in TOML as an inline table tagged by `distribution`:
///
/// ```toml
/// mass = { distribution = "uniform", low = 0.5, high = 1.5 }
/// bulk_modulus = { distribution = "normal", mean = 1.0, std = 0.1, low = 0.8, high = 1.2 }
/// leakage = { distribution = "log_normal", median = 1.0, sigma = 0.5 }
/// time_s = { distribution = "fixed", value = 1.0 }
/// ```
///
/// `low`/`high` on `normal` and `log_normal` truncate the distribution (the draw is conditioned
/// on lying in `[low, high]`, by inverse-CDF sampling, so no draw is ever rejected).
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(tag = "distribution", rename_all = "snake_case", deny_unknown_fields)]
pub enum Distribution {
    /// Always `value`.
    Fixed {
        /// The value.
        value: f64,
    },
    /// Uniform on `[low, high]`.
    Uniform {
        /// Lower bound.
        low: f64,
        /// Upper bound, `>= low`.
        high: f64,
    },
    /// Normal `N(mean, std²)`, optionally truncated to `[low, high]`.
    Normal {
        /// Mean of the untruncated distribution.
        mean: f64,
        /// Standard deviation of the untruncated distribution, `>= 0`.
        std: f64,
        /// Optional lower truncation bound.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        low: Option<f64>,
        /// Optional upper truncation bound.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        high: Option<f64>,
    },
    /// Log-normal: `ln x ~ N(ln median, sigma²)`, optionally truncated to `[low, high]`.
    LogNormal {
        /// Median `exp(μ)`, `> 0`.
        median: f64,
        /// Standard deviation of `ln x`, `>= 0`.
        sigma: f64,
        /// Optional lower truncation bound (`> 0`).
        #[serde(default, skip_serializing_if = "Option::is_none")]
        low: Option<f64>,
        /// Optional upper truncation bound.
        #[serde(default, skip_serializing_if = "Option::is_none")]
        high: Option<f64>,
    },
}

/// Where a quantity's draws must lie.
#[derive(Clone, Copy, Debug)]
enum Support {
    /// `(0, ∞)`: multiplicative factors.
    Positive,
    /// `[0, ∞)`: times.
    NonNegative,
    /// `[lo, hi]`.
    Closed(f64, f64),
}

impl Support {
    fn describe(self) -> String {
        match self {
            Support::Positive => "draws must be > 0".into(),
            Support::NonNegative => "draws must be >= 0".into(),
            Support::Closed(a, b) => format!("draws must lie in [{a}, {b}]"),
        }
    }
    fn contains_interval(self, lo: f64, hi: f64) -> bool {
        match self {
            Support::Positive => lo > 0.0,
            Support::NonNegative => lo >= 0.0,
            Support::Closed(a, b) => lo >= a && hi <= b,
        }
    }
}

fn finite(field: &str, key: &str, v: f64) -> Result<(), StudyError> {
    if v.is_finite() {
        Ok(())
    } else {
        Err(StudyError::invalid(
            format!("{field}.{key}"),
            v,
            "must be a finite number",
        ))
    }
}

impl Distribution {
    /// The smallest interval holding every draw.
    pub fn range(&self) -> (f64, f64) {
        match *self {
            Distribution::Fixed { value } => (value, value),
            Distribution::Uniform { low, high } => (low, high),
            Distribution::Normal {
                std,
                mean,
                low,
                high,
            } => {
                if std == 0.0 {
                    (mean, mean)
                } else {
                    (
                        low.unwrap_or(f64::NEG_INFINITY),
                        high.unwrap_or(f64::INFINITY),
                    )
                }
            }
            Distribution::LogNormal {
                median,
                sigma,
                low,
                high,
            } => {
                if sigma == 0.0 {
                    (median, median)
                } else {
                    (
                        low.unwrap_or(f64::MIN_POSITIVE),
                        high.unwrap_or(f64::INFINITY),
                    )
                }
            }
        }
    }

    /// Checks the parameters; `field` is the dotted key used in error messages.
    fn validate(&self, field: &str, support: Support) -> Result<(), StudyError> {
        let bounds = |low: Option<f64>, high: Option<f64>| -> Result<(), StudyError> {
            if let Some(l) = low {
                finite(field, "low", l)?;
            }
            if let Some(h) = high {
                finite(field, "high", h)?;
            }
            if let (Some(l), Some(h)) = (low, high) {
                if l > h {
                    return Err(StudyError::invalid(
                        format!("{field}.low"),
                        l,
                        format!("must be <= `high` = {h} (the bounds are reversed)"),
                    ));
                }
            }
            Ok(())
        };
        match *self {
            Distribution::Fixed { value } => finite(field, "value", value)?,
            Distribution::Uniform { low, high } => {
                finite(field, "low", low)?;
                finite(field, "high", high)?;
                bounds(Some(low), Some(high))?;
            }
            Distribution::Normal {
                mean,
                std,
                low,
                high,
            } => {
                finite(field, "mean", mean)?;
                finite(field, "std", std)?;
                if std < 0.0 {
                    return Err(StudyError::invalid(
                        format!("{field}.std"),
                        std,
                        "must be >= 0 (a standard deviation)",
                    ));
                }
                bounds(low, high)?;
                if std == 0.0 && (low.is_some_and(|l| mean < l) || high.is_some_and(|h| mean > h)) {
                    return Err(StudyError::invalid(
                        format!("{field}.mean"),
                        mean,
                        "with std = 0 the mean must lie in [low, high]",
                    ));
                }
            }
            Distribution::LogNormal {
                median,
                sigma,
                low,
                high,
            } => {
                finite(field, "median", median)?;
                finite(field, "sigma", sigma)?;
                if median <= 0.0 {
                    return Err(StudyError::invalid(
                        format!("{field}.median"),
                        median,
                        "must be > 0",
                    ));
                }
                if sigma < 0.0 {
                    return Err(StudyError::invalid(
                        format!("{field}.sigma"),
                        sigma,
                        "must be >= 0 (the standard deviation of ln x)",
                    ));
                }
                if let Some(l) = low {
                    if l <= 0.0 {
                        return Err(StudyError::invalid(
                            format!("{field}.low"),
                            l,
                            "must be > 0 for a log-normal",
                        ));
                    }
                }
                bounds(low, high)?;
                if sigma == 0.0
                    && (low.is_some_and(|l| median < l) || high.is_some_and(|h| median > h))
                {
                    return Err(StudyError::invalid(
                        format!("{field}.median"),
                        median,
                        "with sigma = 0 the median must lie in [low, high]",
                    ));
                }
            }
        }
        // The truncated normal/log-normal must keep some probability mass.
        if let Distribution::Normal {
            mean,
            std,
            low,
            high,
        } = *self
        {
            if std > 0.0 {
                let (pa, pb) = crate::normal::normal_mass(
                    low.map(|l| (l - mean) / std),
                    high.map(|h| (h - mean) / std),
                );
                if pb - pa <= 1e-12 {
                    return Err(StudyError::invalid(
                        format!("{field}.low/high"),
                        format!("[{:?}, {:?}]", low, high),
                        format!(
                            "the truncation interval holds no probability of N({mean}, {std}²)"
                        ),
                    ));
                }
            }
        }
        if let Distribution::LogNormal {
            median,
            sigma,
            low,
            high,
        } = *self
        {
            if sigma > 0.0 {
                let mu = median.ln();
                let (pa, pb) = crate::normal::normal_mass(
                    low.map(|l| (l.ln() - mu) / sigma),
                    high.map(|h| (h.ln() - mu) / sigma),
                );
                if pb - pa <= 1e-12 {
                    return Err(StudyError::invalid(
                        format!("{field}.low/high"),
                        format!("[{:?}, {:?}]", low, high),
                        "the truncation interval holds no probability of this log-normal",
                    ));
                }
            }
        }
        let (lo, hi) = self.range();
        if !support.contains_interval(lo, hi) {
            let hint = match (self, support) {
                (Distribution::Normal { .. }, Support::Positive | Support::NonNegative) => {
                    "; truncate the normal with a positive `low`"
                }
                (Distribution::Normal { .. }, Support::Closed(..)) => {
                    "; truncate the normal with `low` and `high`"
                }
                _ => "",
            };
            return Err(StudyError::invalid(
                field,
                format!("range [{lo}, {hi}]"),
                format!("{}{hint}", support.describe()),
            ));
        }
        Ok(())
    }
}

/// `[montecarlo.parameters]`: one optional distribution per `ParameterScaling` factor; a factor
/// left out stays at 1.0.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Parameters {
    /// Factor on `βe`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub bulk_modulus: Option<Distribution>,
    /// Factor on `ps`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub supply_pressure: Option<Distribution>,
    /// Factor on `M`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub mass: Option<Distribution>,
    /// Factor on `B`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub viscous_damping: Option<Distribution>,
    /// Factor on `K`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub stiffness: Option<Distribution>,
    /// Factor on the leakage coefficients.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub leakage: Option<Distribution>,
    /// Factor on the friction forces.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub coulomb_friction: Option<Distribution>,
}

impl Parameters {
    /// The distribution of `factor`, if it is uncertain.
    pub fn get(&self, factor: ScalingFactor) -> Option<&Distribution> {
        match factor {
            ScalingFactor::BulkModulus => self.bulk_modulus.as_ref(),
            ScalingFactor::SupplyPressure => self.supply_pressure.as_ref(),
            ScalingFactor::Mass => self.mass.as_ref(),
            ScalingFactor::ViscousDamping => self.viscous_damping.as_ref(),
            ScalingFactor::Stiffness => self.stiffness.as_ref(),
            ScalingFactor::Leakage => self.leakage.as_ref(),
            ScalingFactor::CoulombFriction => self.coulomb_friction.as_ref(),
        }
    }
}

/// `[montecarlo.load_step]`: a step of the external load force `FL` at `time_s`, of size
/// `force_fraction · ps·A1` (nominal supply pressure times cap-side area, the largest force the
/// cylinder can push) or `force_n` newtons. Exactly one of the two must be given. The step replaces
/// the scenario's own load disturbance.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct LoadStepSpec {
    /// Step size as a fraction of the nominal maximum force `ps·A1`, in `[-1, 1]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force_fraction: Option<Distribution>,
    /// Step size in newtons.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub force_n: Option<Distribution>,
    /// Time of the step in seconds, `>= 0`.
    pub time_s: Distribution,
}

/// The `[montecarlo]` section.
#[derive(Clone, Debug, Default, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct MonteCarloSpec {
    /// Default number of runs (the command line's `--runs` wins).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub runs: Option<u64>,
    /// Default seed (the command line's `--seed` wins).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub seed: Option<u64>,
    /// Controllers to compare, by display name (default: every controller of the scenario).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub controllers: Option<Vec<String>>,
    /// Metrics to record (default: `rmse`, `max_abs`, `iae`; see `docs/robustness.md`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub metrics: Option<Vec<String>>,
    /// Uncertain `ParameterScaling` factors.
    #[serde(default)]
    pub parameters: Parameters,
    /// Drawn load step, if any.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub load_step: Option<LoadStepSpec>,
}

impl MonteCarloSpec {
    /// Checks every distribution against its key's allowed range.
    pub fn validate(&self) -> Result<(), StudyError> {
        if self.runs == Some(0) {
            return Err(StudyError::invalid("montecarlo.runs", 0, "must be >= 1"));
        }
        for f in ScalingFactor::ALL {
            if let Some(d) = self.parameters.get(f) {
                d.validate(
                    &format!("montecarlo.parameters.{}", f.name()),
                    Support::Positive,
                )?;
            }
        }
        if let Some(ls) = &self.load_step {
            match (&ls.force_fraction, &ls.force_n) {
                (Some(d), None) => d.validate(
                    "montecarlo.load_step.force_fraction",
                    Support::Closed(-1.0, 1.0),
                )?,
                (None, Some(d)) => d.validate(
                    "montecarlo.load_step.force_n",
                    Support::Closed(f64::MIN, f64::MAX),
                )?,
                (Some(_), Some(_)) => {
                    return Err(StudyError::invalid(
                        "montecarlo.load_step",
                        "both `force_fraction` and `force_n`",
                        "give exactly one of `force_fraction` and `force_n`",
                    ))
                }
                (None, None) => {
                    return Err(StudyError::invalid(
                        "montecarlo.load_step",
                        "neither `force_fraction` nor `force_n`",
                        "give exactly one of `force_fraction` and `force_n`",
                    ))
                }
            }
            ls.time_s
                .validate("montecarlo.load_step.time_s", Support::NonNegative)?;
        }
        Ok(())
    }

    /// Parses and validates a `[montecarlo]` table.
    pub fn from_toml_value(value: toml::Value) -> Result<Self, StudyError> {
        let spec: MonteCarloSpec =
            value
                .try_into()
                .map_err(|e: toml::de::Error| StudyError::Parse {
                    what: "[montecarlo]".into(),
                    message: e.message().to_string(),
                })?;
        spec.validate()?;
        Ok(spec)
    }
}

/// A scenario file split into the simulator's part and the `[montecarlo]` section.
#[derive(Clone, Debug)]
pub struct SplitScenario {
    /// The scenario without `[montecarlo]`, for the simulator's parser.
    pub scenario: toml::Table,
    /// The parsed and validated `[montecarlo]` section, if present.
    pub montecarlo: Option<MonteCarloSpec>,
    /// Canonical text of the whole file (keys sorted, comments and layout dropped): what
    /// [`scenario_hash`] hashes and what a study stores as `scenario.toml`.
    pub canonical: String,
}

/// Parses a scenario file and takes its `[montecarlo]` section out.
pub fn split_scenario(text: &str, what: &str) -> Result<SplitScenario, StudyError> {
    let mut table: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| StudyError::Parse {
            what: what.to_string(),
            message: vscpid_sim::scenario::toml_error_line(text, &e),
        })?;
    let canonical = toml::to_string(&table).map_err(|e| StudyError::Parse {
        what: what.to_string(),
        message: e.to_string(),
    })?;
    let montecarlo = match table.remove("montecarlo") {
        Some(v) => Some(MonteCarloSpec::from_toml_value(v)?),
        None => None,
    };
    Ok(SplitScenario {
        scenario: table,
        montecarlo,
        canonical,
    })
}

/// 64-bit FNV-1a of `bytes`, as 16 hex digits: identifies the scenario of a study (not a
/// cryptographic hash; it guards against merging shards of different studies by mistake).
pub fn scenario_hash(bytes: &[u8]) -> String {
    let mut h: u64 = 0xcbf2_9ce4_8422_2325;
    for &b in bytes {
        h ^= u64::from(b);
        h = h.wrapping_mul(0x0000_0100_0000_01b3);
    }
    format!("{h:016x}")
}

#[cfg(test)]
mod tests {
    use super::*;

    fn parse(s: &str) -> Result<MonteCarloSpec, StudyError> {
        let v: toml::Value = toml::from_str::<toml::Table>(s).unwrap().into();
        MonteCarloSpec::from_toml_value(v)
    }

    fn invalid_field(e: StudyError) -> String {
        match e {
            StudyError::Invalid { field, .. } => field,
            other => panic!("expected Invalid, got {other:?}"),
        }
    }

    #[test]
    fn parses_every_distribution() {
        let s = parse(
            r#"
            runs = 10
            [parameters]
            bulk_modulus = { distribution = "uniform", low = 0.8, high = 1.2 }
            mass = { distribution = "normal", mean = 1.0, std = 0.2, low = 0.5, high = 1.5 }
            leakage = { distribution = "log_normal", median = 1.0, sigma = 0.5 }
            stiffness = { distribution = "fixed", value = 2.0 }
            [load_step]
            force_fraction = { distribution = "uniform", low = 0.0, high = 0.3 }
            time_s = { distribution = "fixed", value = 1.0 }
            "#,
        )
        .unwrap();
        assert_eq!(s.runs, Some(10));
        assert_eq!(
            s.parameters.mass,
            Some(Distribution::Normal {
                mean: 1.0,
                std: 0.2,
                low: Some(0.5),
                high: Some(1.5)
            })
        );
        assert!(s.parameters.supply_pressure.is_none());
    }

    #[test]
    fn negative_std_is_rejected_naming_the_field() {
        let e = parse(
            r#"[parameters]
            mass = { distribution = "normal", mean = 1.0, std = -0.1, low = 0.5 }"#,
        )
        .unwrap_err();
        let msg = e.to_string();
        assert!(msg.contains("montecarlo.parameters.mass.std"), "{msg}");
        assert!(msg.contains("-0.1") && msg.contains(">= 0"), "{msg}");
    }

    #[test]
    fn reversed_bounds_are_rejected() {
        let e = parse(
            r#"[parameters]
            bulk_modulus = { distribution = "uniform", low = 1.2, high = 0.8 }"#,
        )
        .unwrap_err();
        assert!(e.to_string().contains("reversed"), "{e}");
        assert_eq!(invalid_field(e), "montecarlo.parameters.bulk_modulus.low");
    }

    #[test]
    fn factor_draws_must_be_positive() {
        let e = parse(
            r#"[parameters]
            mass = { distribution = "uniform", low = -0.5, high = 1.5 }"#,
        )
        .unwrap_err();
        assert_eq!(invalid_field(e), "montecarlo.parameters.mass");
        // An untruncated normal can go negative.
        let e = parse(
            r#"[parameters]
            mass = { distribution = "normal", mean = 1.0, std = 0.1 }"#,
        )
        .unwrap_err();
        assert!(e.to_string().contains("positive `low`"), "{e}");
    }

    #[test]
    fn truncation_without_mass_is_rejected() {
        let e = parse(
            r#"[parameters]
            mass = { distribution = "normal", mean = 1.0, std = 0.01, low = 5.0, high = 6.0 }"#,
        )
        .unwrap_err();
        assert!(e.to_string().contains("no probability"), "{e}");
    }

    #[test]
    fn unknown_keys_and_typos_are_rejected() {
        assert!(matches!(
            parse("[parameters]\nmas = { distribution = \"fixed\", value = 1.0 }"),
            Err(StudyError::Parse { .. })
        ));
        assert!(matches!(
            parse("[parameters]\nmass = { distribution = \"uniform\", low = 1.0, hi = 2.0 }"),
            Err(StudyError::Parse { .. })
        ));
        assert!(matches!(
            parse("[parameters]\nmass = { distribution = \"cauchy\", value = 1.0 }"),
            Err(StudyError::Parse { .. })
        ));
    }

    #[test]
    fn load_step_needs_exactly_one_size() {
        let e = parse(
            r#"[load_step]
            time_s = { distribution = "fixed", value = 1.0 }"#,
        )
        .unwrap_err();
        assert_eq!(invalid_field(e), "montecarlo.load_step");
        let e = parse(
            r#"[load_step]
            force_fraction = { distribution = "uniform", low = 0.0, high = 1.5 }
            time_s = { distribution = "fixed", value = 1.0 }"#,
        )
        .unwrap_err();
        assert_eq!(invalid_field(e), "montecarlo.load_step.force_fraction");
        let e = parse(
            r#"[load_step]
            force_n = { distribution = "fixed", value = 100.0 }
            time_s = { distribution = "fixed", value = -1.0 }"#,
        )
        .unwrap_err();
        assert_eq!(invalid_field(e), "montecarlo.load_step.time_s");
    }

    #[test]
    fn split_removes_the_section_and_hash_ignores_layout() {
        let a = split_scenario("name = \"x\"\n[montecarlo]\nruns = 3\n", "a.toml").unwrap();
        assert!(!a.scenario.contains_key("montecarlo"));
        assert_eq!(a.montecarlo.unwrap().runs, Some(3));
        let b = split_scenario(
            "# comment\nname   =  \"x\"\n\n[montecarlo]\nruns=3",
            "b.toml",
        )
        .unwrap();
        assert_eq!(
            scenario_hash(a.canonical.as_bytes()),
            scenario_hash(b.canonical.as_bytes())
        );
        let c = split_scenario("name = \"y\"\n[montecarlo]\nruns = 3\n", "c.toml").unwrap();
        assert_ne!(
            scenario_hash(a.canonical.as_bytes()),
            scenario_hash(c.canonical.as_bytes())
        );
    }

    #[test]
    fn fnv1a_matches_reference_vectors() {
        // Published FNV-1a 64 test vectors.
        assert_eq!(scenario_hash(b""), "cbf29ce484222325");
        assert_eq!(scenario_hash(b"a"), "af63dc4c8601ec8c");
        assert_eq!(scenario_hash(b"foobar"), "85944171f73967e8");
    }
}
