//! The paper's six claims, each a function ([`claim1`] … [`claim6`]) with its rule as a
//! constant string that a report prints verbatim. A claim is a list of pairwise comparisons
//! ("checks"); it *holds* when every check passes, is *partly* true when some do, and *does not
//! hold* when none do (conventions in [`crate::verdict`]).
//!
//! ```
//! use vscpid_paper::claims::{all_claims, claim3};
//! use vscpid_paper::verdict::{ExperimentRuns, RunMetrics, RunResult, Verdict};
//!
//! let run = |settling_time_s: f64| RunResult::Ok(RunMetrics {
//!     rmse_m: 1e-3,
//!     settling_time_s,
//!     steady_state_error_m: 0.0,
//!     disturbance_peak_error_m: 1e-3,
//!     disturbance_recovery_time_s: 0.2,
//!     phase_lag: 5.0,
//!     reversal_roughness: 1.0,
//!     max_abs_error_extension_m: 1e-3,
//!     max_abs_error_retraction_m: 1e-3,
//! });
//! // PID never settles, VSPID fails, VSCPID settles at 0.3 s: claim 3 holds in part.
//! let stat = ExperimentRuns {
//!     pid: run(f64::INFINITY),
//!     vspid: RunResult::Failed("diverged".into()),
//!     vscpid: run(0.3),
//!     setpoint_height_m: 0.02,
//! };
//! let c = claim3(&stat);
//! assert_eq!(c.verdict, Verdict::Partly);
//! assert_eq!(c.checks.iter().filter(|c| c.passed).count(), 1);
//! assert_eq!(all_claims(&stat, &stat).len(), 6);
//! ```

use vscpid_output::suggest::short_num;

use crate::verdict::{
    better, show, Check, ClaimOutcome, ExperimentRuns, Law, RunMetrics, RunResult, Unit, Verdict,
};

/// Factors `(winner, loser)` of a plain comparison.
const ONE: (f64, f64) = (1.0, 1.0);

/// The comparisons of one claim, being built.
struct Builder<'a> {
    runs: &'a [&'a ExperimentRuns],
    checks: Vec<Check>,
}

impl<'a> Builder<'a> {
    fn new(runs: &'a [&'a ExperimentRuns]) -> Self {
        Self {
            runs,
            checks: Vec::new(),
        }
    }

    /// Adds "`wf` × `winner`'s metric < `lf` × `loser`'s" on experiment `exp` (index into
    /// `runs`).
    #[allow(clippy::too_many_arguments)]
    fn compare(
        &mut self,
        exp: usize,
        label: &str,
        metric: fn(&RunMetrics) -> f64,
        unit: Unit,
        winner: Law,
        loser: Law,
        (wf, lf): (f64, f64),
    ) {
        let a = self.runs[exp].get(winner).metrics().map(metric);
        let b = self.runs[exp].get(loser).metrics().map(metric);
        let passed = better(a.map(|x| x * wf), b.map(|x| x * lf), 1.0);
        let side = |f: f64, law: Law, v: Option<f64>| {
            if f == 1.0 {
                format!("{} {}", law.label(), show(v, unit))
            } else {
                format!("{f} × {} {}", law.label(), show(v, unit))
            }
        };
        let op = if passed { "<" } else { "is not below" };
        self.checks.push(Check {
            description: format!(
                "{label}: {} {op} {}",
                side(wf, winner, a),
                side(lf, loser, b)
            ),
            passed,
        });
    }

    fn finish(
        self,
        number: u8,
        title: &'static str,
        rule: &'static str,
        laws: &[Law],
    ) -> ClaimOutcome {
        let passed = self.checks.iter().filter(|c| c.passed).count();
        let mut notes = Vec::new();
        for runs in self.runs {
            for &law in laws {
                if let RunResult::Failed(why) = runs.get(law) {
                    let note = format!(
                        "{} diverged or faulted ({why}): it counts as losing every comparison",
                        law.label()
                    );
                    if !notes.contains(&note) {
                        notes.push(note);
                    }
                }
            }
        }
        ClaimOutcome {
            number,
            title,
            rule,
            verdict: Verdict::from_counts(passed, self.checks.len()),
            checks: self.checks,
            notes,
        }
    }
}

