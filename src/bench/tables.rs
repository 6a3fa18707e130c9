//! The benchmark tables of `isph bench`: each measurement of [`super`] run over its sizes and
//! solvers, with the ratio to the baseline measured in the same run.

use crate::linalg::SolverKind;
use crate::scene::Scene;
use crate::sim::SimError;
use std::path::Path;
use std::time::Instant;

/// Writes the line `format!(…)` to the table's sink.
macro_rules! emit {
    ($out:expr, $($arg:tt)*) => {
        $out(&format!($($arg)*))
    };
}

/// The markdown table of benchmark `what` (`ppe`, `dem`, `thermal`, `dam-break`, `neighbours`)
/// up to 10^`max_exp` particles, line by line to `out` as each row is measured. With `export`, the
/// PPE benchmark also writes each system as Matrix Market files into that directory
/// ([`export_system`]). `dam-break` runs Cholesky (its baseline) and then each of `solvers`.
pub fn table(
    what: &str,
    max_exp: u32,
    export: Option<&Path>,
    solvers: &[SolverKind],
    out: &mut dyn FnMut(&str),
) -> Result<(), SimError> {
    if what == "ppe" {
        emit!(
            out,
            "PPE of the first step of a still-water tank, solved from p = 0 to a relative residual of 1e-8 by a fresh solver (no cached analysis; Cholesky with the nested-dissection order a run gives it, its time in the set-up), {} threads; last column: time over the first row of the size (cholesky where it fits)",
            rayon::current_num_threads()
        );
        emit!(
            out,
            "| dim | solver | unknowns | nnz | set-up ms | factor ms | solve ms | total ms | µs / unknown | iterations | residual | vs first row |"
        );
        emit!(out, "|---|---|---|---|---|---|---|---|---|---|---|---|");
        let cases: Vec<(usize, usize)> = [(2, 4), (2, 5), (2, 6), (3, 4), (3, 5), (3, 6)]
            .into_iter()
            .filter(|(_, e)| *e <= max_exp)
            .map(|(d, e)| (d, 10usize.pow(e)))
            .collect();
        for (dim, n) in cases {
            if dim == 2 {
                ppe_rows::<2>(n, export, out)?;
            } else {
                ppe_rows::<3>(n, export, out)?;
            }
        }
        return Ok(());
    }
    if what == "dem" {
        emit!(
            out,
            "DEM steps of a simple-cubic flux bed (d 0.5 mm, six contacts per grain), 3-D, {} threads; up to {} DEM steps per scene step (one neighbour list each)",
            rayon::current_num_threads(),
            crate::dem::MAX_STEPS_PER_LIST
        );
        emit!(
            out,
            "| grains | list | contacts | DEM steps | ns / grain-step (DEM) | of which forces | candidates | integration | neighbour list ns / grain-step | whole step ns / grain-step | vs kernel list |"
        );
        emit!(out, "|---|---|---|---|---|---|---|---|---|---|---|");
        for e in (4..=max_exp).filter(|e| *e <= 6) {
            let n = 10usize.pow(e);
            let steps = if e >= 6 { 2 } else { 4 };
            let mut baseline = None;
            for (kernel_list, list) in [(true, "kernel 2h"), (false, "DEM")] {
                match crate::bench::dem_step(n, steps, kernel_list) {
                    Ok(r) => {
                        let work = (r.grains.max(1) * r.substeps.max(1)) as f64;
                        let per = |s: f64| s * 1e9 / work;
                        let whole = per(r.total_s);
                        let base = *baseline.get_or_insert(whole);
                        emit!(
                            out,
                            "| {} | {list} | {} | {} | {:.0} | {:.0} | {:.0} | {:.0} | {:.0} | {:.0} | {:.2} |",
                            r.grains,
                            r.contacts,
                            r.substeps,
                            per(r.dem_s),
                            per(r.forces_s),
                            per(r.slots_s),
                            per(r.dem_s - r.forces_s - r.slots_s),
                            per(r.neighbours_s),
                            whole,
                            whole / base
                        );
                    }
                    Err(e) => emit!(out, "| ~{n} | {list} | failed: {e} | | | | | | | | |"),
                }
            }
        }
        return Ok(());
    }
    if what == "thermal" {
        emit!(
            out,
            "thermal step (second step) of a steel block, faces at 1800 K, k(T) table, dt = 100 x forward-Euler limit; {} threads",
            rayon::current_num_threads()
        );
        emit!(
            out,
            "| dim | solver | particles | terms ms | assembly ms | solve ms | step ms | µs / particle | nonlinear it. | linear it. | vs cholesky |"
        );
        emit!(out, "|---|---|---|---|---|---|---|---|---|---|---|");
        let cases: Vec<(usize, usize)> = [(2, 4), (2, 5), (2, 6), (3, 5)]
            .into_iter()
            .filter(|(_, e)| *e <= max_exp)
            .map(|(d, e)| (d, 10usize.pow(e)))
            .collect();
        for (dim, n) in cases {
            let mut baseline = None;
            for solver in SolverKind::ALL.map(SolverKind::name) {
                let row = if dim == 2 {
                    crate::bench::thermal_step::<2>(n, solver)
                } else {
                    crate::bench::thermal_step::<3>(n, solver)
                };
                match row {
                    Ok(r) => {
                        let base = *baseline.get_or_insert(r.step_s);
                        emit!(
                            out,
                            "| {} | {} | {} | {:.1} | {:.1} | {:.1} | {:.1} | {:.2} | {} | {} | {:.2} |",
                            r.dim,
                            r.solver,
                            r.unknowns,
                            r.terms_s * 1e3,
                            r.assembly_s * 1e3,
                            r.solve_s * 1e3,
                            r.step_s * 1e3,
                            r.step_s * 1e6 / r.unknowns.max(1) as f64,
                            r.nonlinear_iterations,
                            r.linear_iterations,
                            r.step_s / base
                        )
                    }
                    Err(e) => emit!(
                        out,
                        "| {dim} | {solver} | ~{n} | — | — | failed: {e} | — | — | — | — | — |"
                    ),
                }
            }
        }
        return Ok(());
    }
    if what == "dam-break" {
        let path = crate::study::project_path("cases/dam_break_2d_bench.toml");
        emit!(
            out,
            "whole run of {} with each solver, {} threads; the step count moves by several per cent with round-off (the adaptive step follows a splash particle's speed), so compare ms per step; last column: ms per step over cholesky's",
            path.display(),
            rayon::current_num_threads()
        );
        emit!(
            out,
            "| solver | steps | wall s | ms / step | neighbours s | assembly s | solve s (symbolic, factor) | rest s | vs cholesky |"
        );
        emit!(out, "|---|---|---|---|---|---|---|---|---|");
        // Cholesky first, the baseline of the last column, then the others asked for.
        let mut kinds = vec![SolverKind::Cholesky];
        kinds.extend(solvers.iter().filter(|&&k| k != SolverKind::Cholesky));
        let mut baseline = None;
        for kind in kinds {
            let solver = kind.name();
            let scene = Scene::load(&path, &[format!("fluid.solver={solver}")])?;
            let mut sim = crate::sim::Simulation::<2>::new(scene)?;
            let t0 = Instant::now();
            let mut sums = [0.0f64; 6];
            while sim.t < sim.scene.time.t_end * (1.0 - 1e-12) {
                let r = sim.step_once()?;
                sums[0] += r.wall_neighbours_s;
                if let Some(crate::fluid::SchemeDetails::Projection(p)) =
                    r.fluid.as_ref().and_then(|f| f.details.as_ref())
                {
                    sums[1] += p.wall_assembly_s;
                    sums[2] += p.wall_solve_s;
                    sums[3] += p.wall_rest_s;
                    sums[4] += p.wall_solve_setup_s;
                    sums[5] += p.wall_solve_factor_s;
                }
            }
            let wall = t0.elapsed().as_secs_f64();
            let per_step = wall / sim.step.max(1) as f64 * 1e3;
            let base = *baseline.get_or_insert(per_step);
            emit!(
                out,
                "| {solver} | {} | {wall:.2} | {per_step:.2} | {:.2} | {:.2} | {:.2} ({:.2}, {:.2}) | {:.2} | {:.2} |",
                sim.step,
                sums[0],
                sums[1],
                sums[2],
                sums[4],
                sums[5],
                sums[3],
                per_step / base
            );
        }
        return Ok(());
    }
    if what == "neighbours" {
        let sizes: Vec<usize> = (4..=max_exp.max(4)).map(|e| 10usize.pow(e)).collect();
        let mut rows = crate::bench::neighbours::<2>(&sizes, 11_000);
        rows.extend(crate::bench::neighbours::<3>(&sizes, 11_000));
        emit!(
            out,
            "neighbour search: cell list, h = 1.3 dx (radius 2.6 dx), jittered lattice, {} threads",
            rayon::current_num_threads()
        );
        emit!(
            out,
            "| dim | particles | neighbours/particle | build ns/particle | traversal ns/particle | total ms | brute force ms | cell list / brute force | skin 0.1: candidates ns/particle | filter ns/particle | filter / build |"
        );
        emit!(out, "|---|---|---|---|---|---|---|---|---|---|---|");
        for r in rows {
            let total = r.build_s + r.traverse_s;
            let brute = r
                .brute_s
                .map(|b| format!("{:.1}", b * 1e3))
                .unwrap_or_else(|| "—".into());
            let ratio = r
                .brute_s
                .map(|b| format!("{:.4}", total / b))
                .unwrap_or_else(|| "—".into());
            emit!(
                out,
                "| {} | {} | {:.1} | {:.1} | {:.1} | {:.2} | {brute} | {ratio} | {:.1} | {:.1} | {:.3} |",
                r.dim,
                r.n,
                r.mean_neighbours,
                r.build_s / r.n as f64 * 1e9,
                r.traverse_s / r.n as f64 * 1e9,
                total * 1e3,
                r.candidates_s / r.n as f64 * 1e9,
                r.filter_s / r.n as f64 * 1e9,
                r.filter_s / r.build_s
            );
        }
    }
    Ok(())
}

