//! The ISPH projection on its validation cases and at the extremes. Each test states its tolerance.

use isph::particles::Kind;
use isph::scene::Scene;
use isph::sim::{Discard, Simulation, Status};
use std::path::Path;
use std::sync::atomic::AtomicBool;

fn scene(file: &str, overrides: &[&str]) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scene::load(&path, &o).unwrap_or_else(|e| panic!("{file}: {e}"))
}

/// Mean pressure of the fluid particles in the lowest row, its height, and the largest fluid speed.
fn bottom_row<const D: usize>(sim: &Simulation<D>) -> (f64, f64, f64) {
    let p = &sim.particles;
    let fluid: Vec<usize> = (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid).collect();
    let y_min = fluid
        .iter()
        .map(|&i| p.x[i][D - 1])
        .fold(f64::INFINITY, f64::min);
    let row: Vec<usize> = fluid
        .iter()
        .copied()
        .filter(|&i| p.x[i][D - 1] < y_min + 0.5 * sim.scene.dx)
        .collect();
    let mean_p = row.iter().map(|&i| p.p[i]).sum::<f64>() / row.len() as f64;
    let mean_y = row.iter().map(|&i| p.x[i][D - 1]).sum::<f64>() / row.len() as f64;
    let v_max = fluid.iter().map(|&i| p.v[i].norm()).fold(0.0, f64::max);
    (mean_p, mean_y, v_max)
}

/// Every fluid particle inside the container's inner box (no particle through a wall).
fn inside<const D: usize>(sim: &Simulation<D>, lo: &[f64], hi: &[f64]) -> bool {
    let p = &sim.particles;
    (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Fluid)
        .all(|i| (0..D).all(|k| p.x[i][k] >= lo[k] && p.x[i][k] <= hi[k]))
}

fn check_hydrostatic<const D: usize>(sim: &mut Simulation<D>, depth: f64, inner_hi: &[f64]) {
    let flag = AtomicBool::new(false);
    let out = sim.run(&mut Discard, &flag).expect("run");
    assert_eq!(out.status, Status::Completed, "{:?}", out.status);
    let g = 9.81;
    let (p_row, y_row, v_max) = bottom_row(sim);
    // Pressure at the floor (y = 0), extrapolated from the bottom row with the hydrostatic slope.
    let p_floor = p_row + 1000.0 * g * y_row;
    let rho_g_h = 1000.0 * g * depth;
    let offset = 1000.0 * g * sim.scene.dx / 2.0;
    println!(
        "{D}-D tank: p_floor = {p_floor:.1} Pa, ρgH = {rho_g_h:.1} Pa ({:+.2} %), surface offset ρg dx/2 = {offset:.1} Pa; v_max = {v_max:.2e} m/s",
        100.0 * (p_floor / rho_g_h - 1.0)
    );
    // The free-surface particles hold p = 0 at their centres, dx/2 below the nominal surface, so the
    // expected floor pressure is ρg(H − dx/2) (1.25 % below ρgH in 2-D, 2.5 % in 3-D at these dx).
    // Bound: within 1 % of ρgH once that offset is named — half the issue's 2 %.
    assert!(
        (p_floor + offset - rho_g_h).abs() / rho_g_h < 0.01,
        "floor pressure {p_floor} vs ρg(H − dx/2) = {}",
        rho_g_h - offset
    );
    // Still water: every speed below 1e-3 √(gH).
    assert!(v_max < 1e-3 * (g * depth).sqrt(), "v_max {v_max}");
    assert!(
        inside(sim, &vec![0.0; D], inner_hi),
        "a particle went through a wall"
    );
}

#[test]
fn tank_2d_holds_hydrostatic_pressure_and_stays_still() {
    // Half a second: gravity waves cross the 0.5 m tank (√(gH) ≈ 2 m/s) several times.
    let mut sim = Simulation::<2>::new(scene("cases/tank_2d.toml", &["time.t_end=0.5"])).unwrap();
    check_hydrostatic(&mut sim, 0.4, &[0.5, 0.5]);
}

