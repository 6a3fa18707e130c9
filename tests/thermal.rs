//! The implicit thermal solve against analytic solutions: Fourier series, erfc, lumped bodies,
//! Neumann's Stefan solutions; convergence order, energy balance, the extremes (conductivity
//! contrast 1e4, a step 1000 times the explicit limit, Stefan numbers 0.01 and 5) and melting that
//! hands particles to the fluid.

use isph::particles::Kind;
use isph::scene::Scene;
use isph::sim::Simulation;
use isph::study::accuracy::Accuracy;
use isph::study::converge;
use isph::thermal::{STEFAN_BOLTZMANN, ThermalReport, analytic};
use std::path::Path;
use std::sync::atomic::AtomicBool;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn load(file: &str, set: &[&str]) -> Scene {
    let o: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    Scene::load(&root().join(file), &o).unwrap_or_else(|e| panic!("{file}: {e}"))
}

fn parse(text: &str) -> Scene {
    Scene::parse(text, "test", &[]).unwrap_or_else(|e| panic!("{e}"))
}

/// Runs to t_end, returning the thermal module's report of every step.
fn run<const D: usize>(sim: &mut Simulation<D>) -> Vec<ThermalReport> {
    let t_end = sim.scene.time.t_end;
    let mut records = Vec::new();
    while sim.t < t_end * (1.0 - 1e-12) {
        records.push(thermal_report(
            sim.step_once().unwrap_or_else(|e| panic!("{e}")),
        ));
    }
    records
}

/// The thermal part of a step record.
fn thermal_report(record: isph::sim::StepRecord) -> ThermalReport {
    record.thermal.expect("a thermal scene reports its step")
}

fn orders(file: &str, dxs: &[f64]) -> (Vec<converge::ConvergeRow>, f64) {
    let scene = load(file, &[]);
    let stop = AtomicBool::new(false);
    let rows =
        converge::run::<2>(&scene, dxs, 2.0, &root().join("validation"), &stop, |_| {}).unwrap();
    let p = converge::fitted_order(&rows);
    println!("{file}:\n{}", converge::markdown(&rows));
    (rows, p)
}

/// The slab between stepped faces converges at second order in space with dt ∝ dx² (backward
/// Euler, first order in time): the issue asks for at least 1.8. Measured 2.04, 2.01; finest error
/// 5.9e-4 of the 100 K step.
#[test]
fn slab_converges_at_second_order() {
    let (rows, p) = orders("cases/conduction_slab.toml", &[0.01, 0.005, 0.0025]);
    assert!(p >= 1.8, "fitted order {p}");
    for q in converge::pairwise_orders(&rows) {
        assert!(q >= 1.8, "pairwise order {q}");
    }
    assert!(rows[2].error() < 1e-3, "error {}", rows[2].error());
}

/// The semi-infinite body (erfc) and the square plate with four fixed edges (corners by doubly
/// mirrored ghosts) converge at second order too (measured 2.00 and 2.01).
#[test]
fn erfc_and_plate_converge_at_second_order() {
    let (_, p) = orders("cases/conduction_semi_infinite.toml", &[0.004, 0.002]);
    assert!(p >= 1.8, "semi-infinite order {p}");
    let (rows, p) = orders("cases/conduction_plate_2d.toml", &[0.01, 0.005]);
    assert!(p >= 1.8, "plate order {p}");
    assert!(rows[1].error() < 5e-3);
}

/// Pure conduction: every step's energy balance (ΔE against the heat through the mirror faces)
/// closes to 1e-8 relative (measured ≤ 5e-13); no temperature leaves [300, 400] K.
#[test]
fn pure_conduction_energy_balance_closes() {
    let mut sim = Simulation::<2>::new(load("cases/conduction_slab.toml", &[])).unwrap();
    for r in run(&mut sim) {
        let b = r.thermal_energy_balance;
        assert!(b.abs() < 1e-8, "energy balance {b} in {r:?}");
        assert!(r.thermal_t_min >= 300.0 - 1e-9);
        assert!(r.thermal_t_max <= 400.0 + 1e-9);
    }
}

