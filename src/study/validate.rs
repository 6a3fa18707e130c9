//! Validation cases against reference data.
//!
//! Dam break (Martin & Moyce 1952): the front position Z = x_front/a against T = t √(2g/a), where
//! x_front is the front of the bulk along the floor ([`front`]).

use super::reference::{self, Reference};
use super::{StudyError, create_dir, project_path, write};
use crate::output::plot::{Scale, Series, Style, line_plot};
use crate::particles::Kind;
use crate::scene::Scene;
use crate::sim::{SimError, Simulation};
use std::path::Path;
use std::path::PathBuf;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Result of one dam-break run.
#[derive(Debug, Clone)]
pub struct DamBreakRun {
    /// Particle spacing [m].
    pub dx: f64,
    /// Fluid particles.
    pub fluid_particles: usize,
    /// (T, Z) after every step.
    pub front: Vec<(f64, f64)>,
    /// RMS difference in Z for T ≤ 3 against each reference, with the number of points compared.
    pub rms: Vec<(String, f64, usize)>,
    /// Steps taken.
    pub steps: u64,
    /// Wall time [s].
    pub wall_s: f64,
    /// Why the run stopped early, if it did.
    pub stopped: Option<String>,
}

/// Column width a [m]: the x extent of the scene's fluid body.
pub fn column_width(scene: &Scene) -> Result<f64, String> {
    scene
        .bodies
        .iter()
        .find(|b| b.kind == Kind::Fluid)
        .and_then(|b| match &b.shape {
            crate::scene::Shape::Box { min, max } => Some(max[0] - min[0]),
            _ => None,
        })
        .ok_or_else(|| {
            "the dam-break scene needs a fluid body of shape `box` (the column)".to_string()
        })
}

/// Runs the dam-break scene and tracks the front after every step until T = `t_star_end` or the
/// scene's `t_end`, whichever comes first.
pub fn dam_break(
    scene: Scene,
    references: &[Reference],
    t_star_end: f64,
    stop: &AtomicBool,
) -> Result<DamBreakRun, SimError> {
    let a = column_width(&scene).map_err(|m| {
        SimError::Scene(crate::scene::SceneError::invalid("bodies", "no column", m))
    })?;
    let g: f64 = scene.gravity().iter().map(|c| c * c).sum::<f64>().sqrt();
    let time_scale = (2.0 * g / a).sqrt();
    let dx = scene.dx;
    let start = Instant::now();
    let mut sim = Simulation::<2>::new(scene)?;
    let front_of = |sim: &Simulation<2>| front(sim, a);
    let fluid_particles = sim.particles.count_by_kind()[Kind::Fluid as usize];
    let mut front = vec![(0.0, front_of(&sim))];
    let mut stopped = None;
    let t_end = sim.scene.time.t_end;
    while sim.t * time_scale < t_star_end && sim.t < t_end * (1.0 - 1e-12) {
        if stop.load(Ordering::Relaxed) {
            stopped = Some("interrupted".to_string());
            break;
        }
        match sim.step_once() {
            Ok(_) => front.push((sim.t * time_scale, front_of(&sim))),
            Err(e) => {
                stopped = Some(e.to_string());
                break;
            }
        }
    }
    let rms = references
        .iter()
        .map(|r| {
            let (v, n) = reference::rms_difference(&front, &r.points, 3.0);
            (r.name.clone(), v, n)
        })
        .collect();
    Ok(DamBreakRun {
        dx,
        fluid_particles,
        front,
        rms,
        steps: sim.step,
        wall_s: start.elapsed().as_secs_f64(),
        stopped,
    })
}

/// Z = x_front / a, the front of the bulk: the largest x of the fluid particles within 2 Δx of the
/// floor that have at least [`FRONT_NEIGHBOURS`] fluid neighbours within 1.5 Δx, plus Δx/2 (the
/// particle's own half width, so the initial column face gives Z = 1). A particle that has run
/// ahead alone or in a pair (spray, a droplet shed at the tip) is not the front: counting it made
/// the finer runs look faster by one particle's lead.
pub fn front(sim: &Simulation<2>, a: f64) -> f64 {
    let p = &sim.particles;
    let dx = sim.scene.dx;
    let floor = (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Wall)
        .map(|i| p.x[i][1])
        .fold(f64::NEG_INFINITY, f64::max)
        .min(0.0);
    let band: Vec<usize> = (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Fluid && p.x[i][1] < floor + 2.0 * dx)
        .collect();
    let close = |i: usize, j: usize| {
        j != i
            && p.kind[j] == Kind::Fluid
            && sim.domain.displacement(&p.x[i], &p.x[j]).norm() < 1.5 * dx
    };
    // The step's neighbour list holds every pair within the kernel support (> 1.5 Δx) at the
    // step's start; before the first step there is none and all fluid particles are candidates.
    let fluid: Vec<usize> = (0..p.len()).filter(|&j| p.kind[j] == Kind::Fluid).collect();
    let has_list = sim.neighbours.entries() > 0 && sim.neighbours.particles() == p.len();
    let x = band
        .iter()
        .filter(|&&i| {
            let count = if has_list {
                sim.neighbours
                    .of(i)
                    .iter()
                    .filter(|&&j| close(i, j as usize))
                    .count()
            } else {
                fluid.iter().filter(|&&j| close(i, j)).count()
            };
            count >= FRONT_NEIGHBOURS
        })
        .map(|&i| p.x[i][0])
        .fold(f64::NEG_INFINITY, f64::max);
    (x + 0.5 * dx) / a
}

