//! # vscpid-paper
//!
//! The paper's experiments, Theorem 1 inputs and claims: the reproduction of "A novel variable
//! structure compensation PID control (VSCPID) for trajectory tracking of asymmetrical hydraulic
//! cylinder systems" as a library, which the `vscpid` CLI, the Python package and the FMUs drive.
//!
//! * [`reproduce`](mod@reproduce): the two experiments × two plant models × three laws, run,
//!   classified (`vscpid_sim::outcome`) and judged ([`reproduce::reproduce`], [`reproduce::reproduce_with`]);
//! * [`theorem1`](mod@theorem1): a scenario's VSCPID gains → Theorem 1's inputs (eq. (9)–(10))
//!   and report;
//! * [`claims`]: the six claims, each with its printed rule, giving a [`verdict::Verdict`] and
//!   the comparisons that decided it;
//! * [`verdict`]: the types the claims compare and return;
//! * [`claim_map`]: the six verdicts over many readings of what the paper leaves open (sample
//!   rate, switching function, load, references, valve, PID integral gain, …), a search for the
//!   reading under which the most hold (`vscpid claims`).
//!
//! ```
//! use vscpid_paper::reproduce::{reproduce, Options};
//! use vscpid_paper::verdict::Verdict;
//!
//! let r = reproduce(&Options { duration_s: Some(0.02) }).unwrap();
//! for (model, claims) in vscpid_paper::reproduce::MODELS.iter().zip(&r.claims) {
//!     for c in claims {
//!         assert!(matches!(c.verdict, Verdict::Holds | Verdict::Partly | Verdict::DoesNotHold));
//!         println!("{} model, claim {}: {} ({})", model.id, c.number, c.verdict, c.rule);
//!     }
//! }
//! ```

pub mod claim_map;
pub mod claims;
mod error;
pub mod reproduce;
pub mod theorem1;
pub mod verdict;

pub use error::PaperError;
pub use reproduce::{reproduce, reproduce_with, Reproduction};
pub use theorem1::{theorem1, theorem1_margins, Theorem1};
pub use verdict::{ClaimOutcome, Law, Verdict};
