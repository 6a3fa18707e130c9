//! Scheme comparison: the same scene with several pressure schemes, each row its cost (wall time,
//! steps, mean Δt, pressure iterations per step) beside its accuracy (density error, ∇·u, the scene's
//! reference metric).
//!
//! A scheme is written `NAME[:option[:option…]]`:
//! - `ppe[:SOLVER[:TOLERANCE]]`, e.g. `ppe:cholesky`, `ppe:pcg-ic0:1e-8`, `ppe:pcg-jacobi:1e-4`;
//! - `homogenise[:DENSITY_TOLERANCE]`, e.g. `homogenise:1e-3`;
//! - `wcsph[:SOUND_SPEED]`, e.g. `wcsph:30`;
//!
//! and any option may instead be `key=value` for a `[fluid]` key (`wcsph:density_diffusion=0.05`).

use super::accuracy::{Accuracy, Measured};
use super::{StudyError, create_dir, project_path, write};
use crate::fluid::SchemeKind;
use crate::fluid::scheme::positional_options;
use crate::output::plot::{Scale, Series, Style, line_plot};
use crate::scene::{Scene, SceneError};
use crate::sim::{SimError, Simulation};
use std::path::Path;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

/// The `[fluid]` overrides of a scheme written `NAME[:options]` (module doc).
pub fn scheme_overrides(spec: &str) -> Result<Vec<String>, SceneError> {
    let mut parts = spec.trim().split(':');
    let name = parts.next().unwrap_or_default().trim();
    let Some(kind) = SchemeKind::from_name(name) else {
        let names: Vec<&str> = SchemeKind::ALL.iter().map(|k| k.name()).collect();
        return Err(SceneError::invalid(
            "scheme",
            name,
            format!(
                "must be one of {} (with options NAME:OPTION:…)",
                names.join(", ")
            ),
        ));
    };
    let positional = positional_options(kind);
    let mut out = vec![format!("fluid.scheme={name}")];
    for (k, option) in parts.enumerate() {
        let option = option.trim();
        if let Some((key, value)) = option.split_once('=') {
            out.push(format!("fluid.{}={}", key.trim(), value.trim()));
        } else if let Some(key) = positional.get(k) {
            out.push(format!("fluid.{key}={option}"));
        } else {
            return Err(SceneError::invalid(
                "scheme",
                spec,
                format!(
                    "`{name}` takes at most {} positional options ({}); give further ones as key=value",
                    positional.len(),
                    positional.join(", ")
                ),
            ));
        }
    }
    Ok(out)
}

/// One row of the comparison.
#[derive(Debug, Clone)]
pub struct CompareRow {
    /// The scheme as given.
    pub scheme: String,
    /// The scheme as the run labelled it (solver, tolerance, sound speed).
    pub label: String,
    /// Particle spacing [m].
    pub dx: f64,
    /// Wall time of the run [s].
    pub wall_s: f64,
    /// Steps taken.
    pub steps: u64,
    /// Mean time step [s].
    pub mean_dt: f64,
    /// Pressure iterations per step (PCG or homogenising loop; 0 for Cholesky and WCSPH).
    pub iterations_per_step: f64,
    /// Largest density error |ρ/ρ0 − 1| over the run (fluid off the free surface).
    pub density_error_max: f64,
    /// Mean over steps of the mean density error.
    pub density_error_mean: f64,
    /// Mean over steps of the mean |∇·u| [1/s].
    pub divergence_mean: f64,
    /// The scene's accuracy metric, if it has a `[reference]`.
    pub accuracy: Option<Measured>,
    /// Why the run stopped early, if it did.
    pub stopped: Option<String>,
}

/// Runs `scene` to its `t_end` with `scheme` and measures it.
pub fn run_scheme<const D: usize>(
    scene: &Scene,
    scheme: &str,
    validation: &Path,
    stop: &AtomicBool,
) -> Result<CompareRow, SimError> {
    let text = scene.to_toml();
    let overrides = scheme_overrides(scheme)?;
    let scene = Scene::parse(&text, "compare", &overrides)?;
    run_measured::<D>(scene, scheme, validation, stop)
}

