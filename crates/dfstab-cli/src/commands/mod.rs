//! One module per subcommand.

pub mod actuator;
pub mod df;
