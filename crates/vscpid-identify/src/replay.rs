//! Output-error replay: a record's measured input through the library's own plant.
//!
//! The plant is the one [`vscpid_sim::Scenario::build_plants`] builds for `vscpid run`, and it
//! is integrated with the same fixed-step RK4 ([`vscpid_ode::integrate_rk4`]) under a
//! zero-order hold of the input, as the sampled-data runner does: between two measured
//! instants `t_i`, `t_{i+1}` the input logged at `t_i` is held, and the interval is cut into
//! `ceil((t_{i+1} − t_i)/h_max)` equal steps, `h_max` the scenario's integration step
//! (`1/(rate_hz·substeps)`). Non-uniform timestamps therefore need nothing special; the model is
//! compared at the measured instants.
//!
//! **Re-anchoring.** The position integrates the velocity, so a slightly wrong flow gain makes
//! the simulated position drift away over a long record and the cost grows without bound. The
//! record is therefore cut into segments of `anchor_interval_s`; at the end of each segment the
//! mean position residual of the segment, `c_j = mean(y − ŷ)`, is removed from that segment's
//! position residuals and added to the model's position state, so the next segment starts on
//! the measured track. This is multiple shooting with each segment's position offset as a
//! nuisance parameter solved in closed form (the least-squares offset is the mean); it averages
//! the noise of a whole segment (2 µm over 1000 samples: 0.06 µm) and assumes nothing about
//! the motion's shape. The other states run on. With `anchor_interval_s = 0` the replay is a
//! pure simulation (as `vscpid run` and the fit percentages use).
//!
//! **Initial state.** The model starts at rest at the mean measured position over the
//! record's leading rest (the samples before the input first changes, at most 0.2 s), which
//! averages the sensor noise; records should start at rest (`vscpid excite`'s start with a
//! 0.1 s rest).

use vscpid_ode::{integrate_rk4, OdeSystem};
use vscpid_plant::{Plant, PlantInput, PlantOutputs};
use vscpid_sim::scenario::ScenarioPlants;

use crate::record::{Record, Signal};

/// Which logged column drives the model.
#[derive(Clone, Copy, Debug, PartialEq, Eq)]
pub enum InputKind {
    /// The measured spool position `spool_m`; the scenario's valve dynamics are bypassed.
    Spool,
    /// The valve command `spool_command_m`, through the scenario's valve dynamics.
    Command,
}

impl InputKind {
    /// The record column.
    pub fn column(self) -> &'static str {
        match self {
            InputKind::Spool => crate::record::SPOOL_COLUMN,
            InputKind::Command => crate::record::COMMAND_COLUMN,
        }
    }

    /// The input of `record` (present: checked when the identification is set up).
    pub fn of(self, record: &Record) -> Option<&[f64]> {
        match self {
            InputKind::Spool => record.spool_m.as_deref(),
            InputKind::Command => record.spool_command_m.as_deref(),
        }
    }
}

/// A record prepared for replay: its input, its anchors and the integration step counts.
#[derive(Clone, Debug)]
pub struct PreparedRecord {
    /// The input (m).
    pub input: Vec<f64>,
    /// The load force (N) at each instant.
    pub load_n: Vec<f64>,
    /// RK4 steps for each interval `[t_i, t_{i+1}]`.
    pub steps: Vec<usize>,
    /// The first sample of each segment after the first (sorted, `> 0`); empty: no
    /// re-anchoring.
    pub anchors: Vec<usize>,
    /// The measured position (m), where logged.
    pub position_m: Option<Vec<f64>>,
    /// The initial position (m): the mean measured position over the record's leading rest
    /// ([`rest_samples`]), or the scenario's initial position when the position is not logged.
    pub initial_position_m: f64,
}

impl PreparedRecord {
    /// Prepares `record` for a replay driven by `input`, with steps of at most `max_step_s`
    /// and anchors every `anchor_interval_s` (0: none).
    pub fn new(
        record: &Record,
        input: InputKind,
        max_step_s: f64,
        anchor_interval_s: f64,
        fallback_position_m: f64,
    ) -> Self {
        let u = input.of(record).unwrap_or(&[]).to_vec();
        let load_n = record
            .load_force_n
            .clone()
            .unwrap_or_else(|| vec![0.0; record.len()]);
        let steps = record
            .time_s
            .windows(2)
            .map(|w| (((w[1] - w[0]) / max_step_s) - 1e-9).ceil().max(1.0) as usize)
            .collect();
        let position = record.output(Signal::Position);
        let mut anchors = Vec::new();
        if position.is_some() && anchor_interval_s > 0.0 {
            let mut next = record.time_s[0] + anchor_interval_s;
            for (i, &t) in record.time_s.iter().enumerate().skip(1) {
                if t >= next {
                    anchors.push(i);
                    next = t + anchor_interval_s;
                }
            }
        }
        let initial_position_m = position.map_or(fallback_position_m, |y| {
            let rest = rest_samples(&record.time_s, &u);
            y[..rest].iter().sum::<f64>() / rest as f64
        });
        Self {
            input: u,
            load_n,
            steps,
            anchors,
            position_m: position.map(<[f64]>::to_vec),
            initial_position_m,
        }
    }
}

