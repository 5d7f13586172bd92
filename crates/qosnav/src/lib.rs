//! The façade: wires a scenario to concrete maps and planners.
