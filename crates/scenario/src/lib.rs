//! Scenario files of qosnav: serde types with units in every field name, defaults, validation
