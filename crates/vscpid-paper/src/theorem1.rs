//! Theorem 1 (eq. (10)) for a scenario's VSCPID gains: the mapping from a scenario to the
//! theorem's inputs, and its evaluation.
//!
//! The inputs are derived from the scenario:
//! * gains `Kp, Kd, λ1, λ2, h` from its first `vscpid` controller, `u` in the scenario's output
//!   unit (`[controller] output_unit`);
//! * `α1..α4` (Assumption A, eq. (9)) as the maxima of `|x1d|, |x2d|, |x3d|, |x3d'|` over the
//!   run, sampled at the controller rate (an ideal step has zero derivatives: its Dirac impulses
//!   are dropped, as in the simulator);
//! * `α5 = max γKc|FL| + |FL'|/M` over the envelope (no model uncertainty bound: `f = 0`), with
//!   `|FL|` and `|FL'|` the maxima of the scenario's load over the run;
//! * the envelope: `pL ∈ [−ps/2, +ps/2]` and `|xv| ≤` the valve's spool stroke
//!   (`[plant.twochamber] spool_stroke_m`), on the paper model `[plant.paper]`.
//!
//! ```
//! let s = vscpid_sim::builtin("paper-static").unwrap();
//! let t = vscpid_paper::theorem1(&s).unwrap();
//! assert_eq!(t.controller, "VSCPID");
//! // The paper's h = 2 violates C3 (h_min ≈ 2.58 on the dynamic experiment, see docs/stability.md).
//! let [c1, c2, c3] = t.worst_relative_margins();
//! assert!(c1.is_finite() && c2.is_finite() && c3.is_finite());
//! assert!(t.to_text().contains("Theorem 1 for these gains"));
//! ```

use vscpid_output::suggest::short_num;
use vscpid_plant::{PaperModel, PaperParams};
use vscpid_sim::disturbance::{Disturbance, LoadContext};
use vscpid_sim::scenario::ControllerSpec;
use vscpid_sim::Scenario;
use vscpid_stability::{
    disturbance_bound, evaluate, Alphas, Envelope, StabilityInputs, StabilityReport,
};

use crate::PaperError;

/// Theorem 1 inputs and result for a scenario.
#[derive(Clone, Debug)]
pub struct Theorem1 {
    /// Name of the controller whose gains were checked.
    pub controller: String,
    /// The inputs.
    pub inputs: StabilityInputs,
    /// Largest |FL| (N) and |FL'| (N/s) of the load.
    pub load_max: (f64, f64),
    /// The report.
    pub report: StabilityReport,
    /// The design model the check used ([`vscpid_sim::scenario::PlantSection::design_model_text`]).
    pub design_model: String,
}

impl Theorem1 {
    /// The relative margins `[C1, C2, C3]`, each the worst over both directions of motion
    /// (positive: the condition holds).
    pub fn worst_relative_margins(&self) -> [f64; 3] {
        let mut m = [f64::INFINITY; 3];
        for d in [&self.report.extension, &self.report.retraction] {
            for (i, c) in d.conditions.iter().enumerate() {
                m[i] = m[i].min(c.relative_margin);
            }
        }
        m
    }

    /// A readable text: inputs, the design model, then the report's table.
    pub fn to_text(&self) -> String {
        let g = &self.inputs.gains;
        let a = &self.inputs.bounds;
        let e = &self.inputs.envelope;
        let unit = if self.inputs.spool_m_per_unit == 1.0 {
            "m"
        } else {
            "mm"
        };
        format!(
            "controller {}: Kp = {}, Kd = {}, λ1 = {}, λ2 = {}, h = {} (u in {unit} of spool)\n\
             Assumption A: α1 = {:.4e} m, α2 = {:.4e} m/s, α3 = {:.4e} m/s², α4 = {:.4e} m/s³, \
             α5 = {:.4e} m/s³ (|FL| ≤ {:.1} N, |FL'| ≤ {:.4e} N/s)\n\
             envelope: pL ∈ [{:.3e}, {:.3e}] Pa, |xv| ≤ {:.3e} m\n{}\n{}\n\nTheorem 1 for these \
             gains: {}\n",
            self.controller,
            g.kp,
            g.kd,
            g.lambda1,
            g.lambda2,
            g.h,
            a.a1_m,
            a.a2_m_per_s,
            a.a3_m_per_s2,
            a.a4_m_per_s3,
            a.a5_m_per_s3,
            self.load_max.0,
            self.load_max.1,
            e.load_pressure_min_pa,
            e.load_pressure_max_pa,
            e.spool_max_m,
            self.design_model,
            self.report,
            if self.report.holds() {
                "all conditions HOLD in both directions"
            } else {
                "VIOLATED (see the rows marked NO)"
            }
        )
    }
}

