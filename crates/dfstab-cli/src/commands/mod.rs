//! One module per subcommand: its arguments (`Args`) and `run`.

pub mod actuator;
pub mod attractor;
pub mod boundaries;
mod chain_cycles;
pub mod df;
pub mod element_df;
pub mod gain_phase;
pub mod limit_cycles;
pub mod linear;
pub mod loop_file;
pub mod margins;
pub mod merge;
pub mod orbit;
pub mod orbit_continue;
pub mod report;
mod ring_cycles;
pub mod root_locus;
pub mod simulate;
pub mod static_df;
pub mod study;
pub mod time_domain;
pub mod vehicle;
pub mod verify;
