//! Stability at the extremes (issue 18, item 5): `isph validate extremes` in CI. Every case must
//! be refused with its key named, complete within its physical bound (still water, the maximum
//! principle, free fall, no fluid below a wall's surface), or stop naming particle or time and
//! cause, with a readable run file ([`isph::study::extremes`]).

use std::sync::atomic::AtomicBool;

#[test]
fn every_extreme_case_ends_within_its_bound_or_with_a_named_stop() {
    let dir = tempfile::tempdir().unwrap();
    let (rows, table) = isph::study::extremes::study(dir.path(), &AtomicBool::new(false)).unwrap();
    println!("{table}");
    let bad: Vec<&str> = rows.iter().filter(|r| !r.ok).map(|r| r.name).collect();
    assert!(
        bad.is_empty(),
        "cases outside their bound: {bad:?}\n{table}"
    );
}
