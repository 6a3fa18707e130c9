//! `isph` command line: parses arguments and calls the library.

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};
use isph::output::vtk::VtkSeries;
use isph::output::{Frame, OutputError, RunFile};
use isph::scene::Scene;
use isph::sim::{Observer, Status};
use std::io::IsTerminal;
use std::path::{Path, PathBuf};
use std::sync::Arc;
use std::sync::atomic::{AtomicBool, Ordering};
use std::time::Instant;

#[derive(Parser)]
#[command(
    name = "isph",
    version,
    about = "Incompressible SPH with sparse linear algebra at its centre"
)]
struct Cli {
    /// Worker threads (0 = all cores).
    #[arg(long, global = true, default_value_t = 0)]
    threads: usize,
    /// No progress output on stderr.
    #[arg(long, short, global = true)]
    quiet: bool,
    #[command(subcommand)]
    cmd: Cmd,
}

#[derive(Subcommand)]
enum Cmd {
    /// Run a scene and write an MCAP run file.
    Run {
        /// Scene file (TOML).
        scene: PathBuf,
        /// Output file (default: SCENE_NAME.mcap in the current directory).
        #[arg(long, short)]
        out: Option<PathBuf>,
        /// Override a scene key, e.g. --set time.t_end=0.5 (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Pressure scheme NAME[:options], e.g. ppe:pcg-ic0:1e-8, homogenise:1e-3, wcsph (applied
        /// after --set).
        #[arg(long)]
        scheme: Option<String>,
    },
    /// Validate a scene: particle counts per body, memory estimate, time-step limits.
    Check {
        /// Scene file (TOML).
        scene: PathBuf,
        /// Override a scene key (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
    },
    /// Describe a run file: channels, frames, time span, status, scene.
    Info {
        /// MCAP run file.
        file: PathBuf,
        /// Also print the resolved scene.
        #[arg(long)]
        scene: bool,
    },
    /// Export a run file's frames for ParaView.
    Export {
        /// MCAP run file.
        file: PathBuf,
        /// Directory for the .vtu files and the .pvd series.
        #[arg(long)]
        vtk: PathBuf,
    },
    /// Validation cases against reference data.
    Validate {
        /// Which case.
        #[arg(value_parser = ["dam-break", "column-collapse", "still-water", "lobovsky"])]
        case: String,
        /// Scene file (default: cases/dam_break_2d.toml, cases/column_collapse_2d.toml,
        /// cases/dam_break_lobovsky_2d.toml; still water runs cases/tank_2d.toml and
        /// cases/tank_3d.toml unless a scene is given).
        #[arg(long)]
        scene: Option<PathBuf>,
        /// Pressure schemes, comma separated, as for `compare` (still water, lobovsky; default
        /// ppe,homogenise,wcsph).
        #[arg(long = "scheme", value_delimiter = ',')]
        schemes: Vec<String>,
        /// Simulated time [s] (still water; default 20).
        #[arg(long)]
        t_end: Option<f64>,
        /// Particle spacings to run, comma separated (dam break; default: the scene's dx, dx/2 and
        /// dx/4).
        #[arg(long, value_delimiter = ',')]
        dx: Vec<f64>,
        /// Column aspect ratios H/L_i to run, comma separated (column collapse; default
        /// 0.5,1,2,4,6).
        #[arg(long, value_delimiter = ',')]
        aspect: Vec<f64>,
        /// Realisations per aspect ratio, differing by their random start (column collapse).
        #[arg(long, default_value_t = 3)]
        realisations: usize,
        /// Override a scene key (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Output directory for the CSV and PNG files.
        #[arg(long)]
        out: PathBuf,
    },
    /// Run a scene with several pressure schemes and compare cost against accuracy.
    Compare {
        /// Scene file (TOML) with a [fluid] table (and a [reference] for the accuracy column).
        scene: PathBuf,
        /// Schemes, comma separated: ppe[:SOLVER[:TOL]], homogenise[:TOL], wcsph[:C0], options
        /// also as key=value (e.g. "ppe:cholesky,ppe:pcg-ic0:1e-8,homogenise:1e-3,wcsph").
        #[arg(long, value_delimiter = ',', required = true)]
        schemes: Vec<String>,
        /// Particle spacings, comma separated (default: the scene's).
        #[arg(long, value_delimiter = ',')]
        dx: Vec<f64>,
        /// Override a scene key (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Output directory for compare.csv and compare.png.
        #[arg(long)]
        out: PathBuf,
    },
    /// Run a scene at several particle spacings: error against its analytic [reference] and the
    /// observed order of accuracy.
    Converge {
        /// Scene file (TOML) with a [reference] that has an analytic solution.
        scene: PathBuf,
        /// Particle spacings, comma separated, e.g. 0.01,0.005,0.0025.
        #[arg(long, value_delimiter = ',', required = true)]
        dx: Vec<f64>,
        /// A fixed time.dt scales as (dx / scene dx)^EXPONENT (2: first-order time stepping kept in
        /// step with second-order space; 1 for Crank–Nicolson; 0 keeps dt).
        #[arg(long, default_value_t = 2.0)]
        dt_exponent: f64,
        /// Override a scene key (repeatable).
        #[arg(long = "set", value_name = "KEY=VALUE")]
        set: Vec<String>,
        /// Output directory for converge.csv and converge.png.
        #[arg(long)]
        out: PathBuf,
    },
    /// Benchmarks (release build), each with its baseline from the same run.
    Bench {
        /// What to measure.
        #[arg(value_parser = ["neighbours", "ppe", "dam-break", "thermal", "dem"])]
        what: String,
        /// Largest size as a power of ten (default 6).
        #[arg(long, default_value_t = 6)]
        max_exp: u32,
    },
}