/// A block 0.02 × 0.02 m, insulated except for `faces`, one material; `extra` adds keys to its
/// boundary entry, `power` is the volume source.
fn block(k: f64, dt: f64, t_end: f64, power: f64, boundary: &str) -> Scene {
    parse(&format!(
        r#"
dim = 2
dx = 0.002
[domain]
min = [-0.01, -0.01]
max = [0.03, 0.03]
[time]
t_end = {t_end}
dt = {dt}
output_interval = {t_end}
[[materials]]
name = "m"
density = 1000.0
[[bodies]]
name = "block"
kind = "solid"
material = "m"
shape = {{ type = "box", min = [0.0, 0.0], max = [0.02, 0.02] }}
[thermal]
ambient = 300.0
nonlinear_tolerance = 1e-10
[[thermal.materials]]
material = "m"
conductivity = {k}
specific_heat = 1000.0
[[thermal.bodies]]
body = "block"
initial = 500.0
power = {power}
{boundary}
"#
    ))
}

fn mean_temperature(sim: &Simulation<2>) -> f64 {
    let th = &sim.particles.thermal;
    th.temperature.iter().sum::<f64>() / th.temperature.len() as f64
}

/// Volume source P in an insulated block: ρ c dT/dt = P exactly, T = T0 + P t / (ρ c) (to
/// round-off: the source is constant and the pairs conserve energy).
#[test]
fn volume_source_heats_an_insulated_block_exactly() {
    let mut sim = Simulation::<2>::new(block(10.0, 0.1, 2.0, 1e6, "")).unwrap();
    run(&mut sim);
    let expected = 500.0 + 1e6 * 2.0 / (1000.0 * 1000.0);
    let th = &sim.particles.thermal;
    for &t in &th.temperature {
        assert!((t - expected).abs() < 1e-9, "T {t} vs {expected}");
    }
}

/// A face flux q on x+ only: the stored energy rises by q H t (H = 0.02 m, the exposed column
/// of 10 particles of face area dx each) — to round-off, and nothing is lost elsewhere.
#[test]
fn face_flux_enters_through_the_exposed_column() {
    let b = "[[thermal.boundaries]]\nbody = \"block\"\nfaces = [\"x+\"]\nflux = 5.0e4";
    let mut sim = Simulation::<2>::new(block(10.0, 0.05, 1.0, 0.0, b)).unwrap();
    let e0 = sim.thermal.as_ref().unwrap().stored_energy(&sim.particles);
    let records = run(&mut sim);
    let e1 = sim.thermal.as_ref().unwrap().stored_energy(&sim.particles);
    let expected = 5.0e4 * 0.02 * 1.0;
    assert!(
        ((e1 - e0) / expected - 1.0).abs() < 1e-10,
        "ΔE {} vs q H t {expected}",
        e1 - e0
    );
    for r in records {
        assert!(r.thermal_energy_balance.abs() < 1e-8);
    }
}

/// Newton cooling of a block of very high conductivity (Biot number h L / k = 2e-7, so it stays
/// isothermal to ~1e-5 K) by convection on all four faces: backward Euler gives
/// T_n − T∞ = (T0 − T∞) / (1 + Δt/τ)ⁿ with τ = ρ c V / (h A); checked to 1e-4 K (at k = 1e5,
/// Bi = 2e-4, the block's own gradient made it 2e-3 K), and the run is within 3 % of the exact
/// e^{−t/τ} (Δt/τ = 0.05: backward Euler's first-order lag after 20 steps is 2.4 %).
#[test]
fn convection_cools_a_lumped_block_as_newton() {
    let b = "[[thermal.boundaries]]\nbody = \"block\"\nfaces = [\"x-\", \"x+\", \"y-\", \"y+\"]\nconvection = 1000.0";
    let (rho_c, side, h) = (1e6, 0.02, 1000.0);
    let tau = rho_c * side * side / (h * 4.0 * side);
    let dt = 0.05 * tau;
    let steps = 20;
    let mut sim =
        Simulation::<2>::new(block(1e8, dt, steps as f64 * dt * (1.0 + 1e-12), 0.0, b)).unwrap();
    run(&mut sim);
    let t = mean_temperature(&sim);
    let be = 300.0 + 200.0 / (1.0 + dt / tau).powi(steps);
    let exact = 300.0 + 200.0 * (-(steps as f64) * dt / tau).exp();
    assert!((t - be).abs() < 1e-4, "T {t} vs backward Euler {be}");
    assert!(((t - 300.0) / (exact - 300.0) - 1.0).abs() < 0.03);
}

