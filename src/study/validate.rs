//! Validation cases against reference data.
//!
//! Dam break (Martin & Moyce 1952): the front position Z = x_front/a against T = t √(2g/a), where
//! x_front is the front of the bulk along the floor ([`front`]).

use super::reference::{self, Reference};
use crate::particles::Kind;
use crate::scene::Scene;
use crate::sim::{SimError, Simulation};
use std::path::Path;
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
