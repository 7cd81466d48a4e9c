//! Summary of a study, computed from `runs.csv` alone (read in index order), so a whole run and
//! a merge of its shards give byte-identical summaries.
//!
//! A failed run (classified by `vscpid_sim::outcome`: non-finite state, integrator error,
//! controller fault, or left its position bound) has no metric values: it never enters a mean,
//! a percentile, a worst case or a paired test as a number, loses every win count it is in, and
//! is counted per controller and reason ([`FailureCounts`]).

use std::collections::BTreeMap;
use std::fmt::Write as _;
use std::path::Path;

use vscpid_output::escape::markdown as md;
use vscpid_sim::outcome::{parse_reason, FailureReason};

use crate::manifest::Manifest;
use crate::runs::read_runs;
use crate::stats::{self, Wilcoxon, WinCount};
use crate::StudyError;

/// Distribution of one metric of one controller over the successful runs.
#[derive(Clone, Debug, PartialEq)]
pub struct MetricStats {
    /// Controller.
    pub controller: String,
    /// Metric.
    pub metric: String,
    /// Runs that produced a value.
    pub ok: u64,
    /// Runs that failed (no value).
    pub failed: u64,
    /// Mean.
    pub mean: f64,
    /// Sample standard deviation.
    pub std: f64,
    /// 5th percentile (type 7).
    pub p05: f64,
    /// Median.
    pub p50: f64,
    /// 95th percentile.
    pub p95: f64,
    /// Largest value (the worst case: every metric is smaller-is-better).
    pub worst: f64,
    /// Run index of the worst case (the first one on ties).
    pub worst_index: Option<u64>,
}

/// Paired comparison of two controllers on one metric.
#[derive(Clone, Debug, PartialEq)]
pub struct PairStats {
    /// Metric.
    pub metric: String,
    /// First controller.
    pub a: String,
    /// Second controller.
    pub b: String,
    /// Wins/ties/losses of `a` (a failure loses).
    pub wins: WinCount,
    /// Median of `a − b` over runs where both succeeded.
    pub median_diff: f64,
    /// Wilcoxon signed-rank test of `a − b` over runs where both succeeded.
    pub wilcoxon: Wilcoxon,
}

/// The failed runs of one controller, by reason.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct FailureCounts {
    /// Runs per [`FailureReason`], in [`FailureReason::ALL`] order.
    pub by_reason: [u64; 4],
    /// Runs that failed for another reason (e.g. a metric undefined for the scenario).
    pub other: u64,
    /// The messages of the `other` runs and how many runs gave each (at most
    /// [`FailureCounts::MAX_MESSAGES`] distinct messages are kept; the rest count in `other`
    /// only).
    pub other_messages: BTreeMap<String, u64>,
}

impl FailureCounts {
    /// Distinct `other` messages kept.
    pub const MAX_MESSAGES: usize = 16;

    /// Counts the `<controller>.error` cells of a controller's runs (empty = the run completed).
    pub fn count<'a>(errors: impl IntoIterator<Item = &'a str>) -> Self {
        let mut c = Self::default();
        for e in errors.into_iter().filter(|e| !e.is_empty()) {
            match parse_reason(e) {
                Some(r) => {
                    let i = FailureReason::ALL
                        .iter()
                        .position(|x| *x == r)
                        .unwrap_or_default();
                    c.by_reason[i] += 1;
                }
                None => {
                    c.other += 1;
                    let known = c.other_messages.len();
                    match c.other_messages.get_mut(e) {
                        Some(n) => *n += 1,
                        None if known < Self::MAX_MESSAGES => {
                            c.other_messages.insert(e.to_string(), 1);
                        }
                        None => {}
                    }
                }
            }
        }
        c
    }

    /// Failed runs in all.
    pub fn total(&self) -> u64 {
        self.by_reason.iter().sum::<u64>() + self.other
    }

    /// `reason: count` for every reason with runs, e.g. `left_position_bound: 4`.
    pub fn describe(&self) -> String {
        let mut parts: Vec<String> = FailureReason::ALL
            .iter()
            .zip(self.by_reason)
            .filter(|(_, n)| *n > 0)
            .map(|(r, n)| format!("{r}: {n}"))
            .collect();
        if self.other > 0 {
            // The most frequent messages first (ties in message order), at most three.
            let mut msgs: Vec<(&String, &u64)> = self.other_messages.iter().collect();
            msgs.sort_by(|a, b| b.1.cmp(a.1));
            let shown: Vec<String> = msgs
                .iter()
                .take(3)
                .map(|(m, n)| format!("{n}× {m}"))
                .collect();
            let listed: u64 = msgs.iter().take(3).map(|(_, n)| **n).sum();
            let rest = self.other - listed;
            let mut why = shown.join("; ");
            if rest > 0 {
                if !why.is_empty() {
                    why.push_str("; ");
                }
                why.push_str(&format!("{rest}× other messages (see runs.csv)"));
            }
            parts.push(format!("other: {} ({why})", self.other));
        }
        parts.join(", ")
    }

    /// The `summary.csv` column names of the counts.
    pub fn columns() -> Vec<String> {
        let mut c: Vec<String> = FailureReason::ALL
            .iter()
            .map(|r| format!("failed_{r}"))
            .collect();
        c.push("failed_other".into());
        c
    }
}

