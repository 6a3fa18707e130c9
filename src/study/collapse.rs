//! Granular column collapse (2-D, discs): a column of width L_i and height H = a L_i released
//! against a back wall spreads over a rough floor; the deposit's runout L_f gives the normalised
//! runout (L_f − L_i)/L_i, which the quasi-2-D channel experiments of Lube et al. 2005 (Phys.
//! Rev. E 72, 041301) and Lajeunesse et al. 2005 (Phys. Fluids 17, 103302) found to depend on a
//! alone: linear for small a, a power 2/3 for large a (Lube et al.: 1.2 a for a < 1.8, 1.9 a^{2/3}
//! for a > 2.8 — the constants as commonly quoted; check the paper before citing them).
//!
//! The front of the deposit is the end of its connected part: bins of one diameter from the back
//! wall, the first gap of more than two empty bins ends it (single grains that rolled away do not
//! count). The run ends once the grains have come to rest (kinetic energy per grain below 1e-4
//! m g d, after the column has fallen) or at the scene's `t_end`.

use super::{StudyError, create_dir, project_path, write};
use crate::output::plot::{Scale, Series, Style, line_plot};
use crate::particles::Kind;
use crate::scene::{Scene, SceneError, Shape};
use crate::sim::{SimError, Simulation};
use std::path::{Path, PathBuf};
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// Lube et al. 2005 normalised runout (L_f − L_i)/L_i at aspect ratio `a`: 1.2 a below 1.8,
/// 1.9 a^{2/3} above 2.8, none in the transition between.
pub fn lube_runout(a: f64) -> Option<f64> {
    if a < 1.8 {
        Some(1.2 * a)
    } else if a > 2.8 {
        Some(1.9 * a.powf(2.0 / 3.0))
    } else {
        None
    }
}

/// One collapse.
#[derive(Debug, Clone)]
pub struct CollapseRow {
    /// Aspect ratio a = H / L_i.
    pub aspect: f64,
    /// Grains.
    pub grains: usize,
    /// Column width L_i [m].
    pub width: f64,
    /// Runout L_f of the connected deposit [m].
    pub runout: f64,
    /// Final height at the back wall over L_i.
    pub height_ratio: f64,
    /// Simulated time at rest [s] (or `t_end`).
    pub t_rest: f64,
    /// The grains came to rest before `t_end`.
    pub settled: bool,
    /// Wall time [s].
    pub wall_s: f64,
}

impl CollapseRow {
    /// Normalised runout (L_f − L_i)/L_i.
    pub fn normalised_runout(&self) -> f64 {
        (self.runout - self.width) / self.width
    }
}

/// The grain column of the scene: its name and box.
fn column(scene: &Scene) -> Result<(usize, [f64; 2], [f64; 2]), SceneError> {
    scene
        .bodies
        .iter()
        .enumerate()
        .find_map(|(k, b)| match (&b.kind, &b.shape) {
            (Kind::Grain, Shape::Box { min, max }) if min.len() == 2 => {
                Some((k, [min[0], min[1]], [max[0], max[1]]))
            }
            _ => None,
        })
        .ok_or_else(|| {
            SceneError::invalid(
                "bodies",
                "no column",
                "the collapse needs a 2-D grain body of shape `box` (the column)",
            )
        })
}

/// The scene with its column raised to height a L_i.
pub fn with_aspect(base: &Scene, aspect: f64) -> Result<Scene, SceneError> {
    let (k, min, max) = column(base)?;
    let mut scene = base.clone();
    let height = aspect * (max[0] - min[0]);
    if let Shape::Box { max, .. } = &mut scene.bodies[k].shape {
        max[1] = min[1] + height;
    }
    scene.validate()?;
    Ok(scene)
}

/// Runout of the connected deposit and the largest grain top, from the back wall at `x0`.
pub fn deposit(sim: &Simulation<2>, x0: f64) -> (f64, f64) {
    let p = &sim.particles;
    let radius = |a: usize| p.dem.radius.get(a).copied().unwrap_or(0.5 * sim.scene.dx);
    let grains: Vec<usize> = (0..p.len()).filter(|&a| p.kind[a] == Kind::Grain).collect();
    let d = grains.iter().map(|&a| 2.0 * radius(a)).fold(0.0, f64::max);
    let far = grains.iter().map(|&a| p.x[a][0]).fold(x0, f64::max);
    let bins = ((far - x0) / d).ceil() as usize + 1;
    let mut occupied = vec![false; bins];
    for &a in &grains {
        occupied[(((p.x[a][0] - x0) / d).max(0.0) as usize).min(bins - 1)] = true;
    }
    let mut end = 0;
    let mut gap = 0;
    for (b, &o) in occupied.iter().enumerate() {
        if o {
            end = b;
            gap = 0;
        } else {
            gap += 1;
            if gap > 2 {
                break;
            }
        }
    }
    // The front: the farthest grain edge within the connected bins.
    let limit = x0 + (end + 1) as f64 * d;
    let front = grains
        .iter()
        .filter(|&&a| p.x[a][0] < limit)
        .map(|&a| p.x[a][0] + radius(a))
        .fold(x0, f64::max);
    let top = grains
        .iter()
        .map(|&a| p.x[a][1] + radius(a))
        .fold(f64::NEG_INFINITY, f64::max);
    (front - x0, top)
}

