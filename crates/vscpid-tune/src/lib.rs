//! Controller tuning under the constraints of a real valve and real oil.
//!
//! [`tune()`] searches the named keys of one controller of a scenario (any law: PID, VSPID,
//! VSCPID, SMC) for the best robust value of a metric over a spread of plants ([`plants`]: a
//! Monte Carlo sample of a study's uncertainty, or an identification's confidence intervals),
//! subject to [`constraints`]: the spool at its stop for at most 2 % of the run, a bounded
//! control roughness, chamber pressures between the floor (with a margin) and the supply, the
//! piston inside its stroke, no failed run, Theorem 1 for the VS laws, and gain and phase
//! margins of the loop linearised about mid-stroke with the sampling delay ([`linear`]). The
//! result is checked on fresh out-of-sample plants. Numerics only: nothing here prints or
//! writes files.

pub mod analysis;
pub mod constraints;
pub mod error;
pub mod keys;
pub mod linear;
pub mod plants;
pub mod tune;

pub use analysis::{analyze, Analysis, AnalysisOptions};
pub use constraints::{Enforce, Limits};
pub use error::TuneError;
pub use plants::PlantSpread;
pub use tune::{tune, tune_with_cancel, Aggregate, Evaluation, TuneOptions, TuneResult};
