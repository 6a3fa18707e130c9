//! Dam break against the experiment of Lobovsky, Botia-Vera, Castellana, Mas-Soler & Souto-Iglesias
//! (2014, J. Fluids Struct. 48:407), H = 300 mm: water levels at four probes and the impact
//! pressure on the downstream wall, in the units of their Figs. 16 and 18 — h/H and p/(ρgH)
//! against t √(g/H).
//!
//! - Water level at a probe x_p: the top of the water column that stands on the floor there — the
//!   fluid particles closer than Δx to x_p (the one or two columns there), taken upwards from the
//!   floor until a vertical gap of more than 1.5 Δx — plus Δx/2 (the top particle's half height); 0
//!   where no water touches the floor. A plunging jet or a drop above an air cavity is not the
//!   level.
//! - Wall pressure at a sensor of centre height y_s on the downstream wall (the container's inner
//!   face at x_w): the mean over five points of the sensor's diameter (y_s ± 4.5 mm, on the face) of
//!   the Shepard interpolation Σ_b p_b m_b W(|x − x_b|) / Σ_b m_b W over the fluid particles (one
//!   density: the rest volumes are proportional to the masses).

use super::reference::{self, Reference};
use super::{StudyError, create_dir, project_path, schemes_or_all, write};
use crate::output::plot::{Scale, Series, Style, line_plot};
use crate::particles::{Kind, Vector};
use crate::scene::{Scene, SceneError, Shape};
use crate::sim::{SimError, Simulation};
use std::path::Path;
use std::path::PathBuf;
use std::sync::atomic::AtomicBool;
use std::time::Instant;

/// Water-level probes (name, x [m] from the back wall; TNL-SPH's measuretool configuration).
pub const LEVEL_PROBES: [(&str, f64); 4] =
    [("H1", 0.300), ("H2", 0.865), ("H3", 1.114), ("H4", 1.3625)];

/// Pressure sensors on the downstream wall (name, centre height [m] above the floor).
pub const PRESSURE_SENSORS: [(&str, f64); 4] =
    [("P1", 0.003), ("P2", 0.015), ("P3", 0.030), ("P4", 0.080)];

/// Radius of a pressure sensor's face [m].
pub const SENSOR_RADIUS: f64 = 0.0045;

/// The experimental series of one probe or sensor.
#[derive(Debug, Clone)]
pub struct Measured {
    /// Probe or sensor name.
    pub name: &'static str,
    /// Experimental series (t √(g/H), h/H or p/(ρgH)); more than one file where the data has them.
    pub references: Vec<Reference>,
}

