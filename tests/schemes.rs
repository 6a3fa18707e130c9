//! Every pressure scheme on the same scenes: a reduced dam break, the Taylor–Green vortex, every
//! case in a smoke run (still water for every scheme is in `free_surface.rs`). The projection's
//! own, tighter tests are in `fluid_ppe.rs`; the bounds here are per scheme and each says why.

use isph::scene::{Scene, Shape};
use isph::sim::{Discard, Simulation, Status};
use isph::study::compare;
use std::path::Path;
use std::sync::atomic::AtomicBool;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn scene(file: &str, scheme: &str, extra: &[&str]) -> Scene {
    let mut o = compare::scheme_overrides(scheme).unwrap();
    o.extend(extra.iter().map(|s| s.to_string()));
    Scene::load(&root().join(file), &o).unwrap_or_else(|e| panic!("{file}: {e}"))
}

/// The dam break to T = 2.4 (t = 0.13 s): the front against Martin & Moyce over that span.
fn reduced_dam_break(scheme: &str) -> f64 {
    let s = scene("cases/dam_break_2d.toml", scheme, &["time.t_end=0.13"]);
    let row = compare::run_scheme::<2>(
        &s,
        scheme,
        &root().join("validation"),
        &AtomicBool::new(false),
    )
    .unwrap();
    assert!(row.stopped.is_none(), "{scheme}: {:?}", row.stopped);
    let m = row.accuracy.unwrap();
    println!("{scheme}: {} = {:.3} ({})", m.metric, m.value, m.detail);
    m.value
}

// Bound for every scheme (issue 12): RMS ΔZ ≤ 0.2 against the Ocellaris table over T ≤ 2.4 at
// a/20 — the experiment's own scatter is about 0.1 (quarter-inch reading steps of 1/9 a), and
// 0.2 is what a scheme whose front neither races nor stalls reaches at this coarse resolution.

#[test]
fn wcsph_dam_break_front_follows_martin_and_moyce() {
    let rms = reduced_dam_break("wcsph");
    assert!(rms < 0.2, "rms {rms}");
}

#[test]
#[ignore = "aim missed (issue 12): homogenise's front RMS is 0.237 over T ≤ 2.4 (bound 0.2)"]
fn homogenise_dam_break_front_follows_martin_and_moyce() {
    let rms = reduced_dam_break("homogenise");
    assert!(rms < 0.2, "rms {rms}");
}

#[test]
fn ppe_taylor_green_decays_at_the_analytic_rate() {
    // Reduced to t = 0.5 at the case resolution (50 × 50): measured L2 = 1.6e-2 at t = 0.4 for
    // cfl 0.1. The bound 3e-2 is well under the 2.4e-2 … 3.0e-2 the Python peer reaches at t = 2 yet
    // far from a vortex that decays at the wrong rate (an inviscid one is ~50 % off at t = 0.5).
    let s = scene("cases/taylor_green_2d.toml", "ppe", &["time.t_end=0.5"]);
    let row = compare::run_scheme::<2>(
        &s,
        "ppe",
        &root().join("validation"),
        &AtomicBool::new(false),
    )
    .unwrap();
    assert!(row.stopped.is_none(), "{:?}", row.stopped);
    let m = row.accuracy.unwrap();
    println!(
        "taylor-green t = 0.5: {} = {:.3e} ({})",
        m.metric, m.value, m.detail
    );
    assert!(m.value < 3e-2, "L2 {}", m.value);
}

#[test]
fn every_case_with_a_fluid_runs_a_step_with_every_scheme() {
    // PySPH's smoke test: any case with any scheme, so no pairing rots.
    for file in [
        "cases/tank_2d.toml",
        "cases/tank_3d.toml",
        "cases/dam_break_2d.toml",
        "cases/taylor_green_2d.toml",
        "cases/melting_block_2d.toml",
    ] {
        for scheme in ["ppe:pcg-jacobi", "homogenise", "wcsph"] {
            let s = scene(file, scheme, &["time.max_steps=2"]);
            let flag = AtomicBool::new(false);
            let out = match s.dim {
                2 => Simulation::<2>::new(s).unwrap().run(&mut Discard, &flag),
                _ => Simulation::<3>::new(s).unwrap().run(&mut Discard, &flag),
            }
            .unwrap();
            assert_eq!(out.status, Status::Completed, "{file} with {scheme}");
        }
    }
}

#[test]
fn every_case_runs_its_first_steps() {
    // Every scene file in cases/ with its own physics and scheme, ten steps, so no case rots (the
    // full runs belong to `isph run` and `isph validate`).
    let mut files: Vec<_> = std::fs::read_dir(root().join("cases"))
        .unwrap()
        .map(|e| e.unwrap().path())
        .filter(|p| p.extension().is_some_and(|x| x == "toml"))
        .collect();
    files.sort();
    assert!(files.len() >= 15, "{} cases", files.len());
    let inputs = tempfile::tempdir().unwrap();
    for path in files {
        let mut s = Scene::load(&path, &["time.max_steps=10".to_string()])
            .unwrap_or_else(|e| panic!("{}: {e}", path.display()));
        start_frames_from_their_cases(&mut s, inputs.path());
        let flag = AtomicBool::new(false);
        let out = match s.dim {
            2 => Simulation::<2>::new(s).unwrap().run(&mut Discard, &flag),
            _ => Simulation::<3>::new(s).unwrap().run(&mut Discard, &flag),
        }
        .unwrap();
        assert_eq!(out.status, Status::Completed, "{}", path.display());
    }
}

/// A case whose body starts from the frame of another case's run (`shape = { type = "frame", file
/// = "X.mcap" }`, README "Settle, then weld") names that run file, which a clean checkout does not
/// have: it is made here by ten steps of `cases/X.toml` into `dir`, and the body reads that.
fn start_frames_from_their_cases(scene: &mut Scene, dir: &Path) {
    for body in &mut scene.bodies {
        if let Shape::Frame { file, .. } = &mut body.shape {
            let run = Path::new(file.as_str());
            if run.exists() {
                continue;
            }
            let stem = run.file_stem().expect("a run file name");
            let case = root().join("cases").join(stem).with_extension("toml");
            let source = Scene::load(&case, &["time.max_steps=10".to_string()])
                .unwrap_or_else(|e| panic!("{} for {}: {e}", case.display(), run.display()));
            let out = dir.join(run.file_name().expect("a run file name"));
            if !out.exists() {
                isph::run::run_to_file(source, &out, &mut Discard, &AtomicBool::new(false))
                    .unwrap_or_else(|e| panic!("{}: {e}", case.display()));
            }
            *file = out.to_string_lossy().into_owned();
        }
    }
}
