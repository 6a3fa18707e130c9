//! Checkpoint and restart (issue 18, item 2): a run stopped part-way — by its step limit, or by
//! `kill -9` — and continued with `isph run --restart` writes the frames of the uninterrupted
//! run bit for bit, and the same per-step diagnostics but for the costs, for the projection,
//! the explicit schemes, the DEM (tangential springs), the thermal step with melting, fluid +
//! DEM + heat together, and a run that appends droplets.

use isph::output::mcap::RunFile;

mod common;
use std::path::{Path, PathBuf};
use std::process::Command;

fn binary() -> Command {
    let mut c = Command::new(env!("CARGO_BIN_EXE_isph"));
    c.arg("--quiet");
    c
}

fn scene_path(scene: &str) -> PathBuf {
    Path::new(env!("CARGO_MANIFEST_DIR")).join(scene)
}

/// Runs `scene` with `--set` overrides `set` to `out`; `Ok` when the binary succeeded.
fn run(scene: &str, set: &[&str], out: &Path) -> bool {
    let mut c = binary();
    c.arg("run");
    for s in set {
        c.args(["--set", s]);
    }
    c.arg("--out").arg(out).arg(scene_path(scene));
    c.status().unwrap().success()
}

/// `isph run --restart file` with `--set` overrides; the status and stderr.
fn restart(file: &Path, set: &[&str]) -> (bool, String) {
    let mut c = binary();
    c.args(["run", "--restart"]).arg(file);
    for s in set {
        c.args(["--set", s]);
    }
    let out = c.output().unwrap();
    (
        out.status.success(),
        String::from_utf8_lossy(&out.stderr).into_owned(),
    )
}

/// The frames of `restarted` are those of `full` bit for bit, and so are the diagnostics but
/// for what reports cost: the `wall_*` times, the solvers' `*reused_*` flags (the first step
/// after a restart finds no cached analysis to reuse, and computes the one it would have
/// reused) and the count of neighbour candidate builds (a restart builds its own: the list it
/// filters is the same, `tests/verlet_list.rs`); returns the number of frames compared.
fn assert_same_run(full: &Path, restarted: &Path, what: &str) -> usize {
    let (a, b) = (
        RunFile::open(full).unwrap(),
        RunFile::open(restarted).unwrap(),
    );
    let frames = common::assert_same_run(
        &a,
        &b,
        |k| k.starts_with("wall_") || k.contains("reused_") || k == "neighbour_builds",
        what,
    );
    let end = b.summary().unwrap().metadata["isph.end"]["status"].clone();
    assert_eq!(end, "completed", "{what}: the restarted run's end");
    frames
}

/// Runs `scene` through, and again stopped after `stop_after` steps and restarted; the two
/// files must agree.
fn stopped_and_restarted(scene: &str, set: &[&str], stop_after: u64) {
    let dir = tempfile::tempdir().unwrap();
    let full = dir.path().join("full.mcap");
    let part = dir.path().join("part.mcap");
    assert!(run(scene, set, &full), "{scene}: full run");
    let limit = format!("time.max_steps={stop_after}");
    let mut stopped: Vec<&str> = set.to_vec();
    stopped.push(&limit);
    assert!(run(scene, &stopped, &part), "{scene}: stopped run");
    let before = RunFile::open(&part).unwrap().summary().unwrap().steps;
    assert_eq!(before, stop_after, "{scene}: the stopped run's steps");
    let (ok, err) = restart(&part, &["time.max_steps=1000000000"]);
    assert!(ok, "{scene}: restart failed: {err}");
    let frames = assert_same_run(&full, &part, scene);
    println!(
        "{scene} {set:?}: stopped after {stop_after} steps, restarted: {frames} frames identical"
    );
}

#[test]
fn a_stopped_projection_run_restarts_bit_for_bit() {
    stopped_and_restarted("cases/dam_break_2d.toml", &["time.t_end=0.2"], 137);
    stopped_and_restarted(
        "cases/dam_break_2d.toml",
        &["time.t_end=0.1", "fluid.solver=pcg-amg"],
        61,
    );
}

#[test]
fn stopped_explicit_scheme_runs_restart_bit_for_bit() {
    stopped_and_restarted(
        "cases/dam_break_2d.toml",
        &["time.t_end=0.05", "fluid.scheme=homogenise"],
        23,
    );
    stopped_and_restarted(
        "cases/dam_break_2d.toml",
        &["time.t_end=0.02", "fluid.scheme=wcsph"],
        150,
    );
}

