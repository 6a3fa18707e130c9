//! What post-processing asks of a run file: the scene it ran and its frame at a given time.

use super::{Frame, OutputError, RunFile};

impl RunFile {
    /// The scene text the run was started with (as `isph run` stores it).
    pub fn scene_text(&self) -> Result<String, OutputError> {
        self.metadata()?
            .get("isph")
            .and_then(|m| m.get("scene"))
            .cloned()
            .ok_or_else(|| self.format("the run file holds no scene (not written by `isph run`)"))
    }

    /// The last particle frame at or before `time` (frame times are stored in whole nanoseconds,
    /// so 1 ns of slack), or the last frame when `time` is None; None when there is no such frame.
    pub fn frame_at(&self, time: Option<f64>) -> Result<Option<Frame>, OutputError> {
        let mut chosen = None;
        self.for_each_frame(|frame| {
            if time.is_none_or(|t| frame.t <= t + 1e-9) {
                chosen = Some(frame);
            }
            Ok(())
        })?;
        Ok(chosen)
    }

    /// The first particle frame (None when there is none).
    pub fn first_frame(&self) -> Result<Option<Frame>, OutputError> {
        let mut first = None;
        self.for_each_frame(|frame| {
            if first.is_none() {
                first = Some(frame);
            }
            Ok(())
        })?;
        Ok(first)
    }
}