/// Rule of claim 1.
pub const RULE1: &str = "Static experiment. PID's disturbance peak |e| and its recovery time must \
both exceed those of VSPID and of VSCPID (4 comparisons). All 4 → holds; some → partly; none → \
does not hold.";

/// Claim 1: static disturbance rejection.
pub fn claim1(stat: &ExperimentRuns) -> ClaimOutcome {
    let runs = [stat];
    let mut b = Builder::new(&runs);
    for law in [Law::Vspid, Law::Vscpid] {
        b.compare(
            0,
            "static disturbance peak |e|",
            |m| m.disturbance_peak_error_m.abs(),
            Unit::Mm,
            law,
            Law::Pid,
            ONE,
        );
        b.compare(
            0,
            "static disturbance recovery time",
            |m| m.disturbance_recovery_time_s,
            Unit::S,
            law,
            Law::Pid,
            ONE,
        );
    }
    b.finish(
        1,
        "Static: PID is hit by the disturbance, VSPID and VSCPID reject it",
        RULE1,
        &Law::ALL,
    )
}

/// Rule of claim 2.
pub const RULE2: &str = "Static experiment. |sse(VSPID)| > 1 % of the set-point height, and \
|sse(VSPID)| > 2 × |sse(VSCPID)| (2 conditions). Both → holds; one → partly; none → does not \
hold. A failed VSPID run counts as keeping an error, a failed VSCPID run as losing.";

/// Claim 2: VSPID keeps a steady-state error.
pub fn claim2(stat: &ExperimentRuns) -> ClaimOutcome {
    let runs = [stat];
    let mut b = Builder::new(&runs);
    let sse = |m: &RunMetrics| m.steady_state_error_m.abs();
    let v = stat.vspid.metrics().map(sse);
    let threshold = 0.01 * stat.setpoint_height_m.abs();
    // VSPID "wins" this check by having the larger error; a failed VSPID run keeps an error.
    let passed = match v {
        None => true,
        Some(x) => x.is_infinite() || x > threshold,
    };
    b.checks.push(Check {
        description: format!(
            "static |sse|: VSPID {} {} 1 % of set-point height {}",
            show(v, Unit::Mm),
            if passed { ">" } else { "is not above" },
            show(Some(threshold), Unit::Mm)
        ),
        passed,
    });
    b.compare(
        0,
        "static |sse|",
        sse,
        Unit::Mm,
        Law::Vscpid,
        Law::Vspid,
        (2.0, 1.0),
    );
    let mut outcome = b.finish(
        2,
        "Static: VSPID keeps a steady-state error",
        RULE2,
        &[Law::Vspid, Law::Vscpid],
    );
    for law in [Law::Vspid, Law::Vscpid] {
        if let Some(note) = stat
            .get(law)
            .metrics()
            .and_then(|m| wrong_way(law, m.steady_state_error_m, stat.setpoint_height_m))
        {
            outcome.notes.push(note);
        }
    }
    outcome
}

/// The note for a run whose final position lies on the far side of its start from the step
/// (e = y − x1d, so the piston moved `height + e`): its steady-state error is a drift the
/// wrong way, larger than the step itself.
fn wrong_way(law: Law, error_m: f64, height_m: f64) -> Option<String> {
    let moved = height_m + error_m;
    if !(moved.is_finite() && height_m != 0.0 && moved * height_m < 0.0) {
        return None;
    }
    let mm = |x: f64| {
        let sign = if x > 0.0 { "+" } else { "" };
        format!("{sign}{} mm", short_num(x * 1e3))
    };
    Some(format!(
        "{} drove the wrong way: it moved {} for a {} step (final error {}), so its \
         steady-state error is a wrong-way drift, larger than the step itself",
        law.label(),
        mm(moved),
        mm(height_m),
        mm(error_m)
    ))
}

/// Rule of claim 3.
pub const RULE3: &str = "Static experiment. 2 % settling time of VSPID < PID's, and of VSCPID < \
PID's (2 comparisons; never settled = +inf). Both → holds; one → partly; none → does not hold.";