/// Everything `summary.csv`, `pairwise.csv`, `summary.md` and the plots show.
#[derive(Clone, Debug, PartialEq)]
pub struct Summary {
    /// Runs in the study (or shard).
    pub runs: u64,
    /// First run index.
    pub first_index: u64,
    /// Controllers.
    pub controllers: Vec<String>,
    /// Metrics.
    pub metrics: Vec<String>,
    /// Per controller and metric (controller-major).
    pub stats: Vec<MetricStats>,
    /// Per metric and unordered controller pair (`a` before `b` in controller order).
    pub pairs: Vec<PairStats>,
    /// Sorted successful values per controller and metric (same order as `stats`), for plots.
    pub sorted_values: Vec<Vec<f64>>,
    /// Failed runs per controller (controller order), by reason.
    pub failures: Vec<FailureCounts>,
}

impl Summary {
    /// Reads `runs.csv` of a folder described by `manifest` and computes the summary.
    pub fn from_runs_file(
        path: &Path,
        manifest: &Manifest,
        header: &[String],
    ) -> Result<Self, StudyError> {
        let file = crate::output::open_runs(path)?;
        let nc = manifest.controllers.len();
        let nm = manifest.metrics.len();
        // Column of each (controller, metric).
        let mut cols = Vec::with_capacity(nc * nm);
        for c in &manifest.controllers {
            for m in &manifest.metrics {
                let name = format!("{c}.{m}");
                let col =
                    header
                        .iter()
                        .position(|h| *h == name)
                        .ok_or_else(|| StudyError::Runs {
                            path: path.to_path_buf(),
                            line: 1,
                            message: format!("no column {name}"),
                        })?;
                cols.push(col);
            }
        }
        // Column of each controller's error.
        let error_cols = manifest
            .controllers
            .iter()
            .map(|c| {
                let name = format!("{c}.error");
                header
                    .iter()
                    .position(|h| *h == name)
                    .ok_or_else(|| StudyError::Runs {
                        path: path.to_path_buf(),
                        line: 1,
                        message: format!("no column {name}"),
                    })
            })
            .collect::<Result<Vec<_>, _>>()?;
        let mut values: Vec<Vec<f64>> = vec![Vec::new(); nc * nm];
        let mut errors: Vec<Vec<String>> = vec![Vec::new(); nc];
        read_runs(
            std::io::BufReader::new(file),
            path,
            header,
            manifest.first_index,
            manifest.end_index,
            |idx, rec| {
                for (k, &col) in cols.iter().enumerate() {
                    let s = rec.get(col).unwrap_or("");
                    let v: f64 = s.parse().map_err(|_| StudyError::Runs {
                        path: path.to_path_buf(),
                        // The record's own line; else its place after the header.
                        line: rec
                            .position()
                            .map_or(idx - manifest.first_index + 2, csv::Position::line),
                        message: format!(
                            "column {} ({}) holds {s:?}, not a number",
                            col + 1,
                            header[col]
                        ),
                    })?;
                    values[k].push(v);
                }
                for (ci, &col) in error_cols.iter().enumerate() {
                    errors[ci].push(rec.get(col).unwrap_or("").to_string());
                }
                Ok(())
            },
        )?;
        Ok(Self::compute(manifest, &values, &errors))
    }

