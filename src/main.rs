//! `isph` command line: parses arguments and calls the library.

mod inspect;

use anyhow::{Context, Result, bail};
use clap::{Parser, Subcommand};
use isph::output::{Frame, OutputError};
use isph::scene::Scene;
use isph::sim::{Observer, Status};
use isph::study;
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
        #[arg(required_unless_present = "restart")]
        scene: Option<PathBuf>,
        /// Continue this run file (finished, interrupted or killed) from its last checkpoint,
        /// with the scene it holds; `--set` may change only time.t_end, time.max_steps and
        /// time.checkpoint_interval. The file is rewritten unless --out names another.
        #[arg(long, value_name = "RUN.mcap", conflicts_with_all = ["scene", "scheme"])]
        restart: Option<PathBuf>,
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
    /// Write a finished copy of a truncated run file (its writer was killed, e.g. by kill -9).
    Repair {
        /// Truncated MCAP run file.
        file: PathBuf,
        /// The finished copy.
        #[arg(long)]
        out: PathBuf,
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
        #[arg(value_parser = ["dam-break", "column-collapse", "still-water", "lobovsky", "extremes"])]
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
    /// The flux-melting paper's probes on a run: slag thickness along the travel (x) in a band
    /// of y, its transverse profile, and the flux bed's height against the first frame (CSV, PNG).
    Slag {
        /// MCAP run file (3-D).
        file: PathBuf,
        /// The frame at or before this time [s] (default: the last).
        #[arg(long)]
        time: Option<f64>,
        /// The flux body (default: the scene's only grain body).
        #[arg(long)]
        body: Option<String>,
        /// Band of y the profiles along x are taken in, y=CENTRE±HALF [m] (or CENTRE+-HALF;
        /// default: the body's middle ± d/2).
        #[arg(long, value_parser = study::slag::parse_band)]
        band: Option<(f64, f64)>,
        /// Bin width [m] (default: the grain diameter).
        #[arg(long)]
        bin: Option<f64>,
        /// x of the transverse profile [m] (default: the middle of the slag).
        #[arg(long)]
        section_x: Option<f64>,
        /// Body whose mean x is the arc; slag is taken behind it (default: the bead's carrier).
        #[arg(long)]
        carrier: Option<String>,
        /// Output directory.
        #[arg(long)]
        out: PathBuf,
    },
    /// Cross-section of a frame: particles near a plane, coloured by temperature band (split at
    /// the melting points) and by body and state (PNG, CSV).
    Section {
        /// MCAP run file.
        file: PathBuf,
        /// The frame at or before this time [s] (default: the last).
        #[arg(long)]
        time: Option<f64>,
        /// The plane, AXIS=VALUE [m], e.g. y=0.0034 (3-D; default: y through the middle).
        #[arg(long, value_parser = study::section::parse_plane)]
        plane: Option<(usize, f64)>,
        /// Half thickness of the slice [m] (default dx/2).
        #[arg(long)]
        half_thickness: Option<f64>,
        /// Output directory.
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
        /// `ppe`: also write each system as Matrix Market files into this directory (the input of
        /// bench/peer/pyamg_ppe.sh).
        #[arg(long)]
        export: Option<PathBuf>,
        /// `dam-break`: the solvers to run after Cholesky, the baseline, comma-separated (default
        /// every solver).
        #[arg(long, value_delimiter = ',')]
        solver: Vec<String>,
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
            restart,
            out,
            mut set,
            scheme,
        } => {
            if let Some(s) = scheme {
                set.extend(isph::study::compare::scheme_overrides(&s)?);
            }
            match (scene, restart) {
                (_, Some(file)) => restart_run(&file, out, &set, cli.quiet),
                (Some(scene), None) => run(&scene, out, &set, cli.quiet),
                (None, None) => bail!("give a scene file or --restart RUN.mcap"),
            }
        }
        Cmd::Check { scene, set } => inspect::check(&scene, &set),
        Cmd::Info { file, scene } => inspect::info(&file, scene),
        Cmd::Repair { file, out } => {
            let s = isph::output::restart::repair(&file, &out)?;
            println!(
                "{}: {} frames and {} steps of {} in a finished file",
                out.display(),
                s.frames,
                s.steps,
                file.display()
            );
            Ok(())
        }
        Cmd::Export { file, vtk } => inspect::export(&file, &vtk),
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
        } => {
            let stop = stop_flag()?;
            let table = match case.as_str() {
                "column-collapse" => {
                    study::collapse::study(scene, &aspect, realisations, &set, &out, &stop, &log)?
                }
                "still-water" => study::still_water::study(
                    scene,
                    &schemes,
                    t_end.unwrap_or(20.0),
                    &set,
                    &out,
                    &stop,
                    &log,
                )?,
                "lobovsky" => study::lobovsky::study(scene, &schemes, &set, &out, &stop, &log)?,
                "extremes" => study::extremes::study(&out, &stop)?.1,
                _ => study::validate::study(&case, scene, &dx, &set, &out, &stop, &log)?,
            };
            print!("{table}");
            Ok(())
        }
        Cmd::Compare {
            scene,
            schemes,
            dx,
            set,
            out,
        } => {
            let base = load(&scene, &set)?;
            let stop = stop_flag()?;
            print!(
                "{}",
                study::compare::study(&base, &schemes, &dx, &out, &stop, &log)?
            );
            Ok(())
        }
        Cmd::Converge {
            scene,
            dx,
            dt_exponent,
            set,
            out,
        } => {
            let base = load(&scene, &set)?;
            let stop = stop_flag()?;
            print!(
                "{}",
                study::converge::study(&base, &dx, dt_exponent, &out, &stop, &log)?
            );
            Ok(())
        }
        Cmd::Slag {
            file,
            time,
            body,
            band,
            bin,
            section_x,
            carrier,
            out,
        } => {
            let opts = study::slag::SlagOptions {
                time,
                body,
                band,
                bin,
                section_x,
                carrier,
            };
            print!("{}", study::slag::study(&file, &opts, &out)?);
            Ok(())
        }
        Cmd::Section {
            file,
            time,
            plane,
            half_thickness,
            out,
        } => {
            let opts = study::section::SectionOptions {
                time,
                plane,
                half_thickness,
            };
            print!("{}", study::section::study(&file, &opts, &out)?);
            Ok(())
        }
        Cmd::Bench {
            what,
            max_exp,
            export,
            solver,
        } => {
            if cfg!(debug_assertions) {
                eprintln!("warning: debug build; benchmark figures need `cargo run --release`");
            }
            if !solver.is_empty() && what != "dam-break" {
                anyhow::bail!("--solver selects the solvers of `isph bench dam-break` only");
            }
            let solvers = if solver.is_empty() {
                isph::linalg::SolverKind::ALL.to_vec()
            } else {
                solver
                    .iter()
                    .map(|name| {
                        isph::linalg::SolverKind::from_name(name)
                            .ok_or_else(|| anyhow::anyhow!("unknown solver `{name}`"))
                    })
                    .collect::<anyhow::Result<Vec<_>>>()?
            };
            isph::bench::tables::table(&what, max_exp, export.as_deref(), &solvers, &mut |line| {
                println!("{line}")
            })?;
            Ok(())
        }
    }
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
    fn step(&mut self, _: f64, _: &isph::sim::StepRecord) -> Result<(), OutputError> {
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

/// A stop flag that SIGINT (Ctrl-C), SIGTERM and SIGHUP set: runs and studies finish cleanly with
/// what they have (ctrlc's `termination` feature adds the last two).
fn stop_flag() -> Result<Arc<AtomicBool>> {
    let stop = Arc::new(AtomicBool::new(false));
    let flag = stop.clone();
    ctrlc::set_handler(move || flag.store(true, Ordering::Relaxed))
        .context("installing the SIGINT/SIGTERM/SIGHUP handler")?;
    Ok(stop)
}

/// Progress lines of a study, on stderr.
fn log(line: &str) {
    eprintln!("{line}");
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
    let stop = stop_flag()?;
    let mut progress = Progress::new(quiet);
    let outcome = isph::run::run_to_file(scene, &out, &mut progress, &stop)?;
    progress.finish();
    report_outcome(outcome, &out, quiet)
}

fn restart_run(file: &Path, out: Option<PathBuf>, set: &[String], quiet: bool) -> Result<()> {
    let out = out.unwrap_or_else(|| file.to_path_buf());
    let stop = stop_flag()?;
    let mut progress = Progress::new(quiet);
    let outcome = isph::run::restart_to_file(file, &out, set, &mut progress, &stop)?;
    progress.finish();
    report_outcome(outcome, &out, quiet)
}

/// Prints how a run ended; an interrupted or failed run is an error of the command.
fn report_outcome(outcome: isph::sim::RunOutcome, out: &Path, quiet: bool) -> Result<()> {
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