/// Claim 3: the nonlinear laws converge faster than PID.
pub fn claim3(stat: &ExperimentRuns) -> ClaimOutcome {
    let runs = [stat];
    let mut b = Builder::new(&runs);
    for law in [Law::Vspid, Law::Vscpid] {
        b.compare(
            0,
            "static settling time (2 %)",
            |m| m.settling_time_s,
            Unit::S,
            law,
            Law::Pid,
            ONE,
        );
    }
    b.finish(
        3,
        "The nonlinear laws converge faster than PID",
        RULE3,
        &Law::ALL,
    )
}

/// Rule of claim 4.
pub const RULE4: &str = "Dynamic experiment. |phase lag(VSCPID)| < |phase lag| of PID and of \
VSPID, and RMSE(VSCPID) < RMSE of PID and of VSPID (4 comparisons). All → holds; some → partly; \
none → does not hold.";

/// Claim 4: dynamic phase lag and tracking error.
pub fn claim4(dynamic: &ExperimentRuns) -> ClaimOutcome {
    let runs = [dynamic];
    let mut b = Builder::new(&runs);
    for other in [Law::Pid, Law::Vspid] {
        b.compare(
            0,
            "dynamic |phase lag|",
            |m| m.phase_lag.abs(),
            Unit::Deg,
            Law::Vscpid,
            other,
            ONE,
        );
    }
    for other in [Law::Pid, Law::Vspid] {
        b.compare(
            0,
            "dynamic RMSE",
            |m| m.rmse_m,
            Unit::Mm,
            Law::Vscpid,
            other,
            ONE,
        );
    }
    b.finish(
        4,
        "Dynamic: PID and VSPID lag more than VSCPID; VSCPID's error is smallest",
        RULE4,
        &Law::ALL,
    )
}

/// Rule of claim 5.
pub const RULE5: &str = "Dynamic experiment. VSCPID's reversal roughness index < that of PID and \
of VSPID, and |ratio − 1| of VSCPID < that of PID and of VSPID, where ratio = max/min of the \
extension and retraction max|e| (4 comparisons). All → holds; some → partly; none → does not \
hold.";

/// Claim 5: errors jitter at the extend→retract change except for VSCPID.
pub fn claim5(dynamic: &ExperimentRuns) -> ClaimOutcome {
    let runs = [dynamic];
    let mut b = Builder::new(&runs);
    for other in [Law::Pid, Law::Vspid] {
        b.compare(
            0,
            "dynamic reversal roughness",
            |m| m.reversal_roughness.abs(),
            Unit::MmPerS,
            Law::Vscpid,
            other,
            ONE,
        );
    }
    for other in [Law::Pid, Law::Vspid] {
        b.compare(
            0,
            "dynamic |ext/retr max|e| ratio − 1|",
            |m| (m.extension_retraction_ratio() - 1.0).abs(),
            Unit::Plain,
            Law::Vscpid,
            other,
            ONE,
        );
    }
    b.finish(
        5,
        "Dynamic: PID and VSPID jitter at the extend→retract change, VSCPID stays consistent",
        RULE5,
        &Law::ALL,
    )
}

/// Rule of claim 6.
pub const RULE6: &str = "Both experiments. RMSE(VSCPID) < RMSE of PID and of VSPID in the static \
and in the dynamic experiment (4); static settling time(VSCPID) < 1.05 × that of PID and of VSPID \
(2); static disturbance peak |e| of VSCPID < that of PID and of VSPID (2): 8 comparisons. All → \
holds; some → partly; none → does not hold.";

/// Claim 6: summary — smallest errors, no slower, robust.
pub fn claim6(stat: &ExperimentRuns, dynamic: &ExperimentRuns) -> ClaimOutcome {
    let runs = [stat, dynamic];
    let mut b = Builder::new(&runs);
    for (i, name) in [(0, "static RMSE"), (1, "dynamic RMSE")] {
        for other in [Law::Pid, Law::Vspid] {
            b.compare(i, name, |m| m.rmse_m, Unit::Mm, Law::Vscpid, other, ONE);
        }
    }
    for other in [Law::Pid, Law::Vspid] {
        b.compare(
            0,
            "static settling time (2 %), 5 % tolerance",
            |m| m.settling_time_s,
            Unit::S,
            Law::Vscpid,
            other,
            (1.0, 1.05),
        );
    }
    for other in [Law::Pid, Law::Vspid] {
        b.compare(
            0,
            "static disturbance peak |e|",
            |m| m.disturbance_peak_error_m.abs(),
            Unit::Mm,
            Law::Vscpid,
            other,
            ONE,
        );
    }
    b.finish(
        6,
        "Summary: VSCPID has the smallest errors, converges no slower, and is robust",
        RULE6,
        &Law::ALL,
    )
}

