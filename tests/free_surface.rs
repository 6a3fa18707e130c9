//! The free surface on still water: the one-step consistency of the pressure Poisson equation.

use isph::particles::Kind;
use isph::scene::Scene;
use isph::sim::Simulation;
use std::path::Path;

fn scene(file: &str, overrides: &[&str]) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
    let o: Vec<String> = overrides.iter().map(|s| s.to_string()).collect();
    Scene::load(&path, &o).unwrap_or_else(|e| panic!("{file}: {e}"))
}

/// Largest |−∇p/ρ0 + g| over the fluid particles in the first step from rest, read as
/// |u¹ − u⁰|/Δt (u⁰ = 0, so neither viscosity nor shifting acts), and where it is.
fn first_step_acceleration<const D: usize>(sim: &mut Simulation<D>) -> (f64, Vec<f64>) {
    let dt = sim.next_dt();
    sim.advance(dt).expect("step");
    let p = &sim.particles;
    let mut worst = (0.0, vec![]);
    for i in 0..p.len() {
        if p.kind[i] == Kind::Fluid {
            let a = p.v[i].norm() / dt;
            if a > worst.0 {
                worst = (a, p.x[i].iter().copied().collect());
            }
        }
    }
    worst
}

// Bound (issue 12): 1e-3 m/s², 1e-4 g, on every fluid particle, corners included. Still water is
// the exact hydrostatic state p = ρ0 g (H_s − y) with p = 0 on the surface particles; a PPE that
// reproduces it leaves only round-off and the solver's tolerance.

#[test]
fn ppe_balances_gravity_on_still_water_in_2d() {
    let mut sim = Simulation::<2>::new(scene("cases/tank_2d.toml", &[])).unwrap();
    let (a, x) = first_step_acceleration(&mut sim);
    println!("2-D tank: largest |−∇p/ρ0 + g| = {a:.3e} m/s² at {x:?}");
    assert!(a < 1e-3, "{a} m/s² at {x:?}");
}

#[test]
fn ppe_balances_gravity_on_still_water_in_3d() {
    let mut sim =
        Simulation::<3>::new(scene("cases/tank_3d.toml", &["fluid.solver=\"cholesky\""])).unwrap();
    let (a, x) = first_step_acceleration(&mut sim);
    println!("3-D tank: largest |−∇p/ρ0 + g| = {a:.3e} m/s² at {x:?}");
    assert!(a < 1e-3, "{a} m/s² at {x:?}");
}

/// The 2-D tank with its walls of steel (7800 kg/m³) instead of water: a wall bounds the fluid
/// with the fluid's density (its hydrostatic extension, its share of the summation density), so
/// the first step must balance gravity as in the water tank (1e-3 m/s², above) and the water stay
/// still to 0.5 s (v_max ≤ 1e-3 √(gH), the still-water aim). With the wall's own density the
/// step's pressure pushed the water off the walls: the run blew up at t = 5.9 ms.
#[test]
fn ppe_holds_still_water_in_a_tank_of_another_material() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/tank_2d.toml");
    let text = std::fs::read_to_string(path).unwrap();
    let water_walls = "name = \"tank\"\nkind = \"wall\"\nmaterial = \"water\"";
    assert!(text.contains(water_walls));
    let text = text.replace(
        water_walls,
        "name = \"tank\"\nkind = \"wall\"\nmaterial = \"steel\"",
    ) + "\n[[materials]]\nname = \"steel\"\ndensity = 7800.0\n";
    let steel = Scene::parse(&text, "steel tank", &["time.t_end=0.5".to_string()]).unwrap();
    steel.validate().unwrap();
    let mut sim = Simulation::<2>::new(steel).unwrap();
    let (a, x) = first_step_acceleration(&mut sim);
    while sim.t < 0.5 * (1.0 - 1e-12) {
        sim.step_once().unwrap();
    }
    let p = &sim.particles;
    let v_max = (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Fluid)
        .map(|i| p.v[i].norm())
        .fold(0.0, f64::max);
    let bound = 1e-3 * (9.81f64 * 0.4).sqrt();
    println!(
        "steel tank: first step |−∇p/ρ0 + g| = {a:.3e} m/s² at {x:?}; v_max at 0.5 s {v_max:.2e} m/s (bound {bound:.2e})"
    );
    assert!(a < 1e-3, "{a} m/s² at {x:?}");
    assert!(v_max < bound, "{v_max}");
}