impl Theorem1 {
    /// What the conditions assume of the input, and where that fails: the switching gain `h`
    /// against the output the valve can deliver (`±spool_max_m` of spool), and, given the
    /// metrics of a run with these gains, the fractions of that run with the spool command at
    /// or beyond the stroke and with `u` at the controller's limits.
    pub fn saturation_caveat(&self, run: Option<&vscpid_sim::Metrics>) -> String {
        let unit_m = self.inputs.spool_m_per_unit;
        let unit = if unit_m == 1.0 { "m" } else { "mm" };
        let reachable = self.inputs.envelope.spool_max_m / unit_m;
        let h = self.inputs.gains.h;
        let mut text = format!(
            "The conditions assume an unsaturated input: the valve delivers the commanded \
             spool displacement, at most {} {unit} of spool here.",
            short_num(reachable)
        );
        if h > reachable {
            text += &format!(
                " h = {} is {}× that reachable output: the switching term alone drives the \
                 spool to its stop.",
                short_num(h),
                short_num(h / reachable)
            );
        }
        let Some(m) = run else {
            return text;
        };
        let pct = |f: f64| format!("{:.1} %", 100.0 * f);
        let command = m.spool_command_at_stop_fraction.unwrap_or(0.0);
        let limit = m.control_at_limit_fraction;
        let saturated = command > 0.0 || limit > 0.0;
        if saturated {
            text += &format!(" The run of {} saturates:", self.controller);
            if command > 0.0 {
                text += &format!(
                    " its spool command is at or beyond the stroke for {} of the samples (the \
                     spool at its stop for {});",
                    pct(command),
                    pct(m.spool_at_stop_fraction.unwrap_or(0.0))
                );
            }
            if limit > 0.0 {
                text += &format!(" u is at the controller's limits for {};", pct(limit));
            }
            text.pop();
            text += ". The verdict above does not cover this run.";
        } else {
            text += &format!(
                " The run of {} stays unsaturated: the conditions apply to it.",
                self.controller
            );
        }
        text
    }
}

/// The worst relative margins of Theorem 1's three conditions for controller `index` of
/// `scenario` alone ([`Theorem1::worst_relative_margins`]): the check the tuner applies to a
/// VSCPID candidate (`vscpid_tune::Theorem1Fn`).
///
/// # Errors
/// The reason as text: no controller `index`, not a VSCPID, or [`theorem1`]'s error.
pub fn theorem1_margins(scenario: &Scenario, index: usize) -> Result<[f64; 3], String> {
    let controller = scenario
        .controllers
        .get(index)
        .ok_or_else(|| format!("no controller #{index}"))?;
    if !matches!(controller, ControllerSpec::Vscpid(_)) {
        return Err("Theorem 1 applies to VSCPID".into());
    }
    let mut one = scenario.clone();
    one.controllers = vec![controller.clone()];
    theorem1(&one)
        .map(|t| t.worst_relative_margins())
        .map_err(|e| e.to_string())
}

