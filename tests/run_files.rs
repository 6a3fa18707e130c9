//! MCAP run files: frames and diagnostics round-trip exactly; a run stopped by the stop flag or by
//! SIGINT, SIGTERM and SIGHUP leave a finished, readable file; VTK export writes arrays that decode to the frame data.

use base64::Engine;
use isph::output::{FieldData, Frame, McapWriter, RunFile};
use isph::particles::{Kind, Particles};
use isph::scene::Scene;
use isph::sim::{Discard, Observer, Simulation, Status};
use nalgebra::SVector;
use std::collections::BTreeMap;
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};

/// The 2-D tank without physics (nothing moves): tests/scenes/static_tank.toml.
fn tank_scene(overrides: &[&str]) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("tests/scenes/static_tank.toml");
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scene::load(&path, &o).expect("tank scene")
}

fn sample_particles() -> Particles<3> {
    let mut p = Particles::<3>::default();
    for i in 0..257 {
        let f = i as f64;
        p.push(
            SVector::<f64, 3>::new(f.sin(), f.cos() * 1e-7, f * 1e3),
            SVector::<f64, 3>::new(-f, 0.5, f64::MIN_POSITIVE),
            1.0,
            1000.0 + f,
            Kind::ALL[i % 5],
            0,
            (i % 3) as u16,
        );
        p.p[i] = f * std::f64::consts::PI;
    }
    p
}

#[test]
fn frames_and_diagnostics_round_trip_exactly() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("rt.mcap");
    let parts = sample_particles();
    let frames: Vec<Frame> = (0..4)
        .map(|k| {
            let extra = vec![(
                "temperature".to_string(),
                (0..parts.len()).map(|i| 300.0 + (i * k) as f64).collect(),
            )];
            Frame::from_particles(&parts, 0.125 * k as f64, 10 * k as u64, extra)
        })
        .collect();
    let mut w =
        McapWriter::create(&path, BTreeMap::from([("scene".into(), "dim = 3".into())])).unwrap();
    for f in &frames {
        w.write_frame(f).unwrap();
        w.write_diagnostics(f.t, &serde_json::json!({"t": f.t, "iterations": 7}))
            .unwrap();
    }
    w.finish(BTreeMap::from([("status".into(), "completed".into())]))
        .unwrap();

    let rf = RunFile::open(&path).unwrap();
    let back = rf.frames().unwrap();
    assert_eq!(
        back, frames,
        "frames must round-trip bit for bit (FLOAT64 fields)"
    );
    let diags = rf.diagnostics().unwrap();
    assert_eq!(diags.len(), 4);
    assert_eq!(diags[3]["iterations"], 7);
    let s = rf.summary().unwrap();
    assert_eq!((s.frames, s.steps, s.particles), (4, 4, 257));
    assert_eq!(s.frame_span, Some((0.0, 0.375)));
    assert_eq!(s.metadata["isph"]["scene"], "dim = 3");
    assert_eq!(s.metadata["isph.end"]["status"], "completed");
    assert!(
        s.channels
            .iter()
            .any(|c| c.0 == "/particles" && c.1 == "foxglove.PointCloud")
    );
}

/// Sets the stop flag after a given number of steps, as Ctrl-C would.
struct StopAfter<'a> {
    steps: u64,
    flag: &'a AtomicBool,
}

impl Observer for StopAfter<'_> {
    fn frame(&mut self, _: &Frame) -> Result<(), isph::output::OutputError> {
        Ok(())
    }
    fn step(&mut self, _: f64, _: &isph::sim::StepRecord) -> Result<(), isph::output::OutputError> {
        Ok(())
    }
    fn progress(&mut self, _: f64, _: f64, _: f64, step: u64) {
        if step >= self.steps {
            self.flag.store(true, Ordering::Relaxed);
        }
    }
}

