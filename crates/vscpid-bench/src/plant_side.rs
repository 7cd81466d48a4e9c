//! The plant side of a lockstep batch alone: [`PlantSide`].
//!
//! A batched study run (`vscpid_sim::batch`) costs its plant side (holding each lane's spool
//! command, the lanes' RK4 integration, the kinematics at each sample: what a batch with ideal
//! sensing and the core metrics reads of the outputs) plus its per-sample part
//! (sensing, the control law, counters, metrics, outcome). To know how much of a batch each
//! part takes, and so what a faster per-sample part could at best give, [`PlantSide`] replays
//! the plant side of real runs with nothing else: it records the spool commands of `L` runs
//! made one at a time, then integrates the `L` plants in lockstep under those commands, exactly
//! as a batch does. Because the lanes give the scalar model's bits, the replay retraces the
//! recorded trajectories bit for bit (`tests/plant_side.rs` checks it), so its cost is that of
//! the same states, branches and all.
//!
//! The replay holds the load at zero (and so skips the batch's evaluation of the load per
//! right-hand side): it is for scenarios without a load during the run, such as `vscpid bench`'s
//! 1 s runs of `paper-dynamic`, whose load step comes at 1 s. [`PlantSide::record`] refuses
//! runs with a load at any sample.

use std::hint::black_box;

use vscpid_ode::{integrate_rk4_lanes, OdeError};
use vscpid_plant::{PaperLanes, PaperModel, Plant, PlantLanes, TwoChamberLanes, TwoChamberModel};
use vscpid_sim::batch::LANES;
use vscpid_sim::scenario::ScenarioPlants;
use vscpid_sim::simd::LaneKernel;
use vscpid_sim::{MetricNeeds, PreparedScenario, Recorder};

use crate::divider::DividerOps;
use crate::HeldLanes;

/// The recorded spool commands of `L` runs and their plants, ready to be replayed in lockstep
/// (see the module docs).
pub struct PlantSide<B, const N: usize, const L: usize> {
    lanes: B,
    x0: [[f64; L]; N],
    /// `commands[k][i]`: lane `i`'s spool command (m) computed at sample `k`, held until
    /// sample `k + 1`.
    commands: Vec<[f64; L]>,
    /// `positions[k][i]`: lane `i`'s position (m) at sample `k`, as recorded.
    positions: Vec<[f64; L]>,
    sample_period_s: f64,
    substeps: usize,
}