/// Radiation of the same lumped block, ε = 0.8 to T∞ = 300 K from 500 K: against an RK4
/// integration of ρ c V dT/dt = −ε σ A (T⁴ − T∞⁴) with 1000 sub-steps (independent of the
/// linearisation); backward Euler at Δt = t_end / 400 is within 0.1 K of it (its first-order lag
/// is 0.43 K at t_end / 40).
#[test]
fn radiation_cools_a_lumped_block() {
    let b = "[[thermal.boundaries]]\nbody = \"block\"\nfaces = [\"x-\", \"x+\", \"y-\", \"y+\"]\nemissivity = 0.8";
    let t_end = 200.0;
    let mut sim = Simulation::<2>::new(block(1e8, t_end / 400.0, t_end, 0.0, b)).unwrap();
    let records = run(&mut sim);
    let t = mean_temperature(&sim);
    let rate = |temp: f64| -0.8 * STEFAN_BOLTZMANN * 0.08 * (temp.powi(4) - 300f64.powi(4)) / 400.0;
    let (mut y, n) = (500.0, 1000);
    let hstep = t_end / n as f64;
    for _ in 0..n {
        let k1 = rate(y);
        let k2 = rate(y + 0.5 * hstep * k1);
        let k3 = rate(y + 0.5 * hstep * k2);
        let k4 = rate(y + hstep * k3);
        y += hstep / 6.0 * (k1 + 2.0 * k2 + 2.0 * k3 + k4);
    }
    println!("radiation: T {t:.4} vs RK4 {y:.4}");
    assert!((t - y).abs() < 0.1, "T {t} vs {y}");
    assert!(y < 480.0, "the test must cool noticeably ({y})");
    for r in records {
        assert!(r.thermal_converged, "{r:?}");
        let b = r.thermal_energy_balance;
        assert!(b.abs() < 1e-8, "balance {b}: {r:?}");
    }
}

/// The Neumann roots of `thermal::analytic` against the independent mpmath table in
/// validation/stefan_neumann_lambda_computed.csv (30 digits there), to 1e-9.
#[test]
fn neumann_roots_match_the_reference_table() {
    let text =
        std::fs::read_to_string(root().join("validation/stefan_neumann_lambda_computed.csv"))
            .unwrap();
    let mut n = 0;
    for line in text
        .lines()
        .filter(|l| !l.starts_with('#') && !l.starts_with("case"))
    {
        let f: Vec<&str> = line.split(',').collect();
        let (st_l, st_s, lambda): (f64, f64, f64) = (
            f[1].parse().unwrap(),
            f[2].parse().unwrap(),
            f[4].parse().unwrap(),
        );
        let got = if f[0] == "one_phase" {
            analytic::neumann_one_phase(st_l)
        } else {
            analytic::neumann_two_phase(st_l, st_s, f[3].parse().unwrap())
        };
        assert!((got - lambda).abs() < 1e-9, "{line}: {got}");
        n += 1;
    }
    assert_eq!(n, 13);
}

fn stefan_front(file: &str, set: &[&str]) -> f64 {
    let scene = load(file, set);
    let mut acc = Accuracy::for_scene(&scene, &root().join("validation"))
        .unwrap()
        .unwrap();
    let mut sim = Simulation::<2>::new(scene).unwrap();
    let t_end = sim.scene.time.t_end;
    while sim.t < t_end * (1.0 - 1e-12) {
        let r = thermal_report(sim.step_once().unwrap());
        assert!(r.thermal_converged, "{r:?}");
        acc.observe(&sim);
    }
    let m = acc.measure(&sim);
    println!(
        "{file} {set:?}: {} = {:.3e}; {}",
        m.metric, m.value, m.detail
    );
    m.value
}

/// The melting front (molten volume over the face) within 2 % of 2λ√(α_l t) at every step once it
/// has crossed ten particles: one-phase St = 0.1 (measured 0.16 %) and two-phase St_l 0.5, St_s 0.2
/// (measured 1.2 %), both at dx = 1 mm.
#[test]
fn stefan_fronts_within_two_percent() {
    let e1 = stefan_front("cases/stefan_one_phase.toml", &["dx=0.001", "time.dt=0.1"]);
    assert!(e1 < 0.02, "one-phase {e1}");
    let e2 = stefan_front("cases/stefan_two_phase.toml", &[]);
    assert!(e2 < 0.02, "two-phase {e2}");
}

