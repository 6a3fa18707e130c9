//! Convergence studies: one scene at several particle spacings, the error against the scene's
//! analytic `[reference]` at each, and the observed order of accuracy
//! p = ln(e_i / e_{i+1}) / ln(Δx_i / Δx_{i+1}) between neighbours and by a least-squares fit of
//! ln e against ln Δx over all of them.

use super::compare::{self, CompareRow};
use super::{StudyError, create_dir, project_path, write};
use crate::output::plot::{Scale, Series, Style, line_plot};
use crate::scene::{Scene, SceneError};
use crate::sim::SimError;
use std::path::Path;
use std::sync::atomic::AtomicBool;

/// One resolution of a study.
#[derive(Debug, Clone)]
pub struct ConvergeRow {
    /// Particle spacing [m].
    pub dx: f64,
    /// Time step [s] (mean over the run).
    pub dt: f64,
    /// Particles.
    pub particles: usize,
    /// The run.
    pub run: CompareRow,
}

impl ConvergeRow {
    /// The error, NaN if the run was not measured.
    pub fn error(&self) -> f64 {
        self.run
            .accuracy
            .as_ref()
            .map(|m| m.value)
            .unwrap_or(f64::NAN)
    }
}

/// The scene at spacing `dx`, with a fixed `time.dt` scaled by (dx / dx_scene)^`dt_exponent`
/// (2 keeps a first-order time error in step with a second-order space error).
pub fn at_resolution(base: &Scene, dx: f64, dt_exponent: f64) -> Result<Scene, SceneError> {
    let mut scene = base.clone();
    scene.dx = dx;
    if let Some(dt) = base.time.dt {
        scene.time.dt = Some(dt * (dx / base.dx).powf(dt_exponent));
    }
    scene.validate()?;
    Ok(scene)
}

/// Runs `base` at every spacing in `dxs`.
pub fn run<const D: usize>(
    base: &Scene,
    dxs: &[f64],
    dt_exponent: f64,
    validation: &Path,
    stop: &AtomicBool,
    mut progress: impl FnMut(&ConvergeRow),
) -> Result<Vec<ConvergeRow>, SimError> {
    if base.reference.is_none() {
        return Err(SceneError::invalid(
            "reference",
            "absent",
            "a convergence study needs a [reference] with an analytic solution",
        )
        .into());
    }
    let mut rows = Vec::new();
    for &dx in dxs {
        let scene = at_resolution(base, dx, dt_exponent)?;
        let particles = crate::geometry::build::<D>(&scene)?.len();
        let run = compare::run_measured::<D>(scene, "converge", validation, stop)?;
        let row = ConvergeRow {
            dx,
            dt: run.mean_dt,
            particles,
            run,
        };
        progress(&row);
        rows.push(row);
    }
    Ok(rows)
}

/// Observed orders between successive rows (sorted by decreasing dx).
pub fn pairwise_orders(rows: &[ConvergeRow]) -> Vec<f64> {
    let mut r: Vec<&ConvergeRow> = rows.iter().collect();
    r.sort_by(|a, b| b.dx.total_cmp(&a.dx));
    r.windows(2)
        .map(|w| (w[0].error() / w[1].error()).ln() / (w[0].dx / w[1].dx).ln())
        .collect()
}

/// Least-squares slope of ln(error) against ln(dx) over the rows with a finite, positive error.
pub fn fitted_order(rows: &[ConvergeRow]) -> f64 {
    let pts: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| r.error().is_finite() && r.error() > 0.0)
        .map(|r| (r.dx.ln(), r.error().ln()))
        .collect();
    let n = pts.len() as f64;
    if pts.len() < 2 {
        return f64::NAN;
    }
    let (mx, my) = (
        pts.iter().map(|p| p.0).sum::<f64>() / n,
        pts.iter().map(|p| p.1).sum::<f64>() / n,
    );
    let sxy: f64 = pts.iter().map(|p| (p.0 - mx) * (p.1 - my)).sum();
    let sxx: f64 = pts.iter().map(|p| (p.0 - mx).powi(2)).sum();
    sxy / sxx
}

/// `dx,error,wall_s` plus the step, the particle count and the metric.
pub fn csv(rows: &[ConvergeRow]) -> String {
    let mut s = String::from("dx,error,wall_s,dt,particles,steps,metric,detail\n");
    for r in rows {
        let (metric, detail) = r
            .run
            .accuracy
            .as_ref()
            .map(|m| (m.metric, m.detail.replace(',', ";")))
            .unwrap_or(("", String::new()));
        s.push_str(&format!(
            "{:e},{:e},{:.4},{:e},{},{},{metric},{detail}\n",
            r.dx,
            r.error(),
            r.run.wall_s,
            r.dt,
            r.particles,
            r.run.steps
        ));
    }
    s
}