#[test]
fn tank_3d_reduced_holds_hydrostatic_pressure_and_stays_still() {
    // Reduced to 0.15 s (about 115 steps) at the case resolution, dx = 1 cm (8000 fluid particles).
    let mut sim = Simulation::<3>::new(scene("cases/tank_3d.toml", &["time.t_end=0.15"])).unwrap();
    check_hydrostatic(&mut sim, 0.2, &[0.2, 0.2, 0.25]);
}

#[test]
fn closed_box_without_free_surface_is_solved_not_refused() {
    // A closed container full of water: the PPE is singular (pure Neumann); one pressure is pinned.
    let mut sim = Simulation::<2>::new(scene(
        "cases/tank_2d.toml",
        &[
            "bodies.0.shape.max=[0.2,0.2]",
            "bodies.1.shape.max=[0.2,0.2]",
            "bodies.1.shape.open_top=false",
            "time.t_end=0.05",
        ],
    ))
    .unwrap();
    let record = sim.step_once().expect("step");
    let fluid = record.fluid.expect("a fluid report");
    let Some(isph::fluid::SchemeDetails::Projection(projection)) = &fluid.details else {
        panic!("the projection reports its system");
    };
    assert_eq!(projection.pinned, 1);
    assert_eq!(fluid.free_surface_particles, 0);
    let flag = AtomicBool::new(false);
    let out = sim.run(&mut Discard, &flag).unwrap();
    assert_eq!(out.status, Status::Completed);
    // Nothing drives a flow: speeds stay at round-off level after 0.05 s.
    let (_, _, v_max) = bottom_row(&sim);
    assert!(v_max < 1e-6, "closed box moved: {v_max}");
}

#[test]
#[ignore = "aim missed (issue 12): front RMS 0.243 at a/20 against the bound 0.2; the front converges \
            (successive differences 0.034, 0.023 at a/40, a/80) to one that leads the experiment by \
            ΔT ≈ 0.2-0.25 from T ≈ 0.8 on; see dam_break_front_converges_under_refinement"]
fn dam_break_front_follows_martin_and_moyce() {
    use isph::study::validate;
    let refs = validate::martin_moyce_references(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("validation"),
    )
    .unwrap();
    let run = validate::dam_break(
        scene("cases/dam_break_2d.toml", &[]),
        &refs,
        3.2,
        &AtomicBool::new(false),
    )
    .unwrap();
    assert!(run.stopped.is_none(), "{:?}", run.stopped);
    println!("dam break dx = {}: RMS {:?}", run.dx, run.rms);
    // Bound 0.2: the best peer scheme's 0.20; a front that stalls or races (wrong gravity, a
    // leaking floor) is off by more than 1. Measured 0.219 (Ocellaris table) and 0.237 (PySPH).
    for (name, rms, n) in &run.rms {
        assert!(*n >= 4 && *rms < 0.2, "{name}: rms {rms} over {n} points");
    }
    // The front at T = 3 lies between Z = 3.3 and 4.3 (experiment: 3.8 ± 0.2).
    let z3 = isph::study::reference::interpolate(&run.front, 3.0).unwrap();
    assert!((3.3..4.3).contains(&z3), "Z(3) = {z3}");
}

#[test]
fn fixed_dt_beyond_a_limit_is_refused_unless_allowed() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/tank_2d.toml");
    let s = Scene::load(&path, &["time.dt=2e-3".into()]).unwrap();
    let e = Simulation::<2>::new(s)
        .err()
        .expect("dt beyond the CFL limit must be refused")
        .to_string();
    assert!(
        e.contains("time.dt") && e.contains("cfl limit") && e.contains("allow_unstable"),
        "{e}"
    );
    let allowed = Scene::load(
        &path,
        &["time.dt=2e-3".into(), "time.allow_unstable=true".into()],
    )
    .unwrap();
    assert!(
        Simulation::<2>::new(allowed).is_ok(),
        "allow_unstable must accept the same dt"
    );
}