/// Runs `scene` to its `t_end` (or `max_steps`) and measures cost, pressure diagnostics and the
/// accuracy against its `[reference]`; `label` names the run in the row.
pub fn run_measured<const D: usize>(
    scene: Scene,
    label: &str,
    validation: &Path,
    stop: &AtomicBool,
) -> Result<CompareRow, SimError> {
    let scheme = label;
    let mut accuracy = Accuracy::for_scene(&scene, validation)
        .map_err(|m| SceneError::invalid("reference", "", m))?;
    let start = Instant::now();
    let mut sim = Simulation::<D>::new(scene)?;
    if let Some(a) = &mut accuracy {
        a.observe(&sim);
    }
    let t_end = sim.scene.time.t_end;
    let max_steps = sim.scene.time.max_steps.unwrap_or(u64::MAX);
    let (mut iterations, mut rho_max, mut rho_mean, mut div_mean) = (0.0, 0.0f64, 0.0, 0.0);
    let mut label = String::new();
    let mut stopped = None;
    while sim.t < t_end * (1.0 - 1e-12) && sim.step < max_steps {
        if stop.load(Ordering::Relaxed) {
            stopped = Some("interrupted".to_string());
            break;
        }
        match sim.step_once() {
            Ok(record) => {
                if let Some(f) = &record.fluid {
                    iterations += f.iterations as f64;
                    rho_max = rho_max.max(f.density_error_max);
                    rho_mean += f.density_error_mean;
                    div_mean += f.divergence_mean;
                    if label.is_empty() {
                        label.clone_from(&f.scheme);
                    }
                }
                if let Some(a) = &mut accuracy {
                    a.observe(&sim);
                }
            }
            Err(e) => {
                stopped = Some(e.to_string());
                break;
            }
        }
    }
    let wall_s = start.elapsed().as_secs_f64();
    let steps = sim.step.max(1) as f64;
    Ok(CompareRow {
        scheme: scheme.to_string(),
        label,
        dx: sim.scene.dx,
        wall_s,
        steps: sim.step,
        mean_dt: sim.t / steps,
        iterations_per_step: iterations / steps,
        density_error_max: rho_max,
        density_error_mean: rho_mean / steps,
        divergence_mean: div_mean / steps,
        accuracy: accuracy.map(|a| a.measure(&sim)),
        stopped,
    })
}

/// CSV of the rows (header included).
pub fn csv(rows: &[CompareRow]) -> String {
    let mut s = String::from(
        "scheme,label,dx,wall_s,steps,mean_dt,iterations_per_step,density_error_max,density_error_mean,divergence_mean,metric,accuracy,detail,stopped\n",
    );
    for r in rows {
        let (metric, value, detail) = match &r.accuracy {
            Some(m) => (m.metric, m.value, m.detail.clone()),
            None => ("", f64::NAN, String::new()),
        };
        let quote = |t: &str| format!("\"{}\"", t.replace('"', "'"));
        s.push_str(&format!(
            "{},{},{:e},{:.4},{},{:.6e},{:.2},{:.4e},{:.4e},{:.4e},{},{:.4e},{},{}\n",
            quote(&r.scheme),
            quote(&r.label),
            r.dx,
            r.wall_s,
            r.steps,
            r.mean_dt,
            r.iterations_per_step,
            r.density_error_max,
            r.density_error_mean,
            r.divergence_mean,
            quote(metric),
            value,
            quote(&detail),
            quote(r.stopped.as_deref().unwrap_or(""))
        ));
    }
    s
}

/// Markdown table of the rows.
pub fn markdown(rows: &[CompareRow]) -> String {
    let metric = rows
        .iter()
        .find_map(|r| r.accuracy.as_ref().map(|m| m.metric))
        .unwrap_or("accuracy");
    let mut s = format!(
        "| scheme | dx [m] | wall [s] | steps | mean dt [s] | pressure iterations / step | max \\|ρ/ρ0−1\\| | mean \\|ρ/ρ0−1\\| | mean \\|∇·u\\| [1/s] | {metric} | detail |\n|---|---|---|---|---|---|---|---|---|---|---|\n"
    );
    for r in rows {
        let (value, detail) = match &r.accuracy {
            Some(m) => (format!("{:.3e}", m.value), m.detail.clone()),
            None => ("—".into(), String::new()),
        };
        let detail = match &r.stopped {
            Some(why) => format!("{detail} — stopped: {why}"),
            None => detail,
        };
        s.push_str(&format!(
            "| {} ({}) | {:.4e} | {:.2} | {} | {:.3e} | {:.1} | {:.2e} | {:.2e} | {:.2e} | {value} | {detail} |\n",
            r.scheme,
            r.label,
            r.dx,
            r.wall_s,
            r.steps,
            r.mean_dt,
            r.iterations_per_step,
            r.density_error_max,
            r.density_error_mean,
            r.divergence_mean
        ));
    }
    s
}