/// Stefan numbers at the extremes: St = 0.01 (latent heat 100× the sensible heat, λ = 0.0706, a
/// front that crawls: 200 s for 20 spacings) and St = 5 (λ = 1.060, 20 spacings in 1 s).
#[test]
fn stefan_numbers_from_001_to_5() {
    let slow = stefan_front(
        "cases/stefan_one_phase.toml",
        &[
            "dx=0.001",
            "thermal.materials.0.latent_heat=1.0e6",
            "time.t_end=200.0",
            "time.dt=1.0",
        ],
    );
    assert!(slow < 0.02, "St 0.01: {slow}");
    let fast = stefan_front(
        "cases/stefan_one_phase.toml",
        &[
            "dx=0.001",
            "thermal.materials.0.latent_heat=2000.0",
            "time.t_end=1.0",
            "time.dt=0.005",
        ],
    );
    assert!(fast < 0.02, "St 5: {fast}");
}

/// Two bars in series, k = 100 and 0.01 W/(m·K) (contrast 1e4), outer faces at 400 and 300 K,
/// run to steady state (backward Euler with Δt = 1e9 s): the profile falls monotonically, stays
/// within [300, 400], and the flux −k dT/dx measured inside each bar agrees with the series
/// resistance q = ΔT / (L1/k1 + L2/k2) within 3 % (the SPH interface is about one smoothing length
/// wide, O(h/L) = 5 % of a bar at most).
#[test]
fn conductivity_contrast_1e4_keeps_the_flux_continuous() {
    let scene = parse(
        r#"
dim = 2
dx = 0.001
[domain]
min = [-0.005, 0.0]
max = [0.105, 0.008]
periodic = [false, true]
[time]
t_end = 2e9
dt = 1e9
output_interval = 1e9
[[materials]]
name = "good"
density = 1000.0
[[materials]]
name = "poor"
density = 1000.0
[[bodies]]
name = "left"
kind = "solid"
material = "good"
shape = { type = "box", min = [0.0, 0.0], max = [0.05, 0.008] }
[[bodies]]
name = "right"
kind = "solid"
material = "poor"
shape = { type = "box", min = [0.05, 0.0], max = [0.1, 0.008] }
[thermal]
[[thermal.materials]]
material = "good"
conductivity = 100.0
specific_heat = 1000.0
[[thermal.materials]]
material = "poor"
conductivity = 0.01
specific_heat = 1000.0
[[thermal.boundaries]]
body = "left"
faces = ["x-"]
temperature = 400.0
[[thermal.boundaries]]
body = "right"
faces = ["x+"]
temperature = 300.0
"#,
    );
    let mut sim = Simulation::<2>::new(scene).unwrap();
    run(&mut sim);
    let th = &sim.particles.thermal;
    let p = &sim.particles;
    // Column means along x.
    let mut cols: Vec<(f64, f64, usize)> = Vec::new();
    for a in 0..p.len() {
        let x = p.x[a][0];
        match cols.iter_mut().find(|c| (c.0 - x).abs() < 1e-9) {
            Some(c) => {
                c.1 += th.temperature[a];
                c.2 += 1;
            }
            None => cols.push((x, th.temperature[a], 1)),
        }
    }
    let mut cols: Vec<(f64, f64)> = cols.into_iter().map(|c| (c.0, c.1 / c.2 as f64)).collect();
    cols.sort_by(|a, b| a.0.total_cmp(&b.0));
    for w in cols.windows(2) {
        assert!(w[1].1 < w[0].1, "profile not monotone at x = {}", w[1].0);
        assert!(w[0].1 <= 400.0 && w[1].1 >= 300.0);
    }
    let q = 100.0 / (0.05 / 100.0 + 0.05 / 0.01);
    // Slopes from columns a quarter and three quarters into each bar.
    let at = |x: f64| {
        cols.iter()
            .min_by(|a, b| (a.0 - x).abs().total_cmp(&(b.0 - x).abs()))
            .copied()
            .unwrap()
    };
    let slope = |x0: f64, x1: f64| {
        let (a, b) = (at(x0), at(x1));
        (b.1 - a.1) / (b.0 - a.0)
    };
    let q_left = -100.0 * slope(0.0125, 0.0375);
    let q_right = -0.01 * slope(0.0625, 0.0875);
    println!("contrast: q {q:.5}, left {q_left:.5}, right {q_right:.5}");
    assert!((q_left / q - 1.0).abs() < 0.03, "left flux {q_left} vs {q}");
    assert!(
        (q_right / q - 1.0).abs() < 0.03,
        "right flux {q_right} vs {q}"
    );
}

