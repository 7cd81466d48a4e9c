//! The model side of a fit: the working scenario, its records prepared for replay, and the
//! weighted residuals of a parameter vector.

use std::sync::atomic::{AtomicBool, Ordering};

use vscpid_plant::ParameterScaling;
use vscpid_plant::ValveDynamics;
use vscpid_sim::scenario::{PlantModelKind, Scenario, ScenarioPlants};

use crate::error::IdentifyError;
use crate::params::ParameterSpace;
use crate::record::{Record, Signal};
use crate::replay::{replay, InputKind, PreparedRecord};

/// Which signals of a record the model is compared on.
#[derive(Clone, Debug)]
pub struct Compared {
    /// The signals, in [`Signal::ALL`] order.
    pub signals: Vec<Signal>,
}

/// The scenario an identification works on: the user's, with the `[uncertainty]` factors
/// reset to 1 (the fit estimates the plant itself), the `[[disturbance]]` list emptied (the
/// record's `load_force_n` column is the load) and, for a spool-driven replay, the valve
/// dynamics bypassed (the measured spool is the valve's output).
pub fn working_scenario(scenario: &Scenario, input: InputKind) -> Scenario {
    let mut s = scenario.clone();
    s.uncertainty = ParameterScaling::default();
    s.disturbance.clear();
    if input == InputKind::Spool && s.plant.model == PlantModelKind::Twochamber {
        s.plant.twochamber.valve_dynamics = ValveDynamics::None;
    }
    s
}

/// The signals a model of `model` outputs.
pub fn model_signals(model: PlantModelKind) -> &'static [Signal] {
    match model {
        PlantModelKind::Paper => &[Signal::Position, Signal::Velocity],
        PlantModelKind::Twochamber => &Signal::ALL,
    }
}

/// Everything fixed during a fit.
#[derive(Clone, Debug)]
pub struct FitModel<'a> {
    /// The parameters and the scenario they are written into.
    pub space: ParameterSpace,
    /// The fit records.
    pub records: Vec<Record>,
    /// Each record prepared for replay.
    pub prepared: Vec<PreparedRecord>,
    /// The signals compared in each record.
    pub compared: Vec<Compared>,
    /// Whether the cost re-anchors the position.
    pub anchored: bool,
    /// The caller's cancel flag: once set, no replay runs (every residual evaluation fails at
    /// once, so an optimiser in progress ends within its next evaluations).
    pub cancel: &'a AtomicBool,
}

/// Residual value of a sample when the replay fails (in noise standard deviations): large
/// enough that an optimiser's trial step into a region where the model blows up is rejected.
pub const FAILED_RESIDUAL: f64 = 1e6;

