//! Where a TOML error of a scenario lies: the key path (`controllers[2].kp`,
//! `plant.twochamber.bulk_modulus_pa`) and the line of that key.
//!
//! The TOML parser's span locates an error in a plain table at the offending value. Inside a
//! table chosen by its `kind` (`[sensing]`, `[reference]`, `[[disturbance]]`,
//! `[[controllers]]`, `[plant.twochamber.valve_dynamics]`) serde first collects the whole
//! table to read its `kind`, so the parser can only point at the table's header, and for an
//! array of tables at the *first* header. There the failing entry and key are found by
//! deserializing each entry of those tables on its own, then each of its keys with the
//! entry's `kind` alone: the key that gives the same error on its own, and without which the
//! entry no longer does, is the culprit (a missing key names the entry). The key's line then
//! comes from the parser's spans of the document (`toml_edit`).

use std::fmt;
use std::ops::Range;

use serde::de::DeserializeOwned;
use toml_edit::{Item, TableLike};
use vscpid_plant::ValveDynamics;

use super::schema::ControllerSpec;
use crate::disturbance::DisturbanceSpec;
use crate::error::ScenarioError;
use crate::reference::ReferenceSpec;
use crate::sensing::SensingSpec;

/// One step of a key path: a table key or an array index.
#[derive(Clone, Debug, PartialEq, Eq)]
pub enum Segment {
    /// A key.
    Key(String),
    /// An index into an array (of tables).
    Index(usize),
}

/// A key path in a TOML document, written `controllers[2].kp`.
#[derive(Clone, Debug, Default, PartialEq, Eq)]
pub struct KeyPath(pub Vec<Segment>);

impl KeyPath {
    fn key(mut self, k: &str) -> Self {
        self.0.push(Segment::Key(k.to_string()));
        self
    }

    fn index(mut self, i: usize) -> Self {
        self.0.push(Segment::Index(i));
        self
    }

    fn keys(path: &[&str]) -> Self {
        path.iter().fold(Self::default(), |p, k| p.key(k))
    }
}

impl fmt::Display for KeyPath {
    fn fmt(&self, f: &mut fmt::Formatter<'_>) -> fmt::Result {
        for (i, s) in self.0.iter().enumerate() {
            match s {
                Segment::Key(k) if i == 0 => write!(f, "{k}")?,
                Segment::Key(k) => write!(f, ".{k}")?,
                Segment::Index(n) => write!(f, "[{n}]")?,
            }
        }
        Ok(())
    }
}

/// 1-based line and column of byte `offset` in `text`.
fn line_column(text: &str, offset: usize) -> (usize, usize) {
    let offset = offset.min(text.len());
    let before = text.get(..offset).unwrap_or("");
    let line = before.matches('\n').count() + 1;
    let line_start = before.rfind('\n').map_or(0, |i| i + 1);
    (line, before[line_start..].chars().count() + 1)
}

/// The error of a scenario text that `toml::from_str` rejected: a
/// [`ScenarioError::Syntax`] when it is not TOML, otherwise a [`ScenarioError::Key`] naming
/// the key path and its line.
pub(crate) fn locate(text: &str, e: &toml::de::Error) -> ScenarioError {
    let message = with_suggestion(&e.message().trim().replace('\n', " "));
    let doc = match toml_edit::ImDocument::parse(text) {
        Ok(doc) => doc,
        Err(_) => return syntax(text, e, message),
    };
    let root = doc.as_table();
    let in_kind_table = text
        .parse::<toml::Table>()
        .ok()
        .and_then(|table| kind_table_culprit(&table, e.message()));
    let path = in_kind_table.or_else(|| {
        e.span()
            .and_then(|span| path_at(root, span.start, KeyPath::default()))
    });
    let Some(path) = path else {
        return syntax(text, e, message);
    };
    let offset = span_of(root, &path.0)
        .map(|s| s.start)
        .or_else(|| e.span().map(|s| s.start))
        .unwrap_or(0);
    let (line, column) = line_column(text, offset);
    ScenarioError::Key {
        path: path.to_string(),
        line,
        column,
        message,
    }
}