#[test]
fn interrupted_run_leaves_a_readable_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("stopped.mcap");
    let scene = tank_scene(&["time.output_interval=0.1", "time.dt=0.01"]);
    let flag = AtomicBool::new(false);
    let mut obs = StopAfter {
        steps: 25,
        flag: &flag,
    };
    let out = isph::run::run_to_file(scene, &path, &mut obs, &flag).unwrap();
    assert_eq!(out.status, Status::Interrupted);
    assert_eq!(out.steps, 25);
    let s = RunFile::open(&path).unwrap().summary().unwrap();
    assert_eq!(s.metadata["isph.end"]["status"], "interrupted");
    assert_eq!(s.steps, 25);
    // Frames at t = 0, 0.1, 0.2 and the state at the stop (t = 0.25).
    assert_eq!(s.frames, 4);
    let (_, t_last) = s.frame_span.unwrap();
    assert!((t_last - 0.25).abs() < 1e-9, "last frame at {t_last}");
}

/// `isph run --quiet` of the project's `scene` with `--set` values, writing `out`, in the background.
fn spawn_run(scene: &str, set: &[&str], out: &Path) -> std::process::Child {
    let mut cmd = std::process::Command::new(env!("CARGO_BIN_EXE_isph"));
    cmd.args(["run", "--quiet"]);
    for s in set {
        cmd.args(["--set", s]);
    }
    cmd.arg("--out")
        .arg(out)
        .arg(Path::new(env!("CARGO_MANIFEST_DIR")).join(scene))
        .spawn()
        .unwrap()
}

/// SIGINT (Ctrl-C), SIGTERM (`kill`, `timeout`, a batch system's time limit) and SIGHUP (a closed
/// terminal) each end a run cleanly: a finished file whose `isph.end` says `interrupted`.
#[test]
fn a_signal_to_the_binary_leaves_a_readable_file() {
    for signal in ["INT", "TERM", "HUP"] {
        signal_leaves_a_readable_file(signal);
    }
}

fn signal_leaves_a_readable_file(signal: &str) {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join(format!("sig{signal}.mcap"));
    // A long run with tiny steps, so that the signal arrives mid-run.
    let mut child = spawn_run(
        "tests/scenes/static_tank.toml",
        &["time.dt=1e-6", "time.t_end=100"],
        &path,
    );
    let mut waited = 0;
    while waited < 200 && RunFile::open(&path).is_err() {
        std::thread::sleep(std::time::Duration::from_millis(50));
        waited += 1;
    }
    std::thread::sleep(std::time::Duration::from_millis(500));
    let killed = std::process::Command::new("kill")
        .args([&format!("-{signal}"), &child.id().to_string()])
        .status()
        .unwrap();
    assert!(killed.success());
    let status = child.wait().unwrap();
    assert!(
        !status.success(),
        "SIG{signal}: an interrupted run exits non-zero"
    );
    let s = RunFile::open(&path)
        .unwrap_or_else(|e| panic!("SIG{signal}: {e}"))
        .summary()
        .unwrap();
    assert_eq!(
        s.metadata["isph.end"]["status"], "interrupted",
        "SIG{signal}"
    );
    assert!(
        s.frames >= 2 && s.steps > 0,
        "{} frames, {} steps",
        s.frames,
        s.steps
    );
}

#[test]
fn static_scene_run_keeps_every_particle_in_place() {
    let scene = tank_scene(&[]);
    let mut sim = Simulation::<2>::new(scene).unwrap();
    let x0 = sim.particles.x.clone();
    let flag = AtomicBool::new(false);
    let out = sim.run(&mut Discard, &flag).unwrap();
    assert_eq!(out.status, Status::Completed);
    assert!((out.t - 1.0).abs() < 1e-12);
    assert_eq!(sim.particles.x, x0);
    // 2000 water + 468 wall particles (0.5/0.01 × 0.4/0.01 = 2000; walls 3 layers around 50 × 50, open top).
    assert_eq!(sim.particles.count_by_kind()[Kind::Fluid as usize], 2000);
    assert_eq!(
        sim.particles.count_by_kind()[Kind::Wall as usize],
        3 * (50 + 6) + 2 * 3 * 50
    );
}

