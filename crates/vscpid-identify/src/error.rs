//! The errors of identification: each names the file, line, column, key or option at fault,
//! the value found and what is allowed.

use vscpid_sim::{ScenarioError, SimError};

/// Why an identification (or an excitation) could not be made.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum IdentifyError {
    /// A measured record is unusable: the message names the record (its file), the line of
    /// the file where known, and the column.
    #[error("{record}{}: {message}", line.map(|l| format!(", line {l}")).unwrap_or_default())]
    Data {
        /// The record's name (its file path for a CSV).
        record: String,
        /// The 1-based line of the file (the header is line 1), where one is at fault.
        line: Option<u64>,
        /// What is wrong and what is allowed.
        message: String,
    },
    /// A fitted key (`--fit`, `--bounds`, `--start`, the `[identify]` table) is unknown, not a
    /// number, not a parameter of the scenario's plant, or its bounds and start disagree.
    #[error("{key}: {message}")]
    Key {
        /// The scenario key as given.
        key: String,
        /// What is wrong and what is allowed.
        message: String,
    },
    /// An option has a value outside its range.
    #[error("{option} = {value}: {allowed}")]
    Option {
        /// The option, as the command line or the `[identify]` table spells it.
        option: String,
        /// The value given.
        value: String,
        /// What is allowed.
        allowed: String,
    },
    /// The scenario (with the fitted values written in) is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// Building or simulating the scenario's plant failed.
    #[error(transparent)]
    Sim(#[from] SimError),
    /// No start of the fit reached a finite cost.
    #[error("the fit failed from every start: {0}")]
    Fit(String),
    /// The caller's cancel flag was set ([`crate::identify_with_cancel`]): the fit stopped
    /// before its end; nothing was estimated.
    #[error("the identification was cancelled")]
    Cancelled,
}

impl IdentifyError {
    pub(crate) fn data(record: &str, line: Option<u64>, message: impl Into<String>) -> Self {
        Self::Data {
            record: record.to_string(),
            line,
            message: message.into(),
        }
    }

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

/// The closest of `candidates` to `given` (Levenshtein distance at most a third of its
/// length, at least 2), for "did you mean" hints.
pub fn closest<'a>(given: &str, candidates: impl IntoIterator<Item = &'a str>) -> Option<&'a str> {
    let limit = (given.len() / 3).max(2);
    candidates
        .into_iter()
        .map(|c| (strsim::levenshtein(given, c), c))
        .filter(|(d, _)| *d <= limit)
        .min_by_key(|(d, _)| *d)
        .map(|(_, c)| c)
}

/// `" (did you mean `x`?)"` or nothing.
pub(crate) fn did_you_mean<'a>(
    given: &str,
    candidates: impl IntoIterator<Item = &'a str>,
) -> String {
    closest(given, candidates)
        .map(|c| format!(" (did you mean `{c}`?)"))
        .unwrap_or_default()
}