/// Initial jitter of realisation `k` of `count`: 0.5 ± 0.1 steps around the middle (a granular
/// collapse of a few hundred grains is one sample of a noisy process; the realisations differ by
/// their random start only).
pub fn realisation_jitter(k: usize, count: usize) -> f64 {
    0.5 + 0.1 * (k as f64 - 0.5 * (count as f64 - 1.0))
}

/// Runs `count` realisations of the collapse at `aspect` (initial jitters from
/// [`realisation_jitter`]).
pub fn run_realisations(
    base: &Scene,
    aspect: f64,
    count: usize,
    stop: &AtomicBool,
) -> Result<Vec<CollapseRow>, SimError> {
    (0..count)
        .map(|k| {
            let mut scene = base.clone();
            if let Some(dem) = &mut scene.dem {
                dem.initial_jitter = realisation_jitter(k, count);
            }
            run(&scene, aspect, stop)
        })
        .collect()
}

/// Mean and sample standard deviation of the normalised runouts of `rows`.
pub fn runout_statistics(rows: &[CollapseRow]) -> (f64, f64) {
    let n = rows.len() as f64;
    let mean = rows.iter().map(|r| r.normalised_runout()).sum::<f64>() / n;
    let var = if rows.len() > 1 {
        rows.iter()
            .map(|r| (r.normalised_runout() - mean).powi(2))
            .sum::<f64>()
            / (n - 1.0)
    } else {
        0.0
    };
    (mean, var.sqrt())
}

/// Runs the collapse at aspect ratio `aspect` until the grains rest or `t_end`.
pub fn run(base: &Scene, aspect: f64, stop: &AtomicBool) -> Result<CollapseRow, SimError> {
    let scene = with_aspect(base, aspect)?;
    let (_, min, max) = column(&scene)?;
    let width = max[0] - min[0];
    let g: f64 = scene.gravity().iter().map(|c| c * c).sum::<f64>().sqrt();
    let fall = (2.0 * (max[1] - min[1]) / g).sqrt();
    let start = Instant::now();
    let mut sim = Simulation::<2>::new(scene)?;
    let grains: Vec<usize> = (0..sim.particles.len())
        .filter(|&a| sim.particles.kind[a] == Kind::Grain)
        .collect();
    let (mass, d) = grains
        .first()
        .map(|&a| {
            let r = sim.particles.dem.radius.get(a).copied().unwrap_or(0.0);
            (sim.particles.mass[a], 2.0 * r)
        })
        .unwrap_or((0.0, 0.0));
    let rest = 1e-4 * mass * g * d * grains.len() as f64;
    let t_end = sim.scene.time.t_end;
    let mut settled = false;
    while sim.t < t_end * (1.0 - 1e-12) && !stop.load(Ordering::Relaxed) {
        let r = sim.step_once()?;
        let ke = r.dem.map_or(f64::INFINITY, |d| d.dem_kinetic_energy);
        if sim.t > 2.0 * fall && ke < rest {
            settled = true;
            break;
        }
    }
    let (runout, top) = deposit(&sim, min[0]);
    Ok(CollapseRow {
        aspect,
        grains: grains.len(),
        width,
        runout,
        height_ratio: (top - min[1]) / width,
        t_rest: sim.t,
        settled,
        wall_s: start.elapsed().as_secs_f64(),
    })
}

/// CSV of a series: one row per run with its realisation and the Lube et al. value where it
/// applies.
pub fn csv(rows: &[(usize, CollapseRow)]) -> String {
    let mut s = String::from(
        "aspect,realisation,grains,width_m,runout_m,normalised_runout,lube2005,height_ratio,t_rest_s,settled,wall_s\n",
    );
    for (k, r) in rows {
        let lube = lube_runout(r.aspect).map_or(String::new(), |v| format!("{v:.4}"));
        s.push_str(&format!(
            "{},{k},{},{:.6},{:.6},{:.4},{lube},{:.4},{:.4},{},{:.2}\n",
            r.aspect,
            r.grains,
            r.width,
            r.runout,
            r.normalised_runout(),
            r.height_ratio,
            r.t_rest,
            r.settled,
            r.wall_s
        ));
    }
    s
}