    /// The summary of `values[c·metrics + m]` (one value per run in index order, `NaN` = failed)
    /// and `errors[c]` (each run's error cell, empty when it completed).
    pub fn compute(manifest: &Manifest, values: &[Vec<f64>], errors: &[Vec<String>]) -> Self {
        let nm = manifest.metrics.len();
        let first = manifest.first_index;
        let runs = manifest.end_index - manifest.first_index;
        let mut stats_v = Vec::new();
        let mut sorted_values = Vec::new();
        for (ci, c) in manifest.controllers.iter().enumerate() {
            for (mi, m) in manifest.metrics.iter().enumerate() {
                let col = &values[ci * nm + mi];
                let ok: Vec<f64> = col.iter().copied().filter(|v| !v.is_nan()).collect();
                let s = stats::sorted(&ok);
                let mut worst_index = None;
                let mut worst = f64::NAN;
                for (i, &v) in col.iter().enumerate() {
                    if !v.is_nan() && (worst_index.is_none() || v > worst) {
                        worst = v;
                        worst_index = Some(first + i as u64);
                    }
                }
                stats_v.push(MetricStats {
                    controller: c.clone(),
                    metric: m.clone(),
                    ok: ok.len() as u64,
                    failed: (col.len() - ok.len()) as u64,
                    mean: stats::mean(&ok),
                    std: stats::std_dev(&ok),
                    p05: stats::percentile_sorted(&s, 5.0),
                    p50: stats::percentile_sorted(&s, 50.0),
                    p95: stats::percentile_sorted(&s, 95.0),
                    worst,
                    worst_index,
                });
                sorted_values.push(s);
            }
        }
        let mut pairs = Vec::new();
        let nc = manifest.controllers.len();
        for (mi, m) in manifest.metrics.iter().enumerate() {
            for a in 0..nc {
                for b in a + 1..nc {
                    let va = &values[a * nm + mi];
                    let vb = &values[b * nm + mi];
                    let diffs: Vec<f64> = va
                        .iter()
                        .zip(vb)
                        .filter(|(x, y)| !x.is_nan() && !y.is_nan())
                        .map(|(x, y)| x - y)
                        .collect();
                    pairs.push(PairStats {
                        metric: m.clone(),
                        a: manifest.controllers[a].clone(),
                        b: manifest.controllers[b].clone(),
                        wins: WinCount::count(va, vb),
                        median_diff: stats::percentile_sorted(&stats::sorted(&diffs), 50.0),
                        wilcoxon: stats::wilcoxon_signed_rank(&diffs),
                    });
                }
            }
        }
        let failures = (0..nc)
            .map(|ci| {
                FailureCounts::count(errors.get(ci).into_iter().flatten().map(String::as_str))
            })
            .collect();
        Self {
            runs,
            first_index: first,
            controllers: manifest.controllers.clone(),
            metrics: manifest.metrics.clone(),
            stats: stats_v,
            pairs,
            sorted_values,
            failures,
        }
    }

    /// Whether the study had runs and every controller failed on every one of them (no metric
    /// value at all).
    pub fn no_valid_run(&self) -> bool {
        self.runs > 0 && self.failures.iter().all(|f| f.total() == self.runs)
    }

    /// [`StudyError::NoValidRun`] when [`Summary::no_valid_run`], naming every controller's
    /// reasons with their counts.
    pub fn require_a_valid_run(&self) -> Result<(), StudyError> {
        if !self.no_valid_run() {
            return Ok(());
        }
        let reasons = self
            .controllers
            .iter()
            .zip(&self.failures)
            .map(|(c, f)| format!("{c}: {}", f.describe()))
            .collect::<Vec<_>>()
            .join("; ");
        Err(StudyError::NoValidRun {
            runs: self.runs,
            reasons,
        })
    }

    /// The failed runs of `controller`.
    pub fn failures_of(&self, controller: &str) -> FailureCounts {
        self.controllers
            .iter()
            .position(|c| c == controller)
            .and_then(|i| self.failures.get(i).cloned())
            .unwrap_or_default()
    }

    /// One line per controller with failed runs: `VSPID: 4 of 4 runs failed (left_position_bound:
    /// 4)`; empty when none failed.
    pub fn failure_lines(&self) -> Vec<String> {
        self.controllers
            .iter()
            .zip(&self.failures)
            .filter(|(_, f)| f.total() > 0)
            .map(|(c, f)| {
                format!(
                    "{c}: {} of {} runs failed ({}); their metrics enter no statistic",
                    f.total(),
                    self.runs,
                    f.describe()
                )
            })
            .collect()
    }

    /// `summary.csv`.
    pub fn to_csv(&self) -> String {
        let mut s =
            String::from("controller,metric,runs,failed,mean,std,p05,p50,p95,worst,worst_index");
        for c in FailureCounts::columns() {
            s.push(',');
            s.push_str(&c);
        }
        s.push('\n');
        for m in &self.stats {
            let f = self.failures_of(&m.controller);
            let _ = write!(
                s,
                "{},{},{},{},{},{},{},{},{},{},{}",
                m.controller,
                m.metric,
                m.ok + m.failed,
                m.failed,
                m.mean,
                m.std,
                m.p05,
                m.p50,
                m.p95,
                m.worst,
                m.worst_index.map_or(String::new(), |i| i.to_string())
            );
            for n in f.by_reason.iter().chain([&f.other]) {
                let _ = write!(s, ",{n}");
            }
            s.push('\n');
        }
        s
    }

