//! What an FMU is: a scenario, a part and (for the controller and loop parts) a controller, and
//! the files under `resources/` that carry them to the generic shared library.
//!
//! `resources/vscpid.toml` holds `[fmu] part`, `controller` (index into the scenario's
//! `[[controllers]]`) and `guid`; `resources/scenario.toml` is the complete scenario (a normal
//! scenario file: `vscpid run resources/scenario.toml` runs it); a CSV reference is copied to
//! `resources/reference.csv`.

use std::path::{Path, PathBuf};

use serde::{Deserialize, Serialize};
use vscpid_output::input::{self, Limit};
use vscpid_sim::reference::ReferenceSpec;
use vscpid_sim::scenario::ControllerSpec;
use vscpid_sim::{Scenario, ScenarioError};

use crate::variable::Params;

/// Which part of the scenario an FMU exports.
#[derive(Clone, Copy, Debug, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "lowercase")]
pub enum Part {
    /// The scenario's true plant: spool command and load in, motion and pressures out.
    Plant,
    /// One controller: tracking signals in, control output and terms out.
    Controller,
    /// The whole closed loop of one controller: no inputs, the CSV columns out.
    Loop,
}

impl Part {
    /// `plant`, `controller` or `loop`.
    pub fn name(self) -> &'static str {
        match self {
            Self::Plant => "plant",
            Self::Controller => "controller",
            Self::Loop => "loop",
        }
    }

    /// The FMU's `modelIdentifier` (also the shared library's file name without `.so`).
    pub fn model_identifier(self) -> &'static str {
        match self {
            Self::Plant => "vscpid_plant",
            Self::Controller => "vscpid_controller",
            Self::Loop => "vscpid_loop",
        }
    }
}

impl std::str::FromStr for Part {
    type Err = FmuError;
    fn from_str(s: &str) -> Result<Self, FmuError> {
        match s {
            "plant" => Ok(Self::Plant),
            "controller" => Ok(Self::Controller),
            "loop" => Ok(Self::Loop),
            _ => Err(FmuError::Resources(format!(
                "part = {s:?} is unknown (allowed: plant, controller, loop)"
            ))),
        }
    }
}

/// Why an FMU cannot be made or loaded.
#[derive(Debug, thiserror::Error)]
#[non_exhaustive]
pub enum FmuError {
    /// The scenario is invalid.
    #[error(transparent)]
    Scenario(#[from] ScenarioError),
    /// `--controller NAME` names no controller of the scenario.
    #[error("controller {name:?} is not in the scenario (known: {known})")]
    UnknownController {
        /// The requested name.
        name: String,
        /// The scenario's controller names.
        known: String,
    },
    /// The resource files are missing or malformed.
    #[error("FMU resources: {0}")]
    Resources(String),
}

/// `resources/vscpid.toml`.
#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct ResourceFile {
    fmu: FmuSection,
}

#[derive(Clone, Debug, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
struct FmuSection {
    part: Part,
    /// Index into `[[controllers]]` (controller and loop parts).
    controller: Option<usize>,
    guid: String,
}

/// A validated FMU definition.
#[derive(Clone, Debug, PartialEq)]
pub struct FmuConfig {
    /// The part.
    pub part: Part,
    /// The controller index (controller and loop parts; `None` for the plant).
    pub controller: Option<usize>,
    /// The scenario, validated.
    pub scenario: Scenario,
    /// The CSV reference's bytes (`reference.csv` in the resources), if the scenario has one.
    pub reference_csv: Option<Vec<u8>>,
}

/// The default controller of the controller and loop parts: the first VSCPID law (the paper's),
/// else the first controller.
fn default_controller(s: &Scenario) -> usize {
    s.controllers
        .iter()
        .position(|c| matches!(c, ControllerSpec::Vscpid(_)))
        .unwrap_or(0)
}

