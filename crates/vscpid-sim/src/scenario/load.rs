//! Reading and writing scenario TOML.
//!
//! [`Scenario::from_toml_str`] parses *and validates* a scenario (missing keys take their
//! defaults, so a fragment such as `duration_s = 1.0` is a complete scenario).
//! [`Scenario::from_toml_file`] reads a *file*: a regular file of at most
//! [`MAX_SCENARIO_FILE_BYTES`] that states at its top level the [`REQUIRED_FILE_KEYS`] (`name`
//! and `duration_s`), so that an empty or unrelated TOML file is not silently taken for the
//! default scenario. [`Scenario::to_toml_string`] writes every key, so its output is a complete,
//! editable file that parses back to the same scenario.

use std::path::Path;

use vscpid_output::input::{self, Limit};

use super::schema::Scenario;
use crate::error::ScenarioError;

/// The largest scenario file [`Scenario::from_toml_file`] reads: 1 MiB (a complete scenario is
/// about 3 kB; a CSV reference is a separate file).
pub const MAX_SCENARIO_FILE_BYTES: u64 = Limit::TEXT.bytes;

/// The top-level keys a scenario file must state: what it is called and how long it runs.
pub const REQUIRED_FILE_KEYS: [&str; 2] = ["name", "duration_s"];

/// A TOML error of `text` on one line: `line L, column C (<that line>): <message>` (the
/// parser's own text spans several lines with a drawing of the place).
pub fn toml_error_line(text: &str, e: &toml::de::Error) -> String {
    let message = e.message().trim().replace('\n', " ");
    let Some(span) = e.span() else {
        return message;
    };
    let start = span.start.min(text.len());
    let before = text.get(..start).unwrap_or("");
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    let column = before[line_start..].chars().count() + 1;
    let line_text: String = text[line_start..]
        .lines()
        .next()
        .unwrap_or("")
        .trim()
        .chars()
        .take(60)
        .collect();
    format!("line {line}, column {column} (`{line_text}`): {message}")
}

fn toml_error(text: &str, e: &toml::de::Error) -> ScenarioError {
    super::keys::locate(text, e)
}

/// Reads the scenario file: a regular file of at most [`MAX_SCENARIO_FILE_BYTES`], as UTF-8.
fn read_bounded(path: &Path) -> Result<String, ScenarioError> {
    input::read_text(path, Limit::TEXT, "scenario file").map_err(ScenarioError::Read)
}

impl Scenario {
    /// Parses and validates a scenario. Relative CSV paths resolve against the working directory.
    ///
    /// # Errors
    /// [`ScenarioError::Syntax`] for text that is not TOML; [`ScenarioError::Key`] for a value
    /// of the wrong type or an unknown variant (naming the key path and its line);
    /// [`ScenarioError::UnknownKey`]; the validation errors of [`Scenario::validate`].
    pub fn from_toml_str(text: &str) -> Result<Self, ScenarioError> {
        Self::from_toml_str_in(text, None)
    }

    /// As [`Scenario::from_toml_str`], with relative CSV paths resolved against `base_dir`
    /// (kept as [`Scenario::base_dir`]) when given.
    ///
    /// # Errors
    /// As [`Scenario::from_toml_str`].
    pub fn from_toml_str_in(text: &str, base_dir: Option<&Path>) -> Result<Self, ScenarioError> {
        let (mut scenario, _) = parse(text)?;
        scenario.base_dir = base_dir.map(Path::to_path_buf);
        scenario.validate()?;
        Ok(scenario)
    }

    /// Reads, parses and validates a scenario file; relative CSV paths resolve against its folder.
    ///
    /// # Errors
    /// [`ScenarioError::Read`] when the path is not a regular file, is larger than
    /// [`MAX_SCENARIO_FILE_BYTES`] or is not UTF-8; [`ScenarioError::Parse`] when it lacks one
    /// of [`REQUIRED_FILE_KEYS`]; otherwise as [`Scenario::from_toml_str`].
    pub fn from_toml_file(path: &Path) -> Result<Self, ScenarioError> {
        let text = read_bounded(path)?;
        let (mut scenario, table) = parse(&text)?;
        if let Some(missing) = REQUIRED_FILE_KEYS.iter().find(|k| !table.contains_key(**k)) {
            return Err(ScenarioError::Parse(format!(
                "{}: missing key `{missing}` (a scenario file states `{}` at its top level)",
                path.display(),
                REQUIRED_FILE_KEYS.join("` and `")
            )));
        }
        scenario.base_dir = path.parent().map(Path::to_path_buf);
        scenario.validate()?;
        Ok(scenario)
    }

    /// The complete TOML of this scenario (every key, [`REQUIRED_FILE_KEYS`] included), which
    /// parses back to an equal scenario.
    pub fn to_toml_string(&self) -> String {
        toml::to_string(self).unwrap_or_else(|e| format!("# serialisation failed: {e}\n"))
    }
}

/// Parses `text` (not yet validated) with the datasheet keys of `[plant.twochamber]` read into
/// their raw values, and rejects unknown keys; also returns the table as written.
fn parse(text: &str) -> Result<(Scenario, toml::Table), ScenarioError> {
    let written: toml::Table = text
        .parse()
        .map_err(|e: toml::de::Error| toml_error(text, &e))?;
    let mut table = written.clone();
    let Some(datasheet) = super::datasheet::take(&mut table)? else {
        let scenario: Scenario = toml::from_str(text).map_err(|e| toml_error(text, &e))?;
        check_known_keys(&written, &scenario)?;
        return Ok((scenario, written));
    };
    // The text without the datasheet keys, every other key on its own line and column (so
    // that an error elsewhere names its line); the table itself when that cannot be had.
    let blanked = without_datasheet_keys(text);
    let mut scenario: Scenario = match blanked {
        Some(b) if b.parse::<toml::Table>().is_ok_and(|t| t == table) => {
            toml::from_str(&b).map_err(|e| toml_error(&b, &e))?
        }
        _ => toml::Value::Table(table.clone())
            .try_into()
            .map_err(|e| toml_error(text, &e))?,
    };
    check_known_keys(&table, &scenario)?;
    datasheet.apply(&mut scenario.plant.twochamber);
    Ok((scenario, written))
}

