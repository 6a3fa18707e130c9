//! Run files that outlive their writer: a finished copy of a killed run's file
//! ([`repair`]), and the start of a restarted run ([`resume`]): every message up to the last
//! checkpoint, copied as it was, and the state to continue from.

use super::mcap::{
    CHECKPOINT_TOPIC, DIAGNOSTICS_TOPIC, McapWriter, OutputError, PARTICLES_TOPIC, RunFile,
    RunSummary,
};
use std::collections::BTreeMap;
use std::path::Path;

/// Writes `out`, a finished copy of the truncated run file `file` (its writer was killed): the
/// start metadata, every message up to the first incomplete record, the summary, and an `isph.end`
/// of status `truncated` that says how far the run got. Refuses a file that is not truncated.
pub fn repair(file: &Path, out: &Path) -> Result<RunSummary, OutputError> {
    let run = RunFile::open(file)?;
    if !run.truncated {
        return Err(run.format("the file is finished (it ends with its footer): nothing to repair"));
    }
    let metadata = run.metadata()?;
    let start = metadata.get("isph").cloned().unwrap_or_default();
    let mut w = McapWriter::create(out, start)?;
    let mut last = 0u64;
    run.for_each_message(|topic, _, t, seq, data| {
        last = last.max(t);
        w.write_raw(topic, t, seq, data)
    })?;
    let end = BTreeMap::from([
        ("status".to_string(), "truncated".to_string()),
        (
            "message".to_string(),
            format!(
                "repaired from {}: its writer was killed; the run reached at least t = {:.6e} s",
                file.display(),
                last as f64 * 1e-9
            ),
        ),
    ]);
    w.finish(end)?;
    RunFile::open(out)?.summary()
}

/// Where a restarted run begins: the writer of its new file, holding every message of the old
/// one up to and including the last checkpoint, and that checkpoint's state.
pub struct Resumed {
    /// The new file, open, its counters where the old file's messages left them.
    pub writer: McapWriter,
    /// The encoded state of the checkpoint ([`crate::output::StateReader`]).
    pub state: Vec<u8>,
    /// Step of the last frame copied (0 if none).
    pub last_frame_step: u64,
}

/// Creates `out` with start metadata `start` and copies into it every message of `run` up to
/// and including its last checkpoint, raw (log times and sequence numbers as they were): the
/// frames and diagnostics after the checkpoint, which the restarted run writes again, and an
/// interrupted run's closing frame, are left out. Works on finished and truncated files alike.
pub fn resume(
    run: &RunFile,
    out: &Path,
    start: BTreeMap<String, String>,
) -> Result<Resumed, OutputError> {
    let mut last = None;
    let mut index = 0usize;
    run.for_each_message(|topic, _, _, _, data| {
        if topic == CHECKPOINT_TOPIC {
            last = Some((index, data.to_vec()));
        }
        index += 1;
        Ok(())
    })?;
    let Some((last_index, state)) = last else {
        return Err(run.format(
            "the file holds no checkpoint to restart from (a run writes one every \
             time.checkpoint_interval seconds of wall time and when it ends)",
        ));
    };
    let mut writer = McapWriter::create(out, start)?;
    let mut index = 0usize;
    let mut diagnostics = 0u32;
    let mut last_frame_step = 0u64;
    run.for_each_message(|topic, _, t, seq, data| {
        if index <= last_index {
            writer.write_raw(topic, t, seq, data)?;
            if topic == DIAGNOSTICS_TOPIC {
                diagnostics += 1;
            }
            if topic == PARTICLES_TOPIC {
                last_frame_step = seq as u64;
            }
        }
        index += 1;
        Ok(())
    })?;
    writer.steps = diagnostics;
    Ok(Resumed {
        writer,
        state,
        last_frame_step,
    })
}