/// A deserialiser's "unknown field `x`, expected one of `a`, `b`, …" (or variant) as "unknown
/// field `x`; did you mean `a`?" when one of the names is a near miss
/// ([`vscpid_output::suggest::did_you_mean`]); unchanged otherwise, so the list stays when
/// nothing is near.
pub(crate) fn with_suggestion(message: &str) -> String {
    let Some((head, rest)) = ["unknown field `", "unknown variant `"]
        .iter()
        .find_map(|p| message.strip_prefix(p).map(|rest| (*p, rest)))
    else {
        return message.to_string();
    };
    let Some((name, tail)) = rest.split_once('`') else {
        return message.to_string();
    };
    let Some(list) = tail
        .strip_prefix(", expected one of ")
        .or_else(|| tail.strip_prefix(", expected "))
    else {
        return message.to_string();
    };
    let candidates: Vec<&str> = list
        .split(", ")
        .flat_map(|part| part.split(" or "))
        .map(|c| c.trim().trim_matches('`'))
        .filter(|c| !c.is_empty())
        .collect();
    match vscpid_output::suggest::did_you_mean(name, candidates.iter().copied()) {
        Some(near) => format!("{head}{name}`; did you mean `{near}`?"),
        None => message.to_string(),
    }
}

fn syntax(text: &str, e: &toml::de::Error, message: String) -> ScenarioError {
    let (line, column, line_text) = match e.span() {
        Some(span) => {
            let (line, column) = line_column(text, span.start);
            let line_text: String = text
                .lines()
                .nth(line - 1)
                .unwrap_or("")
                .trim()
                .chars()
                .take(60)
                .collect();
            (line, column, line_text)
        }
        None => (0, 0, String::new()),
    };
    ScenarioError::Syntax {
        line,
        column,
        line_text,
        message,
    }
}

/// Whether `value` fails to deserialize as `T` with exactly `message`.
fn fails_with<T: DeserializeOwned>(value: &toml::Value, message: &str) -> bool {
    value
        .clone()
        .try_into::<T>()
        .is_err_and(|e: toml::de::Error| e.message() == message)
}

/// The entry (and, when one key alone gives the error, the key) of a `kind` table that fails
/// with `message`.
fn kind_table_culprit(table: &toml::Table, message: &str) -> Option<KeyPath> {
    fn entries<'a>(
        table: &'a toml::Table,
        path: &[&str],
        array: bool,
    ) -> Vec<(KeyPath, &'a toml::Value)> {
        let mut value = None;
        let mut t = table;
        for (i, k) in path.iter().enumerate() {
            let v = t.get(*k);
            if i + 1 == path.len() {
                value = v;
            } else if let Some(toml::Value::Table(inner)) = v {
                t = inner;
            } else {
                return Vec::new();
            }
        }
        let base = KeyPath::keys(path);
        match (value, array) {
            (Some(toml::Value::Array(items)), true) => items
                .iter()
                .enumerate()
                .map(|(i, v)| (base.clone().index(i), v))
                .collect(),
            (Some(v), false) => vec![(base, v)],
            _ => Vec::new(),
        }
    }
    fn search<T: DeserializeOwned>(
        found: Vec<(KeyPath, &toml::Value)>,
        message: &str,
    ) -> Option<KeyPath> {
        let (path, value) = found
            .into_iter()
            .find(|(_, v)| fails_with::<T>(v, message))?;
        let toml::Value::Table(entry) = value else {
            return Some(path);
        };
        let kind = entry.get("kind");
        // An unknown `kind` fails whatever the other keys are.
        if kind.is_some_and(|k| fails_with::<T>(&single_kind(k), message)) {
            return Some(path.key("kind"));
        }
        let culprit = entry.iter().find(|(k, v)| {
            if k.as_str() == "kind" {
                return false;
            }
            let mut alone = toml::Table::new();
            if let Some(kind) = kind {
                alone.insert("kind".into(), kind.clone());
            }
            alone.insert((*k).clone(), (*v).clone());
            // The key fails on its own, and the entry without it does not fail that way (a
            // missing key fails whatever else is there).
            let mut without = entry.clone();
            without.remove(k.as_str());
            fails_with::<T>(&toml::Value::Table(alone), message)
                && !fails_with::<T>(&toml::Value::Table(without), message)
        });
        Some(match culprit {
            Some((k, _)) => path.key(k),
            None => path,
        })
    }
    fn single_kind(kind: &toml::Value) -> toml::Value {
        let mut t = toml::Table::new();
        t.insert("kind".into(), kind.clone());
        toml::Value::Table(t)
    }
    search::<SensingSpec>(entries(table, &["sensing"], false), message)
        .or_else(|| search::<ReferenceSpec>(entries(table, &["reference"], false), message))
        .or_else(|| search::<DisturbanceSpec>(entries(table, &["disturbance"], true), message))
        .or_else(|| search::<ControllerSpec>(entries(table, &["controllers"], true), message))
        .or_else(|| {
            search::<ValveDynamics>(
                entries(table, &["plant", "twochamber", "valve_dynamics"], false),
                message,
            )
        })
}