/// The 2-D tank halved (0.25 m × 0.2 m of water, 1000 fluid particles at dx = 1 cm) run past the
/// 2.6 s at which still water used to break up, with `scheme`.
fn still_tank(scheme: &str, t_end: f64) -> isph::study::still_water::StillWaterRun {
    let mut o = vec![
        "bodies.0.shape.max=[0.25,0.2]".to_string(),
        "bodies.1.shape.max=[0.25,0.3]".to_string(),
        "domain.max=[0.3,0.4]".to_string(),
        format!("time.t_end={t_end}"),
    ];
    o.extend(isph::study::compare::scheme_overrides(scheme).unwrap());
    let o: Vec<&str> = o.iter().map(String::as_str).collect();
    let flag = std::sync::atomic::AtomicBool::new(false);
    let run =
        isph::study::still_water::still_water::<2>(scene("cases/tank_2d.toml", &o), 0.05, &flag)
            .expect("run");
    let last = run.last();
    let gap = run
        .samples
        .iter()
        .map(|s| s.wall_gap)
        .fold(f64::INFINITY, f64::min);
    println!(
        "{}: t {:.2} s, v_max/√(gH) {:.2e} at the end (peak {:.2e}), floor error {:+.3} %, wall gap {gap:.3} Δx",
        run.scheme,
        last.t,
        last.speed_ratio,
        run.peak_speed_ratio,
        100.0 * last.floor_error
    );
    assert!(run.stopped.is_none(), "{:?}", run.stopped);
    assert!(last.t >= 3.0, "stopped at {}", last.t);
    // Floor pressure within 1 % of ρg(H − Δx/2); no fluid particle within Δx/2 of a wall particle.
    assert!(
        last.floor_error.abs() < 0.01,
        "floor error {}",
        last.floor_error
    );
    assert!(gap > 0.5, "a fluid particle came within {gap} Δx of a wall");
    run
}

// Aims of issue 12 for still water: v_max ≤ 1e-3 √(gH) for the projection, ≤ 5e-3 √(gH) for the
// explicit schemes, floor pressure within 1 % of ρg(H − Δx/2), no particle within Δx/2 of a wall.

#[test]
fn ppe_still_water_stays_still_past_three_seconds() {
    let run = still_tank("ppe", 3.2);
    // At rest throughout, not only at the end.
    assert!(run.peak_speed_ratio < 1e-3, "peak {}", run.peak_speed_ratio);
}

#[test]
#[ignore = "aim missed (issue 12): homogenise stirs still water at 4e-2 √(gH) after 3.2 s (aim \
            5e-3) and its floor pressure is 37 % off. Without side walls (tank_periodic_2d) the noise \
            follows the stopping tolerance (2.7e-4 at 1e-8); with them 1.35e-2 remains at 1e-8. The dry \
            wall above the waterline pushes the top corner particle off the wall (15x its speed at \
            0.02 s without it), but is not what sets the noise (halved tank at 1e-7: 4.4e-2 without, \
            3.4e-2 with). The square start lattice is linearly unstable under the symmetric pressure \
            force: step Jacobian of tank_periodic_2d at rest, 20.6 /s at g and 41.3 /s at 4 g (∝ √g)"]
fn homogenise_still_water_stays_still_past_three_seconds() {
    let run = still_tank("homogenise", 3.2);
    assert!(run.last().speed_ratio < 5e-3, "{}", run.last().speed_ratio);
}

#[test]
#[ignore = "aim missed (issue 12): wcsph stirs the halved tank at 1.6e-2 √(gH) after 3.2 s with the \
            floor 1.6 % off (the full tank: 6.4e-3 √(gH), +0.89 %); aim 5e-3 √(gH), 1 %. Without side \
            walls (tank_periodic_2d) 6.5e-5 at 1 s: the contact line at the walls drives it. The square \
            start lattice is linearly unstable here too (step Jacobian of tank_periodic_2d: 56 /s)"]
fn wcsph_still_water_stays_still_past_three_seconds() {
    let run = still_tank("wcsph", 3.2);
    assert!(run.last().speed_ratio < 5e-3, "{}", run.last().speed_ratio);
}

/// Mean height of the fluid particles that start in the top row, over their rest height, in Δx.
fn top_row_lift(sim: &Simulation<2>, top: &[usize], rest: f64) -> f64 {
    let mean = top.iter().map(|&i| sim.particles.x[i][1]).sum::<f64>() / top.len() as f64;
    (mean - rest) / sim.scene.dx
}

