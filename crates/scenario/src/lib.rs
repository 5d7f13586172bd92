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
mod validate;

pub use model::*;
pub use validate::{ScenarioError, ScenarioErrorKind};

use objects::ObjectsOnly;
use std::path::Path;

impl Scenario {
    /// Parses and validates a scenario from JSON text.
    pub fn from_json(text: &str) -> Result<Scenario, ScenarioError> {
        let mut de = serde_json::Deserializer::from_str(text);
        let scenario: Scenario = serde_path_to_error::deserialize(ObjectsOnly(&mut de))
            .map_err(ScenarioError::from_serde)?;
        // serde_json stops after the value; anything but white space after it
        // is a second value or a typo, never to be ignored.
        de.end().map_err(|_| {
            ScenarioError::new(
                "",
                ScenarioErrorKind::Invalid("trailing content after the scenario object".into()),
            )
        })?;
        scenario.validate()?;
        Ok(scenario)
    }

    /// Reads, parses and validates a scenario file.
    pub fn load(path: &Path) -> Result<Scenario, ScenarioError> {
        let text = std::fs::read_to_string(path).map_err(|e| ScenarioError::io(path, &e))?;
        let mut scenario = Self::from_json(&text)?;
        scenario.base_dir = Some(
            path.parent()
                .map_or_else(std::path::PathBuf::new, Path::to_path_buf),
        );
        Ok(scenario)
    }

    /// The scenario as pretty JSON, every default spelt out.
    pub fn to_json_pretty(&self) -> String {
        serde_json::to_string_pretty(self).expect("a scenario always serialises")
    }
}

#[cfg(test)]
mod tests;
