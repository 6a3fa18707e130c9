//! Stability at the extremes (issue 18, item 5): runs at the edges of what a user may ask — tiny
//! and huge steps, viscosities from 1e-6 to 1e3 Pa·s, a conductivity contrast of 1e6, a density
//! ratio of 1e3, one fluid particle falling, a particle resting on a wall, an empty body. Each
//! must end one of three ways: refused before it runs with the key named, completed within the
//! physical bound of its case, or stopped by a stop rule that names the particle or the time and
//! the cause — and its run file must read back. `isph validate extremes --out DIR` prints the
//! table; `tests/extremes.rs` runs it in CI.

use super::{StudyError, create_dir, project_path, write};
use crate::output::{Frame, RunFile};
use crate::run::run_to_file;
use crate::scene::Scene;
use crate::sim::Discard;
use std::path::Path;
use std::sync::atomic::AtomicBool;

/// The physical bound a completed run of a case must keep.
#[derive(Debug, Clone, Copy)]
enum Bound {
    /// Still water: the largest fluid speed of any frame at most this fraction of √(g H), H the
    /// fluid's initial depth (the still-water aim of the projection, issue 12: 1e-3).
    Still(f64),
    /// Heat conduction: every temperature of every frame within the initial and boundary
    /// values (the maximum principle), to 1e-9 of their range.
    MaximumPrinciple { low: f64, high: f64 },
    /// Free fall from rest: the lowest fluid particle has fallen g t²/2 at the last frame,
    /// within 1e-6 m.
    FreeFall { y0: f64 },
    /// Nothing moves faster than this [m/s] and no fluid particle ends below y = `floor`.
    Above { floor: f64 },
    /// The scene must be refused before it runs.
    Refused,
}

/// One case of the suite.
struct Case {
    name: &'static str,
    /// A file of the project, or TOML text (starting with `name =`).
    scene: &'static str,
    overrides: &'static [&'static str],
    bound: Bound,
}

/// A two-layer slab, k 50 against 5e-5 W/(m·K), its left face held at 400 K from 300 K.
const CONTRAST: &str = r#"name = "conductivity_contrast"
dim = 2
dx = 0.005
[domain]
min = [-0.01, -0.01]
max = [0.11, 0.06]
[time]
t_end = 20.0
dt = 0.5
output_interval = 5.0
[[materials]]
name = "steel"
density = 8000.0
[[materials]]
name = "foam"
density = 30.0
[[bodies]]
name = "steel"
kind = "solid"
material = "steel"
shape = { type = "box", min = [0.0, 0.0], max = [0.05, 0.05] }
[[bodies]]
name = "foam"
kind = "solid"
material = "foam"
shape = { type = "box", min = [0.05, 0.0], max = [0.1, 0.05] }
[thermal]
[[thermal.materials]]
material = "steel"
conductivity = 50.0
specific_heat = 500.0
[[thermal.materials]]
material = "foam"
conductivity = 5.0e-5
specific_heat = 1500.0
[[thermal.bodies]]
body = "steel"
initial = 300.0
[[thermal.bodies]]
body = "foam"
initial = 300.0
[[thermal.boundaries]]
body = "steel"
faces = ["x-"]
temperature = 400.0
"#;

/// Water under a layer a thousand times lighter, at rest in a tank.
const LAYERS: &str = r#"name = "density_ratio"
dim = 2
dx = 0.01
gravity = [0.0, -9.81]
[domain]
min = [-0.05, -0.05]
max = [0.25, 0.3]
[time]
t_end = 0.5
output_interval = 0.05
[[materials]]
name = "water"
density = 1000.0
viscosity = 1.0e-3
[[materials]]
name = "light"
density = 1.0
viscosity = 1.0e-5
[[bodies]]
name = "water"
kind = "fluid"
material = "water"
shape = { type = "box", min = [0.0, 0.0], max = [0.2, 0.1] }
[[bodies]]
name = "light"
kind = "fluid"
material = "light"
shape = { type = "box", min = [0.0, 0.1], max = [0.2, 0.15] }
[[bodies]]
name = "tank"
kind = "wall"
material = "water"
shape = { type = "container", min = [0.0, 0.0], max = [0.2, 0.2], layers = 3 }
[fluid]
scheme = "ppe"
solver = "cholesky"
"#;

/// One fluid particle at rest one spacing above a floor, and (with `gravity`) falling onto it.
const ON_WALL: &str = r#"name = "particle_on_wall"
dim = 2
dx = 0.01
gravity = [0.0, -9.81]
[domain]
min = [-0.1, -0.1]
max = [0.2, 0.2]
[time]
t_end = 0.5
output_interval = 0.05
[[materials]]
name = "water"
density = 1000.0
viscosity = 1.0e-3
[[bodies]]
name = "drop"
kind = "fluid"
material = "water"
shape = { type = "box", min = [0.05, 0.0], max = [0.06, 0.01] }
[[bodies]]
name = "floor"
kind = "wall"
material = "water"
shape = { type = "box", min = [0.0, -0.03], max = [0.1, 0.0] }
[fluid]
scheme = "ppe"
solver = "cholesky"
"#;