impl FmuConfig {
    /// Checks `scenario` and picks the controller `controller` (a display name; `None`: the
    /// first VSCPID law, else the first controller). A CSV reference is read now and carried in
    /// the resources.
    ///
    /// # Errors
    /// [`FmuError::Scenario`] for an invalid scenario, [`FmuError::UnknownController`].
    pub fn new(
        scenario: &Scenario,
        part: Part,
        controller: Option<&str>,
    ) -> Result<Self, FmuError> {
        scenario.validate()?;
        let mut scenario = scenario.clone();
        let index = match part {
            Part::Plant => None,
            Part::Controller | Part::Loop => Some(match controller {
                None => default_controller(&scenario),
                Some(name) => scenario
                    .controllers
                    .iter()
                    .position(|c| c.name() == name)
                    .ok_or_else(|| FmuError::UnknownController {
                        name: name.into(),
                        known: scenario
                            .controllers
                            .iter()
                            .map(ControllerSpec::name)
                            .collect::<Vec<_>>()
                            .join(", "),
                    })?,
            }),
        };
        let mut reference_csv = None;
        if let ReferenceSpec::Csv { path } = &scenario.reference {
            let p = Path::new(path);
            let full = match (&scenario.base_dir, p.is_relative()) {
                (Some(base), true) => base.join(p),
                _ => p.to_path_buf(),
            };
            let bytes = input::read(&full, Limit::TABLE, "CSV reference")
                .map_err(|e| FmuError::Resources(format!("reference.path: {e}")))?;
            reference_csv = Some(bytes);
            scenario.reference = ReferenceSpec::Csv {
                path: "reference.csv".into(),
            };
        }
        scenario.base_dir = None;
        Ok(Self {
            part,
            controller: index,
            scenario,
            reference_csv,
        })
    }

    /// The parameter values at instantiation: for the plant part the true plant (the plant
    /// section scaled by `[uncertainty]`, which is then reset to 1) and RK4 substeps equal to
    /// the scenario's `sample.substeps`.
    pub fn initial_params(&self) -> Params {
        let mut scenario = self.scenario.clone();
        if self.part == Part::Plant {
            let u = scenario.uncertainty;
            scenario.plant.paper = scenario.plant.paper.map(|p| p.scaled(&u));
            scenario.plant.twochamber = scenario.plant.twochamber.scaled(&u);
            scenario.uncertainty = vscpid_plant::ParameterScaling::default();
        }
        Params {
            plant_substeps: scenario.sample.substeps,
            scenario,
            controller: self.controller.unwrap_or(0),
        }
    }

    /// The FMU's GUID: a hash of its complete definition (the same definition gives the same
    /// GUID), formatted as a UUID.
    pub fn guid(&self) -> String {
        guid_of(
            self.part,
            self.controller,
            &self.scenario.to_toml_string(),
            self.reference_csv.as_deref(),
        )
    }

    /// The files of `resources/`: `(file name, bytes)`.
    pub fn resource_files(&self) -> Vec<(String, Vec<u8>)> {
        let head = ResourceFile {
            fmu: FmuSection {
                part: self.part,
                controller: self.controller,
                guid: self.guid(),
            },
        };
        let mut out = vec![
            (
                "vscpid.toml".to_string(),
                toml::to_string(&head).unwrap_or_default().into_bytes(),
            ),
            (
                "scenario.toml".to_string(),
                self.scenario.to_toml_string().into_bytes(),
            ),
        ];
        if let Some(csv) = &self.reference_csv {
            out.push(("reference.csv".to_string(), csv.clone()));
        }
        out
    }

    /// Loads the definition from a `resources/` folder and checks its GUID.
    ///
    /// # Errors
    /// [`FmuError::Resources`] when a file is missing or malformed or the GUID differs from
    /// `expected_guid`, [`FmuError::Scenario`] for an invalid scenario.
    pub fn from_resources(dir: &Path, expected_guid: Option<&str>) -> Result<Self, FmuError> {
        // Every resource is read through the bounded reader: a resource replaced by a fifo or
        // a link to `/dev/zero` is refused at once instead of blocking or filling the host.
        let read = |name: &str| {
            input::read_text(&dir.join(name), Limit::TEXT, "FMU resource")
                .map_err(|e| FmuError::Resources(e.to_string()))
        };
        let head: ResourceFile = toml::from_str(&read("vscpid.toml")?)
            .map_err(|e| FmuError::Resources(format!("vscpid.toml: {e}")))?;
        let scenario_text = read("scenario.toml")?;
        let mut scenario: Scenario = toml::from_str(&scenario_text)
            .map_err(|e| FmuError::Resources(format!("scenario.toml: {e}")))?;
        scenario.base_dir = Some(dir.to_path_buf());
        scenario.validate()?;
        let reference_csv = match &scenario.reference {
            ReferenceSpec::Csv { .. } => Some(
                input::read(&dir.join("reference.csv"), Limit::TABLE, "FMU resource")
                    .map_err(|e| FmuError::Resources(e.to_string()))?,
            ),
            _ => None,
        };
        if let Some(i) = head.fmu.controller {
            if i >= scenario.controllers.len() {
                return Err(FmuError::Resources(format!(
                    "vscpid.toml: controller = {i} is out of range (the scenario has {} \
                     controllers)",
                    scenario.controllers.len()
                )));
            }
        }
        let config = Self {
            part: head.fmu.part,
            controller: head.fmu.controller,
            scenario,
            reference_csv,
        };
        if config.part != Part::Plant && config.controller.is_none() {
            return Err(FmuError::Resources(
                "vscpid.toml: the controller and loop parts need `controller`".into(),
            ));
        }
        let guid = guid_of(
            config.part,
            config.controller,
            &scenario_text,
            config.reference_csv.as_deref(),
        );
        if guid != head.fmu.guid {
            return Err(FmuError::Resources(format!(
                "vscpid.toml: guid {} does not match its content ({guid})",
                head.fmu.guid
            )));
        }
        if let Some(expected) = expected_guid {
            if expected != guid {
                return Err(FmuError::Resources(format!(
                    "the host passed GUID {expected}, this FMU's resources are {guid}"
                )));
            }
        }
        Ok(config)
    }
}