    /// `pairwise.csv`.
    pub fn pairwise_csv(&self) -> String {
        let mut s = String::from(
            "metric,a,b,a_wins,ties,b_wins,a_win_rate,median_a_minus_b,wilcoxon_n,w_plus,w_minus,z,p_value\n",
        );
        for p in &self.pairs {
            let _ = writeln!(
                s,
                "{},{},{},{},{},{},{},{},{},{},{},{},{}",
                p.metric,
                p.a,
                p.b,
                p.wins.a_wins,
                p.wins.ties,
                p.wins.b_wins,
                p.wins.win_rate(),
                p.median_diff,
                p.wilcoxon.n,
                p.wilcoxon.w_plus,
                p.wilcoxon.w_minus,
                p.wilcoxon.z,
                p.wilcoxon.p_value
            );
        }
        s
    }

    /// The statistics tables as Markdown (no title), for `summary.md` and the reproduction report.
    pub fn markdown_tables(&self) -> String {
        let mut s = String::new();
        let failed = self.failure_lines();
        if !failed.is_empty() {
            s.push_str("**Failed runs** (a failed run enters no mean, percentile or test and loses every comparison):\n\n");
            for l in failed {
                let _ = writeln!(s, "- {}", md(&l));
            }
            s.push('\n');
        }
        for m in &self.metrics {
            let _ = writeln!(
                s,
                "**{m}** [{}] over {} runs (smaller is better)\n",
                metric_unit(m),
                self.runs
            );
            s.push_str("| controller | mean | std | p5 | p50 | p95 | worst (run) | failed |\n");
            s.push_str("|---|---:|---:|---:|---:|---:|---:|---:|\n");
            for st in self.stats.iter().filter(|x| &x.metric == m) {
                let _ = writeln!(
                    s,
                    "| {} | {} | {} | {} | {} | {} | {} ({}) | {} |",
                    md(&st.controller),
                    g(st.mean),
                    g(st.std),
                    g(st.p05),
                    g(st.p50),
                    g(st.p95),
                    g(st.worst),
                    st.worst_index.map_or("-".into(), |i| i.to_string()),
                    st.failed
                );
            }
            s.push('\n');
            if self.controllers.len() > 1 {
                s.push_str("| a vs b | a wins | ties | b wins | a win rate | median(a − b) | Wilcoxon p |\n");
                s.push_str("|---|---:|---:|---:|---:|---:|---:|\n");
                for p in self.pairs.iter().filter(|p| &p.metric == m) {
                    let _ = writeln!(
                        s,
                        "| {} vs {} | {} | {} | {} | {:.3} | {} | {} |",
                        md(&p.a),
                        md(&p.b),
                        p.wins.a_wins,
                        p.wins.ties,
                        p.wins.b_wins,
                        p.wins.win_rate(),
                        g(p.median_diff),
                        pval(p.wilcoxon.p_value)
                    );
                }
                s.push('\n');
            }
        }
        s
    }

    /// `summary.md`; `scenario_name` is the scenario's `name` (the hash alone when `None`).
    pub fn to_markdown(
        &self,
        title: &str,
        manifest: &Manifest,
        scenario_name: Option<&str>,
    ) -> String {
        let mut s = String::new();
        let _ = writeln!(s, "# {}\n", md(title));
        let scenario = match scenario_name {
            Some(name) => format!(
                "Scenario \"{}\" (hash {})",
                md(name),
                manifest.scenario_hash
            ),
            None => format!("Scenario hash {}", manifest.scenario_hash),
        };
        let _ = writeln!(
            s,
            "{scenario}, seed {}, runs {}..{} of {} (shard {}). Every controller ran on the same samples; \
             percentiles are type 7 (linear interpolation), the paired test is Wilcoxon's signed-rank test \
             (normal approximation, tie and continuity corrections, two-sided) on runs where both succeeded; \
             a failed run loses its comparisons. Values are in the unit beside each metric's name.\n",
            manifest.seed,
            manifest.first_index,
            manifest.end_index,
            manifest.runs,
            manifest.shard
        );
        s.push_str(&self.markdown_tables());
        for m in &self.metrics {
            let _ = writeln!(s, "![ECDF of {m}](ecdf-{}.svg)\n", file_stem(m));
        }
        s
    }
}