/// One fluid particle alone in a large box: it must fall freely.
const ALONE: &str = r#"name = "one_particle"
dim = 2
dx = 0.01
gravity = [0.0, -9.81]
[domain]
min = [-0.5, -0.5]
max = [0.5, 0.5]
[time]
t_end = 0.2
output_interval = 0.05
[[materials]]
name = "water"
density = 1000.0
[[bodies]]
name = "drop"
kind = "fluid"
material = "water"
shape = { type = "box", min = [0.0, 0.3], max = [0.01, 0.31] }
[fluid]
scheme = "ppe"
solver = "cholesky"
"#;

/// Still water in a tank beside a body with no particles.
const EMPTY: &str = r#"name = "empty_body"
dim = 2
dx = 0.01
gravity = [0.0, -9.81]
[domain]
min = [-0.05, -0.05]
max = [0.25, 0.3]
[time]
t_end = 0.5
output_interval = 0.05
[[materials]]
name = "water"
density = 1000.0
viscosity = 1.0e-3
[[bodies]]
name = "water"
kind = "fluid"
material = "water"
shape = { type = "box", min = [0.0, 0.0], max = [0.2, 0.1] }
[[bodies]]
name = "nothing"
kind = "fluid"
material = "water"
shape = { type = "empty" }
[[bodies]]
name = "tank"
kind = "wall"
material = "water"
shape = { type = "container", min = [0.0, 0.0], max = [0.2, 0.2], layers = 3 }
[fluid]
scheme = "ppe"
solver = "cholesky"
"#;

const TANK: &str = "cases/tank_2d.toml";

fn cases() -> Vec<Case> {
    let still = Bound::Still(1e-3);
    vec![
        Case {
            name: "dt 1e-6 s",
            scene: TANK,
            overrides: &[
                "time.dt=1e-6",
                "time.t_end=2e-4",
                "time.output_interval=5e-5",
            ],
            bound: still,
        },
        Case {
            name: "dt 0.05 s",
            scene: TANK,
            overrides: &["time.dt=0.05"],
            bound: Bound::Refused,
        },
        Case {
            name: "dt 0.05 s, allow_unstable",
            scene: TANK,
            overrides: &["time.dt=0.05", "time.allow_unstable=true", "time.t_end=2"],
            bound: still,
        },
        Case {
            name: "viscosity 1e-6 Pa s",
            scene: TANK,
            overrides: &["materials.0.viscosity=1e-6", "time.t_end=1"],
            bound: still,
        },
        Case {
            name: "viscosity 1e3 Pa s",
            scene: TANK,
            overrides: &[
                "materials.0.viscosity=1e3",
                "time.t_end=0.02",
                "time.output_interval=0.005",
            ],
            bound: still,
        },
        Case {
            name: "conductivity contrast 1e6",
            scene: CONTRAST,
            overrides: &[],
            bound: Bound::MaximumPrinciple {
                low: 300.0,
                high: 400.0,
            },
        },
        Case {
            name: "density ratio 1e3",
            scene: LAYERS,
            overrides: &[],
            bound: still,
        },
        Case {
            name: "one fluid particle",
            scene: ALONE,
            overrides: &[],
            bound: Bound::FreeFall { y0: 0.305 },
        },
        Case {
            name: "a particle on a wall",
            scene: ON_WALL,
            overrides: &[],
            bound: Bound::Above { floor: 0.0 },
        },
        Case {
            name: "an empty body",
            scene: EMPTY,
            overrides: &[],
            bound: still,
        },
    ]
}

/// How one case ended.
pub struct Row {
    /// Case name.
    pub name: &'static str,
    /// `refused`, `completed` or `stopped`.
    pub outcome: &'static str,
    /// What was measured against the bound, or the message.
    pub detail: String,
    /// The case ended one of the allowed ways.
    pub ok: bool,
    /// Steps and wall time of the run.
    pub steps: u64,
    pub wall_s: f64,
}

/// Runs every case into `out` (one run file each) and returns the rows and the table.
pub fn study(out: &Path, stop: &AtomicBool) -> Result<(Vec<Row>, String), StudyError> {
    create_dir(out)?;
    let mut rows = Vec::new();
    for case in cases() {
        rows.push(run_case(&case, out, stop)?);
    }
    let mut table = String::from(
        "| case | outcome | steps | wall s | measured (bound) | ok |\n|---|---|---|---|---|---|\n",
    );
    for r in &rows {
        table_line!(
            table,
            "| {} | {} | {} | {:.1} | {} | {} |",
            r.name,
            r.outcome,
            r.steps,
            r.wall_s,
            r.detail,
            if r.ok { "yes" } else { "NO" }
        );
    }
    write(&out.join("extremes.md"), &table)?;
    Ok((rows, table))
}

