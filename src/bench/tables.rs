//! The benchmark tables of `isph bench`: each measurement of [`super`] run over its sizes and
//! solvers, with the ratio to the baseline measured in the same run.

use crate::scene::Scene;
use crate::sim::SimError;
use std::time::Instant;

/// Writes the line `format!(…)` to the table's sink.
macro_rules! emit {
    ($out:expr, $($arg:tt)*) => {
        $out(&format!($($arg)*))
    };
}

/// The markdown table of benchmark `what` (`ppe`, `dem`, `thermal`, `dam-break`, `neighbours`)
/// up to 10^`max_exp` particles, line by line to `out` as each row is measured.
pub fn table(what: &str, max_exp: u32, out: &mut dyn FnMut(&str)) -> Result<(), SimError> {
    if what == "ppe" {
        emit!(
            out,
            "PPE step on a still-water tank (second step: warm start and symbolic cache filled), {} threads",
            rayon::current_num_threads()
        );
        emit!(
            out,
            "| dim | solver | unknowns | nnz | neighbours ms | assembly ms | solve ms (of which set-up) | iterations | residual |"
        );
        emit!(out, "|---|---|---|---|---|---|---|---|---|");
        let cases: Vec<(usize, usize)> = [(2, 4), (2, 5), (2, 6), (3, 4), (3, 5)]
            .into_iter()
            .filter(|(_, e)| *e <= max_exp)
            .map(|(d, e)| (d, 10usize.pow(e)))
            .collect();
        for (dim, n) in cases {
            for solver in ["cholesky", "cholesky-parallel", "pcg-jacobi", "pcg-ic0"] {
                let row = if dim == 2 {
                    crate::bench::ppe_step::<2>(n, solver)
                } else {
                    crate::bench::ppe_step::<3>(n, solver)
                };
                match row {
                    Ok(r) => emit!(
                        out,
                        "| {} | {} | {} | {} | {:.1} | {:.1} | {:.1} ({:.1}) | {} | {:.1e} |",
                        r.dim,
                        r.solver,
                        r.unknowns,
                        r.nnz,
                        r.neighbours_s * 1e3,
                        r.assembly_s * 1e3,
                        r.solve_s * 1e3,
                        r.setup_s * 1e3,
                        r.iterations,
                        r.residual
                    ),
                    Err(e) => {
                        emit!(
                            out,
                            "| {dim} | {solver} | ~{n} | — | — | — | failed: {e} | — | — |"
                        )
                    }
                }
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
            for solver in ["cholesky", "cholesky-parallel", "pcg-jacobi", "pcg-ic0"] {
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
            "whole run of {} with each solver, {} threads",
            path.display(),
            rayon::current_num_threads()
        );
        emit!(
            out,
            "| solver | steps | wall s | neighbours s | assembly s | solve s (symbolic, factor) | rest s |"
        );
        emit!(out, "|---|---|---|---|---|---|---|");
        for solver in ["cholesky", "cholesky-parallel", "pcg-jacobi", "pcg-ic0"] {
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
            emit!(
                out,
                "| {solver} | {} | {:.2} | {:.2} | {:.2} | {:.2} ({:.2}, {:.2}) | {:.2} |",
                sim.step,
                t0.elapsed().as_secs_f64(),
                sums[0],
                sums[1],
                sums[2],
                sums[4],
                sums[5],
                sums[3]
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
            "| dim | particles | neighbours/particle | build ns/particle | traversal ns/particle | total ms | brute force ms | cell list / brute force |"
        );
        emit!(out, "|---|---|---|---|---|---|---|---|");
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
                "| {} | {} | {:.1} | {:.1} | {:.1} | {:.2} | {brute} | {ratio} |",
                r.dim,
                r.n,
                r.mean_neighbours,
                r.build_s / r.n as f64 * 1e9,
                r.traverse_s / r.n as f64 * 1e9,
                total * 1e3
            );
        }
    }
    Ok(())
}
