//! One module per subcommand; each parses nothing itself (clap does) and
//! returns [`qosnav::Error`] for the binary to print.

pub mod plan;
pub mod radio_map;
pub mod simulate;
pub mod validate;
