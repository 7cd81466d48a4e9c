//! `L` models of one kind advanced together in lockstep: [`PlantLanes`].
//!
//! A batched study (`vscpid_sim::batch`) integrates `L` independent
//! runs at the same instants. Their states are held as structure-of-arrays
//! (`x[component][lane]`), each lane with its own model (its own drawn parameters), held spool
//! command and load. An implementation evaluates every lane's right-hand side with **exactly the
//! arithmetic of the scalar [`Plant::derivatives`]** of that lane's model (same operations, same
//! order), so a lane gives the bits of the run alone; the point is that `L` independent
//! evaluations overlap in the core (and vectorise where they are branch-free), where one run is
//! bound by the latency of its derivative chain.

use crate::plant::{Plant, PlantOutputs};

/// `L` models of type [`PlantLanes::Model`] evaluated together (see the module docs).
pub trait PlantLanes<const N: usize, const L: usize>: Sized {
    /// The scalar model of one lane.
    type Model: Plant<N> + Clone;

    /// The lanes of `models`, with the spool command zero in every lane; `Err` with the reason
    /// when these models cannot share a batch (e.g. different model structure).
    ///
    /// # Errors
    /// The reason, for the caller to run the models one at a time instead.
    fn try_new(models: &[Self::Model; L]) -> Result<Self, &'static str>;

    /// Holds spool command `spool_m[i]` (m) in lane `i` over the next sample interval
    /// (zero-order hold), as `PlantInput::spool_command_m`.
    fn hold_spool(&mut self, spool_m: &[f64; L]);

    /// `dx = f(x)` of every lane under the held spool commands, with load force `load_n[i]`
    /// (N) and its rate `load_rate[i]` (N/s), `None` meaning a zero rate in every lane: in lane
    /// `i`, the bits of `Plant::derivatives` of lane `i`'s model with that input.
    fn derivatives(
        &self,
        x: &[[f64; L]; N],
        load_n: &[f64; L],
        load_rate: Option<&[f64; L]>,
        dx: &mut [[f64; L]; N],
    );

    /// The physical outputs of every lane at state `x` under the held spool commands and load
    /// force `load_n[i]` (N): in lane `i`, the bits of `Plant::outputs` of lane `i`'s model with
    /// that input.
    fn outputs(&self, x: &[[f64; L]; N], load_n: &[f64; L], out: &mut [PlantOutputs; L]);

    /// The true position, velocity and acceleration of every lane (`kinematics[0]`, `[1]`,
    /// `[2]`): the first three fields of [`PlantLanes::outputs`], bit for bit, for a caller that
    /// needs nothing else (a study's lockstep batch with ideal sensing). The default takes them
    /// from `outputs`; a model whose state holds them copies them.
    #[inline(always)]
    fn kinematics(&self, x: &[[f64; L]; N], load_n: &[f64; L], kinematics: &mut [[f64; L]; 3]) {
        let mut out = [PlantOutputs::default(); L];
        self.outputs(x, load_n, &mut out);
        for (i, o) in out.iter().enumerate() {
            kinematics[0][i] = o.position_m;
            kinematics[1][i] = o.velocity_m_s;
            kinematics[2][i] = o.acceleration_m_s2;
        }
    }
}
