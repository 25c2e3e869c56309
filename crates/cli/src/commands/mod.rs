//! One module per subcommand: its arguments and the call into the library crates.

pub mod bench;
pub mod calib;
pub mod data_args;
pub mod data_info;
pub mod demo;
pub mod evaluate;
pub mod predict;
pub mod report;
pub mod synth;
pub mod train;