/// Evaluates Theorem 1 for the first VSCPID controller of `scenario`.
pub fn theorem1(scenario: &Scenario) -> Result<Theorem1, PaperError> {
    let (controller, spec) = scenario
        .controllers
        .iter()
        .find_map(|c| match c {
            ControllerSpec::Vscpid(s) => Some((c.name(), s)),
            _ => None,
        })
        .ok_or(PaperError::NoVscpid)?;
    let gains = spec.gains();
    let (design, _) = scenario.plant.design_model();
    let model = PaperModel::new(PaperParams::try_new(design).map_err(PaperError::PaperParams)?);
    let ps = design.supply_pressure_pa;
    let envelope = Envelope {
        load_pressure_min_pa: -0.5 * ps,
        load_pressure_max_pa: 0.5 * ps,
        spool_max_m: scenario.plant.twochamber.spool_stroke_m,
        load_pressure_points: 21,
        spool_points: 21,
    };
    let rc = scenario.run_config();
    let dt = rc.sample_period_s();
    let samples = ((scenario.duration_s / dt).round() as usize).clamp(2, 10_000_000) + 1;
    let disturbance = Disturbance::from_specs(&scenario.disturbance, true);
    let (mut fl_max, mut fl_rate_max) = (0.0_f64, 0.0_f64);
    for k in 0..samples {
        let (f, df) = disturbance.evaluate(&LoadContext {
            time_s: k as f64 * dt,
            ..LoadContext::default()
        });
        fl_max = fl_max.max(f.abs());
        fl_rate_max = fl_rate_max.max(df.abs());
    }
    let a5 = disturbance_bound(&model, &envelope, fl_max, fl_rate_max, 0.0).map_err(|source| {
        PaperError::Stability {
            what: "disturbance bound α5",
            source,
        }
    })?;
    let reference = scenario.build_reference()?;
    let bounds = Alphas::from_fn(
        |t| {
            let r = reference.sample(t);
            [
                r.position_m,
                r.velocity_m_s,
                r.acceleration_m_s2,
                r.jerk_m_s3,
            ]
        },
        0.0,
        scenario.duration_s,
        samples,
        a5,
    )
    .map_err(|source| PaperError::Stability {
        what: "reference bounds α1..α4",
        source,
    })?;
    let inputs = StabilityInputs {
        gains,
        spool_m_per_unit: rc.output_unit.spool_m_per_unit(),
        envelope,
        bounds,
    };
    let report = evaluate(&model, &inputs).map_err(|source| PaperError::Stability {
        what: "Theorem 1 evaluation",
        source,
    })?;
    Ok(Theorem1 {
        controller,
        inputs,
        load_max: (fl_max, fl_rate_max),
        report,
        design_model: scenario.plant.design_model_text(),
    })
}

#[cfg(test)]
mod tests {
    use super::*;
    use vscpid_sim::run_scenario;

    fn example() -> Scenario {
        let path = std::path::Path::new(env!("CARGO_MANIFEST_DIR"))
            .join("../../examples/twochamber-dynamic.toml");
        Scenario::from_toml_file(&path).unwrap()
    }

    #[test]
    fn the_caveat_flags_a_run_that_saturates_the_valve() {
        let s = example();
        let t = theorem1(&s).unwrap();
        let text = t.saturation_caveat(None);
        // 2 mm of stroke in mm of spool: the paper's h = 2 is at, not above, the stroke.
        assert_eq!(t.inputs.envelope.spool_max_m, 2e-3);
        assert!(text.contains("at most 2 mm of spool"), "{text}");
        assert!(!text.contains("reachable output:"), "{text}");
        let run = run_scenario(&s, 2, &mut []).unwrap();
        let text = t.saturation_caveat(Some(&run.metrics));
        // docs/robustness.md: VSCPID's command at the stroke 88.5 %, the spool on a stop for 17.3 % of the run.
        assert!(
            text.contains(
                "The run of VSCPID saturates: its spool command is at or beyond the stroke for \
                 88.5 % of the samples (the spool at its stop for 17.3 %). The verdict above \
                 does not cover this run."
            ),
            "{text}"
        );
        // h = 10 mm against ±2 mm: 5 times the reachable output.
        let mut big = s.clone();
        for c in &mut big.controllers {
            if let ControllerSpec::Vscpid(v) = c {
                v.h = 10.0;
            }
        }
        let text = theorem1(&big).unwrap().saturation_caveat(None);
        assert!(
            text.contains("h = 10 is 5× that reachable output"),
            "{text}"
        );
    }

    #[test]
    fn an_unsaturated_run_is_said_to_be_covered() {
        let s = example();
        let t = theorem1(&s).unwrap();
        let quiet = vscpid_sim::Metrics {
            spool_command_at_stop_fraction: Some(0.0),
            spool_at_stop_fraction: Some(0.0),
            ..Default::default()
        };
        let text = t.saturation_caveat(Some(&quiet));
        assert!(text.ends_with("The run of VSCPID stays unsaturated: the conditions apply to it."));
        let limited = vscpid_sim::Metrics {
            control_at_limit_fraction: 0.25,
            ..quiet
        };
        let text = t.saturation_caveat(Some(&limited));
        assert!(
            text.ends_with(
                "The run of VSCPID saturates: u is at the controller's limits for 25.0 %. The \
                 verdict above does not cover this run."
            ),
            "{text}"
        );
    }
}