/// Backward Euler at 1000 times the explicit limit Δt_FE = ρ c Δx² / (2 D k) of forward Euler on
/// the 5-point stencil (the SPH stencil's limit is of the same order): the slab's temperatures stay
/// within the initial and boundary values [300, 400] K at every step, and each profile rises
/// monotonically from the centre to the faces.
#[test]
fn thousandfold_explicit_step_stays_monotone() {
    let dx = 0.005;
    let dt_fe = 8000.0 * 500.0 * dx * dx / (2.0 * 2.0 * 50.0);
    let dt = 1000.0 * dt_fe;
    let mut sim = Simulation::<2>::new(load(
        "cases/conduction_slab.toml",
        &[
            &format!("time.dt={dt}"),
            &format!("time.t_end={}", 10.0 * dt),
        ],
    ))
    .unwrap();
    for _ in 0..10 {
        let r = thermal_report(sim.step_once().unwrap());
        assert!(r.thermal_t_min >= 300.0 - 1e-9, "{r:?}");
        assert!(r.thermal_t_max <= 400.0 + 1e-9, "{r:?}");
        let th = &sim.particles.thermal;
        let p = &sim.particles;
        let row: Vec<(f64, f64)> = {
            let mut v: Vec<(f64, f64)> = (0..p.len())
                .filter(|&a| (p.x[a][1] - 0.5 * dx).abs() < 1e-9)
                .map(|a| (p.x[a][0], th.temperature[a]))
                .collect();
            v.sort_by(|a, b| a.0.total_cmp(&b.0));
            v
        };
        for w in row.windows(2) {
            // Falling from the x- face to the centre, rising from the centre to the x+ face.
            let monotone = if w[1].0 < 0.05 {
                w[1].1 <= w[0].1 + 1e-12
            } else {
                w[1].1 >= w[0].1 - 1e-12
            };
            assert!(monotone, "not monotone near x = {}", w[1].0);
        }
    }
}

/// A solid block heated on its right face (cases/melting_block_2d.toml): particles turn fluid as
/// their liquid fraction reaches 1 and flow down and out under gravity, while every particle that
/// has not melted stays exactly where it was.
#[test]
fn melting_block_flows_and_the_rest_stays_put() {
    let mut sim =
        Simulation::<2>::new(load("cases/melting_block_2d.toml", &["time.t_end=0.6"])).unwrap();
    let x0 = sim.particles.x.clone();
    let records = run(&mut sim);
    let p = &sim.particles;
    let th = sim.thermal.as_ref().unwrap();
    let fl = th.liquid_fraction(p);
    let block: Vec<usize> = (0..p.len()).filter(|&a| p.body[a] == 0).collect();
    let molten: Vec<usize> = block
        .iter()
        .copied()
        .filter(|&a| p.kind[a] == Kind::Fluid)
        .collect();
    let solid: Vec<usize> = block
        .iter()
        .copied()
        .filter(|&a| p.kind[a] == Kind::Solid)
        .collect();
    let melted: u64 = records.iter().map(|r| r.thermal_melted as u64).sum();
    let dx = sim.scene.dx;
    let moved = |a: usize| (p.x[a] - x0[a]).norm();
    let mean_drop = molten.iter().map(|&a| x0[a][1] - p.x[a][1]).sum::<f64>() / molten.len() as f64;
    println!(
        "melted {melted}, fluid now {}, solid {}; molten mean displacement {:.2} dx, mean drop {:.2} dx",
        molten.len(),
        solid.len(),
        molten.iter().map(|&a| moved(a)).sum::<f64>() / molten.len() as f64 / dx,
        mean_drop / dx
    );
    assert!(molten.len() >= 40, "only {} molten particles", molten.len());
    assert!(
        mean_drop > 3.0 * dx,
        "the melt did not run down ({mean_drop})"
    );
    for &a in &molten {
        assert!(
            fl[a] > 0.0,
            "a fluid particle with f_l = 0 should have solidified"
        );
    }
    for &a in &solid {
        assert_eq!(moved(a), 0.0, "unmolten particle {a} moved");
        assert!(fl[a] < 1.0);
    }
    // The melt comes from the heated side: every molten particle started in the right half.
    assert!(molten.iter().all(|&a| x0[a][0] > 0.02));
}

