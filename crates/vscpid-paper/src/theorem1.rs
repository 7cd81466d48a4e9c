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