/// The GUID of a definition from the texts of its resources (FNV-1a, 128 bits, with the offset
/// basis and prime of the FNV specification; formatted as a UUID).
fn guid_of(
    part: Part,
    controller: Option<usize>,
    scenario_toml: &str,
    csv: Option<&[u8]>,
) -> String {
    let mut h: u128 = 0x6c62272e07bb014262b821756295c58d;
    let prime: u128 = 0x0000000001000000000000000000013B;
    let head = format!(
        "vscpid-fmu {}|{}|{controller:?}|",
        env!("CARGO_PKG_VERSION"),
        part.name()
    );
    for b in head
        .bytes()
        .chain(scenario_toml.bytes())
        .chain(csv.unwrap_or_default().iter().copied())
    {
        h ^= u128::from(b);
        h = h.wrapping_mul(prime);
    }
    let s = format!("{h:032x}");
    format!(
        "{{{}-{}-{}-{}-{}}}",
        &s[0..8],
        &s[8..12],
        &s[12..16],
        &s[16..20],
        &s[20..32]
    )
}

/// The local path of a `file:` URI (`file:///a/b`, `file:/a/b`, `file://localhost/a/b`),
/// percent-decoded; a plain path is returned as it is.
///
/// # Errors
/// [`FmuError::Resources`] for another scheme or host, or bad percent-encoding.
pub fn path_from_uri(uri: &str) -> Result<PathBuf, FmuError> {
    let bad = |why: &str| FmuError::Resources(format!("fmuResourceLocation {uri:?}: {why}"));
    let rest = if let Some(r) = uri.strip_prefix("file://") {
        if r.starts_with('/') {
            r
        } else if let Some(r) = r.strip_prefix("localhost") {
            r
        } else {
            return Err(bad("only local file URIs are supported"));
        }
    } else if let Some(r) = uri.strip_prefix("file:") {
        r
    } else if uri.contains("://") {
        return Err(bad("only file: URIs are supported"));
    } else {
        uri
    };
    let bytes = rest.as_bytes();
    let mut out = Vec::with_capacity(bytes.len());
    let mut i = 0;
    while i < bytes.len() {
        if bytes[i] == b'%' {
            let hex = bytes
                .get(i + 1..i + 3)
                .and_then(|h| std::str::from_utf8(h).ok())
                .and_then(|h| u8::from_str_radix(h, 16).ok())
                .ok_or_else(|| bad("bad percent-encoding"))?;
            out.push(hex);
            i += 3;
        } else {
            out.push(bytes[i]);
            i += 1;
        }
    }
    let text = String::from_utf8(out).map_err(|_| bad("not UTF-8 after decoding"))?;
    Ok(PathBuf::from(text))
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn file_uris_decode_to_paths() {
        for (uri, path) in [
            ("file:///tmp/a%20b/resources", "/tmp/a b/resources"),
            ("file:/tmp/x/resources/", "/tmp/x/resources/"),
            ("file://localhost/tmp/%C3%A9", "/tmp/é"),
            ("/plain/path", "/plain/path"),
        ] {
            assert_eq!(path_from_uri(uri).unwrap(), PathBuf::from(path), "{uri}");
        }
        for uri in [
            "http://x/y",
            "file://host/share",
            "file:///a%2",
            "file:///a%zz",
        ] {
            assert!(path_from_uri(uri).is_err(), "{uri}");
        }
    }
}