/// `text` with each datasheet key of `[plant.twochamber]` and its value overwritten by spaces.
fn without_datasheet_keys(text: &str) -> Option<String> {
    let doc = toml_edit::ImDocument::parse(text).ok()?;
    let two = doc.get("plant")?.get("twochamber")?.as_table_like()?;
    let mut bytes = text.as_bytes().to_vec();
    for (key, _) in super::datasheet::DATASHEET_KEYS {
        let Some((k, item)) = two.get_key_value(key) else {
            continue;
        };
        let (start, end) = (k.span()?.start, item.span()?.end);
        for b in bytes.get_mut(start..end)? {
            if *b != b'\n' {
                *b = b' ';
            }
        }
    }
    String::from_utf8(bytes).ok()
}

/// Rejects every key of `input` that the parsed scenario does not have. Serde's
/// `deny_unknown_fields` covers the plain tables and the struct variants, but not the unit
/// variants of a `kind` (`[sensing] kind = "ideal"` took any other key silently);
/// [`Scenario::to_toml_string`] writes every key of the variant each `kind` picks (`[sensing]`'s
/// `delay_samples` and `acceleration` when they differ from their defaults, so those two are
/// known keys in any case), so a key absent from it is unknown. The error names the table (with its `kind`), the key and the
/// allowed keys.
fn check_known_keys(input: &toml::Table, parsed: &Scenario) -> Result<(), ScenarioError> {
    // Serialisation cannot fail for a parsed scenario; if it ever did, serde's checks remain.
    let Ok(toml::Value::Table(mut known)) = toml::Value::try_from(parsed) else {
        return Ok(());
    };
    // `[sensing]`'s loop options are written only away from their defaults; a file may state
    // the defaults.
    if let Some(toml::Value::Table(sensing)) = known.get_mut("sensing") {
        for key in ["delay_samples", "acceleration"] {
            sensing
                .entry(key)
                .or_insert_with(|| toml::Value::Boolean(false));
        }
    }
    unknown_keys(input, &known, "")
}

fn unknown_keys(input: &toml::Table, known: &toml::Table, at: &str) -> Result<(), ScenarioError> {
    for (key, value) in input {
        let here = if at.is_empty() {
            key.clone()
        } else {
            format!("{at}.{key}")
        };
        let Some(known_value) = known.get(key) else {
            let table = match (at, known.get("kind").and_then(toml::Value::as_str)) {
                ("", _) => "top level".to_string(),
                (t, Some(kind)) => format!("{t} (kind = \"{kind}\")"),
                (t, None) => t.to_string(),
            };
            let mut allowed: Vec<&str> = known.keys().map(String::as_str).collect();
            allowed.sort_unstable();
            return Err(ScenarioError::UnknownKey {
                table,
                key: key.clone(),
                allowed: allowed.join(", "),
            });
        };
        match (value, known_value) {
            (toml::Value::Table(a), toml::Value::Table(b)) => unknown_keys(a, b, &here)?,
            (toml::Value::Array(a), toml::Value::Array(b)) => {
                for (i, (x, y)) in a.iter().zip(b).enumerate() {
                    if let (toml::Value::Table(x), toml::Value::Table(y)) = (x, y) {
                        unknown_keys(x, y, &format!("{here}[{i}]"))?;
                    }
                }
            }
            _ => {}
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    fn err(text: &str) -> String {
        Scenario::from_toml_str(text).unwrap_err().to_string()
    }

    /// Unknown keys in the tables of unit variants, nested tables and array entries are
    /// errors naming the table (with its kind), the key and the allowed keys.
    #[test]
    fn unknown_keys_of_every_variant_are_rejected() {
        let e = err("[sensing]\nkind = \"ideal\"\nposition_noise_std_m = 1e-6\n");
        // Ideal sensing is a struct variant (its loop options): serde's own check.
        assert!(
            e.contains(
                "sensing.position_noise_std_m (line 3, column 1): unknown field \
                 `position_noise_std_m`, expected `delay_samples` or `acceleration`"
            ),
            "{e}"
        );
        // The loop options at their defaults (not written by a dump) are known keys.
        let s = Scenario::from_toml_str(
            "[sensing]\nkind = \"ideal\"\ndelay_samples = 0\nacceleration = \"differentiate\"\n",
        )
        .unwrap();
        assert_eq!(s.sensing, crate::sensing::SensingSpec::default());
        let e = err("[plant.twochamber.valve_dynamics]\nkind = \"none\"\ntime_constant_s = 1\n");
        assert!(
            e.contains("`time_constant_s` in [plant.twochamber.valve_dynamics (kind = \"none\")]"),
            "{e}"
        );
        let e = err("[[controllers]]\nkind = \"pid\"\n[[controllers]]\nkind = \"smc\"\nkp = 1\n");
        // serde's own check names the key and the allowed keys for struct variants.
        assert!(e.contains("kp"), "{e}");
        let e = err("namee = \"x\"\n");
        assert!(e.contains("namee"), "{e}");
        // Every key the writer writes reads back.
        let s = crate::builtin("paper-dynamic").unwrap();
        assert_eq!(Scenario::from_toml_str(&s.to_toml_string()).unwrap(), s);
    }
}