impl<B: PlantLanes<N, L>, const N: usize, const L: usize> PlantSide<B, N, L> {
    /// Runs controller `runs[i].1` of scenario `runs[i].0` one at a time and records its spool
    /// commands and positions; `plant_of` gives a scenario's plant (`None` when it is not of this
    /// lane type). The scenarios must share their timing and have no load at any sample; the
    /// replay is then checked once to retrace every recorded position bit for bit.
    ///
    /// # Errors
    /// The reason, when the runs cannot be replayed together or the replay does not retrace
    /// them.
    pub fn record(
        runs: &[(&PreparedScenario, usize); L],
        plant_of: impl Fn(&PreparedScenario) -> Option<B::Model>,
    ) -> Result<Self, String> {
        let config = *runs[0].0.run_config();
        let mut models = Vec::with_capacity(L);
        let mut x0 = [[0.0; L]; N];
        let samples = config.last_sample() as usize + 1;
        let mut commands = vec![[0.0; L]; samples];
        let mut positions = vec![[0.0; L]; samples];
        for (i, &(p, index)) in runs.iter().enumerate() {
            if *p.run_config() != config {
                return Err("the runs do not share their timing".into());
            }
            let plant = plant_of(p).ok_or("a plant of another model or with several phases")?;
            let x: [f64; N] = plant.rest_state(p.scenario().initial_position_m, 0.0);
            for c in 0..N {
                x0[c][i] = x[c];
            }
            models.push(plant);
            let mut rec = Recorder::with_capacity(samples);
            p.run(index, MetricNeeds::CORE, &mut [&mut rec])
                .map_err(|e| format!("{}: {e}", p.scenario().name))?;
            if rec.records.len() != samples {
                return Err(format!("{}: the run stopped early", p.scenario().name));
            }
            for (k, r) in rec.records.iter().enumerate() {
                if r.load_force_n != 0.0 {
                    return Err(format!(
                        "{}: a load of {} N at {} s (the replay holds the load at zero)",
                        p.scenario().name,
                        r.load_force_n,
                        r.time_s
                    ));
                }
                commands[k][i] = r.spool_command_m;
                positions[k][i] = r.plant.position_m;
            }
        }
        let models: [B::Model; L] = models
            .try_into()
            .map_err(|_| "wrong number of runs".to_string())?;
        let lanes = B::try_new(&models).map_err(str::to_string)?;
        let mut side = Self {
            lanes,
            x0,
            commands,
            positions: Vec::new(),
            sample_period_s: config.sample_period_s(),
            substeps: config.substeps,
        };
        // The replay must retrace the runs (it would not under a load between samples, which
        // the records cannot show): checked once here, bit for bit.
        let mut first_difference = None;
        side.replay(|k, kinematics| {
            for (i, &got) in kinematics[0].iter().enumerate() {
                let want = positions[k][i];
                if first_difference.is_none() && got.to_bits() != want.to_bits() {
                    first_difference = Some((k, i, got, want));
                }
            }
        })
        .map_err(|e| e.to_string())?;
        if let Some((k, i, got, want)) = first_difference {
            return Err(format!(
                "the replay leaves the recorded run {i} at sample {k} ({got:e} m against \
                 {want:e} m): the runs are not of the kind it can replay"
            ));
        }
        side.positions = positions;
        Ok(side)
    }

    /// The positions (m) of every lane at every sample, as the runs recorded them.
    pub fn recorded_positions(&self) -> &[[f64; L]] {
        &self.positions
    }

    /// Replays the plant side: from the initial states, at every sample interval holds the
    /// recorded commands, integrates the lanes in lockstep with the runs' RK4 substeps and
    /// evaluates the kinematics (`PlantLanes::kinematics`: position, velocity, acceleration) at
    /// the new sample, as a batch with ideal sensing and the core metrics does. Calls
    /// `at_sample(k, kinematics)` at every sample `k ≥ 1`.
    ///
    /// # Errors
    /// As [`integrate_rk4_lanes`] (a bad interval or substep count).
    #[inline(always)]
    pub fn replay(
        &mut self,
        mut at_sample: impl FnMut(usize, &[[f64; L]; 3]),
    ) -> Result<[[f64; L]; N], OdeError> {
        let mut x = self.x0;
        let mut failed = [None; L];
        let mut out = [[0.0; L]; 3];
        let ts = self.sample_period_s;
        let lanes = &mut self.lanes;
        for k in 1..self.commands.len() {
            lanes.hold_spool(&self.commands[k - 1]);
            let sys = HeldLanes {
                lanes: &*lanes,
                load_n: [0.0; L],
            };
            let (t0, t1) = ((k - 1) as f64 * ts, k as f64 * ts);
            integrate_rk4_lanes(&sys, t0, t1, self.substeps, &mut x, &mut failed)?;
            lanes.kinematics(&x, &[0.0; L], &mut out);
            at_sample(k, &out);
        }
        Ok(x)
    }

    /// [`PlantSide::replay`] for timing: the kinematics are kept from being optimised away, and
    /// nothing else is done with them.
    ///
    /// # Errors
    /// As [`PlantSide::replay`].
    #[inline(always)]
    pub fn replay_for_timing(&mut self) -> Result<[[f64; L]; N], OdeError> {
        self.replay(|_, out| {
            black_box(out);
        })
    }
}

/// The paper plant of a scenario with one plant phase (for [`PlantSide::record`]).
pub fn paper_plant_of(p: &PreparedScenario) -> Option<PaperModel> {
    match p.plants() {
        ScenarioPlants::Paper(phases) if phases.len() == 1 => Some(phases[0].plant),
        _ => None,
    }
}

