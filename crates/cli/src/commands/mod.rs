//! One module per verb of the command line.

pub mod data;
pub mod train;