/// Crank–Nicolson (θ = ½) is second order in time: with dt ∝ dx (not dx²) the slab still converges
/// at second order (measured 2.03, 2.01; backward Euler at dt ∝ dx would give first).
#[test]
fn crank_nicolson_converges_at_second_order_with_dt_proportional_to_dx() {
    let scene = load("cases/conduction_slab.toml", &["thermal.theta=0.5"]);
    let stop = AtomicBool::new(false);
    let rows = converge::run::<2>(
        &scene,
        &[0.01, 0.005, 0.0025],
        1.0,
        &root().join("validation"),
        &stop,
        |_| {},
    )
    .unwrap();
    println!("{}", converge::markdown(&rows));
    for q in converge::pairwise_orders(&rows) {
        assert!(q >= 1.8, "pairwise order {q}");
    }
}

/// The way back: still melt (f_l = 1 at T_m) in a tank whose floor face is held 50 K below the
/// melting point freezes from the floor up; frozen particles turn solid, at rest, with f_l = 0, and
/// the front stays near the floor (one-phase Stefan depth 2λ√(αt) = 2.9 mm at St 0.5, t = 0.1 s:
/// measured two rows, 40 particles, fully frozen and the third freezing).
#[test]
fn melt_cooled_from_the_floor_solidifies_into_solid_particles() {
    let scene = parse(
        r#"
dim = 2
dx = 0.001
gravity = [0.0, -9.81]
[domain]
min = [-0.005, -0.005]
max = [0.025, 0.03]
[time]
t_end = 0.1
output_interval = 0.1
[[materials]]
name = "melt"
density = 1000.0
viscosity = 0.01
[[materials]]
name = "steel"
density = 1000.0
[[bodies]]
name = "melt"
kind = "fluid"
material = "melt"
shape = { type = "box", min = [0.0, 0.0], max = [0.02, 0.02] }
[[bodies]]
name = "tank"
kind = "wall"
material = "steel"
shape = { type = "container", min = [0.0, 0.0], max = [0.02, 0.025], layers = 3 }
[fluid]
scheme = "ppe"
[thermal]
[[thermal.materials]]
material = "melt"
conductivity = 100.0
specific_heat = 1000.0
melting_point = 300.0
latent_heat = 1.0e5
[[thermal.bodies]]
body = "melt"
initial = 300.0
liquid_fraction = 1.0
[[thermal.boundaries]]
body = "melt"
faces = ["y-"]
temperature = 250.0
"#,
    );
    let mut sim = Simulation::<2>::new(scene).unwrap();
    let records = run(&mut sim);
    let solidified: u64 = records.iter().map(|r| r.thermal_solidified as u64).sum();
    let p = &sim.particles;
    let fl = sim.thermal.as_ref().unwrap().liquid_fraction(p);
    let frozen: Vec<usize> = (0..p.len())
        .filter(|&a| p.body[a] == 0 && p.kind[a] == Kind::Solid)
        .collect();
    let top = frozen.iter().map(|&a| p.x[a][1]).fold(0.0, f64::max);
    println!(
        "solidified {solidified}, solid now {}, highest {top:.4} m",
        frozen.len()
    );
    assert!(frozen.len() >= 40, "only {} frozen", frozen.len());
    assert_eq!(frozen.len() as u64, solidified);
    for &a in &frozen {
        assert_eq!(p.v[a].norm(), 0.0);
        assert_eq!(fl[a], 0.0);
    }
    // The frozen depth, Σ (1 − f_l) V over the melt's width, against the one-phase Neumann
    // solution for solidification: X = 2λ√(αt) with λ = 0.46479 at St = c (T_m − T_w)/L = 0.5
    // (methods.md §4.4), α = k/(ρc) = 1e-4 m²/s: X = 2.940 mm at t = 0.1 s. Bound: half a spacing
    // (0.5 mm, 17 %), the staircase of the enthalpy method at three spacings of depth.
    let depth: f64 = (0..p.len())
        .filter(|&a| p.body[a] == 0)
        .map(|a| (1.0 - fl[a]) * p.mass[a] / 1000.0)
        .sum::<f64>()
        / 0.02;
    let exact = 2.0 * 0.46479 * (1e-4f64 * sim.t).sqrt();
    println!("frozen depth {depth:.5} m against Neumann {exact:.5} m");
    assert!((depth - exact).abs() < 0.5e-3, "depth {depth} vs {exact}");
    assert!(top < exact + 2e-3, "frozen particle at y = {top}");
}