fn main() -> std::process::ExitCode {
    match dispatch(Cli::parse()) {
        Ok(()) => std::process::ExitCode::SUCCESS,
        Err(e) => {
            // Plain message chain, no backtrace: these are user-facing errors.
            eprintln!("error: {e:#}");
            std::process::ExitCode::FAILURE
        }
    }
}

fn dispatch(cli: Cli) -> Result<()> {
    if cli.threads > 0 {
        rayon::ThreadPoolBuilder::new()
            .num_threads(cli.threads)
            .build_global()
            .context("setting up the thread pool")?;
    }
    match cli.cmd {
        Cmd::Run {
            scene,
            out,
            mut set,
            scheme,
        } => {
            if let Some(s) = scheme {
                set.extend(isph::study::compare::scheme_overrides(&s)?);
            }
            run(&scene, out, &set, cli.quiet)
        }
        Cmd::Check { scene, set } => check(&scene, &set),
        Cmd::Info { file, scene } => info(&file, scene),
        Cmd::Export { file, vtk } => export(&file, &vtk),
        Cmd::Validate {
            case,
            scene,
            dx,
            aspect,
            realisations,
            schemes,
            t_end,
            set,
            out,
        } => match case.as_str() {
            "column-collapse" => column_collapse(scene, &aspect, realisations, &set, &out),
            "still-water" => still_water(scene, &schemes, t_end.unwrap_or(20.0), &set, &out),
            "lobovsky" => lobovsky(scene, &schemes, &set, &out),
            _ => validate(&case, scene, &dx, &set, &out),
        },
        Cmd::Compare {
            scene,
            schemes,
            dx,
            set,
            out,
        } => compare(&scene, &schemes, &dx, &set, &out),
        Cmd::Converge {
            scene,
            dx,
            dt_exponent,
            set,
            out,
        } => converge(&scene, &dx, dt_exponent, &set, &out),
        Cmd::Bench { what, max_exp } => bench(&what, max_exp),
    }
}

fn converge(
    scene_path: &Path,
    dxs: &[f64],
    dt_exponent: f64,
    set: &[String],
    out: &Path,
) -> Result<()> {
    use isph::output::plot::{Scale, Series, Style, line_plot};
    use isph::study::converge;
    let base = load(scene_path, set)?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        ctrlc::set_handler(move || stop.store(true, Ordering::Relaxed))
            .context("installing the Ctrl-C handler")?;
    }
    let validation = project_path("validation");
    let report = |r: &converge::ConvergeRow| {
        eprintln!(
            "dx = {:.4e} m: error {:.4e}, {} particles, {} steps, {:.2} s",
            r.dx,
            r.error(),
            r.particles,
            r.run.steps,
            r.run.wall_s
        )
    };
    let rows = match base.dim {
        2 => converge::run::<2>(&base, dxs, dt_exponent, &validation, &stop, report)?,
        _ => converge::run::<3>(&base, dxs, dt_exponent, &validation, &stop, report)?,
    };
    std::fs::write(out.join("converge.csv"), converge::csv(&rows))?;
    print!("{}", converge::markdown(&rows));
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
            converge::fitted_order(&rows)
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
    .map_err(anyhow::Error::msg)?;
    println!("plot: {}", png.display());
    println!("table: {}", out.join("converge.csv").display());
    Ok(())
}