/// Fluid neighbours within 1.5 Δx that make a floor particle part of the bulk front.
pub const FRONT_NEIGHBOURS: usize = 2;

/// Reads the Martin & Moyce reference files from `dir`.
pub fn martin_moyce_references(dir: &Path) -> Result<Vec<Reference>, String> {
    [
        "martin_moyce_1952_table2_front_ocellaris.csv",
        "martin_moyce_1952_n2_2_a2.25in_pysph.csv",
    ]
    .iter()
    .map(|f| reference::read(&dir.join(f)))
    .collect()
}

/// `isph validate dam-break`: runs the dam break (`scene`, or `cases/dam_break_2d.toml`) at each
/// dx (default: the scene's, half and a quarter), writes `out/front*.csv` and `out/front.png`
/// against Martin & Moyce and returns the table of RMS differences against both references and
/// between successive resolutions; `log` receives a line per run.
pub fn study(
    case: &str,
    scene: Option<PathBuf>,
    dxs: &[f64],
    set: &[String],
    out: &Path,
    stop: &AtomicBool,
    log: &dyn Fn(&str),
) -> Result<String, StudyError> {
    let mut table = String::new();
    if case != "dam-break" {
        return Err(StudyError::Study(
            "unknown validation case {case}".to_string(),
        ));
    }
    let scene_path = scene.unwrap_or_else(|| project_path("cases/dam_break_2d.toml"));
    let base = Scene::load(&scene_path, set)?;
    let refs = martin_moyce_references(&project_path("validation")).map_err(StudyError::Study)?;
    let dxs: Vec<f64> = if dxs.is_empty() {
        vec![base.dx, base.dx / 2.0, base.dx / 4.0]
    } else {
        dxs.to_vec()
    };
    create_dir(out)?;
    let mut series: Vec<Series> = refs
        .iter()
        .map(|r| Series::reference(format!("Martin & Moyce 1952 ({})", r.name), &r.points, 3.5))
        .collect();
    let mut rows = Vec::new();
    for (k, &dx) in dxs.iter().enumerate() {
        let mut scene = base.clone();
        scene.dx = dx;
        scene.validate()?;
        log(&format!("dam break at dx = {dx:.4e} m ..."));
        let run = dam_break(scene, &refs, 3.2, stop)?;
        let mut csv = String::from("T,Z\n");
        for (t, z) in run.front.iter().filter(|p| p.0 <= 3.0 + 1e-9) {
            csv.push_str(&format!("{t:.6},{z:.6}\n"));
        }
        let name = if k == 0 {
            "front.csv".to_string()
        } else {
            format!("front_dx{dx:.4e}.csv")
        };
        write(&out.join(&name), &csv)?;
        series.push(Series {
            name: format!(
                "isph dx = {:.3} mm ({} particles)",
                dx * 1e3,
                run.fluid_particles
            ),
            points: run.front.clone(),
            style: Style::Line,
        });
        rows.push((name, run));
    }
    let png = out.join("front.png");
    line_plot(
        &png,
        "Dam break front, n² = 2",
        "T = t (2g/a)^1/2",
        "Z = x_front / a",
        &series,
        Scale::Linear,
    )
    .map_err(StudyError::Study)?;
    table_line!(
        table,
        "| dx [m] | fluid particles | steps | wall [s] | RMS ΔZ (T ≤ 3) vs {} | vs {} | vs the previous dx | file |",
        refs[0].name,
        refs[1].name
    );
    table_line!(table, "|---|---|---|---|---|---|---|---|");
    for (k, (name, r)) in rows.iter().enumerate() {
        // The coarser run's front at the finer run's steps (both tracked after every step).
        let successive = if k == 0 {
            "—".to_string()
        } else {
            let (d, _) = reference::rms_difference(&rows[k - 1].1.front, &r.front, 3.0);
            format!("{d:.3}")
        };
        table_line!(
            table,
            "| {:.4e} | {} | {} | {:.1} | {:.3} ({} pts) | {:.3} ({} pts) | {successive} | {name}{} |",
            r.dx,
            r.fluid_particles,
            r.steps,
            r.wall_s,
            r.rms[0].1,
            r.rms[0].2,
            r.rms[1].1,
            r.rms[1].2,
            r.stopped
                .as_ref()
                .map(|s| format!(" — stopped early: {s}"))
                .unwrap_or_default()
        );
    }
    table_line!(table, "plot: {}", png.display());
    Ok(table)
}