/// Reads the reference files from `dir` (validation/lobovsky2014): water levels per probe, then
/// pressures per sensor.
pub fn references(dir: &Path) -> Result<(Vec<Measured>, Vec<Measured>), String> {
    let read = |table: &[(&'static str, &[&str])]| -> Result<Vec<Measured>, String> {
        table
            .iter()
            .map(|(name, files)| {
                Ok(Measured {
                    name,
                    references: files
                        .iter()
                        .map(|f| reference::read(&dir.join(f)))
                        .collect::<Result<_, _>>()?,
                })
            })
            .collect()
    };
    let levels = read(&[
        ("H1", &["Fig16_WaterLevels_H1_2.csv"]),
        (
            "H2",
            &["Fig16_WaterLevels_H2_3.csv", "Fig16_WaterLevels_H2_4.csv"],
        ),
        (
            "H3",
            &["Fig16_WaterLevels_H3_3.csv", "Fig16_WaterLevels_H3_4.csv"],
        ),
        (
            "H4",
            &["Fig16_WaterLevels_H4_4.csv", "Fig16_WaterLevels_H4_5.csv"],
        ),
    ])?;
    // The file headers name the sensors: _5 is sensor 1 (3 mm), _4 sensor 2 (15 mm), _2 sensor 3
    // (30 mm), _1 sensor 4 (80 mm); _3 is the lateral 2L.
    let pressures = read(&[
        ("P1", &["Fig18_peak_event_5_sensors_5.csv"]),
        ("P2", &["Fig18_peak_event_5_sensors_4.csv"]),
        ("P3", &["Fig18_peak_event_5_sensors_2.csv"]),
        ("P4", &["Fig18_peak_event_5_sensors_1.csv"]),
    ])?;
    Ok((levels, pressures))
}

/// One run of the Lobovsky dam break.
#[derive(Debug, Clone)]
pub struct LobovskyRun {
    /// Scheme label.
    pub scheme: String,
    /// Particle spacing [m].
    pub dx: f64,
    /// Column height H [m].
    pub height: f64,
    /// Water level per probe: (t √(g/H), h/H) after every step.
    pub levels: Vec<Vec<(f64, f64)>>,
    /// Wall pressure per sensor: (t √(g/H), p/(ρgH)) after every step.
    pub pressures: Vec<Vec<(f64, f64)>>,
    /// Steps taken.
    pub steps: u64,
    /// Wall time [s].
    pub wall_s: f64,
    /// Why the run stopped early, if it did.
    pub stopped: Option<String>,
}

/// Largest value of `s` with x ≤ `x_max`, and where.
pub fn peak(s: &[(f64, f64)], x_max: f64) -> Option<(f64, f64)> {
    s.iter()
        .filter(|p| p.0 <= x_max && p.1.is_finite())
        .copied()
        .max_by(|a, b| a.1.total_cmp(&b.1))
}

/// The first impact on the downstream wall falls before this t √(g/H) (≈ 2.4 in the experiment;
/// the plunging wave's return follows after 5).
pub const FIRST_IMPACT_BEFORE: f64 = 4.5;

/// RMS of h/H against a reference over t √(g/H) ≤ `t_max`.
pub fn level_rms(sim: &[(f64, f64)], reference: &Reference, t_max: f64) -> f64 {
    reference::rms_difference(sim, &reference.points, t_max).0
}

/// Runs the scene (a 2-D dam break with a `box` fluid column and a `container`) to its `t_end`.
pub fn lobovsky(scene: Scene, stop: &AtomicBool) -> Result<LobovskyRun, SimError> {
    let invalid = |m: &str| SimError::Scene(SceneError::invalid("bodies", "", m));
    let column = scene
        .bodies
        .iter()
        .find_map(|b| match (&b.kind, &b.shape) {
            (Kind::Fluid, Shape::Box { min, max }) => {
                Some((min.clone(), max.clone(), b.material.clone()))
            }
            _ => None,
        })
        .ok_or_else(|| invalid("the Lobovsky dam break needs a fluid `box` (the column)"))?;
    let tank = scene
        .bodies
        .iter()
        .find_map(|b| match &b.shape {
            Shape::Container { min, max, .. } => Some((min.clone(), max.clone())),
            _ => None,
        })
        .ok_or_else(|| invalid("the Lobovsky dam break needs a `container` (the tank)"))?;
    let height = column.1[1] - column.0[1];
    let rho = scene
        .materials
        .iter()
        .find(|m| m.name == column.2)
        .map_or(1000.0, |m| m.density);
    let g: f64 = scene.gravity().iter().map(|c| c * c).sum::<f64>().sqrt();
    let time_scale = (g / height).sqrt();
    let (floor, wall_x, back) = (tank.0[1], tank.1[0], tank.0[0]);
    let dx = scene.dx;
    let start = Instant::now();
    let mut sim = Simulation::<2>::new(scene)?;
    let mut levels = vec![Vec::new(); LEVEL_PROBES.len()];
    let mut pressures = vec![Vec::new(); PRESSURE_SENSORS.len()];
    let mut record = |sim: &Simulation<2>| {
        let t = sim.t * time_scale;
        for (k, (_, x)) in LEVEL_PROBES.iter().enumerate() {
            let h = water_level(sim, back + x, floor).map_or(0.0, |top| top - floor);
            levels[k].push((t, h / height));
        }
        for (k, (_, y)) in PRESSURE_SENSORS.iter().enumerate() {
            let p = sensor_pressure(sim, wall_x, floor + y);
            pressures[k].push((t, p / (rho * g * height)));
        }
    };
    record(&sim);
    let stopped = super::step_to_end(&mut sim, stop, &mut record);
    let scheme = sim.fluid.as_ref().map_or_else(String::new, |f| f.label());
    Ok(LobovskyRun {
        scheme,
        dx,
        height,
        levels,
        pressures,
        steps: sim.step,
        wall_s: start.elapsed().as_secs_f64(),
        stopped,
    })
}

/// Top of the water column standing on the floor closer than Δx to x = `x` (module doc) [m];
/// `None` where no water touches the floor there.
fn water_level(sim: &Simulation<2>, x: f64, floor: f64) -> Option<f64> {
    let p = &sim.particles;
    let dx = sim.scene.dx;
    let mut heights: Vec<f64> = (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Fluid && (p.x[i][0] - x).abs() < dx)
        .map(|i| p.x[i][1])
        .collect();
    heights.sort_by(f64::total_cmp);
    let mut top = floor;
    for y in heights {
        if y - top > COLUMN_GAP * dx {
            break;
        }
        top = top.max(y);
    }
    (top > floor).then_some(top + 0.5 * dx)
}

/// A vertical gap of more than this many spacings ends the water column at a probe (the lattice's
/// own spacing is one; an overturning jet or a falling drop above an air cavity is beyond it).
const COLUMN_GAP: f64 = 1.5;

/// Mean Shepard-interpolated fluid pressure over the sensor face centred at (`wall_x`, `y`) [Pa].
fn sensor_pressure(sim: &Simulation<2>, wall_x: f64, y: f64) -> f64 {
    let p = &sim.particles;
    let kernel = &sim.kernel;
    let reach = kernel.support();
    let near: Vec<usize> = (0..p.len())
        .filter(|&i| {
            p.kind[i] == Kind::Fluid
                && (p.x[i][0] - wall_x).abs() < reach
                && (p.x[i][1] - y).abs() < reach + SENSOR_RADIUS
        })
        .collect();
    const POINTS: usize = 5;
    let mut sum = 0.0;
    for k in 0..POINTS {
        let s = -1.0 + 2.0 * k as f64 / (POINTS - 1) as f64;
        let at = Vector::<2>::new(wall_x, y + s * SENSOR_RADIUS);
        let (mut num, mut den) = (0.0, 0.0);
        for &i in &near {
            let w = kernel.w((p.x[i] - at).norm()) * p.mass[i];
            num += p.p[i] * w;
            den += w;
        }
        if den > 0.0 {
            sum += num / den;
        }
    }
    sum / POINTS as f64
}

/// `isph validate lobovsky`: the dam break of Lobovsky et al. 2014 (`scene`, or
/// `cases/dam_break_lobovsky_2d.toml`) under each scheme; `out/lobovsky_SCHEME.csv`, the level and
/// pressure plots, and the table of level RMS and first-impact peaks; `log` receives a line per run.
pub fn study(
    scene: Option<PathBuf>,
    schemes: &[String],
    set: &[String],
    out: &Path,
    stop: &AtomicBool,
    log: &dyn Fn(&str),
) -> Result<String, StudyError> {
    let mut table = String::new();
    let scene_path = scene.unwrap_or_else(|| project_path("cases/dam_break_lobovsky_2d.toml"));
    let (level_refs, pressure_refs) =
        references(&project_path("validation/lobovsky2014")).map_err(StudyError::Study)?;
    create_dir(out)?;
    let mut runs = Vec::new();
    for scheme in schemes_or_all(schemes) {
        let mut overrides = set.to_vec();
        overrides.extend(super::compare::scheme_overrides(&scheme)?);
        let scene = Scene::load(&scene_path, &overrides)?;
        if scene.dim != 2 {
            return Err(StudyError::Study("the Lobovsky case is 2-D".to_string()));
        }
        log(&format!("lobovsky: {scheme} ..."));
        let run = lobovsky(scene, stop)?;
        let tag = run.scheme.replace([':', '='], "_");
        let mut csv = String::from("t_sqrt_g_over_H");
        for (n, _) in LEVEL_PROBES {
            csv.push_str(&format!(",{n}_h_over_H"));
        }
        for (n, _) in PRESSURE_SENSORS {
            csv.push_str(&format!(",{n}_p_over_rho_g_H"));
        }
        csv.push('\n');
        for k in 0..run.levels[0].len() {
            csv.push_str(&format!("{:.6}", run.levels[0][k].0));
            for l in &run.levels {
                csv.push_str(&format!(",{:.6}", l[k].1));
            }
            for p in &run.pressures {
                csv.push_str(&format!(",{:.6}", p[k].1));
            }
            csv.push('\n');
        }
        write(&out.join(format!("lobovsky_{tag}.csv")), &csv)?;
        runs.push(run);
    }
    let plot = |file: String,
                title: String,
                y: &str,
                refs: &[Reference],
                sims: Vec<(String, Vec<(f64, f64)>)>|
     -> Result<(), StudyError> {
        let mut series: Vec<Series> = refs
            .iter()
            .map(|r| {
                Series::reference(format!("Lobovsky et al. 2014 ({})", r.name), &r.points, 8.0)
            })
            .collect();
        series.extend(sims.into_iter().map(|(name, points)| Series {
            name,
            points,
            style: Style::Line,
        }));
        line_plot(
            &out.join(file),
            &title,
            "t (g/H)^1/2",
            y,
            &series,
            Scale::Linear,
        )
        .map_err(StudyError::Study)
    };
    for (k, m) in level_refs.iter().enumerate() {
        let sims = runs
            .iter()
            .map(|r| (r.scheme.clone(), r.levels[k].clone()))
            .collect();
        plot(
            format!("level_{}.png", m.name),
            format!("Water level at {}", m.name),
            "h / H",
            &m.references,
            sims,
        )?;
    }
    for (k, m) in pressure_refs.iter().enumerate() {
        let sims = runs
            .iter()
            .map(|r| (r.scheme.clone(), r.pressures[k].clone()))
            .collect();
        plot(
            format!("pressure_{}.png", m.name),
            format!(
                "Wall pressure at {} ({} mm)",
                m.name,
                PRESSURE_SENSORS[k].1 * 1e3
            ),
            "p / (rho g H)",
            &m.references,
            sims,
        )?;
    }
    table_cell!(table, "| scheme | steps | wall [s] |");
    for m in &level_refs {
        table_cell!(table, " RMS h/H {} |", m.name);
    }
    for m in &pressure_refs {
        table_cell!(table, " first peak {} (t*) |", m.name);
    }
    table_line!(table, "");
    table_line!(
        table,
        "|---|---|---|{}",
        "---|".repeat(level_refs.len() + pressure_refs.len())
    );
    let show =
        |p: Option<(f64, f64)>| p.map_or("—".to_string(), |(t, v)| format!("{v:.2} ({t:.2})"));
    table_cell!(table, "| Lobovsky et al. 2014 | | |");
    for _ in &level_refs {
        table_cell!(table, " |");
    }
    for m in &pressure_refs {
        table_cell!(
            table,
            " {} |",
            show(peak(&m.references[0].points, FIRST_IMPACT_BEFORE))
        );
    }
    table_line!(table, "");
    for r in &runs {
        table_cell!(table, "| {} | {} | {:.1} |", r.scheme, r.steps, r.wall_s);
        for (k, m) in level_refs.iter().enumerate() {
            let rms: Vec<String> = m
                .references
                .iter()
                .map(|f| format!("{:.3}", level_rms(&r.levels[k], f, 8.0)))
                .collect();
            table_cell!(table, " {} |", rms.join(" / "));
        }
        for p in &r.pressures {
            table_cell!(table, " {} |", show(peak(p, FIRST_IMPACT_BEFORE)));
        }
        table_line!(
            table,
            "{}",
            r.stopped
                .as_ref()
                .map(|s| format!(" stopped early: {s}"))
                .unwrap_or_default()
        );
    }
    table_line!(table, "files: {}", out.display());
    Ok(table)
}