/// Progress on stderr: a bar on a terminal, a line every few seconds otherwise.
struct Progress {
    bar: Option<indicatif::ProgressBar>,
    quiet: bool,
    start: Instant,
    last_line: Instant,
}

impl Progress {
    fn new(quiet: bool) -> Self {
        let bar = (!quiet && std::io::stderr().is_terminal()).then(|| {
            let b = indicatif::ProgressBar::new(1000);
            if let Ok(style) = indicatif::ProgressStyle::with_template(
                "{bar:30} {percent:>3}% {msg} [{elapsed_precise} < {eta_precise}]",
            ) {
                b.set_style(style);
            }
            b
        });
        Progress {
            bar,
            quiet,
            start: Instant::now(),
            last_line: Instant::now(),
        }
    }
    fn finish(&self) {
        if let Some(b) = &self.bar {
            b.finish_and_clear();
        }
    }
}

impl Observer for Progress {
    fn frame(&mut self, _: &Frame) -> Result<(), OutputError> {
        Ok(())
    }
    fn step(&mut self, _: f64, _: &serde_json::Value) -> Result<(), OutputError> {
        Ok(())
    }
    fn progress(&mut self, t: f64, dt: f64, t_end: f64, step: u64) {
        if self.quiet {
            return;
        }
        let elapsed = self.start.elapsed().as_secs_f64();
        let rate = step as f64 / elapsed.max(1e-9);
        let msg = format!("t = {t:.4e} / {t_end:.4e} s  dt = {dt:.3e} s  {rate:.1} steps/s");
        if let Some(b) = &self.bar {
            b.set_position((1000.0 * t / t_end).min(1000.0) as u64);
            b.set_message(msg);
        } else if self.last_line.elapsed().as_secs_f64() > 5.0 {
            let eta = elapsed * (t_end - t).max(0.0) / t.max(1e-300);
            eprintln!("{msg}  ETA {eta:.0} s");
            self.last_line = Instant::now();
        }
    }
}

fn load(scene: &Path, set: &[String]) -> Result<Scene> {
    Ok(Scene::load(scene, set)?)
}

fn run(scene_path: &Path, out: Option<PathBuf>, set: &[String], quiet: bool) -> Result<()> {
    let scene = load(scene_path, set)?;
    let name = scene.name.clone().unwrap_or_else(|| "run".into());
    let out = out.unwrap_or_else(|| PathBuf::from(format!("{name}.mcap")));
    let physics = scene.enabled_physics();
    if !quiet {
        if physics.is_empty() {
            eprintln!(
                "scene `{name}`: no physics enabled (no [fluid], [dem] or [thermal] table): particles stay where they are"
            );
        } else {
            eprintln!("scene `{name}`: physics enabled: {}", physics.join(", "));
        }
    }
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        ctrlc::set_handler(move || stop.store(true, Ordering::Relaxed))
            .context("installing the Ctrl-C handler")?;
    }
    let mut progress = Progress::new(quiet);
    let outcome = isph::run::run_to_file(scene, &out, &mut progress, &stop)?;
    progress.finish();
    if !quiet {
        eprintln!(
            "{}: {} steps to t = {:.6e} s in {:.2} s, {} frames -> {}",
            outcome.status.label(),
            outcome.steps,
            outcome.t,
            outcome.wall_s,
            outcome.frames,
            out.display()
        );
    }
    if outcome.removed > 0 {
        eprintln!(
            "warning: {} lone fluid particle(s) left the domain and were removed (diagnostics: removed_particles)",
            outcome.removed
        );
    }
    match outcome.status {
        Status::Completed => Ok(()),
        Status::Interrupted => bail!(
            "interrupted at t = {:.6e} s; {} holds the run up to there",
            outcome.t,
            out.display()
        ),
        Status::Failed(m) => bail!(
            "run stopped: {m}; {} ends with the last good frame",
            out.display()
        ),
    }
}