/// The children of a table-like item, an array of tables or an array value, with their path
/// segments.
fn children(item: &Item) -> Vec<(Segment, Item)> {
    if let Some(t) = item.as_table_like() {
        return t
            .iter()
            .map(|(k, v)| (Segment::Key(k.to_string()), v.clone()))
            .collect();
    }
    if let Some(a) = item.as_array_of_tables() {
        return a
            .iter()
            .enumerate()
            .map(|(i, t)| (Segment::Index(i), Item::Table(t.clone())))
            .collect();
    }
    if let Some(a) = item.as_array() {
        return a
            .iter()
            .enumerate()
            .map(|(i, v)| (Segment::Index(i), Item::Value(v.clone())))
            .collect();
    }
    Vec::new()
}

/// The key span of `key` in `table`, if it has one.
fn key_span(table: &dyn TableLike, key: &str) -> Option<Range<usize>> {
    table.get_key_value(key).and_then(|(k, _)| k.span())
}

/// The innermost key whose value (or key) spans byte `offset`, or the table whose header does.
fn path_at(table: &dyn TableLike, offset: usize, at: KeyPath) -> Option<KeyPath> {
    let mut header = None;
    for (key, item) in table.iter() {
        let here = at.clone().key(key);
        if let Some(p) = path_in_item(item, offset, here.clone()) {
            return Some(p);
        }
        let spans = [item.span(), key_span(table, key)];
        if spans.iter().flatten().any(|s| s.contains(&offset)) {
            header = Some(here);
        }
    }
    header
}

fn path_in_item(item: &Item, offset: usize, at: KeyPath) -> Option<KeyPath> {
    if let Some(t) = item.as_table_like() {
        return path_at(t, offset, at);
    }
    let mut header = None;
    for (segment, child) in children(item) {
        let here = KeyPath({
            let mut v = at.0.clone();
            v.push(segment);
            v
        });
        if let Some(p) = path_in_item(&child, offset, here.clone()) {
            return Some(p);
        }
        if child.span().is_some_and(|s| s.contains(&offset)) {
            header = Some(here);
        }
    }
    header
}

/// The span of the key (or table header) at `path`.
fn span_of(table: &dyn TableLike, path: &[Segment]) -> Option<Range<usize>> {
    let (Segment::Key(first), rest) = path.split_first()? else {
        return None;
    };
    let (key, item) = table.get_key_value(first)?;
    if rest.is_empty() {
        // A `[table]` is located by its header, a key by itself.
        return if item.is_table() {
            item.span().or_else(|| key.span())
        } else {
            key.span().or_else(|| item.span())
        };
    }
    span_in_item(item, rest).or_else(|| key.span())
}

fn span_in_item(item: &Item, path: &[Segment]) -> Option<Range<usize>> {
    match path.split_first()? {
        (Segment::Key(_), _) => span_of(item.as_table_like()?, path),
        (Segment::Index(i), rest) => {
            let child = children(item).into_iter().nth(*i)?.1;
            if rest.is_empty() {
                child.span()
            } else {
                span_in_item(&child, rest).or_else(|| child.span())
            }
        }
    }
}

#[cfg(test)]
mod tests {
    use super::with_suggestion;

    #[test]
    fn a_near_miss_is_suggested_instead_of_the_list() {
        let list = "unknown field `suply_pressure_pa`, expected one of `supply_pressure_pa`, \
                    `tank_pressure_pa`, `cap_area_m2`";
        assert_eq!(
            with_suggestion(list),
            "unknown field `suply_pressure_pa`; did you mean `supply_pressure_pa`?"
        );
        let two = "unknown variant `sing`, expected `sign` or `sat`";
        assert_eq!(
            with_suggestion(two),
            "unknown variant `sing`; did you mean `sign`?"
        );
        // Nothing near: the list stays.
        let far = "unknown field `zzz_qqq_www`, expected one of `supply_pressure_pa`, `mass_kg`";
        assert_eq!(with_suggestion(far), far);
        assert_eq!(
            with_suggestion("invalid type: string"),
            "invalid type: string"
        );
    }