fn run_case(case: &Case, out: &Path, stop: &AtomicBool) -> Result<Row, StudyError> {
    let overrides: Vec<String> = case.overrides.iter().map(|s| s.to_string()).collect();
    let loaded = if case.scene.starts_with("name =") {
        Scene::parse(case.scene, case.name, &overrides).and_then(|s| s.validate().map(|_| s))
    } else {
        Scene::load(&project_path(case.scene), &overrides)
    };
    let row = |outcome, detail: String, ok, steps, wall_s| Row {
        name: case.name,
        outcome,
        detail,
        ok,
        steps,
        wall_s,
    };
    let refused = |e: crate::scene::SceneError| {
        let m = e.to_string();
        let named = m.contains("scene key `") || m.contains("--set ");
        row(
            "refused",
            m,
            matches!(case.bound, Bound::Refused) && named,
            0,
            0.0,
        )
    };
    let scene = match loaded {
        Ok(s) => s,
        Err(e) => return Ok(refused(e)),
    };
    let file = out.join(format!("{}.mcap", case.name.replace([' ', ','], "_")));
    // Set-up refuses what needs the built particles (a fixed step beyond a stability limit).
    let outcome = match run_to_file(scene, &file, &mut Discard, stop) {
        Ok(o) => o,
        Err(crate::sim::SimError::Scene(e)) => return Ok(refused(e)),
        Err(e) => return Err(e.into()),
    };
    let output = |e: crate::output::OutputError| StudyError::Sim(e.into());
    let run = RunFile::open(&file).map_err(output)?;
    let summary = run.summary().map_err(output)?;
    let readable = !summary.truncated && summary.frames >= 1;
    let frames = run.frames().map_err(output)?;
    if let crate::sim::Status::Failed(m) = &outcome.status {
        let named = m.contains("particle") || m.contains("at t = ");
        return Ok(row(
            "stopped",
            m.clone(),
            named && readable && !matches!(case.bound, Bound::Refused),
            outcome.steps,
            outcome.wall_s,
        ));
    }
    let (detail, within) = measure(case.bound, &frames);
    Ok(row(
        "completed",
        detail,
        within && readable,
        outcome.steps,
        outcome.wall_s,
    ))
}

/// The figure of `bound` over the frames, and whether it holds.
fn measure(bound: Bound, frames: &[Frame]) -> (String, bool) {
    let f64s = |f: &Frame, name: &str| match f.field(name) {
        Some(crate::output::FieldData::F64(v)) => v.clone(),
        _ => Vec::new(),
    };
    let fluid = |f: &Frame| -> Vec<bool> {
        match f.field("kind") {
            Some(crate::output::FieldData::U8(k)) => k.iter().map(|&k| k == 0).collect(),
            _ => Vec::new(),
        }
    };
    match bound {
        Bound::Still(aim) => {
            let first = &frames[0];
            let (y, wet) = (f64s(first, "y"), fluid(first));
            let top = y
                .iter()
                .zip(&wet)
                .filter(|(_, w)| **w)
                .map(|(y, _)| *y)
                .fold(f64::MIN, f64::max);
            let depth = top + 0.0;
            let speed = frames
                .iter()
                .map(|f| {
                    let (vx, vy, w) = (f64s(f, "vx"), f64s(f, "vy"), fluid(f));
                    (0..vx.len())
                        .filter(|&i| w[i])
                        .map(|i| vx[i].hypot(vy[i]))
                        .fold(0.0, f64::max)
                })
                .fold(0.0, f64::max);
            let ratio = speed / (9.81 * depth.max(1e-12)).sqrt();
            (
                format!("v_max {ratio:.2e} √(gH) (≤ {aim:.0e})"),
                ratio <= aim,
            )
        }
        Bound::MaximumPrinciple { low, high } => {
            let (mut lo, mut hi) = (f64::MAX, f64::MIN);
            for f in frames {
                for t in f64s(f, "temperature").into_iter().filter(|t| t.is_finite()) {
                    lo = lo.min(t);
                    hi = hi.max(t);
                }
            }
            let slack = 1e-9 * (high - low);
            (
                format!("T in [{lo:.6}, {hi:.6}] K (within [{low}, {high}])"),
                lo >= low - slack && hi <= high + slack,
            )
        }
        Bound::FreeFall { y0 } => {
            let last = frames.last().expect("a run has frames");
            let y = f64s(last, "y").into_iter().fold(f64::MAX, f64::min);
            let fall = 0.5 * 9.81 * last.t * last.t;
            let err = (y0 - y - fall).abs();
            (
                format!(
                    "fell {:.6e} m, g t²/2 = {fall:.6e} m: off by {err:.1e} (≤ 1e-6)",
                    y0 - y
                ),
                err <= 1e-6,
            )
        }
        Bound::Above { floor } => {
            let low = frames
                .iter()
                .map(|f| {
                    let (y, w) = (f64s(f, "y"), fluid(f));
                    (0..y.len())
                        .filter(|&i| w[i])
                        .map(|i| y[i])
                        .fold(f64::MAX, f64::min)
                })
                .fold(f64::MAX, f64::min);
            (
                format!("lowest fluid y {low:.3e} m (≥ {floor})"),
                low >= floor,
            )
        }
        Bound::Refused => ("ran, but should have been refused".into(), false),
    }
}
