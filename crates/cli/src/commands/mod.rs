//! One module per verb of the command line.

pub mod bench;
pub mod data;
pub mod view;
pub mod train;
mod torch_ref;