/// The two-chamber plant of a scenario with one plant phase (for [`PlantSide::record`]).
pub fn two_chamber_plant_of(p: &PreparedScenario) -> Option<TwoChamberModel> {
    match p.plants() {
        ScenarioPlants::TwoChamber(phases) if phases.len() == 1 => Some(phases[0].plant),
        _ => None,
    }
}

/// The plant sides of every controller's batch of [`LANES`] scenarios of one model (the paper
/// or the two-chamber model, as the scenarios say): what `vscpid bench` replays.
pub enum PlantSides {
    /// Paper-model batches.
    Paper(Vec<PlantSide<PaperLanes<LANES>, 3, LANES>>),
    /// Two-chamber batches.
    TwoChamber(Vec<PlantSide<TwoChamberLanes<LANES>, 6, LANES>>),
}

impl PlantSides {
    /// Records [`PlantSide`]s of controller `0..` of the [`LANES`] scenarios `lanes`, one per
    /// controller, of the model of `lanes[0]`.
    ///
    /// # Errors
    /// Not [`LANES`] scenarios, or as [`PlantSide::record`].
    pub fn record(lanes: &[PreparedScenario]) -> Result<Self, String> {
        let Some(first) = lanes.first() else {
            return Err("no scenarios".into());
        };
        if lanes.len() != LANES {
            return Err(format!("{} scenarios, not {LANES}", lanes.len()));
        }
        Ok(match first.plants() {
            ScenarioPlants::Paper(_) => Self::Paper(record_each(lanes, paper_plant_of)?),
            ScenarioPlants::TwoChamber(_) => {
                Self::TwoChamber(record_each(lanes, two_chamber_plant_of)?)
            }
            _ => return Err("a plant model without lockstep lanes".into()),
        })
    }

    /// The model's divisions and square roots per right-hand side.
    pub fn divider_ops(&self) -> DividerOps {
        match self {
            Self::Paper(_) => DividerOps::PAPER,
            Self::TwoChamber(_) => DividerOps::TWO_CHAMBER,
        }
    }

    /// Replays every controller's batch once ([`PlantSide::replay_for_timing`]), compiled for
    /// the process's SIMD path ([`vscpid_sim::simd::simd_path`], as the batches are; the
    /// replay keeps its [`LANES`] lanes on every path).
    ///
    /// # Errors
    /// As [`PlantSide::replay`].
    pub fn replay(&mut self) -> Result<(), OdeError> {
        vscpid_sim::simd::run(Replay(self))
    }
}

/// [`PlantSides::replay`] as a [`LaneKernel`]: the path's instructions, [`LANES`] lanes.
struct Replay<'a>(&'a mut PlantSides);

impl LaneKernel for Replay<'_> {
    type Output = Result<(), OdeError>;

    #[inline(always)]
    fn run_lanes<const IGNORED: usize>(self) -> Self::Output {
        match self.0 {
            PlantSides::Paper(sides) => replay_each(sides),
            PlantSides::TwoChamber(sides) => replay_each(sides),
        }
    }
}

fn record_each<B: PlantLanes<N, LANES>, const N: usize>(
    lanes: &[PreparedScenario],
    plant_of: impl Fn(&PreparedScenario) -> Option<B::Model> + Copy,
) -> Result<Vec<PlantSide<B, N, LANES>>, String> {
    (0..lanes[0].controller_count())
        .map(|ci| {
            let runs: [(&PreparedScenario, usize); LANES] =
                core::array::from_fn(|i| (&lanes[i], ci));
            PlantSide::record(&runs, plant_of)
        })
        .collect()
}

#[inline(always)]
fn replay_each<B: PlantLanes<N, LANES>, const N: usize>(
    sides: &mut [PlantSide<B, N, LANES>],
) -> Result<(), OdeError> {
    for side in sides {
        black_box(side.replay_for_timing()?);
    }
    Ok(())
}
