//! What the run-file tests share: two runs compared as a user would compare them.

use isph::output::mcap::RunFile;

/// Asserts that run files `a` and `b` hold the same frames bit for bit, and the same per-step
/// diagnostics but for the keys `ignored` accepts (costs: wall times, cache flags); returns the
/// number of frames compared. `what` names the case in messages.
pub fn assert_same_run(
    a: &RunFile,
    b: &RunFile,
    ignored: impl Fn(&str) -> bool,
    what: &str,
) -> usize {
    let (fa, fb) = (a.frames().unwrap(), b.frames().unwrap());
    assert!(fa.len() >= 2, "{what}: {} frames", fa.len());
    assert_eq!(fa.len(), fb.len(), "{what}: frame counts");
    for (x, y) in fa.iter().zip(&fb) {
        assert!(x.same_bits(y), "{what}: frame at t = {} differs", x.t);
    }
    let strip = |mut v: serde_json::Value| {
        if let Some(m) = v.as_object_mut() {
            m.retain(|k, _| !ignored(k));
        }
        v
    };
    let (da, db) = (a.diagnostics().unwrap(), b.diagnostics().unwrap());
    assert_eq!(da.len(), db.len(), "{what}: step counts");
    for (k, (x, y)) in da.into_iter().zip(db).enumerate() {
        assert_eq!(strip(x), strip(y), "{what}: diagnostics of step {}", k + 1);
    }
    fa.len()
}