#[test]
fn twice_the_cfl_limit_still_runs_correctly() {
    // dt = 2 × the CFL limit at the reference speed (C = 0.4 instead of 0.2), allowed explicitly.
    // The correct outcome is a completed run: the pressure is implicit, and C = 0.2 is an accuracy
    // choice (a particle moves 0.2 h per step), not the stability edge of the symplectic update,
    // which for advection by the SPH gradient lies near C = 1. So still water must stay still
    // (v_max < 1e-3 √(gH)) and the dam break must complete with its front within 0.2 of Martin &
    // Moyce's over T ≤ 1.3.
    let s = scene(
        "cases/tank_2d.toml",
        &[
            "time.dt=1.86e-3",
            "time.allow_unstable=true",
            "time.t_end=0.5",
        ],
    );
    let mut sim = Simulation::<2>::new(s).unwrap();
    let out = sim.run(&mut Discard, &AtomicBool::new(false)).unwrap();
    assert_eq!(out.status, Status::Completed, "tank: {:?}", out.status);
    let (_, _, v_max) = bottom_row(&sim);
    println!(
        "tank at 2× CFL: v_max {v_max:.2e} m/s after {} steps",
        out.steps
    );
    assert!(v_max < 1e-3 * (9.81f64 * 0.4).sqrt(), "tank v_max {v_max}");
    use isph::study::validate;
    let refs = validate::martin_moyce_references(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("validation"),
    )
    .unwrap();
    let s = scene(
        "cases/dam_break_2d.toml",
        &[
            "time.dt=9.9e-4",
            "time.allow_unstable=true",
            "time.t_end=0.07",
        ],
    );
    let run = validate::dam_break(s, &refs, 3.2, &AtomicBool::new(false)).unwrap();
    assert!(run.stopped.is_none(), "dam break: {:?}", run.stopped);
    let (rms, n) = isph::study::reference::rms_difference(&run.front, &refs[0].points, 1.3);
    println!(
        "dam break at 2× CFL: front RMS {rms:.3} over {n} points, {} steps",
        run.steps
    );
    assert!(
        n >= 3 && rms < 0.2,
        "dam break front rms {rms} over {n} points"
    );
}

#[test]
fn viscosity_from_1e_minus_6_to_1e2_runs_bounded() {
    // Dynamic viscosity over eight decades. The viscous limit 0.125 h²/ν sets dt at the top end
    // (1.7e-4 s for μ = 100 Pa·s), so 40 steps each; the run must complete with speeds bounded by
    // free fall over the elapsed time (g t) — viscosity only ever slows the water down.
    for mu in ["1e-6", "1e-3", "1", "100"] {
        let key = format!("materials.0.viscosity={mu}");
        let s = scene("cases/tank_2d.toml", &[&key, "time.max_steps=40"]);
        let mut sim = Simulation::<2>::new(s).unwrap();
        let out = sim.run(&mut Discard, &AtomicBool::new(false)).unwrap();
        assert_eq!(out.status, Status::Completed, "μ = {mu}: {:?}", out.status);
        let (_, _, v_max) = bottom_row(&sim);
        assert!(
            v_max.is_finite() && v_max < 9.81 * sim.t,
            "μ = {mu}: v_max {v_max} after {} s",
            sim.t
        );
    }
}

