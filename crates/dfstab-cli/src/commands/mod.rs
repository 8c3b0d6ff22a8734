//! One module per subcommand: its arguments (`Args`) and `run`.

pub mod actuator;
pub mod boundaries;
pub mod df;
pub mod gain_phase;
pub mod limit_cycles;
pub mod linear;
pub mod root_locus;
// Not yet wired into main.rs: the `df` command will use it.
#[allow(dead_code)]
pub mod static_df;
pub mod vehicle;
