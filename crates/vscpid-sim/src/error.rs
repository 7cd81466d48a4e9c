//! Error types of the simulator.

use vscpid_control::ConfigError;
use vscpid_ode::OdeError;
use vscpid_output::InputError;
use vscpid_plant::ParamError;

/// Why a scenario was rejected. Every variant names the key path (e.g.
/// `plant.twochamber.mass_kg`, `controllers[1].kp`), the value and the allowed range.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum ScenarioError {
    /// A scenario that cannot be read as one (e.g. a file without the required top-level keys).
    #[error("scenario TOML: {0}")]
    Parse(String),
    /// The text is not TOML.
    #[error("scenario TOML: line {line}, column {column} (`{line_text}`): {message}")]
    Syntax {
        /// 1-based line of the error (0 when the parser gave no place).
        line: usize,
        /// 1-based column.
        column: usize,
        /// The start of that line as written.
        line_text: String,
        /// The parser's message.
        message: String,
    },
    /// A key has a value of the wrong type or an unknown variant, or a table lacks a key it
    /// needs: the key path (`controllers[2].kp`, `plant.twochamber.bulk_modulus_pa`) and the
    /// line of that key (of the table's own header for a missing key).
    #[error("{path} (line {line}, column {column}): {message}")]
    Key {
        /// Key path.
        path: String,
        /// 1-based line of the key.
        line: usize,
        /// 1-based column of the key.
        column: usize,
        /// What is wrong (serde's message: the type found and the one expected, or the
        /// variants allowed).
        message: String,
    },
    /// The scenario file itself could not be read (not a regular file, too large, not UTF-8).
    #[error(transparent)]
    Read(InputError),
    /// A file the scenario names could not be read (`key` is the key that names it).
    #[error("{key}: {source}")]
    File {
        /// The key naming the file, e.g. `reference.path`.
        key: &'static str,
        /// Why it could not be read (names the file).
        source: InputError,
    },
    /// A key that the table (for the variant its `kind` picks) does not have.
    #[error("unknown key `{key}` in [{table}]: allowed keys are {allowed}")]
    UnknownKey {
        /// The table, e.g. `sensing (kind = "ideal")` or `controllers[1] (kind = "pid")`.
        table: String,
        /// The unknown key.
        key: String,
        /// The keys the table has, comma-separated.
        allowed: String,
    },
    /// Two keys that cannot go together, or a key without the one it needs (a datasheet key
    /// beside the raw key it determines, a rated flow without its pressure drop).
    #[error("{key} and {other}: {reason}")]
    KeyConflict {
        /// The key path of the key at fault.
        key: String,
        /// The key path of the other key.
        other: String,
        /// Why, and what to give instead.
        reason: String,
    },
    /// A value of the scenario itself is out of range.
    #[error("{path} = {value} is out of range (allowed: {allowed})")]
    Invalid {
        /// Key path.
        path: String,
        /// The value as written.
        value: String,
        /// The allowed range in words.
        allowed: String,
    },
    /// A plant parameter was rejected by the plant crate.
    #[error("{section}.{source}")]
    Param {
        /// `plant.paper`, `plant.twochamber`, or `uncertainty (scaled plant.…)`.
        section: String,
        /// The plant crate's error (names the field, the value and the range).
        source: ParamError,
    },
    /// A controller setting was rejected by the control crate.
    #[error("{path} = {value}: {source}")]
    Controller {
        /// Key path, e.g. `controllers[2].lambda1`.
        path: String,
        /// The value.
        value: f64,
        /// The control crate's error (states the allowed range).
        source: ConfigError,
    },
    /// The reference table could not be read.
    #[error("reference.path ({path}): {source}")]
    Table {
        /// The CSV path.
        path: String,
        /// What was wrong.
        source: TableError,
    },
    /// Two `[[controllers]]` entries have the same display name, or names that map to the
    /// same file stem ([`crate::scenario::file_stem`]), so their output files would collide.
    #[error(
        "controllers[{first}] (name \"{first_name}\") and controllers[{second}] (name \"{second_name}\") {why}: controller names must be unique and map to distinct file names"
    )]
    DuplicateController {
        /// Index of the earlier entry.
        first: usize,
        /// Its display name.
        first_name: String,
        /// Index of the later entry.
        second: usize,
        /// Its display name.
        second_name: String,
        /// `have the same name` or ``both map to the file stem `…` ``.
        why: String,
    },
    /// The two-chamber plant cannot hold the load at `t = 0` at rest with the valve closed.
    #[error(
        "the load at t = 0 ([[disturbance]]: {load_n} N) cannot be held at rest at \
         initial_position_m = {position_m} m: the chambers would start at p1 = {:.3} MPa, \
         p2 = {:.3} MPa, outside [pressure_floor_pa, supply_pressure_pa] = [{:.3}, {:.3}] MPa \
         (allowed: a load in [{min_n:.1}, {max_n:.1}] N, the capacity of the supply on the \
         piston areas of plant.twochamber scaled by [uncertainty])",
        cap_pressure_pa / 1e6,
        rod_pressure_pa / 1e6,
        floor_pa / 1e6,
        supply_pa / 1e6
    )]
    RestLoad {
        /// The load at `t = 0` (N).
        load_n: f64,
        /// The initial position (m).
        position_m: f64,
        /// The cap-side pressure the rest state would need (Pa).
        cap_pressure_pa: f64,
        /// The rod-side pressure the rest state would need (Pa).
        rod_pressure_pa: f64,
        /// `pressure_floor_pa` (Pa).
        floor_pa: f64,
        /// `supply_pressure_pa` (Pa).
        supply_pa: f64,
        /// The smallest load held at rest (N).
        min_n: f64,
        /// The largest load held at rest (N).
        max_n: f64,
    },
    /// No built-in scenario has that name.
    #[error("no built-in scenario `{name}` (known: {known})")]
    UnknownBuiltin {
        /// The requested name.
        name: String,
        /// The known names, comma separated.
        known: String,
    },
}