/// Markdown table with the observed order beside each refinement.
pub fn markdown(rows: &[ConvergeRow]) -> String {
    let mut r: Vec<&ConvergeRow> = rows.iter().collect();
    r.sort_by(|a, b| b.dx.total_cmp(&a.dx));
    let metric = r
        .iter()
        .find_map(|x| x.run.accuracy.as_ref().map(|m| m.metric))
        .unwrap_or("error");
    let mut s = format!(
        "| dx [m] | particles | dt [s] | steps | wall [s] | {metric} | observed order | detail |\n|---|---|---|---|---|---|---|---|\n"
    );
    for (i, row) in r.iter().enumerate() {
        let order = if i == 0 {
            "—".to_string()
        } else {
            let p = (r[i - 1].error() / row.error()).ln() / (r[i - 1].dx / row.dx).ln();
            format!("{p:.2}")
        };
        let detail = row
            .run
            .accuracy
            .as_ref()
            .map(|m| m.detail.clone())
            .unwrap_or_default();
        let stopped = row
            .run
            .stopped
            .as_ref()
            .map(|w| format!(" — stopped: {w}"))
            .unwrap_or_default();
        s.push_str(&format!(
            "| {:.4e} | {} | {:.3e} | {} | {:.2} | {:.4e} | {order} | {detail}{stopped} |\n",
            row.dx,
            row.particles,
            row.dt,
            row.run.steps,
            row.run.wall_s,
            row.error()
        ));
    }
    s.push_str(&format!(
        "\nfitted order (least squares over all resolutions): {:.2}\n",
        fitted_order(rows)
    ));
    s
}

/// `isph converge`: runs `base` at each dx, writes `out/converge.csv` and `out/converge.png`
/// (log–log, with order-1 and order-2 guides) and returns the table; `log` receives a line per run.
pub fn study(
    base: &Scene,
    dxs: &[f64],
    dt_exponent: f64,
    out: &Path,
    stop: &AtomicBool,
    log: &dyn Fn(&str),
) -> Result<String, StudyError> {
    let mut table = String::new();
    create_dir(out)?;
    let validation = project_path("validation");
    let report = |r: &ConvergeRow| {
        log(&format!(
            "dx = {:.4e} m: error {:.4e}, {} particles, {} steps, {:.2} s",
            r.dx,
            r.error(),
            r.particles,
            r.run.steps,
            r.run.wall_s
        ))
    };
    let rows = match base.dim {
        2 => run::<2>(base, dxs, dt_exponent, &validation, stop, report)?,
        _ => run::<3>(base, dxs, dt_exponent, &validation, stop, report)?,
    };
    write(&out.join("converge.csv"), &csv(&rows))?;
    table_cell!(table, "{}", markdown(&rows));
    let metric = rows
        .iter()
        .find_map(|r| r.run.accuracy.as_ref().map(|m| m.metric))
        .unwrap_or("error");
    let measured: Vec<(f64, f64)> = rows
        .iter()
        .filter(|r| r.error().is_finite() && r.error() > 0.0)
        .map(|r| (r.dx, r.error()))
        .collect();
    let mut series = vec![Series {
        name: format!(
            "{} (fitted order {:.2})",
            base.name.as_deref().unwrap_or("run"),
            fitted_order(&rows)
        ),
        points: measured.clone(),
        style: Style::Line,
    }];
    if let (Some(&(dx0, e0)), true) = (measured.first(), measured.len() > 1) {
        for (p, name) in [(1.0, "order 1"), (2.0, "order 2")] {
            series.push(Series {
                name: name.to_string(),
                points: measured
                    .iter()
                    .map(|&(dx, _)| (dx, e0 * (dx / dx0).powf(p)))
                    .collect(),
                style: Style::Points,
            });
        }
    }
    let png = out.join("converge.png");
    line_plot(
        &png,
        &format!("{}: convergence", base.name.as_deref().unwrap_or("scene")),
        "dx [m]",
        metric,
        &series,
        Scale::LogLog,
    )
    .map_err(StudyError::Study)?;
    table_line!(table, "plot: {}", png.display());
    table_line!(table, "table: {}", out.join("converge.csv").display());
    Ok(table)
}
