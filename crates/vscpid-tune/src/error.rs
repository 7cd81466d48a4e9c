//! The errors of tuning, each naming the key, option or file at fault and what is allowed.

use vscpid_identify::IdentifyError;
use vscpid_sim::{ScenarioError, SimError};
use vscpid_study::StudyError;

/// Why a tuning could not be made.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum TuneError {
    /// A tuned key or bound is unknown or out of range.
    #[error("{key}: {message}")]
    Key {
        /// The key as given.
        key: String,
        /// What is wrong and what is allowed.
        message: String,
    },
    /// An option is out of range.
    #[error("{option} = {value}: {allowed}")]
    Option {
        /// The option.
        option: String,
        /// The value given.
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// A plant-spread file (an identification's fit.csv) is unusable.
    #[error("{file}: {message}")]
    File {
        /// The file.
        file: String,
        /// What is wrong.
        message: String,
    },
    /// No evaluated candidate meets every constraint.
    #[error("{0}")]
    Infeasible(String),
    /// The caller's cancel flag was set ([`crate::tune::tune_with_cancel`]): the tuning
    /// stopped before its end; nothing was chosen.
    #[error("the tuning was cancelled")]
    Cancelled,
    /// The scenario is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// A simulation could not be set up.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// The plant spread could not be sampled.
    #[error(transparent)]
    Study(#[from] StudyError),
    /// Writing identified values into a plant failed.
    #[error(transparent)]
    Identify(#[from] IdentifyError),
}

impl TuneError {
    pub(crate) fn key(key: &str, message: impl Into<String>) -> Self {
        Self::Key {
            key: key.to_string(),
            message: message.into(),
        }
    }

    pub(crate) fn option(
        option: &str,
        value: impl std::fmt::Display,
        allowed: impl Into<String>,
    ) -> Self {
        Self::Option {
            option: option.to_string(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }
}