/// The longest rest the initial position is averaged over (s).
pub const MAX_LEAD_IN_S: f64 = 0.2;

/// The samples of the record's leading rest: those before the input first differs from its
/// first value, within [`MAX_LEAD_IN_S`] of the start; at least one.
pub fn rest_samples(time_s: &[f64], input: &[f64]) -> usize {
    let t0 = time_s[0];
    let u0 = input.first().copied().unwrap_or(0.0);
    let scale = input.iter().fold(0.0f64, |a, v| a.max(v.abs()));
    time_s
        .iter()
        .zip(input)
        .take_while(|(t, u)| **t - t0 <= MAX_LEAD_IN_S && (**u - u0).abs() <= 1e-9 * scale)
        .count()
        .max(1)
}

/// The plant under a held input.
struct Held<'a, P> {
    plant: &'a P,
    input: PlantInput,
}

impl<P: Plant<N>, const N: usize> OdeSystem<N> for Held<'_, P> {
    #[inline]
    fn rhs(&self, t: f64, x: &[f64; N], dx: &mut [f64; N]) {
        self.plant.derivatives(t, x, &self.input, dx);
    }
}

/// Why a replay stopped.
#[derive(Clone, Debug, PartialEq)]
pub struct ReplayFailure {
    /// The time (s) at which the state stopped being finite.
    pub time_s: f64,
}

/// One re-anchoring segment: samples `start..end` and the position offset `c` removed from
/// their position residuals (and added to the state at `end`).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Segment {
    /// The first sample.
    pub start: usize,
    /// One past the last sample.
    pub end: usize,
    /// The mean position residual `mean(y − ŷ)` over the segment (m).
    pub offset_m: f64,
}

/// Replays `prepared` (of `record`) through the first plant of `plants`, calling `visit` with
/// each sample index and the model's outputs there. When `anchored` (and the record has
/// anchors) returns the re-anchoring segments, whose offsets the caller removes from the
/// position residuals; otherwise an empty list.
///
/// # Errors
/// [`ReplayFailure`] when the state becomes non-finite.
pub fn replay(
    plants: &ScenarioPlants,
    record: &Record,
    prepared: &PreparedRecord,
    anchored: bool,
    visit: &mut dyn FnMut(usize, &PlantOutputs),
) -> Result<Vec<Segment>, ReplayFailure> {
    match plants {
        ScenarioPlants::Paper(p) => replay_plant(&p[0].plant, record, prepared, anchored, visit),
        ScenarioPlants::TwoChamber(p) => {
            replay_plant(&p[0].plant, record, prepared, anchored, visit)
        }
        // A plant model this module does not know yet cannot be replayed.
        _ => Err(ReplayFailure { time_s: f64::NAN }),
    }
}

fn replay_plant<P: Plant<N>, const N: usize>(
    plant: &P,
    record: &Record,
    prepared: &PreparedRecord,
    anchored: bool,
    visit: &mut dyn FnMut(usize, &PlantOutputs),
) -> Result<Vec<Segment>, ReplayFailure> {
    let t = &record.time_s;
    let mut x = plant.rest_state(prepared.initial_position_m, prepared.load_n[0]);
    let anchored = anchored && !prepared.anchors.is_empty();
    let measured = prepared.position_m.as_deref().filter(|_| anchored);
    let mut segments = Vec::new();
    let mut next_anchor = prepared.anchors.iter().copied().peekable();
    let (mut seg_start, mut seg_sum) = (0usize, 0.0f64);
    let n = t.len();
    for i in 0..n {
        let next_load = prepared.load_n[(i + 1).min(n - 1)];
        let dt = if i + 1 < n { t[i + 1] - t[i] } else { 1.0 };
        let input = PlantInput {
            spool_command_m: prepared.input[i],
            load_force_n: prepared.load_n[i],
            load_force_rate_n_per_s: (next_load - prepared.load_n[i]) / dt,
        };
        if let Some(y) = measured {
            if next_anchor.peek() == Some(&i) {
                next_anchor.next();
                let offset_m = seg_sum / (i - seg_start) as f64;
                segments.push(Segment {
                    start: seg_start,
                    end: i,
                    offset_m,
                });
                x[0] += offset_m;
                (seg_start, seg_sum) = (i, 0.0);
            }
            let o = plant.outputs(&x, &input);
            seg_sum += y[i] - o.position_m;
            visit(i, &o);
        } else {
            visit(i, &plant.outputs(&x, &input));
        }
        if i + 1 < n {
            let sys = Held { plant, input };
            integrate_rk4(&sys, t[i], t[i + 1], prepared.steps[i], &mut x)
                .map_err(|_| ReplayFailure { time_s: t[i + 1] })?;
        }
    }
    if measured.is_some() {
        segments.push(Segment {
            start: seg_start,
            end: n,
            offset_m: seg_sum / (n - seg_start) as f64,
        });
    }
    Ok(segments)
}