/// Minimal reader for the `.vtu` files isph writes: the decoded bytes of a named DataArray.
fn vtu_array(doc: &str, name: &str) -> Vec<u8> {
    let tag = format!("Name=\"{name}\"");
    let at = doc.find(&tag).unwrap_or_else(|| panic!("no array {name}"));
    let start = doc[at..].find('>').unwrap() + at + 1;
    let end = doc[start..].find("</DataArray>").unwrap() + start;
    let raw = base64::engine::general_purpose::STANDARD
        .decode(doc[start..end].trim())
        .unwrap();
    let len = u64::from_le_bytes(raw[..8].try_into().unwrap()) as usize;
    assert_eq!(len, raw.len() - 8, "{name}: header byte count");
    raw[8..].to_vec()
}

#[test]
fn vtk_export_decodes_to_the_frame() {
    let parts = sample_particles();
    let frame = Frame::from_particles(&parts, 0.5, 3, vec![]);
    let dir = tempfile::tempdir().unwrap();
    let mut series = isph::output::vtk::VtkSeries::create(dir.path(), "s").unwrap();
    series.add(&frame).unwrap();
    series.add(&frame).unwrap();
    let (pvd, n) = series.finish().unwrap();
    assert_eq!(n, 2);
    let pvd = std::fs::read_to_string(pvd).unwrap();
    assert!(pvd.contains("file=\"s_00001.vtu\"") && pvd.contains("type=\"Collection\""));
    let doc = std::fs::read_to_string(dir.path().join("s_00000.vtu")).unwrap();
    assert!(doc.starts_with("<?xml") && doc.contains("NumberOfPoints=\"257\""));
    let f64s = |b: Vec<u8>| -> Vec<f64> {
        b.chunks(8)
            .map(|c| f64::from_le_bytes(c.try_into().unwrap()))
            .collect()
    };
    let pts = f64s(vtu_array(&doc, "Points"));
    assert_eq!(pts.len(), 3 * 257);
    for i in 0..257 {
        assert_eq!(&pts[3 * i..3 * i + 3], parts.x[i].as_slice());
    }
    assert_eq!(f64s(vtu_array(&doc, "pressure")), parts.p);
    let kinds = vtu_array(&doc, "kind");
    assert_eq!(
        kinds,
        parts.kind.iter().map(|k| *k as u8).collect::<Vec<_>>()
    );
    match frame.field("body") {
        Some(FieldData::U16(b)) => {
            let bytes: Vec<u8> = b.iter().flat_map(|v| v.to_le_bytes()).collect();
            assert_eq!(vtu_array(&doc, "body"), bytes);
        }
        other => panic!("body field {other:?}"),
    }
}

/// Keeps every frame it is handed.
#[derive(Default)]
struct KeepFrames(Vec<Frame>);

impl Observer for KeepFrames {
    fn frame(&mut self, frame: &Frame) -> Result<(), isph::output::OutputError> {
        self.0.push(frame.clone());
        Ok(())
    }
    fn step(&mut self, _: f64, _: &isph::sim::StepRecord) -> Result<(), isph::output::OutputError> {
        Ok(())
    }
}

/// A hot and a cold block of water side by side, pushed out of the top of the domain by gravity
/// pointing up: conduction changes every temperature each step, and the run fails when the water
/// leaves the domain.
fn escaping_hot_and_cold_water(overrides: &[&str]) -> Scene {
    let text = r#"
name = "escape"
dim = 2
dx = 0.01
gravity = [0.0, 9.81]
[domain]
min = [-0.05, -0.05]
max = [0.3, 0.3]
[time]
t_end = 0.4
output_interval = 0.1
[[materials]]
name = "water"
density = 1000.0
viscosity = 1.0e-3
[[bodies]]
name = "hot"
kind = "fluid"
material = "water"
shape = { type = "box", min = [0.1, 0.1], max = [0.15, 0.2] }
[[bodies]]
name = "cold"
kind = "fluid"
material = "water"
shape = { type = "box", min = [0.15, 0.1], max = [0.2, 0.2] }
[fluid]
scheme = "ppe"
[thermal]
[[thermal.materials]]
material = "water"
conductivity = 100.0
specific_heat = 1000.0
[[thermal.bodies]]
body = "hot"
initial = 400.0
[[thermal.bodies]]
body = "cold"
initial = 300.0
"#;
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scene::parse(text, "escape", &o).expect("escape scene")
}