/// The PPE table's rows of the tank of about `n` particles in `D` dimensions, one per solver.
fn ppe_rows<const D: usize>(
    n: usize,
    export: Option<&Path>,
    out: &mut dyn FnMut(&str),
) -> Result<(), SimError> {
    let bench = crate::bench::ppe_system::<D>(n)?;
    let sys = &bench.sys;
    if let Some(dir) = export {
        export_system(dir, D, n, sys)?;
    }
    let mut baseline = None;
    for solver in SolverKind::ALL {
        // A Cholesky factor of a 3-D system of 10^6 unknowns does not fit in memory here.
        let direct = matches!(solver, SolverKind::Cholesky | SolverKind::CholeskyParallel);
        if direct && (D == 3 && n > 100_000 || n > 1_000_000) {
            emit!(
                out,
                "| {D} | {} | {} | {} | skipped: a direct factor of this size does not fit | — | — | — | — | — | — | — |",
                solver.name(),
                sys.b.len(),
                sys.a.nnz()
            );
            continue;
        }
        match crate::bench::ppe_solve(&bench, solver) {
            Ok(r) => {
                let base = *baseline.get_or_insert(r.total_s());
                emit!(
                    out,
                    "| {} | {} | {} | {} | {:.1} | {:.1} | {:.1} | {:.1} | {:.2} | {} | {:.1e} | {:.2} |",
                    r.dim,
                    r.solver,
                    r.unknowns,
                    r.nnz,
                    r.setup_s * 1e3,
                    r.factor_s * 1e3,
                    r.solve_s * 1e3,
                    r.total_s() * 1e3,
                    r.total_s() * 1e6 / r.unknowns.max(1) as f64,
                    r.iterations,
                    r.residual,
                    r.total_s() / base
                )
            }
            Err(e) => emit!(
                out,
                "| {D} | {} | {} | {} | failed: {e} | — | — | — | — | — | — | — |",
                solver.name(),
                sys.b.len(),
                sys.a.nnz()
            ),
        }
    }
    Ok(())
}

