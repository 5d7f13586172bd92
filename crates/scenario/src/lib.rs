//! Scenario files: the factory, the radio link and every parameter of a run.
//!
//! A scenario is JSON in which every field carries its unit in its name
//! (`height_m`, `carrier_ghz`), so a file says what it means without this
//! crate at hand. Every parameter defaults to the paper's value (its Table I,
//! completed where it is silent; docs/model.md states each); only the layout (`obstacles`,
//! `transport_points`) must be given. Unknown fields are refused: a misspelt
//! or wrongly-united field must never be silently replaced by its default.
//!
//! Every struct is a JSON object: an array where a struct belongs is refused
//! rather than read positionally. [`Scenario::from_json`] checks everything
//! that can be checked from the file alone, every value against its range
//! and every size against its limit ([`limits`]), and names the field path
//! of the first problem in one line. Whether transport points are free needs
//! the occupancy grid: that check is the façade's.
//!
//! The crate reads the one file it is asked to read and does no other I/O.

pub mod limits;
mod model;
mod objects;
mod obstacle;
mod validate;

pub use model::*;
pub use validate::{ScenarioError, ScenarioErrorKind};

use objects::ObjectsOnly;
use std::path::Path;

impl Scenario {
    /// The files the scenario names, relative to its folder: a Nav2 map's
    /// YAML and its masks' (`layout`), an imported radio map
    /// (`radio.import.path`). What they name in turn (a map's image) is
    /// their reader's to say.
    pub fn named_files(&self) -> Vec<std::path::PathBuf> {
        let folder = self.base_dir.as_deref().unwrap_or(Path::new(""));
        let layout = self.layout.iter().flat_map(|l| {
            std::iter::once(&l.ros_map)
                .chain(l.keepout.as_ref())
                .chain(l.speed.as_ref())
        });
        let import = (self.radio.import.iter()).flat_map(|im| im.path.as_slice());
        layout.chain(import).map(|f| folder.join(f)).collect()
    }

    /// Parses and validates a scenario from JSON text.
    pub fn from_json(text: &str) -> Result<Scenario, ScenarioError> {
        // serde_json would stop at its recursion limit too, in its own
        // words; this names the limit (docs/model.md §8, "Input files").
        infile::check_nesting(text, infile::MAX_NESTING)
            .map_err(|e| ScenarioError::invalid("", e.to_string()))?;
        Self::parse(text)
    }

    /// [`Scenario::from_json`] of text whose nesting is checked.
    fn parse(text: &str) -> Result<Scenario, ScenarioError> {
        // Well-formed first, so that a malformed file is called that, and a
        // failure of the typed parse below is always about a field's value
        // (serde_json calls some of those "syntax": `null` for a name).
        let mut check = serde_json::Deserializer::from_str(text);
        // Into a value rather than ignored: serde_json's fast skip words its
        // errors differently ("key must be a string" for a trailing comma).
        serde_path_to_error::deserialize::<_, serde_json::Value>(&mut check)
            .map_err(|e| ScenarioError::from_serde(e, text))?;
        let mut de = serde_json::Deserializer::from_str(text);
        let scenario: Scenario = serde_path_to_error::deserialize(ObjectsOnly(&mut de))
            .map_err(|e| ScenarioError::from_serde(e, text))?;
        // serde_json stops after the value; anything but white space after it
        // is a second value or a typo, never to be ignored.
        de.end().map_err(|_| {
            ScenarioError::new(
                "",
                ScenarioErrorKind::Invalid("trailing content after the scenario object".into()),
            )
        })?;
        if scenario.layout.is_some() {
            refuse_area_size_beside_a_map(text)?;
        }
        scenario.validate()?;
        Ok(scenario)
    }

    /// Reads, parses and validates a scenario file.
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        Self::from_json_at(&read_text(path)?, path)
    }

    /// [`Scenario::from_json`] of the text of the file at `path` (read
    /// already, or kept elsewhere): the paths in it (`layout.ros_map`,
    /// `radio.import.path`) are relative to that file's folder.
    pub fn from_json_at(text: &str, path: &Path) -> Result<Scenario, ScenarioError> {
        // As in `from_json`, with the file named (docs/model.md §8, "Input files").
        infile::check_nesting(text, infile::MAX_NESTING)
            .map_err(|e| ScenarioError::invalid("", format!("{}: {e}", path.display())))?;
        let mut scenario = Self::parse(text)?;
        scenario.base_dir = Some(
            path.parent()
                .map_or_else(|| Path::new(".").to_path_buf(), Path::to_path_buf),
        );
        Ok(scenario)
    }

    /// This scenario with the field at the dotted `path` (`planning.slot_slack`,
    /// `transport_points.3.x_m`: object fields by name, array items by index)
    /// set to `value`, then checked exactly as a file is, so an error names
    /// the path (docs/model.md §6, "Sweeps").
    pub fn with_field(
        &self,
        path: &str,
        value: serde_json::Value,
    ) -> Result<Scenario, ScenarioError> {
        use serde_json::Value;
        let mut root =
            serde_json::to_value(self).map_err(|e| ScenarioError::invalid("", e.to_string()))?;
        let parts: Vec<&str> = path.split('.').collect();
        let mut node = &mut root;
        for (k, part) in parts.iter().enumerate() {
            let here = parts[..=k].join(".");
            let parent = parts[..k].join(".");
            let last = k + 1 == parts.len();
            let slot = match node {
                Value::Object(map) => {
                    if !last && !map.contains_key(*part) {
                        return Err(ScenarioError::invalid(here.as_str(), "no such field"));
                    }
                    // A new last key is left to the file's check, which
                    // refuses an unknown field by its path.
                    map.entry(part.to_string()).or_insert(Value::Null)
                }
                Value::Array(items) => {
                    let len = items.len();
                    part.parse::<usize>()
                        .ok()
                        .and_then(|i| items.get_mut(i))
                        .ok_or_else(|| {
                            ScenarioError::invalid(
                                here.as_str(),
                                format!("not an index of the {len} items of `{parent}`"),
                            )
                        })?
                }
                _ => {
                    return Err(ScenarioError::invalid(
                        here.as_str(),
                        format!("`{parent}` is a value, not an object or array"),
                    ));
                }
            };
            node = slot;
        }
        *node = value;
        Self::from_json(&root.to_string())
    }

    /// The scenario as pretty JSON, every default spelt out.
    pub fn to_json_pretty(&self) -> String {
        serde_json::to_string_pretty(self).expect("a scenario always serialises")
    }
}

/// The text of the scenario file at `path`: a regular file of at most
/// [`limits::MAX_SCENARIO_BYTES`], checked before it is read, UTF-8, a
/// byte-order mark dropped (docs/model.md §8, "Input files").
pub fn read_text(path: &Path) -> Result<String, ScenarioError> {
    infile::read_text_bounded(path, limits::MAX_SCENARIO_BYTES).map_err(ScenarioError::input)
}

/// With a Nav2 map the area is the map's extent (docs/model.md §2): a size
/// in the file beside it would be ignored or contradict it, so it is refused.
fn refuse_area_size_beside_a_map(text: &str) -> Result<(), ScenarioError> {
    let value: serde_json::Value = serde_json::from_str(text)
        .map_err(|e| ScenarioError::invalid("", format!("malformed JSON: {e}")))?;
    for field in ["width_m", "height_m"] {
        if value.pointer(&format!("/area/{field}")).is_some() {
            return Err(ScenarioError::invalid(
                format!("area.{field}"),
                "not allowed with layout.ros_map: the area is the map's extent",
            ));
        }
    }
    Ok(())
}

#[cfg(test)]
mod tests;