impl FitModel<'_> {
    /// The plant of the scenario with parameter values `p`.
    ///
    /// # Errors
    /// The scenario's or the plant's validation error.
    pub fn plants_at(&self, p: &[f64]) -> Result<ScenarioPlants, IdentifyError> {
        let s = self.space.scenario_at(p)?;
        Ok(s.build_plants()?)
    }

    /// `true` once the caller's cancel flag is set.
    pub fn cancelled(&self) -> bool {
        self.cancel.load(Ordering::Relaxed)
    }

    /// The same fit on the first `seconds` of each record (whole records when shorter).
    pub fn truncated(
        &self,
        seconds: f64,
        input: InputKind,
        max_step_s: f64,
        anchor_interval_s: f64,
        fallback_position_m: f64,
    ) -> Self {
        let records: Vec<Record> = self.records.iter().map(|r| r.truncated(seconds)).collect();
        Self {
            space: self.space.clone(),
            prepared: records
                .iter()
                .map(|r| {
                    PreparedRecord::new(
                        r,
                        input,
                        max_step_s,
                        anchor_interval_s,
                        fallback_position_m,
                    )
                })
                .collect(),
            records,
            compared: self.compared.clone(),
            anchored: self.anchored,
            cancel: self.cancel,
        }
    }

    /// The number of position offsets the re-anchoring estimates (one per segment).
    pub fn nuisance_count(&self) -> usize {
        if !self.anchored {
            return 0;
        }
        self.prepared
            .iter()
            .filter(|p| p.position_m.is_some() && !p.anchors.is_empty())
            .map(|p| p.anchors.len() + 1)
            .sum()
    }

    /// The number of residuals.
    pub fn residual_count(&self) -> usize {
        self.records
            .iter()
            .zip(&self.compared)
            .map(|(r, c)| r.len() * c.signals.len())
            .sum()
    }

    /// Unweighted residuals `measured − model` of every record and compared signal (record by
    /// record, sample by sample, signal by signal), the model at `p`; `None` when the
    /// parameters are invalid or the replay blows up.
    pub fn raw_residuals(&self, p: &[f64], anchored: bool) -> Option<Vec<f64>> {
        if self.cancelled() {
            return None;
        }
        let plants = self.plants_at(p).ok()?;
        let mut out = Vec::with_capacity(self.residual_count());
        for ((record, prep), cmp) in self.records.iter().zip(&self.prepared).zip(&self.compared) {
            let measured: Vec<&[f64]> = cmp
                .signals
                .iter()
                .map(|s| record.output(*s).unwrap_or(&[]))
                .collect();
            let start = out.len();
            out.resize(start + record.len() * cmp.signals.len(), 0.0);
            let block = &mut out[start..];
            let k = cmp.signals.len();
            let mut finite = true;
            let segments = replay(&plants, record, prep, anchored, &mut |i, o| {
                for (j, s) in cmp.signals.iter().enumerate() {
                    let model = s.of(o).unwrap_or(f64::NAN);
                    let r = measured[j][i] - model;
                    finite &= r.is_finite();
                    block[i * k + j] = r;
                }
            })
            .ok()?;
            if let Some(j) = cmp.signals.iter().position(|s| *s == Signal::Position) {
                for seg in &segments {
                    for i in seg.start..seg.end {
                        block[i * k + j] -= seg.offset_m;
                    }
                }
            }
            if !finite {
                return None;
            }
        }
        Some(out)
    }

    /// Residuals weighted by `sigma` (one per [`Signal::ALL`] entry) with the fit's anchoring;
    /// a failed replay gives [`FAILED_RESIDUAL`] everywhere.
    pub fn weighted_residuals(&self, p: &[f64], sigma: &[f64; 4]) -> Vec<f64> {
        match self.raw_residuals(p, self.anchored) {
            Some(mut r) => {
                let mut offset = 0;
                for (record, cmp) in self.records.iter().zip(&self.compared) {
                    let k = cmp.signals.len();
                    let w: Vec<f64> = cmp
                        .signals
                        .iter()
                        .map(|s| 1.0 / sigma[*s as usize])
                        .collect();
                    for i in 0..record.len() * k {
                        r[offset + i] *= w[i % k];
                    }
                    offset += record.len() * k;
                }
                r
            }
            None => vec![FAILED_RESIDUAL; self.residual_count()],
        }
    }

    /// The root mean square of the unweighted residuals per signal ([`Signal::ALL`] order;
    /// `NaN` for a signal not compared).
    pub fn rms_per_signal(&self, raw: &[f64]) -> [f64; 4] {
        let mut sum = [0.0; 4];
        let mut n = [0usize; 4];
        let mut offset = 0;
        for (record, cmp) in self.records.iter().zip(&self.compared) {
            let k = cmp.signals.len();
            for i in 0..record.len() * k {
                let s = cmp.signals[i % k] as usize;
                sum[s] += raw[offset + i] * raw[offset + i];
                n[s] += 1;
            }
            offset += record.len() * k;
        }
        let mut out = [f64::NAN; 4];
        for s in 0..4 {
            if n[s] > 0 {
                out[s] = (sum[s] / n[s] as f64).sqrt();
            }
        }
        out
    }
}
