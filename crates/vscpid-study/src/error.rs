//! The crate's error type.

use std::path::PathBuf;

/// Everything that can go wrong in a study. Messages name the field, the value and the allowed
/// range (or the file and the line) so that a user can fix the input without reading the code.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum StudyError {
    /// A `[montecarlo]` key (or a command-line value) is out of its allowed range.
    #[error("invalid `{field}` = {value}: {allowed}")]
    Invalid {
        /// Dotted path of the key, e.g. `montecarlo.parameters.mass.std`.
        field: String,
        /// The offending value as written.
        value: String,
        /// The allowed range or the rule that was broken.
        allowed: String,
    },
    /// The scenario file is not valid TOML or its `[montecarlo]` section does not parse.
    #[error("cannot parse {what}: {message}")]
    Parse {
        /// What was parsed (a file name or a section).
        what: String,
        /// The parser's message (with line and column when known).
        message: String,
    },
    /// Shards that cannot be merged (different studies, missing or duplicate shards, damaged runs).
    #[error("cannot merge: {0}")]
    Merge(String),
    /// A file could not be read or written.
    #[error("{action} {path}: {source}")]
    Io {
        /// "cannot read", "cannot write", ...
        action: &'static str,
        /// The file.
        path: PathBuf,
        /// The cause.
        #[source]
        source: std::io::Error,
    },
    /// A runs file is damaged (wrong header, unparsable number, out-of-order index).
    #[error("{path}:{line}: {message}")]
    Runs {
        /// The runs file.
        path: PathBuf,
        /// 1-based line number.
        line: u64,
        /// What is wrong.
        message: String,
    },
    /// A simulation could not be set up (bad scenario, unknown controller, ...).
    #[error("simulation setup: {0}")]
    Setup(String),
    /// The optimiser failed.
    #[error("tuning: {0}")]
    Tune(String),
    /// Every run of the study failed for every controller: no metric has a single value.
    #[error(
        "no valid run: all {runs} runs failed for every controller ({reasons}); the \
         `<controller>.error` columns of runs.csv hold each run's message"
    )]
    NoValidRun {
        /// Runs in the study (or shard).
        runs: u64,
        /// Per controller, the reasons with their counts.
        reasons: String,
    },
    /// Writing the output folder failed or was refused (a special file under an output name,
    /// a foreign non-empty folder, a folder another writer holds, ...): vscpid's one writer's
    /// error, with its message.
    #[error(transparent)]
    Output(#[from] vscpid_output::OutputError),
    /// The evaluator asked the study to stop ([`crate::Evaluator::interrupted`]): the runs
    /// file and the summaries are not written, the folder's manifest stays `complete = false`.
    #[error("the study was interrupted")]
    Interrupted,
    /// A file the study reads (a shard's `study.toml`, `scenario.toml` or `runs.csv`, a CSV
    /// reference) is not a regular file within its size limit, or cannot be read.
    #[error(transparent)]
    Input(#[from] vscpid_output::InputError),
    /// Plotting failed.
    #[error("plot {path}: {message}")]
    Plot {
        /// The plot file.
        path: PathBuf,
        /// The backend's message.
        message: String,
    },
}

impl StudyError {
    /// Shorthand for [`StudyError::Invalid`].
    pub fn invalid(
        field: impl Into<String>,
        value: impl std::fmt::Display,
        allowed: impl Into<String>,
    ) -> Self {
        Self::Invalid {
            field: field.into(),
            value: value.to_string(),
            allowed: allowed.into(),
        }
    }

    /// Shorthand for [`StudyError::Io`].
    pub fn io(action: &'static str, path: impl Into<PathBuf>, source: std::io::Error) -> Self {
        Self::Io {
            action,
            path: path.into(),
            source,
        }
    }
}