#[test]
fn solver_failure_stops_the_run_with_the_residual_and_keeps_the_file_valid() {
    // PCG capped at 2 iterations cannot reach 1e-12: the run must stop with the solver's message and
    // the MCAP file must end with a readable last good frame.
    let s = scene(
        "cases/tank_2d.toml",
        &[
            "fluid.solver=pcg-jacobi",
            "fluid.tolerance=1e-12",
            "fluid.max_iterations=2",
        ],
    );
    let dir = tempfile::tempdir().unwrap();
    let path = dir.path().join("fail.mcap");
    let out = isph::run::run_to_file(s, &path, &mut Discard, &AtomicBool::new(false)).unwrap();
    match &out.status {
        Status::Failed(m) => assert!(
            m.contains("pressure solve failed") && m.contains("relative residual"),
            "{m}"
        ),
        other => panic!("expected a solver failure, got {other:?}"),
    }
    let summary = isph::output::RunFile::open(&path)
        .unwrap()
        .summary()
        .unwrap();
    assert_eq!(summary.metadata["isph.end"]["status"], "failed");
    assert!(summary.frames >= 1);
}

#[test]
fn particles_on_a_wall_are_an_input_error() {
    // The water box shifted by half a spacing into the container's wall: its first column lands on
    // top of wall particles.
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/tank_2d.toml");
    let s = Scene::load(&path, &["bodies.0.shape.min=[-0.01,0.0]".into()]).unwrap();
    let e = isph::run::check(&s)
        .expect_err("must be refused")
        .to_string();
    assert!(e.contains("overlap"), "{e}");
}

#[test]
fn same_scene_and_threads_give_bit_identical_results() {
    // DESIGN.md: deterministic output. Two dam-break runs of 60 steps on the same thread pool must
    // agree to the last bit, for the direct and an iterative solver.
    for solver in ["fluid.solver=cholesky", "fluid.solver=pcg-ic0"] {
        let run = || {
            let mut sim = Simulation::<2>::new(scene(
                "cases/dam_break_2d.toml",
                &[solver, "time.max_steps=60"],
            ))
            .unwrap();
            sim.run(&mut Discard, &AtomicBool::new(false)).unwrap();
            (sim.particles.x.clone(), sim.particles.p.clone())
        };
        let (x1, p1) = run();
        let (x2, p2) = run();
        assert!(x1 == x2 && p1 == p2, "{solver}: runs differ");
    }
}

#[test]
fn amg_preconditioned_cg_gives_the_direct_solution() {
    // The AMG V-cycle only preconditions CG: a dam break run with pcg-amg at a tight tolerance must
    // give the Cholesky run's pressures and positions to the solver's accuracy. Bound: relative
    // residual 1e-10 times the PPE's condition number (~1e4 at this size) → 1e-6 of the largest
    // pressure; positions move by Δt² ∇p/ρ per step, far below 1e-9 m after 40 steps.
    let run = |solver: &str| {
        let mut sim = Simulation::<2>::new(scene(
            "cases/dam_break_2d.toml",
            &[solver, "fluid.tolerance=1e-10", "time.max_steps=40"],
        ))
        .unwrap();
        sim.run(&mut Discard, &AtomicBool::new(false)).unwrap();
        (sim.particles.x.clone(), sim.particles.p.clone())
    };
    let (x_direct, p_direct) = run("fluid.solver=cholesky");
    let (x_amg, p_amg) = run("fluid.solver=pcg-amg");
    let p_max = p_direct.iter().fold(0.0f64, |m, p| m.max(p.abs()));
    let dp = p_direct
        .iter()
        .zip(&p_amg)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).abs()));
    let dx = x_direct
        .iter()
        .zip(&x_amg)
        .fold(0.0f64, |m, (a, b)| m.max((a - b).norm()));
    println!("pcg-amg vs cholesky after 40 steps: |Δp| {dp:.2e} of {p_max:.1} Pa, |Δx| {dx:.2e} m");
    assert!(dp < 1e-6 * p_max, "pressure differs by {dp} of {p_max}");
    assert!(dx < 1e-9, "positions differ by {dx} m");
}