/// Why a table could not become a reference.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum TableError {
    /// Fewer than two rows.
    #[error("the reference table needs at least 2 rows, got {0}")]
    TooShort(usize),
    /// More rows than [`crate::reference::MAX_TABLE_ROWS`].
    #[error("the reference table has more than {0} rows (allowed: at most {0})")]
    TooLong(usize),
    /// A non-finite value.
    #[error("row {row}: {column} = {value} is not finite")]
    NonFinite {
        /// 1-based data row.
        row: usize,
        /// Column name.
        column: &'static str,
        /// The value.
        value: f64,
    },
    /// Times not strictly increasing.
    #[error("row {row}: time_s = {time_s} does not increase (allowed: strictly increasing)")]
    NotIncreasing {
        /// 1-based data row.
        row: usize,
        /// The offending time.
        time_s: f64,
    },
    /// A malformed CSV file.
    #[error("reading the reference CSV: {0}")]
    Csv(String),
    /// The time and position columns have different lengths.
    #[error("time_s has {time_rows} rows but position_m has {position_rows} (allowed: equal)")]
    LengthMismatch {
        /// Rows of `time_s`.
        time_rows: usize,
        /// Rows of `position_m`.
        position_rows: usize,
    },
    /// The rows are finite but so close in time (or so large) that the spline overflows.
    #[error(
        "row {row}: the spline through the table is not finite (rows too close in time or \
         positions too large; allowed: finite slope and jerk on every interval)"
    )]
    IllConditioned {
        /// 1-based data row at which the spline first became non-finite.
        row: usize,
    },
}

/// Why a run stopped.
#[derive(Clone, Debug, PartialEq, thiserror::Error)]
#[non_exhaustive]
pub enum SimError {
    /// A plant state became NaN or infinite.
    #[error("plant `{plant}`: state `{state}` became non-finite at t = {time_s} s")]
    NonFinite {
        /// Plant name.
        plant: &'static str,
        /// Name of the first non-finite state (from `Plant::state_names`).
        state: &'static str,
        /// End time of the RK4 substep after which it was found (s).
        time_s: f64,
    },
    /// The integrator refused the interval or configuration.
    #[error("integrator: {0}")]
    Ode(OdeError),
    /// The run configuration is invalid.
    #[error("run configuration: {field} = {value} is out of range (allowed: {allowed})")]
    InvalidConfig {
        /// Field name.
        field: &'static str,
        /// The value.
        value: f64,
        /// The allowed range.
        allowed: &'static str,
    },
    /// The scenario is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// An observer asked the run to stop ([`crate::Observer::interrupted`]).
    #[error("the run was interrupted at t = {time_s} s")]
    Interrupted {
        /// The instant of the last sample taken (s).
        time_s: f64,
    },
    /// A [`crate::Simulation`] was stepped after its last sample or after a failed step.
    #[error("the simulation has ended (last sample at t = {final_time_s} s)")]
    Finished {
        /// The instant of the last sample taken (s).
        final_time_s: f64,
    },
    /// `controller_index` is out of range.
    #[error("controller index {index} out of range (the scenario has {count} controllers)")]
    NoSuchController {
        /// Requested index.
        index: usize,
        /// Number of controllers.
        count: usize,
    },
}
