//! Still water over long times: a tank at rest must stay at rest, under every pressure scheme.
//!
//! A run of a scene with a `hydrostatic` `[reference]` (a box of fluid in a container) records, at
//! a fixed sampling interval, the fluid's kinetic energy, the largest speed over √(gH), the
//! floor-pressure error (p_floor − ρg(H − Δx/2))/ρgH of [`super::accuracy`], and the smallest
//! distance from a fluid particle to a wall particle over Δx. The aims (issue 12, from what a
//! still tank is): v_max ≤ 1e-3 √(gH) for the projection and ≤ 5e-3 √(gH) for the explicit
//! schemes after the run, floor pressure within 1 % of ρg(H − Δx/2), no fluid particle within
//! Δx/2 of a wall particle.

use super::accuracy::Accuracy;
use super::{StudyError, create_dir, project_path, schemes_or_all, write};
use crate::output::plot::{Scale, Series, Style, line_plot};
use crate::particles::Kind;
use crate::scene::Scene;
use crate::sim::{SimError, Simulation};
use std::path::{Path, PathBuf};
use std::sync::atomic::AtomicBool;
use std::time::Instant;

/// One sample of a still-water run.
#[derive(Debug, Clone, Copy)]
pub struct Sample {
    /// Simulated time [s].
    pub t: f64,
    /// Kinetic energy of the fluid [J] (per metre of depth in 2-D).
    pub kinetic_energy: f64,
    /// Largest fluid speed over √(gH).
    pub speed_ratio: f64,
    /// (p_floor − ρg(H − Δx/2)) / ρgH.
    pub floor_error: f64,
    /// Smallest fluid–wall particle distance over Δx.
    pub wall_gap: f64,
}

/// A still-water run.
#[derive(Debug, Clone)]
pub struct StillWaterRun {
    /// Scheme label (e.g. `ppe:cholesky`).
    pub scheme: String,
    /// Fluid depth H [m].
    pub depth: f64,
    /// Fluid particles.
    pub fluid_particles: usize,
    /// Samples at the sampling interval, the initial state first and the last state last.
    pub samples: Vec<Sample>,
    /// Largest speed over √(gH) at any step.
    pub peak_speed_ratio: f64,
    /// Steps taken.
    pub steps: u64,
    /// Wall time [s].
    pub wall_s: f64,
    /// Why the run stopped early, if it did.
    pub stopped: Option<String>,
}

impl StillWaterRun {
    /// The last sample.
    pub fn last(&self) -> Sample {
        *self.samples.last().expect("a run has its initial sample")
    }
}

/// Runs `scene` (which must name a `hydrostatic` reference) to its `t_end`, sampling every
/// `interval` seconds.
pub fn still_water<const D: usize>(
    scene: Scene,
    interval: f64,
    stop: &AtomicBool,
) -> Result<StillWaterRun, SimError> {
    let invalid = |m: &str| SimError::Scene(crate::scene::SceneError::invalid("reference", "", m));
    let accuracy = Accuracy::for_scene(&scene, std::path::Path::new(""))
        .map_err(|m| invalid(&m))?
        .ok_or_else(|| invalid("still water needs [reference] type = \"hydrostatic\""))?;
    let Accuracy::Hydrostatic { depth, g, .. } = accuracy else {
        return Err(invalid(
            "still water needs [reference] type = \"hydrostatic\"",
        ));
    };
    let start = Instant::now();
    let mut sim = Simulation::<D>::new(scene)?;
    let fluid_particles = sim.particles.count_by_kind()[Kind::Fluid as usize];
    let scale = (g * depth).sqrt();
    let sample = |sim: &Simulation<D>| Sample {
        t: sim.t,
        kinetic_energy: sim.particles.kinetic_energy(Kind::Fluid),
        speed_ratio: max_speed(sim) / scale,
        floor_error: accuracy.measure(sim).signed,
        wall_gap: smallest_wall_gap(sim) / sim.scene.dx,
    };
    let mut samples = vec![sample(&sim)];
    let mut peak_speed_ratio = 0.0f64;
    let mut next = interval;
    let stopped = super::step_to_end(&mut sim, stop, |sim| {
        peak_speed_ratio = peak_speed_ratio.max(max_speed(sim) / scale);
        if sim.t >= next * (1.0 - 1e-9) {
            samples.push(sample(sim));
            while next <= sim.t * (1.0 + 1e-9) {
                next += interval;
            }
        }
    });
    if samples.last().is_some_and(|s| s.t < sim.t) {
        samples.push(sample(&sim));
    }
    let scheme = sim
        .fluid
        .as_ref()
        .map_or_else(|| "none".to_string(), |f| f.label());
    Ok(StillWaterRun {
        scheme,
        depth,
        fluid_particles,
        samples,
        peak_speed_ratio,
        steps: sim.step,
        wall_s: start.elapsed().as_secs_f64(),
        stopped,
    })
}