/// `isph compare`: runs `base` with each scheme at each dx (the scene's own if `dxs` is empty),
/// writes `out/compare.csv` and `out/compare.png` (the reference metric against wall time) and
/// returns the table; `log` receives a line per run.
pub fn study(
    base: &Scene,
    schemes: &[String],
    dxs: &[f64],
    out: &Path,
    stop: &AtomicBool,
    log: &dyn Fn(&str),
) -> Result<String, StudyError> {
    let mut table = String::new();
    if base.fluid.is_none() {
        return Err(StudyError::Study(format!(
            "scene {} has no [fluid] table: nothing to compare",
            base.name.as_deref().unwrap_or("scene")
        )));
    }
    for s in schemes {
        scheme_overrides(s)?;
    }
    create_dir(out)?;
    let dxs: Vec<f64> = if dxs.is_empty() {
        vec![base.dx]
    } else {
        dxs.to_vec()
    };
    let validation = project_path("validation");
    let mut rows = Vec::new();
    for &dx in &dxs {
        let mut scene = base.clone();
        scene.dx = dx;
        scene.validate()?;
        for s in schemes {
            log(&format!("{s} at dx = {dx:.4e} m ..."));
            let row = crate::with_dimension!(scene.dim, run_scheme(&scene, s, &validation, stop))?;
            if let Some(why) = &row.stopped {
                log(&format!("  stopped early: {why}"));
            }
            rows.push(row);
        }
    }
    write(&out.join("compare.csv"), &csv(&rows))?;
    table_cell!(table, "{}", markdown(&rows));
    let series: Vec<Series> = rows
        .iter()
        .filter_map(|r| {
            let m = r.accuracy.as_ref()?;
            (m.value.is_finite() && m.value > 0.0).then(|| Series {
                name: format!("{} (dx {:.3e})", r.scheme, r.dx),
                points: vec![(r.wall_s, m.value)],
                style: Style::Points,
            })
        })
        .collect();
    if let Some(metric) = rows
        .iter()
        .find_map(|r| r.accuracy.as_ref().map(|m| m.metric))
    {
        let png = out.join("compare.png");
        line_plot(
            &png,
            &format!(
                "{}: accuracy against cost",
                base.name.as_deref().unwrap_or("scene")
            ),
            "wall time [s]",
            metric,
            &series,
            Scale::LogLog,
        )
        .map_err(StudyError::Study)?;
        table_line!(table, "plot: {}", png.display());
    } else {
        table_line!(
            table,
            "(the scene has no [reference]: no accuracy column, no plot)"
        );
    }
    table_line!(table, "table: {}", out.join("compare.csv").display());
    Ok(table)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn scheme_specs_become_fluid_overrides() {
        assert_eq!(
            scheme_overrides("ppe:pcg-ic0:1e-8").unwrap(),
            [
                "fluid.scheme=ppe",
                "fluid.solver=pcg-ic0",
                "fluid.tolerance=1e-8"
            ]
        );
        assert_eq!(
            scheme_overrides(" homogenise:1e-3").unwrap(),
            ["fluid.scheme=homogenise", "fluid.density_tolerance=1e-3"]
        );
        assert_eq!(
            scheme_overrides("wcsph:density_diffusion=0.05").unwrap(),
            ["fluid.scheme=wcsph", "fluid.density_diffusion=0.05"]
        );
        assert!(scheme_overrides("sph").is_err());
        assert!(scheme_overrides("wcsph:30:40").is_err());
    }
}