/// The unit of a study metric by name ([`crate::sim::MetricKind::unit`]); "-" for a name the
/// study does not know (a hand-edited `study.toml`).
pub fn metric_unit(metric: &str) -> &'static str {
    crate::sim::MetricKind::ALL
        .iter()
        .find(|(_, n)| *n == metric)
        .map_or("-", |(k, _)| k.unit())
}

/// A metric name made safe for a file name.
pub fn file_stem(metric: &str) -> String {
    metric
        .chars()
        .map(|c| {
            if c.is_ascii_alphanumeric() || c == '-' || c == '_' {
                c
            } else {
                '_'
            }
        })
        .collect()
}

/// Four significant digits.
pub fn g(x: f64) -> String {
    if x.is_nan() {
        "-".into()
    } else if x == 0.0 || (1e-3..1e4).contains(&x.abs()) {
        let digits = (3 - x.abs().log10().floor().max(-3.0) as i32).clamp(0, 6) as usize;
        if x == 0.0 {
            "0".into()
        } else {
            format!("{x:.digits$}")
        }
    } else {
        format!("{x:.3e}")
    }
}

/// A p-value for tables.
pub fn pval(p: f64) -> String {
    if p.is_nan() {
        "-".into()
    } else if p == 0.0 {
        // 2(1 − Φ(|z|)) underflows for |z| > 38.
        "< 1e-300".into()
    } else if p < 1e-4 {
        format!("{p:.1e}")
    } else {
        format!("{p:.4}")
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn manifest() -> Manifest {
        Manifest {
            format: crate::manifest::FORMAT.into(),
            scenario_hash: "0".into(),
            seed: 1,
            runs: 4,
            shard: "1/1".into(),
            first_index: 0,
            end_index: 4,
            controllers: vec!["a".into(), "b".into()],
            metrics: vec!["m".into()],
        }
    }

    #[test]
    fn hand_computed_summary() {
        let errors = vec![
            vec![String::new(); 4],
            vec![
                String::new(),
                "left_position_bound: diverged: |y| reached 1e16 m".to_string(),
                String::new(),
                String::new(),
            ],
        ];
        let s = Summary::compute(
            &manifest(),
            &[vec![1.0, 2.0, 3.0, 4.0], vec![2.0, f64::NAN, 1.0, 5.0]],
            &errors,
        );
        assert_eq!(s.failures[0].total(), 0);
        assert_eq!(s.failures[1].by_reason, [0, 0, 0, 1]);
        assert_eq!(
            s.failure_lines(),
            vec![
                "b: 1 of 4 runs failed (left_position_bound: 1); their metrics enter no statistic"
                    .to_string()
            ]
        );
        let a = &s.stats[0];
        assert_eq!(
            (a.ok, a.failed, a.mean, a.p50, a.worst, a.worst_index),
            (4, 0, 2.5, 2.5, 4.0, Some(3))
        );
        let b = &s.stats[1];
        assert_eq!(
            (b.ok, b.failed, b.worst, b.worst_index),
            (3, 1, 5.0, Some(3))
        );
        assert!((b.mean - 8.0 / 3.0).abs() < 1e-15);
        let p = &s.pairs[0];
        // a vs b: 1<2 win, NaN loss for b, 3>1 loss, 4<5 win.
        assert_eq!(
            p.wins,
            WinCount {
                a_wins: 3,
                ties: 0,
                b_wins: 1
            }
        );
        // Diffs over both-ok runs: −1, 2, −1 → median −1.
        assert_eq!(p.median_diff, -1.0);
        assert_eq!(p.wilcoxon.n, 3);
        let csv = s.to_csv();
        assert!(csv.lines().nth(1).unwrap().starts_with("a,m,4,0,2.5,"));
        assert!(csv.lines().next().unwrap().ends_with(
            ",failed_non_finite_state,failed_integrator_error,failed_controller_fault,\
             failed_left_position_bound,failed_other"
        ));
        assert!(csv.lines().nth(2).unwrap().ends_with(",0,0,0,1,0"), "{csv}");
        assert!(s.markdown_tables().contains("**Failed runs**"));
        assert!(s
            .to_markdown("t", &manifest(), None)
            .contains("| a vs b | 3 | 0 | 1 | 0.750 |"));
    }

    #[test]
    fn four_significant_digits() {
        assert_eq!(g(1.23456), "1.235");
        assert_eq!(g(123.456), "123.5");
        assert_eq!(g(0.0123456), "0.01235");
        assert_eq!(g(1.5e-7), "1.500e-7");
        assert_eq!(g(0.0), "0");
        assert_eq!(g(f64::NAN), "-");
    }
}