fn max_speed<const D: usize>(sim: &Simulation<D>) -> f64 {
    crate::fluid::Fluid::max_speed(&sim.particles)
}

/// Smallest distance from a fluid particle to a wall or solid particle [m], over the neighbour
/// list of the last step (the kernel support: farther pairs do not matter here).
fn smallest_wall_gap<const D: usize>(sim: &Simulation<D>) -> f64 {
    let p = &sim.particles;
    if sim.neighbours.entries() == 0 {
        return f64::INFINITY;
    }
    let mut gap = f64::INFINITY;
    for a in 0..p.len() {
        if p.kind[a] != Kind::Fluid {
            continue;
        }
        for &b in sim.neighbours.of(a) {
            let b = b as usize;
            if p.kind[b].is_boundary() {
                gap = gap.min(sim.domain.displacement(&p.x[a], &p.x[b]).norm());
            }
        }
    }
    gap
}

/// `isph validate still-water`: tanks at rest (`scene`, or `cases/tank_2d.toml` and
/// `cases/tank_3d.toml`) under each scheme to `t_end`, `out/still_water.csv`, `out/still_water.png`
/// and the table; `log` receives a line per run.
pub fn study(
    scene: Option<PathBuf>,
    schemes: &[String],
    t_end: f64,
    set: &[String],
    out: &Path,
    stop: &AtomicBool,
    log: &dyn Fn(&str),
) -> Result<String, StudyError> {
    let mut table = String::new();
    let scenes = match scene {
        Some(s) => vec![s],
        None => vec![
            project_path("cases/tank_2d.toml"),
            project_path("cases/tank_3d.toml"),
        ],
    };
    let schemes = schemes_or_all(schemes);
    create_dir(out)?;
    let mut csv = String::from(
        "scene,scheme,t,kinetic_energy,vmax_over_sqrt_gH,floor_error,wall_gap_over_dx\n",
    );
    let mut series = Vec::new();
    let mut rows: Vec<(String, StillWaterRun)> = Vec::new();
    for path in &scenes {
        for scheme in &schemes {
            let mut overrides = set.to_vec();
            overrides.push(format!("time.t_end={t_end}"));
            overrides.extend(super::compare::scheme_overrides(scheme)?);
            let scene = Scene::load(path, &overrides)?;
            let name = scene
                .name
                .clone()
                .unwrap_or_else(|| path.display().to_string());
            log(&format!("still water: {name}, {scheme}, {t_end} s ..."));
            let interval = (t_end / 400.0).max(scene.time.output_interval.min(0.05));
            let run = crate::with_dimension!(scene.dim, still_water(scene, interval, stop))?;
            for s in &run.samples {
                csv.push_str(&format!(
                    "{name},{},{:.6},{:.6e},{:.6e},{:.6e},{:.4}\n",
                    run.scheme, s.t, s.kinetic_energy, s.speed_ratio, s.floor_error, s.wall_gap
                ));
            }
            series.push(Series {
                name: format!("{name} {}", run.scheme),
                points: run
                    .samples
                    .iter()
                    .map(|s| (s.t, s.speed_ratio.max(1e-12).log10()))
                    .collect(),
                style: Style::Line,
            });
            rows.push((name, run));
        }
    }
    write(&out.join("still_water.csv"), &csv)?;
    let png = out.join("still_water.png");
    line_plot(
        &png,
        "Still water: largest speed",
        "t [s]",
        "log10(v_max / (gH)^1/2)",
        &series,
        Scale::Linear,
    )
    .map_err(StudyError::Study)?;
    table_line!(
        table,
        "| scene | scheme | fluid particles | t reached [s] | steps | wall [s] | v_max/√(gH) at end | peak | KE at end [J] | floor error at end | smallest wall gap / Δx |"
    );
    table_line!(table, "|---|---|---|---|---|---|---|---|---|---|---|");
    for (name, r) in &rows {
        let last = r.last();
        let gap = r
            .samples
            .iter()
            .map(|s| s.wall_gap)
            .fold(f64::INFINITY, f64::min);
        table_line!(
            table,
            "| {name} | {} | {} | {:.3} | {} | {:.1} | {:.2e} | {:.2e} | {:.3e} | {:+.3} % | {:.3} |{}",
            r.scheme,
            r.fluid_particles,
            last.t,
            r.steps,
            r.wall_s,
            last.speed_ratio,
            r.peak_speed_ratio,
            last.kinetic_energy,
            100.0 * last.floor_error,
            gap,
            r.stopped
                .as_ref()
                .map(|s| format!(" stopped early: {s}"))
                .unwrap_or_default()
        );
    }
    table_line!(
        table,
        "csv: {}, plot: {}",
        out.join("still_water.csv").display(),
        png.display()
    );
    Ok(table)
}