#[test]
fn stopped_dem_thermal_and_coupled_runs_restart_bit_for_bit() {
    // Grains settling in 3-D, and a heap of discs collapsing with friction, whose tangential
    // springs are the DEM's memory between steps.
    stopped_and_restarted(
        "cases/dem_settling_3d.toml",
        &["time.t_end=0.005", "time.output_interval=0.001"],
        7,
    );
    stopped_and_restarted(
        "cases/dem_repose_2d.toml",
        &["time.t_end=0.1", "time.output_interval=0.02"],
        150,
    );
    // A block melting (enthalpy, kind changes).
    stopped_and_restarted(
        "cases/melting_block_2d.toml",
        &["time.t_end=0.05", "time.output_interval=0.01"],
        25,
    );
    // Molten flux on a powder bed: fluid, grains and heat in one scene.
    stopped_and_restarted(
        "cases/melt_on_bed_3d.toml",
        &["time.t_end=0.004", "time.output_interval=0.001"],
        5,
    );
}

#[test]
fn a_run_that_appends_droplets_restarts_bit_for_bit() {
    // Droplets are emitted at t = 0 and 0.015 s; the restart at 0.02 s appends the second
    // droplet's particles again before it reads their state.
    stopped_and_restarted(
        "tests/scenes/droplet_wire_3d.toml",
        &["time.t_end=0.03", "time.output_interval=0.005"],
        200,
    );
}

#[test]
fn a_killed_run_restarts_from_its_last_checkpoint_bit_for_bit() {
    let dir = tempfile::tempdir().unwrap();
    let set = ["time.t_end=0.3", "time.checkpoint_interval=0.3"];
    let full = dir.path().join("full.mcap");
    assert!(run("cases/dam_break_2d.toml", &set, &full));
    let killed = dir.path().join("killed.mcap");
    let mut c = binary();
    c.arg("run");
    for s in set {
        c.args(["--set", s]);
    }
    let mut child = c
        .arg("--out")
        .arg(&killed)
        .arg(scene_path("cases/dam_break_2d.toml"))
        .spawn()
        .unwrap();
    // Kill it once two checkpoints are on disk (each closes its chunk), or after 120 s.
    let checkpoints = |p: &Path| {
        RunFile::open(p)
            .and_then(|r| r.summary())
            .map(|s| {
                s.channels
                    .iter()
                    .find(|c| c.0 == "/checkpoint")
                    .map_or(0, |c| c.2)
            })
            .unwrap_or(0)
    };
    let mut waited = 0;
    while waited < 1200 && checkpoints(&killed) < 2 {
        std::thread::sleep(std::time::Duration::from_millis(100));
        waited += 1;
    }
    child.kill().unwrap();
    child.wait().unwrap();
    let s = RunFile::open(&killed).unwrap().summary().unwrap();
    assert!(
        s.truncated,
        "the run finished before it was killed: make it longer"
    );
    let (ok, err) = restart(&killed, &[]);
    assert!(ok, "restart failed: {err}");
    let frames = assert_same_run(&full, &killed, "killed dam break");
    println!(
        "killed after {} steps ({} checkpoints on disk), restarted: {frames} frames identical",
        s.steps,
        checkpoints(&full).min(2)
    );
}

#[test]
fn a_restart_may_extend_a_run_but_not_change_its_physics() {
    let dir = tempfile::tempdir().unwrap();
    let file = dir.path().join("short.mcap");
    assert!(run("cases/dam_break_2d.toml", &["time.t_end=0.02"], &file));
    let (ok, err) = restart(&file, &["fluid.scheme=wcsph"]);
    assert!(!ok && err.contains("fluid.scheme"), "{err}");
    let (ok, err) = restart(&file, &["time.t_end=0.04"]);
    assert!(ok, "{err}");
    let s = RunFile::open(&file).unwrap().summary().unwrap();
    let end = s.frame_span.map(|(_, t)| t).unwrap_or(0.0);
    assert!((end - 0.04).abs() < 1e-9, "the extended run ends at {end}");
    // A file without a checkpoint (written before checkpoints existed) is refused, by name.
    let bare = dir.path().join("bare.mcap");
    let mut w = isph::output::McapWriter::create(&bare, Default::default()).unwrap();
    w.finish(Default::default()).unwrap();
    let (ok, err) = restart(&bare, &[]);
    assert!(!ok && err.contains("scene"), "{err}");
}
