//! The commands that print what a scene or a run file holds (`check`, `info`) and export its
//! frames (`export`): part of the binary, not of the library.

use anyhow::{Context, Result};
use isph::output::RunFile;
use isph::output::vtk::VtkSeries;
use isph::scene::Scene;
use std::path::Path;

/// `isph check`: counts, memory and time-step limits of a scene.
pub fn check(scene_path: &Path, set: &[String]) -> Result<()> {
    let scene = Scene::load(scene_path, set)?;
    let report = isph::run::check(&scene)?;
    println!(
        "scene `{}`: {}-D, dx = {} m, kernel {}, h = {} dx",
        scene.name.as_deref().unwrap_or(""),
        scene.dim,
        scene.dx,
        scene.kernel.name(),
        scene.h_over_dx
    );
    if let Some(d) = &scene.description {
        println!("  {d}");
    }
    println!("bodies:");
    for (name, kind, n) in &report.bodies {
        println!("  {name:<20} {:<7} {n:>10} particles", kind.name());
    }
    println!("  {:<28} {:>10} particles", "total", report.particles);
    println!(
        "memory estimate: {:.1} MiB (state, neighbour list and, with a fluid, pair cache)",
        report.memory_bytes / (1u64 << 20) as f64
    );
    if report.ppe_matrix_bytes > 0.0 {
        println!(
            "  PPE matrix: {:.1} MiB; a Cholesky factor holds about 5-10x that in 2-D and far more in 3-D (see `isph bench ppe`)",
            report.ppe_matrix_bytes / (1u64 << 20) as f64
        );
    }
    if report.physics.is_empty() {
        println!("physics: none (nothing moves)");
    } else {
        println!("physics: {}", report.physics.join(", "));
    }
    if report.limits.is_empty() {
        println!("time-step limits: none");
    } else {
        println!(
            "time-step limits (reference speed {:.4} m/s):",
            report.reference_speed
        );
        for l in &report.limits {
            println!("  {:<11} dt <= {:.4e} s   ({})", l.name, l.dt, l.formula);
        }
    }
    if let Some(spec) = &scene.dem {
        for line in isph::dem::check_lines(spec, &scene.setup()) {
            println!("{line}");
        }
    }
    match scene.time.dt {
        Some(dt) => println!("time step: fixed dt = {dt:e} s"),
        None if scene.fluid.is_none() && scene.dem.is_some() => {
            println!("time step: 10 DEM steps (one neighbour list each)")
        }
        None => println!(
            "time step: adaptive, CFL number {}",
            scene.time.cfl.unwrap_or(isph::timestep::DEFAULT_CFL)
        ),
    }
    println!("ok");
    Ok(())
}

/// `isph info`: channels, frames, status and scene of a run file.
pub fn info(file: &Path, show_scene: bool) -> Result<()> {
    let rf = RunFile::open(file)?;
    let s = rf.summary()?;
    println!("{}", file.display());
    if let Some(m) = s.metadata.get("isph") {
        println!(
            "  written by isph {} — scene `{}`, {}-D, physics: {}",
            m.get("version").map(String::as_str).unwrap_or("?"),
            m.get("scene_name").map(String::as_str).unwrap_or("?"),
            m.get("dim").map(String::as_str).unwrap_or("?"),
            m.get("physics")
                .filter(|p| !p.is_empty())
                .map(String::as_str)
                .unwrap_or("none"),
        );
    }
    match s.metadata.get("isph.end") {
        Some(e) => {
            let status = e.get("status").map(String::as_str).unwrap_or("?");
            let msg = e.get("message").map(String::as_str).unwrap_or("");
            println!(
                "  status: {status}{}{}",
                if msg.is_empty() { "" } else { " — " },
                msg
            );
        }
        None if s.truncated => println!(
            "  status: truncated — the file ends without its footer (the run was killed); what \
             follows was read from its complete records"
        ),
        None => println!("  status: unknown (no end record: the writer did not finish)"),
    }
    println!("  channels:");
    for (topic, schema, count) in &s.channels {
        println!("    {topic:<14} {schema:<22} {count} messages");
    }
    println!(
        "  particle frames: {} ({} particles)",
        s.frames, s.particles
    );
    if let Some((a, b)) = s.frame_span {
        println!("  time span: {a:.6e} .. {b:.6e} s");
    }
    println!("  diagnostics records (steps): {}", s.steps);
    if show_scene && let Some(sc) = s.metadata.get("isph").and_then(|m| m.get("scene")) {
        println!("  scene:\n{sc}");
    }
    Ok(())
}

/// `isph export --vtk`: the frames as a ParaView series.
pub fn export(file: &Path, dir: &Path) -> Result<()> {
    let rf = RunFile::open(file)?;
    let stem = file
        .file_stem()
        .map(|s| s.to_string_lossy().into_owned())
        .unwrap_or_else(|| "frames".into());
    let mut series =
        VtkSeries::create(dir, &stem).with_context(|| format!("creating {}", dir.display()))?;
    let mut io_err = None;
    rf.for_each_frame(|frame| {
        if let Err(e) = series.add(&frame) {
            io_err = Some(e);
        }
        Ok(())
    })?;
    if let Some(e) = io_err {
        return Err(e).context(format!("writing into {}", dir.display()));
    }
    let (pvd, n) = series.finish()?;
    println!("wrote {n} .vtu frames and {}", pvd.display());
    Ok(())
}