// The cause of the still-water break-up (issue 12), tested directly: the top row lifted off the
// row below is an expansion that incompressible flow does not allow, so the projection must take it
// back. With the density term clamped to compression next to the surface nothing did, a lifted
// row accelerated further up (an eigenvalue 1.009 per step of the linearised step,
// `examples/step_jacobian`), and round-off grew ×18/s until the tank broke up at 15 s. Bound: the
// density term relaxes a volume error by α per step (α = 0.05, Δt ≈ 1 ms: a time scale of 0.02 s),
// so after 0.5 s, 25 of those, less than half the lift may remain — and it must not have grown.
#[test]
fn a_lifted_surface_row_settles_back() {
    let mut sim = Simulation::<2>::new(scene(
        "cases/tank_2d.toml",
        &[
            "bodies.0.shape.max=[0.25,0.2]",
            "bodies.1.shape.max=[0.25,0.3]",
            "domain.max=[0.3,0.4]",
        ],
    ))
    .unwrap();
    let fluid: Vec<usize> = (0..sim.particles.len())
        .filter(|&i| sim.particles.kind[i] == Kind::Fluid)
        .collect();
    let rest = fluid
        .iter()
        .map(|&i| sim.particles.x[i][1])
        .fold(f64::NEG_INFINITY, f64::max);
    let top: Vec<usize> = fluid
        .iter()
        .copied()
        .filter(|&i| (sim.particles.x[i][1] - rest).abs() < 1e-9)
        .collect();
    let lift = 0.05;
    for &i in &top {
        sim.particles.x[i][1] += lift * sim.scene.dx;
    }
    let mut largest = lift;
    while sim.t < 0.5 {
        sim.step_once().expect("step");
        largest = largest.max(top_row_lift(&sim, &top, rest).abs());
    }
    let left = top_row_lift(&sim, &top, rest);
    println!("top row lifted {lift} Δx: {left:+.4} Δx left after 0.5 s (largest {largest:.4} Δx)");
    assert!(left.abs() < 0.5 * lift, "{left} Δx of {lift} Δx left");
    assert!(largest <= lift * 1.01, "the lift grew to {largest} Δx");
}

/// The 3-D blow-up of `homogenise`, tested at its cause: its pressure loop is a relaxed Jacobi
/// iteration, which converges only if ω λ < 2 for the largest eigenvalue λ of K J. With IISPH's
/// ω = 0.5 taken as is and the Wendland kernel at h = 1.3 Δx, λ = 4.2 in 3-D (the lattice bound,
/// checked in `tests/kernels_on_lattice.rs`): the loop hit its cap at the 3rd step of the still
/// tank and the water left the tank at t = 0.023 s. A convergent iteration reaches any tolerance
/// given iterations (its slowest, longest waves shrink by 1 − ω λ_min per iteration), a divergent one
/// none; so with the cap raised to 1000 every step of the still tank's first 0.05 s (about 40
/// steps) must stop on its tolerances, and no particle may be faster than the free-fall speed over
/// one spacing, √(2 g Δx) (0.44 m/s).
#[test]
fn homogenise_loop_converges_on_the_3d_still_tank() {
    use isph::fluid::SchemeDetails;
    let mut sim = Simulation::<3>::new(scene(
        "cases/tank_3d.toml",
        &["fluid.scheme=\"homogenise\"", "fluid.max_iterations=1000"],
    ))
    .unwrap();
    let mut steps = 0;
    while sim.t < 0.05 {
        let record = sim.step_once().expect("step");
        steps += 1;
        let fluid = record.fluid.expect("fluid report");
        let Some(SchemeDetails::Homogenise(loop_report)) = fluid.details else {
            panic!("not a homogenise report");
        };
        assert!(
            loop_report.homogenise_converged,
            "step {steps} at t = {}: loop hit its cap, predicted compression mean {:e}, max {:e}",
            record.t, loop_report.predicted_compression_mean, loop_report.predicted_compression_max
        );
    }
    let p = &sim.particles;
    let v_max = (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Fluid)
        .map(|i| p.v[i].norm())
        .fold(0.0, f64::max);
    println!(
        "3-D tank, homogenise: {steps} steps to t = {:.3} s, v_max {v_max:.3e} m/s",
        sim.t
    );
    let free_fall = (2.0 * 9.81 * sim.scene.dx).sqrt();
    assert!(v_max < free_fall, "v_max {v_max}, bound {free_fall}");
}