fn check(scene_path: &Path, set: &[String]) -> Result<()> {
    let scene = load(scene_path, set)?;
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
        "memory estimate: {:.1} MiB (state and neighbour list)",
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

fn info(file: &Path, show_scene: bool) -> Result<()> {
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

fn export(file: &Path, dir: &Path) -> Result<()> {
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

/// A project file: relative to the current directory if it exists there, else to the source tree
/// this binary was built from.
fn project_path(rel: &str) -> PathBuf {
    let here = PathBuf::from(rel);
    if here.exists() {
        here
    } else {
        Path::new(env!("CARGO_MANIFEST_DIR")).join(rel)
    }
}

fn compare(
    scene_path: &Path,
    schemes: &[String],
    dxs: &[f64],
    set: &[String],
    out: &Path,
) -> Result<()> {
    use isph::output::plot::{Scale, Series, Style, line_plot};
    use isph::study::compare;
    let base = load(scene_path, set)?;
    anyhow::ensure!(
        base.fluid.is_some(),
        "scene {} has no [fluid] table: nothing to compare",
        scene_path.display()
    );
    for s in schemes {
        compare::scheme_overrides(s)?;
    }
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let stop = Arc::new(AtomicBool::new(false));
    {
        let stop = stop.clone();
        ctrlc::set_handler(move || stop.store(true, Ordering::Relaxed))
            .context("installing the Ctrl-C handler")?;
    }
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
            eprintln!("{s} at dx = {dx:.4e} m ...");
            let row = match scene.dim {
                2 => compare::run_scheme::<2>(&scene, s, &validation, &stop)?,
                _ => compare::run_scheme::<3>(&scene, s, &validation, &stop)?,
            };
            if let Some(why) = &row.stopped {
                eprintln!("  stopped early: {why}");
            }
            rows.push(row);
        }
    }
    std::fs::write(out.join("compare.csv"), compare::csv(&rows))?;
    print!("{}", compare::markdown(&rows));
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
        .map_err(anyhow::Error::msg)?;
        println!("plot: {}", png.display());
    } else {
        println!("(the scene has no [reference]: no accuracy column, no plot)");
    }
    println!("table: {}", out.join("compare.csv").display());
    Ok(())
}