    use crate::{Scenario, ScenarioError};

    /// The paper's dynamic scenario with `old` replaced by `new` (the `nth` occurrence, from 0).
    fn variant(old: &str, new: &str, nth: usize) -> String {
        let text = crate::builtin("paper-dynamic").unwrap().to_toml_string();
        let at = text
            .match_indices(old)
            .nth(nth)
            .expect("old text present")
            .0;
        format!("{}{new}{}", &text[..at], &text[at + old.len()..])
    }

    fn key_error(text: &str) -> (String, usize, String) {
        match Scenario::from_toml_str(text).unwrap_err() {
            ScenarioError::Key {
                path,
                line,
                message,
                ..
            } => (path, line, message),
            other => panic!("expected a key error, got {other:?}"),
        }
    }

    fn line_of(text: &str, needle: &str) -> usize {
        text.lines().position(|l| l.contains(needle)).unwrap() + 1
    }

    /// A wrong type in the third `[[controllers]]` names `controllers[2].kp` at its own line,
    /// not the first `[[controllers]]` header.
    #[test]
    fn a_wrong_type_in_a_later_controller_names_its_key_and_line() {
        let text = variant("kp = 1000.0", "kp = \"abc\"", 2);
        let (path, line, message) = key_error(&text);
        assert_eq!(path, "controllers[2].kp");
        assert_eq!(line, line_of(&text, "kp = \"abc\""));
        assert!(
            message.contains("invalid type: string \"abc\""),
            "{message}"
        );
        let shown = Scenario::from_toml_str(&text).unwrap_err().to_string();
        assert!(
            shown.starts_with(&format!("controllers[2].kp (line {line}")),
            "{shown}"
        );
    }

    #[test]
    fn every_kind_table_names_its_key() {
        let cases = [
            (
                variant(
                    "kind = \"ideal\"",
                    "kind = \"ideal\"\nacceleration = \"pressurs\"",
                    0,
                ),
                "sensing.acceleration",
                "acceleration = \"pressurs\"",
                "unknown variant `pressurs`",
            ),
            (
                variant("amplitude_m = 0.05", "amplitude_m = \"big\"", 0),
                "reference.amplitude_m",
                "amplitude_m = \"big\"",
                "invalid type",
            ),
            (
                variant("force_n = 2000.0", "force_n = true", 0),
                "disturbance[0].force_n",
                "force_n = true",
                "invalid type: boolean",
            ),
            (
                variant("damping_ratio = 0.7", "damping_ratio = \"x\"", 0),
                "plant.twochamber.valve_dynamics.damping_ratio",
                "damping_ratio = \"x\"",
                "invalid type",
            ),
            (
                variant("switching = \"sign\"", "switching = \"sgn\"", 1),
                "controllers[2].switching",
                "switching = \"sgn\"",
                "unknown variant `sgn`",
            ),
        ];
        for (text, want_path, line_text, want_message) in cases {
            let (path, line, message) = key_error(&text);
            assert_eq!(path, want_path, "{message}");
            assert_eq!(line, line_of(&text, line_text), "{path}");
            assert!(message.contains(want_message), "{path}: {message}");
        }
    }

    /// Outside the `kind` tables the parser's own span gives the key.
    #[test]
    fn a_wrong_type_in_a_plain_table_names_its_key_path() {
        let text = variant("bulk_modulus_pa = ", "bulk_modulus_pa = \"stiff\" #", 1);
        let (path, line, _) = key_error(&text);
        assert_eq!(path, "plant.twochamber.bulk_modulus_pa");
        assert_eq!(line, line_of(&text, "bulk_modulus_pa = \"stiff\""));
        let (path, _, _) = key_error("duration_s = \"long\"\n");
        assert_eq!(path, "duration_s");
        let text = "[[controllers]]\nkind = \"pid\"\n[[controllers]]\nname = \"x\"\n";
        let (path, line, message) = key_error(text);
        assert_eq!((path.as_str(), line), ("controllers[1]", 3), "{message}");
        assert!(message.contains("missing field `kind`"), "{message}");
    }

    #[test]
    fn text_that_is_not_toml_is_a_syntax_error_with_its_line() {
        match Scenario::from_toml_str("duration_s = 1.0\n[sample\n").unwrap_err() {
            ScenarioError::Syntax { line, .. } => assert_eq!(line, 2),
            other => panic!("expected a syntax error, got {other:?}"),
        }
    }
}