/// Writes the pressure system of the `dim`-D tank of about `n` particles as
/// `DIR/ppe_{dim}d_{n}_A.mtx` (coordinate, general) and `DIR/ppe_{dim}d_{n}_b.mtx` (array), the
/// inputs of `bench/peer/pyamg_ppe.sh`.
pub fn export_system(
    dir: &Path,
    dim: usize,
    n: usize,
    sys: &crate::fluid::ppe::PpeSystem,
) -> Result<(), SimError> {
    let io = |path: &Path| {
        let path = path.to_path_buf();
        move |source: std::io::Error| {
            SimError::Output(crate::output::OutputError::Io { path, source })
        }
    };
    std::fs::create_dir_all(dir).map_err(io(dir))?;
    let matrix = dir.join(format!("ppe_{dim}d_{n}_A.mtx"));
    let rhs = dir.join(format!("ppe_{dim}d_{n}_b.mtx"));
    sprs::io::write_matrix_market(&matrix, &sys.a).map_err(io(&matrix))?;
    let mut text = format!(
        "%%MatrixMarket matrix array real general\n{} 1\n",
        sys.b.len()
    );
    for v in &sys.b {
        text.push_str(&format!("{v:e}\n"));
    }
    std::fs::write(&rhs, text).map_err(io(&rhs))?;
    Ok(())
}