// Issue 13: the state handed over after a failed state check must be one state — positions,
// velocities and every module's fields of the same step. Reference: the same scene stopped cleanly
// at that step (runs are deterministic to the bit).
#[test]
fn the_frame_after_a_failure_is_the_last_good_state_of_every_module() {
    let mut failing = Simulation::<2>::new(escaping_hot_and_cold_water(&[])).unwrap();
    let mut frames = KeepFrames::default();
    let out = failing.run(&mut frames, &AtomicBool::new(false)).unwrap();
    assert!(
        matches!(&out.status, Status::Failed(m) if m.contains("left the domain")),
        "{:?}",
        out.status
    );
    let last = frames.0.last().expect("frames");
    assert_eq!(
        last.step, out.steps,
        "the outcome and the last frame disagree"
    );
    let steps = format!("time.max_steps={}", last.step);
    let mut clean = Simulation::<2>::new(escaping_hot_and_cold_water(&[&steps])).unwrap();
    let mut reference = KeepFrames::default();
    let out = clean.run(&mut reference, &AtomicBool::new(false)).unwrap();
    assert_eq!(out.status, Status::Completed, "{:?}", out.status);
    let expected = reference.0.last().expect("frames");
    assert_eq!(expected.step, last.step);
    for ((name, got), (_, want)) in last.fields.iter().zip(&expected.fields) {
        assert!(
            got == want,
            "field {name} of step {} is not that step's",
            last.step
        );
    }
    assert_eq!(last.fields.len(), expected.fields.len());
}

/// `kill -9` mid-run (or a power loss) leaves a file without its footer: it still opens, reports
/// itself truncated, and every frame and diagnostics record of its complete chunks reads back;
/// `isph repair` turns it into a finished file with the same content (issue 18, item 1). A frame is written every step here so that chunks (4 MB) fill quickly.
#[test]
fn a_killed_run_leaves_a_readable_truncated_file() {
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("killed.mcap");
    let mut child = spawn_run(
        "cases/tank_2d.toml",
        &["time.t_end=100", "time.output_interval=1e-3"],
        &path,
    );
    // Wait for at least two chunks on disk (or give up after 60 s).
    let mut waited = 0;
    while waited < 600 && std::fs::metadata(&path).map_or(0, |m| m.len()) < 9 << 20 {
        std::thread::sleep(std::time::Duration::from_millis(100));
        waited += 1;
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let run = RunFile::open(&path).unwrap();
    let s = run.summary().unwrap();
    assert!(s.truncated);
    assert!(!s.metadata.contains_key("isph.end"));
    assert!(
        s.frames >= 10 && s.steps >= 10,
        "{} frames, {} steps",
        s.frames,
        s.steps
    );
    let frames = run.frames().unwrap();
    assert_eq!(frames.len() as u64, s.frames);
    assert!(frames.iter().all(|f| f.len() == 2468));
    assert!(frames.windows(2).all(|w| w[1].t > w[0].t));
    assert_eq!(run.diagnostics().unwrap().len() as u64, s.steps);
    // `isph repair` writes a finished copy with the same frames and steps.
    let fixed = dir.path().join("repaired.mcap");
    let status = std::process::Command::new(env!("CARGO_BIN_EXE_isph"))
        .arg("repair")
        .arg(&path)
        .arg("--out")
        .arg(&fixed)
        .status()
        .unwrap();
    assert!(status.success());
    let repaired = RunFile::open(&fixed).unwrap();
    let r = repaired.summary().unwrap();
    assert!(!r.truncated);
    assert_eq!(r.metadata["isph.end"]["status"], "truncated");
    assert_eq!(r.metadata["isph"], s.metadata["isph"]);
    assert_eq!((r.frames, r.steps), (s.frames, s.steps));
    assert!(repaired.frames().unwrap() == frames);
    assert!(isph::output::restart::repair(&fixed, &dir.path().join("again.mcap")).is_err());
    println!(
        "killed run: {} frames and {} steps read from a truncated file of {} bytes",
        s.frames,
        s.steps,
        std::fs::metadata(&path).unwrap().len()
    );
}
