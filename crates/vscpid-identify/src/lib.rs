//! Identification of vscpid plants from measured records.
//!
//! An engineer logs the valve input and the piston position (and, better, the chamber
//! pressures) on a bench; [`identify()`] estimates the named scenario keys of the plant by
//! replaying the record's input through the library's own plant ([`replay`]) and minimising
//! the noise-weighted output error with Levenberg–Marquardt ([`fit`]), from several starts.
//! It returns the estimates with standard errors, 95 % confidence intervals and their
//! correlation ([`stats`]), MATLAB-`compare` fit percentages and residual whiteness per
//! record and signal, and an identifiability report ([`findings`], its types in [`report`]) that names what the data
//! cannot tell and what measurement would. [`excite()`] designs an excitation for a plant and
//! simulates its response, for trying the workflow without a bench.
//!
//! Numerics only: nothing here prints or writes files; the command line and Python render
//! and write the results.

pub mod error;
pub mod excite;
pub mod findings;
pub mod fit;
pub mod identify;
pub mod model;
pub mod params;
pub mod record;
pub mod replay;
pub mod report;
pub mod scales;
pub mod stats;

pub use error::IdentifyError;
pub use excite::{excite, Excitation, ExcitationKind, ExciteOptions};
pub use fit::Progress;
pub use identify::{
    identify, identify_with_cancel, Identification, IdentifyOptions, InputChoice, NoiseLevel,
};
pub use record::{ColumnMap, Record, Signal};
pub use replay::InputKind;
pub use report::{Finding, FindingKind, ParameterEstimate, RecordComparison, SignalFit};
