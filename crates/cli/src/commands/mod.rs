//! One module per subcommand: its arguments, parsed, and the one library call it makes.

pub mod bench;
pub mod calib;
pub mod calib_check;
pub mod calib_compare;
pub mod calib_refine;
pub mod check;
pub mod data_info;
pub mod demo;
pub mod evaluate;
pub mod experiment;
pub mod label;
pub mod locate;
pub mod merge;
pub mod predict;
pub mod report;
pub mod synth;
pub mod train;