/// All six claims for one model.
pub fn all_claims(stat: &ExperimentRuns, dynamic: &ExperimentRuns) -> Vec<ClaimOutcome> {
    vec![
        claim1(stat),
        claim2(stat),
        claim3(stat),
        claim4(dynamic),
        claim5(dynamic),
        claim6(stat, dynamic),
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    /// A neutral run: every metric 1 (m or s), symmetric extension/retraction.
    fn base() -> RunMetrics {
        RunMetrics {
            rmse_m: 1e-3,
            settling_time_s: 0.5,
            steady_state_error_m: 0.0,
            disturbance_peak_error_m: 1e-3,
            disturbance_recovery_time_s: 0.2,
            phase_lag: 5.0,
            reversal_roughness: 1.0,
            max_abs_error_extension_m: 1e-3,
            max_abs_error_retraction_m: 1e-3,
        }
    }

    fn table(pid: RunMetrics, vspid: RunMetrics, vscpid: RunMetrics) -> ExperimentRuns {
        ExperimentRuns {
            pid: RunResult::Ok(pid),
            vspid: RunResult::Ok(vspid),
            vscpid: RunResult::Ok(vscpid),
            setpoint_height_m: 0.05,
        }
    }

    fn with(f: impl FnOnce(&mut RunMetrics)) -> RunMetrics {
        let mut m = base();
        f(&mut m);
        m
    }

    #[test]
    fn verdict_from_counts() {
        assert_eq!(Verdict::from_counts(4, 4), Verdict::Holds);
        assert_eq!(Verdict::from_counts(1, 4), Verdict::Partly);
        assert_eq!(Verdict::from_counts(0, 4), Verdict::DoesNotHold);
        assert_eq!(Verdict::from_counts(0, 0), Verdict::DoesNotHold);
    }

    #[test]
    fn better_handles_failures_and_non_finite() {
        assert!(better(Some(1.0), Some(2.0), 1.0));
        assert!(!better(Some(2.0), Some(1.0), 1.0));
        assert!(!better(Some(1.0), Some(1.0), 1.0));
        assert!(better(Some(1.0), None, 1.0));
        assert!(!better(None, Some(1.0), 1.0));
        assert!(!better(None, None, 1.0));
        assert!(better(Some(1.0), Some(f64::INFINITY), 1.0));
        assert!(!better(Some(f64::INFINITY), Some(f64::INFINITY), 1.0));
        assert!(!better(Some(f64::NAN), Some(1.0), 1.0));
        assert!(better(Some(1.0), Some(f64::NAN), 1.0));
        assert!(better(Some(1.0), Some(2.5), 2.0));
        assert!(!better(Some(1.0), Some(1.5), 2.0));
    }

    #[test]
    fn claim1_holds_partly_and_not() {
        let pid_bad = with(|m| {
            m.disturbance_peak_error_m = 5e-3;
            m.disturbance_recovery_time_s = 1.0;
        });
        let c = claim1(&table(pid_bad, base(), base()));
        assert_eq!(c.verdict, Verdict::Holds);
        assert_eq!(c.checks.len(), 4);
        // PID's peak is worse but it recovers as fast: 2 of 4.
        let pid_peak_only = with(|m| m.disturbance_peak_error_m = 5e-3);
        assert_eq!(
            claim1(&table(pid_peak_only, base(), base())).verdict,
            Verdict::Partly
        );
        // PID best everywhere.
        let good = with(|m| {
            m.disturbance_peak_error_m = 1e-4;
            m.disturbance_recovery_time_s = 0.01;
        });
        assert_eq!(
            claim1(&table(good, base(), base())).verdict,
            Verdict::DoesNotHold
        );
    }

    #[test]
    fn claim1_failed_pid_loses_every_comparison() {
        let mut t = table(base(), base(), base());
        t.pid = RunResult::Failed("diverged at t = 0.3 s".into());
        let c = claim1(&t);
        assert_eq!(c.verdict, Verdict::Holds);
        assert_eq!(c.notes.len(), 1);
        assert!(c.notes[0].contains("PID"));
        t.vscpid = RunResult::Failed("fault".into());
        assert_eq!(claim1(&t).verdict, Verdict::Partly);
    }

    /// Every run kind a check sentence can meet: a finite value needing rounding, a larger
    /// one with a negative steady-state error, a time never reached, an undefined metric and a
    /// failed run.
    fn kinds() -> Vec<RunResult> {
        let all = |v: f64| RunMetrics {
            rmse_m: v,
            settling_time_s: v,
            steady_state_error_m: v,
            disturbance_peak_error_m: v,
            disturbance_recovery_time_s: v,
            phase_lag: v,
            reversal_roughness: v,
            max_abs_error_extension_m: v,
            max_abs_error_retraction_m: v,
        };
        let mut large = all(0.025);
        large.steady_state_error_m = -0.025;
        large.max_abs_error_retraction_m = 0.0123456;
        vec![
            RunResult::Ok(all(1.23456789e-3)),
            RunResult::Ok(large),
            RunResult::Ok(all(f64::INFINITY)),
            RunResult::Ok(all(f64::NAN)),
            RunResult::Failed("diverged at t = 0.3 s".into()),
        ]
    }

    /// The sentence faults a reader trips over: a double negation ("never is not below"), an
    /// empty slot, a non-number or a number with noise digits.
    fn sentence_faults(text: &str) -> Vec<String> {
        let mut faults = Vec::new();
        let words: Vec<&str> = text
            .split(|c: char| !c.is_alphanumeric() && c != '\'')
            .collect();
        let negations = words
            .iter()
            .filter(|w| matches!(w.to_lowercase().as_str(), "not" | "never" | "no" | "none"))
            .count();
        if negations > 1 {
            faults.push("double negation".into());
        }
        for bad in [
            "NaN", "nan", "inf", "never", "{", "}", "()", "  ", " :", " ,", ": ,",
        ] {
            if words.contains(&bad)
                || (!bad.chars().all(char::is_alphanumeric) && text.contains(bad))
            {
                faults.push(format!("contains {bad:?}"));
            }
        }
        if text.trim() != text || text.is_empty() || text.ends_with(':') {
            faults.push("empty slot at an end".into());
        }
        for number in text.split(|c: char| !(c.is_ascii_digit() || c == '.')) {
            let digits = number.trim_start_matches(['0', '.']).replace('.', "");
            if digits.len() > 4 {
                faults.push(format!("{number} has more than 4 significant digits"));
            }
        }
        faults
    }

    #[test]
    fn every_check_sentence_reads_cleanly() {
        let kinds = kinds();
        let mut sentences = 0;
        for height in [0.02, -0.02] {
            for pid in &kinds {
                for vspid in &kinds {
                    for vscpid in &kinds {
                        let t = ExperimentRuns {
                            pid: pid.clone(),
                            vspid: vspid.clone(),
                            vscpid: vscpid.clone(),
                            setpoint_height_m: height,
                        };
                        let n = table(base(), base(), base());
                        for c in all_claims(&t, &t).iter().chain(&all_claims(&t, &n)) {
                            let texts = c.checks.iter().map(|k| &k.description).chain(&c.notes);
                            for text in texts {
                                let faults = sentence_faults(text);
                                assert!(
                                    faults.is_empty(),
                                    "claim {}: {text:?}: {faults:?}",
                                    c.number
                                );
                                sentences += 1;
                            }
                        }
                    }
                }
            }
        }
        assert!(sentences > 10_000, "{sentences}");
        // The checker itself finds the faults it is there for.
        assert!(!sentence_faults("VSPID never is not below PID 0.3679 s").is_empty());
        assert!(!sentence_faults("VSPID NaN mm < PID 1 mm").is_empty());
        assert!(!sentence_faults("VSPID 0.36787944 s < PID 1 s").is_empty());
        assert!(!sentence_faults("VSPID  < PID 1 s").is_empty());
        assert!(sentence_faults("VSPID 0.3679 s < PID 1 s").is_empty());
    }

    #[test]
    fn a_never_settling_run_reads_as_infinity_with_one_negation() {
        let never = with(|m| m.settling_time_s = f64::INFINITY);
        let pid = with(|m| m.settling_time_s = 0.36787944);
        let c = claim3(&table(pid, never, base()));
        assert_eq!(
            c.checks[0].description,
            "static settling time (2 %): VSPID ∞ s is not below PID 0.3679 s"
        );
        assert_eq!(
            c.checks[1].description,
            "static settling time (2 %): VSCPID 0.5 s is not below PID 0.3679 s"
        );
    }

    #[test]
    fn a_wrong_way_static_run_is_explained_beside_claim2() {
        // +20 mm step, VSPID ends at −5 mm: e = y − x1d = −5 − 20 = −25 mm.
        let wrong = with(|m| m.steady_state_error_m = -0.025);
        let mut t = table(base(), wrong, base());
        t.setpoint_height_m = 0.02;
        let c = claim2(&t);
        assert_eq!(c.verdict, Verdict::Holds);
        assert_eq!(
            c.notes,
            vec![
                "VSPID drove the wrong way: it moved -5 mm for a +20 mm step (final error -25 \
                 mm), so its steady-state error is a wrong-way drift, larger than the step itself"
                    .to_string()
            ]
        );
        // The same error on a −20 mm step: the piston moved −45 mm, the right way.
        t.setpoint_height_m = -0.02;
        assert!(claim2(&t).notes.is_empty());
        // Short of the set-point (−15 mm of 20 mm): the right way, no note.
        t.vspid = RunResult::Ok(with(|m| m.steady_state_error_m = -0.015));
        t.setpoint_height_m = 0.02;
        assert!(claim2(&t).notes.is_empty());
        // A downward step overshot past the start the other way: VSCPID noted.
        t.vscpid = RunResult::Ok(with(|m| m.steady_state_error_m = 0.03));
        t.setpoint_height_m = -0.02;
        assert_eq!(claim2(&t).notes.len(), 1);
        assert!(claim2(&t).notes[0].starts_with("VSCPID drove the wrong way: it moved +10 mm"));
    }

    #[test]
    fn claim2_cases() {
        // height 50 mm -> threshold 0.5 mm
        let v = with(|m| m.steady_state_error_m = -1e-3);
        let c = with(|m| m.steady_state_error_m = 1e-4);
        assert_eq!(claim2(&table(base(), v, c)).verdict, Verdict::Holds);
        // VSPID's error above 1 % but VSCPID's as large: partly.
        let c_big = with(|m| m.steady_state_error_m = 8e-4);
        assert_eq!(claim2(&table(base(), v, c_big)).verdict, Verdict::Partly);
        // VSPID error tiny (below 1 %) but > 2× VSCPID's: partly.
        let v_small = with(|m| m.steady_state_error_m = 1e-4);
        let c_tiny = with(|m| m.steady_state_error_m = 1e-5);
        assert_eq!(
            claim2(&table(base(), v_small, c_tiny)).verdict,
            Verdict::Partly
        );
        // Both zero: does not hold.
        assert_eq!(
            claim2(&table(base(), base(), base())).verdict,
            Verdict::DoesNotHold
        );
    }

    #[test]
    fn claim3_cases() {
        let slow = with(|m| m.settling_time_s = 1.5);
        let fast = with(|m| m.settling_time_s = 0.3);
        assert_eq!(claim3(&table(slow, fast, fast)).verdict, Verdict::Holds);
        assert_eq!(claim3(&table(slow, slow, fast)).verdict, Verdict::Partly);
        assert_eq!(
            claim3(&table(fast, slow, slow)).verdict,
            Verdict::DoesNotHold
        );
        let never = with(|m| m.settling_time_s = f64::INFINITY);
        assert_eq!(claim3(&table(never, fast, never)).verdict, Verdict::Partly);
    }

    #[test]
    fn claim4_cases() {
        let lag = with(|m| {
            m.phase_lag = -10.0;
            m.rmse_m = 2e-3;
        });
        let good = with(|m| {
            m.phase_lag = 1.0;
            m.rmse_m = 5e-4;
        });
        assert_eq!(claim4(&table(lag, lag, good)).verdict, Verdict::Holds);
        let small_lag_big_rmse = with(|m| {
            m.phase_lag = 1.0;
            m.rmse_m = 5e-3;
        });
        assert_eq!(
            claim4(&table(lag, lag, small_lag_big_rmse)).verdict,
            Verdict::Partly
        );
        assert_eq!(
            claim4(&table(good, good, lag)).verdict,
            Verdict::DoesNotHold
        );
    }

    #[test]
    fn claim5_cases() {
        let rough = with(|m| {
            m.reversal_roughness = 3.0;
            m.max_abs_error_retraction_m = 3e-3;
        });
        let smooth = with(|m| {
            m.reversal_roughness = 0.5;
            m.max_abs_error_retraction_m = 1.1e-3;
        });
        assert_eq!(claim5(&table(rough, rough, smooth)).verdict, Verdict::Holds);
        let smooth_but_asym = with(|m| {
            m.reversal_roughness = 0.5;
            m.max_abs_error_extension_m = 1e-4;
        });
        assert_eq!(
            claim5(&table(rough, rough, smooth_but_asym)).verdict,
            Verdict::Partly
        );
        assert_eq!(
            claim5(&table(smooth, smooth, rough)).verdict,
            Verdict::DoesNotHold
        );
    }

    #[test]
    fn ratio_is_symmetric_and_handles_zero() {
        let m = with(|m| {
            m.max_abs_error_extension_m = 2.0;
            m.max_abs_error_retraction_m = 1.0;
        });
        assert_eq!(m.extension_retraction_ratio(), 2.0);
        let m = with(|m| {
            m.max_abs_error_extension_m = 1.0;
            m.max_abs_error_retraction_m = 2.0;
        });
        assert_eq!(m.extension_retraction_ratio(), 2.0);
        let m = with(|m| {
            m.max_abs_error_extension_m = 0.0;
            m.max_abs_error_retraction_m = 0.0;
        });
        assert_eq!(m.extension_retraction_ratio(), 1.0);
    }

    #[test]
    fn claim6_tolerance_and_counts() {
        let worse = with(|m| {
            m.rmse_m = 2e-3;
            m.disturbance_peak_error_m = 2e-3;
            m.settling_time_s = 0.5;
        });
        // VSCPID settles 4 % slower than the others: within the 5 % tolerance.
        let best = with(|m| {
            m.rmse_m = 1e-3;
            m.disturbance_peak_error_m = 1e-3;
            m.settling_time_s = 0.52;
        });
        let s = table(worse, worse, best);
        let c = claim6(&s, &s);
        assert_eq!(c.checks.len(), 8);
        assert_eq!(c.verdict, Verdict::Holds);
        // 10 % slower: the two settling checks fail.
        let slow = with(|m| {
            m.rmse_m = 1e-3;
            m.disturbance_peak_error_m = 1e-3;
            m.settling_time_s = 0.55;
        });
        let s = table(worse, worse, slow);
        let c = claim6(&s, &s);
        assert_eq!(c.verdict, Verdict::Partly);
        assert_eq!(c.checks.iter().filter(|c| !c.passed).count(), 2);
        // VSCPID failed: loses all.
        let mut s = table(worse, worse, best);
        s.vscpid = RunResult::Failed("NaN".into());
        assert_eq!(claim6(&s, &s).verdict, Verdict::DoesNotHold);
    }

    #[test]
    fn all_claims_are_six_with_rules() {
        let t = table(base(), base(), base());
        let all = all_claims(&t, &t);
        assert_eq!(all.len(), 6);
        for (i, c) in all.iter().enumerate() {
            assert_eq!(c.number as usize, i + 1);
            assert!(!c.rule.is_empty());
        }
    }
}