/// `isph validate column-collapse`: the runout series (`scene`, or `cases/column_collapse_2d.toml`)
/// at each aspect ratio, `realisations` each, `out/collapse.csv`, `out/collapse.png` against Lube
/// et al. 2005, and the table; `log` receives a line per aspect ratio.
pub fn study(
    scene: Option<PathBuf>,
    aspects: &[f64],
    realisations: usize,
    set: &[String],
    out: &Path,
    stop: &AtomicBool,
    log: &dyn Fn(&str),
) -> Result<String, StudyError> {
    let mut table = String::new();
    let scene_path = scene.unwrap_or_else(|| project_path("cases/column_collapse_2d.toml"));
    let base = Scene::load(&scene_path, set)?;
    if base.dim != 2 {
        return Err(StudyError::Study(
            "the column collapse is a 2-D scene".to_string(),
        ));
    }
    let aspects: Vec<f64> = if aspects.is_empty() {
        vec![0.5, 1.0, 2.0, 4.0, 6.0]
    } else {
        aspects.to_vec()
    };
    create_dir(out)?;
    if !((1..=9).contains(&realisations)) {
        return Err(StudyError::Study(
            "--realisations must be 1 to 9 (their initial jitters are 0.5 ± 0.1 steps)".to_string(),
        ));
    }
    let mut series_rows = Vec::new();
    for &a in &aspects {
        log(&format!(
            "column collapse at a = {a}, {realisations} realisation(s) ..."
        ));
        series_rows.push(run_realisations(&base, a, realisations, stop)?);
    }
    let flat: Vec<(usize, CollapseRow)> = series_rows
        .iter()
        .flat_map(|rs| rs.iter().cloned().enumerate())
        .collect();
    write(&out.join("collapse.csv"), &csv(&flat))?;
    let a_max = aspects.iter().copied().fold(1.0, f64::max);
    let law = |lo: f64, hi: f64| -> Vec<(f64, f64)> {
        (0..=40)
            .map(|k| lo * (hi / lo).powf(k as f64 / 40.0))
            .filter_map(|a| lube_runout(a).map(|r| (a, r)))
            .collect()
    };
    let series = vec![
        Series {
            name: "Lube et al. 2005: 1.2 a".into(),
            points: law(0.2, 1.8),
            style: Style::Line,
        },
        Series {
            name: "Lube et al. 2005: 1.9 a^2/3".into(),
            points: law(2.8, a_max.max(3.0)),
            style: Style::Line,
        },
        Series {
            name: "isph (DEM discs), each realisation".into(),
            points: flat
                .iter()
                .map(|(_, r)| (r.aspect, r.normalised_runout()))
                .collect(),
            style: Style::Points,
        },
    ];
    let png = out.join("collapse.png");
    line_plot(
        &png,
        "Granular column collapse, 2-D",
        "a = H / L_i",
        "(L_f - L_i) / L_i",
        &series,
        Scale::LogLog,
    )
    .map_err(StudyError::Study)?;
    table_line!(
        table,
        "| a | grains | (L_f − L_i)/L_i mean ± s.d. ({realisations} runs) | Lube 2005 | ratio | H_f/L_i | all at rest | wall [s] |"
    );
    table_line!(table, "|---|---|---|---|---|---|---|---|");
    for rows in &series_rows {
        let r = &rows[0];
        let (mean, sd) = runout_statistics(rows);
        let lube = lube_runout(r.aspect);
        table_line!(
            table,
            "| {} | {} | {mean:.2} ± {sd:.2} | {} | {} | {:.2} | {} | {:.1} |",
            r.aspect,
            r.grains,
            lube.map_or("—".into(), |v| format!("{v:.2}")),
            lube.map_or("—".into(), |v| format!("{:.2}", mean / v)),
            rows.iter().map(|r| r.height_ratio).sum::<f64>() / rows.len() as f64,
            rows.iter().all(|r| r.settled),
            rows.iter().map(|r| r.wall_s).sum::<f64>()
        );
    }
    table_line!(
        table,
        "csv: {}, plot: {}",
        out.join("collapse.csv").display(),
        png.display()
    );
    Ok(table)
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The two regimes of Lube et al. 2005 and the gap between them.
    #[test]
    fn lube_scaling_regimes() {
        assert_eq!(lube_runout(1.0), Some(1.2));
        assert!(lube_runout(2.0).is_none());
        assert!((lube_runout(8.0).unwrap() - 7.6).abs() < 1e-12);
    }
}
