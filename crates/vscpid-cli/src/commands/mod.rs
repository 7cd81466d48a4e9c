//! One module per command. Later commands (`bench`, `montecarlo`, `merge`, `tune`) go here too,
//! each with an `Args` (clap) and an `execute(&Context, &Args)`.

pub mod analyze;
pub mod bench;
pub mod claims;
mod common;
pub mod excite;
pub mod fmu;
pub mod identify;
pub mod merge;
pub mod montecarlo;
pub mod reproduce;
pub mod run;
pub mod scenario;
pub mod stability;
pub mod tune;

/// Options shared by every command.
#[derive(Clone, Copy, Debug, Default)]
pub struct Context {
    /// `--quiet`: no progress bars.
    pub quiet: bool,
}
