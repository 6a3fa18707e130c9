//! Output: MCAP run files (primary), VTK export for ParaView, CSV tables.

pub mod frame;
pub mod mcap;
pub mod plot;
pub mod vtk;

pub use frame::{FieldData, Frame};
pub use mcap::{McapWriter, OutputError, RunFile, RunSummary};

/// Adds the fields of `extra` (an object) to the step record `record` (the diagnostics JSON).
pub(crate) fn merge_report(record: &mut serde_json::Value, extra: serde_json::Value) {
    if let (Some(r), serde_json::Value::Object(e)) = (record.as_object_mut(), extra) {
        r.extend(e);
    }
}
