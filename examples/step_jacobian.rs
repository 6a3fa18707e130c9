//! Linear stability of one time step about a state at rest: the Jacobian of the step map
//! (positions and velocities of the fluid particles → the same after one step of fixed Δt),
//! built by central differences, and its eigenvalues. A modulus above 1 is a mode that grows from
//! round-off; its eigenvector says where it lives.
//!
//! `cargo run --release --example step_jacobian -- SCENE.toml [--set key=value ...]` (2-D scenes; e.g.
//! `cases/tank_periodic_2d.toml --set fluid.shifting=false`: shifting scales with |u| and has no
//! derivative at rest). `STEP_JACOBIAN_BLOCK=1` also prints the row-uniform vertical block;
//! `STEP_JACOBIAN_SHOW=N` lists the N largest eigenvalues (default 6).

use anyhow::{Context, Result};
use isph::scene::Scene;
use isph::study::stability;
use std::path::PathBuf;

fn main() -> Result<()> {
    let mut args = std::env::args().skip(1);
    let path: PathBuf = args
        .next()
        .context("usage: step_jacobian SCENE [--set k=v]...")?
        .into();
    let mut overrides = Vec::new();
    while let Some(a) = args.next() {
        if a == "--set" {
            overrides.push(args.next().context("--set needs key=value")?);
        }
    }
    let scene = Scene::load(&path, &overrides)?;
    let step = stability::step_jacobian(&scene)?;
    let (jac, dt, fluid) = (&step.matrix, step.dt, &step.fluid);
    eprintln!(
        "{} fluid particles, {} unknowns, dt = {dt:.4e} s",
        fluid.len(),
        jac.nrows()
    );
    // The horizontally uniform vertical modes: rows of equal height moved (or pushed) together.
    let mut heights = step.heights.clone();
    heights.sort_by(f64::total_cmp);
    heights.dedup_by(|a, b| (*a - *b).abs() < 1e-9);
    let row_of = |p: usize| {
        heights
            .iter()
            .position(|&h| (h - step.heights[p]).abs() < 1e-9)
            .unwrap_or(0)
    };
    let rows = heights.len();
    let mut reduced = vec![vec![0.0; 2 * rows]; 2 * rows];
    let mut count = vec![0.0; rows];
    for p in 0..fluid.len() {
        count[row_of(p)] += 1.0;
    }
    for pj in 0..fluid.len() {
        for pk in 0..fluid.len() {
            let (rj, rk) = (row_of(pj), row_of(pk));
            for (cj, oj) in [(1, 0), (3, rows)] {
                for (ck, ok) in [(1, 0), (3, rows)] {
                    reduced[ok + rk][oj + rj] += jac[(4 * pk + ck, 4 * pj + cj)] / count[rk];
                }
            }
        }
    }
    if std::env::var("STEP_JACOBIAN_BLOCK").is_ok() {
        println!("row-uniform vertical block (top rows last; columns: ξ of rows, then v of rows):");
        for (k, line) in reduced.iter().enumerate() {
            let label = if k < rows { "ξ" } else { "v" };
            let cells: Vec<String> = line
                .iter()
                .map(|v| {
                    if v.abs() < 5e-5 {
                        "      .".into()
                    } else {
                        format!("{v:+.4}")
                    }
                })
                .collect();
            println!("  {label}{:<2} {}", k % rows, cells.join(" "));
        }
    }
    let eig = step.eigenpairs()?;
    println!("largest |λ| (growth per second = ln|λ|/dt):");
    let shown: usize = std::env::var("STEP_JACOBIAN_SHOW")
        .ok()
        .and_then(|v| v.parse().ok())
        .unwrap_or(6);
    for m in eig.modes.iter().take(shown) {
        println!(
            "  λ = {:+.8} {:+.8}i   |λ| = {:.8}   rate = {:+.3} /s",
            m.re,
            m.im,
            m.modulus(),
            m.rate(dt)
        );
    }
    // The leading eigenvectors, row by row: the rms of their position and velocity parts.
    for m in eig.modes.iter().take(2) {
        println!(
            "mode λ = {:+.6} {:+.6}i, by row (height, rms ξx, ξy, vx, vy; largest 1):",
            m.re, m.im
        );
        let u = &eig.vectors[m.column];
        let mut rms = vec![[0.0f64; 4]; rows];
        for p in 0..fluid.len() {
            for c in 0..4 {
                let (re, im) = u[4 * p + c];
                rms[row_of(p)][c] += (re * re + im * im) / count[row_of(p)];
            }
        }
        let top = rms.iter().flatten().fold(0.0f64, |m, v| m.max(*v)).sqrt();
        for (r, v) in rms.iter().enumerate().rev() {
            println!(
                "  y = {:.4}  {:.3} {:.3} {:.3} {:.3}",
                heights[r],
                v[0].sqrt() / top,
                v[1].sqrt() / top,
                v[2].sqrt() / top,
                v[3].sqrt() / top
            );
        }
    }
    Ok(())
}