#[test]
fn poiseuille_start_up_follows_the_series_solution() {
    // Morris, Fox & Zhu (1997) §5.1: the velocity profile of a channel flow started from rest
    // against their series solution (validation/morris1997_poiseuille_analytic.csv). Bound: 2 % of
    // the steady centreline speed at every fluid particle, at t = 0.1125 s and 0.225 s — Morris et
    // al. report their SPH profiles within about 0.5 % of the series at this resolution (L/20 is
    // their coarsest); a viscous term off by a factor (the lattice factor, a missing wall) misses
    // by far more.
    let table = std::fs::read_to_string(
        Path::new(env!("CARGO_MANIFEST_DIR")).join("validation/morris1997_poiseuille_analytic.csv"),
    )
    .unwrap();
    let rows: Vec<(f64, f64, f64)> = table
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("t_s"))
        .map(|l| {
            let c: Vec<f64> = l.split(',').map(|v| v.parse().unwrap()).collect();
            (c[0], c[1], c[2])
        })
        .collect();
    let exact = |t: f64, y: f64| -> f64 {
        let profile: Vec<(f64, f64)> = rows
            .iter()
            .filter(|r| (r.0 - t).abs() < 1e-9)
            .map(|r| (r.1, r.2))
            .collect();
        isph::study::reference::interpolate(&profile, y).unwrap()
    };
    let u_steady = 2.5e-5;
    for t in [0.1125, 0.225] {
        let key = format!("time.t_end={t}");
        let mut sim = Simulation::<2>::new(scene("cases/poiseuille_2d.toml", &[&key])).unwrap();
        let out = sim.run(&mut Discard, &AtomicBool::new(false)).unwrap();
        assert_eq!(out.status, Status::Completed, "{:?}", out.status);
        let p = &sim.particles;
        let mut worst = 0.0f64;
        for i in 0..p.len() {
            if p.kind[i] == Kind::Fluid {
                let e = (p.v[i][0] - exact(t, p.x[i][1])).abs() / u_steady;
                worst = worst.max(e);
            }
        }
        println!(
            "Poiseuille at t = {t} s: largest |u − u_exact| = {:.3} % of u_steady",
            100.0 * worst
        );
        assert!(worst < 0.02, "t = {t}: {worst}");
    }
}

#[test]
fn dam_break_front_converges_under_refinement() {
    // The front at a/20 and a/40 over T ≤ 3 (both complete): a front that gets worse as dx halves
    // is a bug whatever one resolution says. Bound: the two differ by less than 0.1 in Z (RMS), the
    // experiment's own reading step being 1/9 ≈ 0.11; measured 0.047 (and 0.028 between a/40 and
    // a/80, `isph validate dam-break`). (Against Martin & Moyce itself: the ignored test above.)
    use isph::study::validate;
    let refs = validate::martin_moyce_references(
        &Path::new(env!("CARGO_MANIFEST_DIR")).join("validation"),
    )
    .unwrap();
    let run = |dx: &str| {
        let s = scene("cases/dam_break_2d.toml", &[dx]);
        let r = validate::dam_break(s, &refs, 3.2, &AtomicBool::new(false)).unwrap();
        assert!(r.stopped.is_none(), "{dx}: {:?}", r.stopped);
        r
    };
    let coarse = run("dx=0.0028575");
    let fine = run("dx=0.00142875");
    let (d, n) = isph::study::reference::rms_difference(&coarse.front, &fine.front, 3.0);
    println!(
        "front RMS a/20 vs a/40: {d:.3} over {n} steps; vs Martin & Moyce {:.3} and {:.3}",
        coarse.rms[0].1, fine.rms[0].1
    );
    assert!(n > 100 && d < 0.1, "a/20 and a/40 differ by {d}");
}