fn validate(
    case: &str,
    scene: Option<PathBuf>,
    dxs: &[f64],
    set: &[String],
    out: &Path,
) -> Result<()> {
    use isph::output::plot::{Scale, Series, Style, line_plot};
    use isph::study::validate;
    anyhow::ensure!(case == "dam-break", "unknown validation case {case}");
    let scene_path = scene.unwrap_or_else(|| project_path("cases/dam_break_2d.toml"));
    let base = load(&scene_path, set)?;
    let refs = validate::martin_moyce_references(&project_path("validation"))
        .map_err(anyhow::Error::msg)?;
    let dxs: Vec<f64> = if dxs.is_empty() {
        vec![base.dx, base.dx / 2.0, base.dx / 4.0]
    } else {
        dxs.to_vec()
    };
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let stop = AtomicBool::new(false);
    let mut series: Vec<Series> = refs
        .iter()
        .map(|r| Series {
            name: format!("Martin & Moyce 1952 ({})", r.name),
            points: r.points.iter().copied().filter(|p| p.0 <= 3.5).collect(),
            style: Style::Points,
        })
        .collect();
    let mut rows = Vec::new();
    for (k, &dx) in dxs.iter().enumerate() {
        let mut scene = base.clone();
        scene.dx = dx;
        scene.validate()?;
        eprintln!("dam break at dx = {dx:.4e} m ...");
        let run = validate::dam_break(scene, &refs, 3.2, &stop)?;
        let mut csv = String::from("T,Z\n");
        for (t, z) in run.front.iter().filter(|p| p.0 <= 3.0 + 1e-9) {
            csv.push_str(&format!("{t:.6},{z:.6}\n"));
        }
        let name = if k == 0 {
            "front.csv".to_string()
        } else {
            format!("front_dx{dx:.4e}.csv")
        };
        std::fs::write(out.join(&name), &csv)?;
        series.push(Series {
            name: format!(
                "isph dx = {:.3} mm ({} particles)",
                dx * 1e3,
                run.fluid_particles
            ),
            points: run.front.clone(),
            style: Style::Line,
        });
        rows.push((name, run));
    }
    let png = out.join("front.png");
    line_plot(
        &png,
        "Dam break front, n² = 2",
        "T = t (2g/a)^1/2",
        "Z = x_front / a",
        &series,
        Scale::Linear,
    )
    .map_err(anyhow::Error::msg)?;
    println!(
        "| dx [m] | fluid particles | steps | wall [s] | RMS ΔZ (T ≤ 3) vs {} | vs {} | vs the previous dx | file |",
        refs[0].name, refs[1].name
    );
    println!("|---|---|---|---|---|---|---|---|");
    for (k, (name, r)) in rows.iter().enumerate() {
        // The coarser run's front at the finer run's steps (both tracked after every step).
        let successive = if k == 0 {
            "—".to_string()
        } else {
            let (d, _) =
                isph::study::reference::rms_difference(&rows[k - 1].1.front, &r.front, 3.0);
            format!("{d:.3}")
        };
        println!(
            "| {:.4e} | {} | {} | {:.1} | {:.3} ({} pts) | {:.3} ({} pts) | {successive} | {name}{} |",
            r.dx,
            r.fluid_particles,
            r.steps,
            r.wall_s,
            r.rms[0].1,
            r.rms[0].2,
            r.rms[1].1,
            r.rms[1].2,
            r.stopped
                .as_ref()
                .map(|s| format!(" — stopped early: {s}"))
                .unwrap_or_default()
        );
    }
    println!("plot: {}", png.display());
    Ok(())
}

