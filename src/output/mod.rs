//! Output: MCAP run files (primary) with their checkpoints, VTK export for ParaView, CSV tables.

pub mod frame;
pub mod mcap;
pub mod plot;
mod query;
pub mod restart;
pub mod vtk;

pub use frame::{FieldData, Frame};
pub use mcap::{McapWriter, OutputError, RunFile, RunSummary};