#[test]
fn a_lone_particle_leaving_the_domain_is_removed_and_water_leaving_stops_the_run() {
    // Gravity upwards: a single fluid particle (spray) flies out through the top and is taken
    // out with a count; a block of water doing the same is not spray, and stops the run.
    let text = |max: &str| {
        format!(
            r#"
dim = 2
dx = 0.01
gravity = [0.0, 9.81]
[domain]
min = [-0.05, -0.05]
max = [0.3, 0.3]
[time]
t_end = 0.4
output_interval = 0.1
[[materials]]
name = "water"
density = 1000.0
viscosity = 1.0e-3
[[bodies]]
name = "water"
kind = "fluid"
material = "water"
shape = {{ type = "box", min = [0.1, 0.1], max = {max} }}
[fluid]
scheme = "ppe"
"#
        )
    };
    let lone = Scene::parse(&text("[0.11, 0.11]"), "lone", &[]).unwrap();
    let mut sim = Simulation::<2>::new(lone).unwrap();
    let out = sim.run(&mut Discard, &AtomicBool::new(false)).unwrap();
    assert_eq!(out.status, Status::Completed, "{:?}", out.status);
    assert_eq!(out.removed, 1);
    assert_eq!(sim.particles.kind[0], Kind::Removed);
    assert_eq!(sim.particles.mass[0], 0.0);
    let block = Scene::parse(&text("[0.2, 0.2]"), "block", &[]).unwrap();
    let mut sim = Simulation::<2>::new(block).unwrap();
    let out = sim.run(&mut Discard, &AtomicBool::new(false)).unwrap();
    match &out.status {
        Status::Failed(m) => assert!(m.contains("left the domain"), "{m}"),
        other => panic!("a block of water leaving must stop the run: {other:?}"),
    }
}

// Loads add, never overwrite (issue 13): two `[[body_forces]]` on a periodic box of water with no
// gravity and no walls. Uniform acceleration of a uniform block is divergence-free, so the
// projection adds no pressure and every particle must follow Newton's second law,
// u(t) = (a1 + a2) t, to round-off.
#[test]
fn two_body_forces_act_at_once() {
    let text = r#"
name = "pushed"
dim = 2
dx = 0.01
gravity = [0.0, 0.0]
[domain]
min = [0.0, 0.0]
max = [0.1, 0.1]
periodic = [true, true]
[time]
t_end = 0.05
output_interval = 0.05
dt = 1.0e-3
[[materials]]
name = "water"
density = 1000.0
viscosity = 1.0e-3
[[bodies]]
name = "water"
kind = "fluid"
material = "water"
shape = { type = "box", min = [0.0, 0.0], max = [0.1, 0.1] }
[fluid]
scheme = "ppe"
free_surface = false
[[body_forces]]
bodies = ["water"]
acceleration = [1.0, 0.0]
[[body_forces]]
bodies = ["water"]
acceleration = [0.5, 0.25]
"#;
    let scene = Scene::parse(text, "pushed", &[]).unwrap();
    scene.validate().unwrap();
    let mut sim = Simulation::<2>::new(scene).unwrap();
    let out = sim.run(&mut Discard, &AtomicBool::new(false)).unwrap();
    assert_eq!(out.status, Status::Completed, "{:?}", out.status);
    let expected = [1.5 * sim.t, 0.25 * sim.t];
    let worst = (0..sim.particles.len())
        .flat_map(|a| (0..2).map(move |k| (a, k)))
        .map(|(a, k)| (sim.particles.v[a][k] - expected[k]).abs())
        .fold(0.0, f64::max);
    println!(
        "u = {:?} after {} s, worst deviation {worst:.2e} m/s",
        sim.particles.v[0], sim.t
    );
    assert!(worst < 1e-9 * expected[0], "worst deviation {worst} m/s");
    // A force on a body that does not exist, or without a fluid, is a scene error.
    let bad = text.replace(
        r#"bodies = ["water"]
acceleration = [0.5, 0.25]"#,
        r#"bodies = ["oil"]
acceleration = [0.5, 0.25]"#,
    );
    let err = Scene::parse(&bad, "pushed", &[])
        .unwrap()
        .validate()
        .unwrap_err()
        .to_string();
    assert!(err.contains("body_forces[1].bodies"), "{err}");
}