/// `isph validate still-water`: tanks at rest under each scheme, CSV, PNG and a table.
fn still_water(
    scene: Option<PathBuf>,
    schemes: &[String],
    t_end: f64,
    set: &[String],
    out: &Path,
) -> Result<()> {
    use isph::output::plot::{Scale, Series, Style, line_plot};
    use isph::study::still_water::{StillWaterRun, still_water};
    let scenes = match scene {
        Some(s) => vec![s],
        None => vec![
            project_path("cases/tank_2d.toml"),
            project_path("cases/tank_3d.toml"),
        ],
    };
    let schemes = schemes_or_all(schemes);
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let stop = AtomicBool::new(false);
    let mut csv = String::from(
        "scene,scheme,t,kinetic_energy,vmax_over_sqrt_gH,floor_error,wall_gap_over_dx\n",
    );
    let mut series = Vec::new();
    let mut rows: Vec<(String, StillWaterRun)> = Vec::new();
    for path in &scenes {
        for scheme in &schemes {
            let mut overrides = set.to_vec();
            overrides.push(format!("time.t_end={t_end}"));
            overrides.extend(isph::study::compare::scheme_overrides(scheme)?);
            let scene = load(path, &overrides)?;
            let name = scene
                .name
                .clone()
                .unwrap_or_else(|| path.display().to_string());
            eprintln!("still water: {name}, {scheme}, {t_end} s ...");
            let interval = (t_end / 400.0).max(scene.time.output_interval.min(0.05));
            let run = match scene.dim {
                2 => still_water::<2>(scene, interval, &stop)?,
                _ => still_water::<3>(scene, interval, &stop)?,
            };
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
    std::fs::write(out.join("still_water.csv"), &csv)?;
    let png = out.join("still_water.png");
    line_plot(
        &png,
        "Still water: largest speed",
        "t [s]",
        "log10(v_max / (gH)^1/2)",
        &series,
        Scale::Linear,
    )
    .map_err(anyhow::Error::msg)?;
    println!(
        "| scene | scheme | fluid particles | t reached [s] | steps | wall [s] | v_max/√(gH) at end | peak | KE at end [J] | floor error at end | smallest wall gap / Δx |"
    );
    println!("|---|---|---|---|---|---|---|---|---|---|---|");
    for (name, r) in &rows {
        let last = r.last();
        let gap = r
            .samples
            .iter()
            .map(|s| s.wall_gap)
            .fold(f64::INFINITY, f64::min);
        println!(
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
    println!(
        "csv: {}, plot: {}",
        out.join("still_water.csv").display(),
        png.display()
    );
    Ok(())
}

/// The schemes a study runs: the given ones, or all three.
fn schemes_or_all(schemes: &[String]) -> Vec<String> {
    if schemes.is_empty() {
        ["ppe", "homogenise", "wcsph"].map(String::from).to_vec()
    } else {
        schemes.to_vec()
    }
}

/// `isph validate lobovsky`: water levels and wall pressures against Lobovsky et al. 2014.
fn lobovsky(scene: Option<PathBuf>, schemes: &[String], set: &[String], out: &Path) -> Result<()> {
    use isph::output::plot::{Scale, Series, Style, line_plot};
    use isph::study::lobovsky::{
        FIRST_IMPACT_BEFORE, LEVEL_PROBES, PRESSURE_SENSORS, level_rms, lobovsky, peak, references,
    };
    let scene_path = scene.unwrap_or_else(|| project_path("cases/dam_break_lobovsky_2d.toml"));
    let (level_refs, pressure_refs) =
        references(&project_path("validation/lobovsky2014")).map_err(anyhow::Error::msg)?;
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let stop = AtomicBool::new(false);
    let mut runs = Vec::new();
    for scheme in schemes_or_all(schemes) {
        let mut overrides = set.to_vec();
        overrides.extend(isph::study::compare::scheme_overrides(&scheme)?);
        let scene = load(&scene_path, &overrides)?;
        anyhow::ensure!(scene.dim == 2, "the Lobovsky case is 2-D");
        eprintln!("lobovsky: {scheme} ...");
        let run = lobovsky(scene, &stop)?;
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
        std::fs::write(out.join(format!("lobovsky_{tag}.csv")), &csv)?;
        runs.push(run);
    }
    let plot = |file: String,
                title: String,
                y: &str,
                refs: &[isph::study::reference::Reference],
                sims: Vec<(String, Vec<(f64, f64)>)>|
     -> Result<()> {
        let mut series: Vec<Series> = refs
            .iter()
            .map(|r| Series {
                name: format!("Lobovsky et al. 2014 ({})", r.name),
                points: r.points.iter().copied().filter(|p| p.0 <= 8.0).collect(),
                style: Style::Points,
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
        .map_err(anyhow::Error::msg)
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
    print!("| scheme | steps | wall [s] |");
    for m in &level_refs {
        print!(" RMS h/H {} |", m.name);
    }
    for m in &pressure_refs {
        print!(" first peak {} (t*) |", m.name);
    }
    println!();
    println!(
        "|---|---|---|{}",
        "---|".repeat(level_refs.len() + pressure_refs.len())
    );
    let show =
        |p: Option<(f64, f64)>| p.map_or("—".to_string(), |(t, v)| format!("{v:.2} ({t:.2})"));
    print!("| Lobovsky et al. 2014 | | |");
    for _ in &level_refs {
        print!(" |");
    }
    for m in &pressure_refs {
        print!(
            " {} |",
            show(peak(&m.references[0].points, FIRST_IMPACT_BEFORE))
        );
    }
    println!();
    for r in &runs {
        print!("| {} | {} | {:.1} |", r.scheme, r.steps, r.wall_s);
        for (k, m) in level_refs.iter().enumerate() {
            let rms: Vec<String> = m
                .references
                .iter()
                .map(|f| format!("{:.3}", level_rms(&r.levels[k], f, 8.0)))
                .collect();
            print!(" {} |", rms.join(" / "));
        }
        for p in &r.pressures {
            print!(" {} |", show(peak(p, FIRST_IMPACT_BEFORE)));
        }
        println!(
            "{}",
            r.stopped
                .as_ref()
                .map(|s| format!(" stopped early: {s}"))
                .unwrap_or_default()
        );
    }
    println!("files: {}", out.display());
    Ok(())
}

/// `isph validate column-collapse`: the runout series against Lube et al. 2005.
fn column_collapse(
    scene: Option<PathBuf>,
    aspects: &[f64],
    realisations: usize,
    set: &[String],
    out: &Path,
) -> Result<()> {
    use isph::output::plot::{Scale, Series, Style, line_plot};
    use isph::study::collapse;
    let scene_path = scene.unwrap_or_else(|| project_path("cases/column_collapse_2d.toml"));
    let base = load(&scene_path, set)?;
    anyhow::ensure!(base.dim == 2, "the column collapse is a 2-D scene");
    let aspects: Vec<f64> = if aspects.is_empty() {
        vec![0.5, 1.0, 2.0, 4.0, 6.0]
    } else {
        aspects.to_vec()
    };
    std::fs::create_dir_all(out).with_context(|| format!("creating {}", out.display()))?;
    let stop = AtomicBool::new(false);
    anyhow::ensure!(
        (1..=9).contains(&realisations),
        "--realisations must be 1 to 9 (their initial jitters are 0.5 ± 0.1 steps)"
    );
    let mut series_rows = Vec::new();
    for &a in &aspects {
        eprintln!("column collapse at a = {a}, {realisations} realisation(s) ...");
        series_rows.push(collapse::run_realisations(&base, a, realisations, &stop)?);
    }
    let flat: Vec<(usize, collapse::CollapseRow)> = series_rows
        .iter()
        .flat_map(|rs| rs.iter().cloned().enumerate())
        .collect();
    std::fs::write(out.join("collapse.csv"), collapse::csv(&flat))?;
    let a_max = aspects.iter().copied().fold(1.0, f64::max);
    let law = |lo: f64, hi: f64| -> Vec<(f64, f64)> {
        (0..=40)
            .map(|k| lo * (hi / lo).powf(k as f64 / 40.0))
            .filter_map(|a| collapse::lube_runout(a).map(|r| (a, r)))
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
    .map_err(anyhow::Error::msg)?;
    println!(
        "| a | grains | (L_f − L_i)/L_i mean ± s.d. ({realisations} runs) | Lube 2005 | ratio | H_f/L_i | all at rest | wall [s] |"
    );
    println!("|---|---|---|---|---|---|---|---|");
    for rows in &series_rows {
        let r = &rows[0];
        let (mean, sd) = collapse::runout_statistics(rows);
        let lube = collapse::lube_runout(r.aspect);
        println!(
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
    println!(
        "csv: {}, plot: {}",
        out.join("collapse.csv").display(),
        png.display()
    );
    Ok(())
}

fn bench(what: &str, max_exp: u32) -> Result<()> {
    if cfg!(debug_assertions) {
        eprintln!("warning: debug build; benchmark figures need `cargo run --release`");
    }
    if what == "ppe" {
        println!(
            "PPE step on a still-water tank (second step: warm start and symbolic cache filled), {} threads",
            rayon::current_num_threads()
        );
        println!(
            "| dim | solver | unknowns | nnz | neighbours ms | assembly ms | solve ms (of which set-up) | iterations | residual |"
        );
        println!("|---|---|---|---|---|---|---|---|---|");
        let cases: Vec<(usize, usize)> = [(2, 4), (2, 5), (2, 6), (3, 4), (3, 5)]
            .into_iter()
            .filter(|(_, e)| *e <= max_exp)
            .map(|(d, e)| (d, 10usize.pow(e)))
            .collect();
        for (dim, n) in cases {
            for solver in ["cholesky", "pcg-jacobi", "pcg-ic0"] {
                let row = if dim == 2 {
                    isph::bench::ppe_step::<2>(n, solver)
                } else {
                    isph::bench::ppe_step::<3>(n, solver)
                };
                match row {
                    Ok(r) => println!(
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
                        println!("| {dim} | {solver} | ~{n} | — | — | — | failed: {e} | — | — |")
                    }
                }
            }
        }
        return Ok(());
    }
    if what == "dem" {
        println!(
            "DEM steps of a simple-cubic flux bed (d 0.5 mm, six contacts per grain), 3-D, {} threads; up to {} DEM steps per scene step (one neighbour list each)",
            rayon::current_num_threads(),
            isph::dem::MAX_STEPS_PER_LIST
        );
        println!(
            "| grains | list | contacts | DEM steps | ns / grain-step (DEM) | of which forces | candidates | integration | neighbour list ns / grain-step | whole step ns / grain-step | vs kernel list |"
        );
        println!("|---|---|---|---|---|---|---|---|---|---|---|");
        for e in (4..=max_exp).filter(|e| *e <= 6) {
            let n = 10usize.pow(e);
            let steps = if e >= 6 { 2 } else { 4 };
            let mut baseline = None;
            for (kernel_list, list) in [(true, "kernel 2h"), (false, "DEM")] {
                match isph::bench::dem_step(n, steps, kernel_list) {
                    Ok(r) => {
                        let work = (r.grains.max(1) * r.substeps.max(1)) as f64;
                        let per = |s: f64| s * 1e9 / work;
                        let whole = per(r.total_s);
                        let base = *baseline.get_or_insert(whole);
                        println!(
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
                    Err(e) => println!("| ~{n} | {list} | failed: {e} | | | | | | | | |"),
                }
            }
        }
        return Ok(());
    }
    if what == "thermal" {
        println!(
            "thermal step (second step) of a steel block, faces at 1800 K, k(T) table, dt = 100 x forward-Euler limit; {} threads",
            rayon::current_num_threads()
        );
        println!(
            "| dim | solver | particles | terms ms | assembly ms | solve ms | step ms | µs / particle | nonlinear it. | linear it. | vs cholesky |"
        );
        println!("|---|---|---|---|---|---|---|---|---|---|---|");
        let cases: Vec<(usize, usize)> = [(2, 4), (2, 5), (2, 6), (3, 5)]
            .into_iter()
            .filter(|(_, e)| *e <= max_exp)
            .map(|(d, e)| (d, 10usize.pow(e)))
            .collect();
        for (dim, n) in cases {
            let mut baseline = None;
            for solver in ["cholesky", "pcg-jacobi", "pcg-ic0"] {
                let row = if dim == 2 {
                    isph::bench::thermal_step::<2>(n, solver)
                } else {
                    isph::bench::thermal_step::<3>(n, solver)
                };
                match row {
                    Ok(r) => {
                        let base = *baseline.get_or_insert(r.step_s);
                        println!(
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
                    Err(e) => println!(
                        "| {dim} | {solver} | ~{n} | — | — | failed: {e} | — | — | — | — | — |"
                    ),
                }
            }
        }
        return Ok(());
    }
    if what == "dam-break" {
        let path = project_path("cases/dam_break_2d_bench.toml");
        println!(
            "whole run of {} with each solver, {} threads",
            path.display(),
            rayon::current_num_threads()
        );
        println!("| solver | steps | wall s | neighbours s | assembly s | solve s | rest s |");
        println!("|---|---|---|---|---|---|---|");
        for solver in ["cholesky", "pcg-jacobi", "pcg-ic0"] {
            let scene = load(&path, &[format!("fluid.solver={solver}")])?;
            let mut sim = isph::sim::Simulation::<2>::new(scene)?;
            let t0 = Instant::now();
            let mut sums = [0.0f64; 4];
            while sim.t < sim.scene.time.t_end * (1.0 - 1e-12) {
                let r = sim.step_once()?;
                for (s, k) in sums.iter_mut().zip([
                    "wall_neighbours_s",
                    "wall_assembly_s",
                    "wall_solve_s",
                    "wall_rest_s",
                ]) {
                    *s += r[k].as_f64().unwrap_or(0.0);
                }
            }
            println!(
                "| {solver} | {} | {:.2} | {:.2} | {:.2} | {:.2} | {:.2} |",
                sim.step,
                t0.elapsed().as_secs_f64(),
                sums[0],
                sums[1],
                sums[2],
                sums[3]
            );
        }
        return Ok(());
    }
    if what == "neighbours" {
        let sizes: Vec<usize> = (4..=max_exp.max(4)).map(|e| 10usize.pow(e)).collect();
        let mut rows = isph::bench::neighbours::<2>(&sizes, 11_000);
        rows.extend(isph::bench::neighbours::<3>(&sizes, 11_000));
        println!(
            "neighbour search: cell list, h = 1.3 dx (radius 2.6 dx), jittered lattice, {} threads",
            rayon::current_num_threads()
        );
        println!(
            "| dim | particles | neighbours/particle | build ns/particle | traversal ns/particle | total ms | brute force ms | cell list / brute force |"
        );
        println!("|---|---|---|---|---|---|---|---|");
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
            println!(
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
