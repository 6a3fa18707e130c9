//! `thermal.interval`: the heat sources and the implicit solve on every k-th scene step, over the
//! time since the last (welding_scenes.md G15). What a user needs of it: that it is exactly a
//! θ-step of k scene steps (so its time error is the known one of that step, no worse), that
//! energy stays conserved while the particles move between solves, and that a restart in the
//! middle of an interval goes on as the run would have.

use isph::scene::Scene;
use isph::sim::{Simulation, StepRecord};
use std::path::Path;

fn load(file: &str, set: &[&str]) -> Scene {
    let o: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    Scene::load(&Path::new(env!("CARGO_MANIFEST_DIR")).join(file), &o)
        .unwrap_or_else(|e| panic!("{file}: {e}"))
}

/// Runs to t_end, returning every step's record.
fn run<const D: usize>(sim: &mut Simulation<D>) -> Vec<StepRecord> {
    let t_end = sim.scene.time.t_end;
    let mut records = Vec::new();
    while sim.t < t_end * (1.0 - 1e-12) {
        records.push(sim.step_once().unwrap_or_else(|e| panic!("{e}")));
    }
    records
}

/// Σ m h over the particles ([`isph::thermal::Thermal::stored_energy`]), not the per-solve
/// figures of the module's report.
fn stored_heat<const D: usize>(sim: &Simulation<D>) -> f64 {
    sim.thermal
        .as_ref()
        .expect("a thermal scene")
        .stored_energy(&sim.particles)
}

/// The slab of `cases/conduction_slab.toml` (faces stepped 300 → 400 K, 40 s) with scene steps of
/// 0.5 s and `thermal.interval = 4` must end where the same slab with steps of 2 s ends, particle
/// by particle to 1e-9 K (round-off of the summed step lengths), after the same 20 solves: so its
/// error against the Fourier series is that of the 2-s step, whatever the scene step.
#[test]
fn an_interval_of_k_steps_is_one_solve_of_their_length() {
    let mut fine = Simulation::<2>::new(load(
        "cases/conduction_slab.toml",
        &["time.dt=0.5", "thermal.interval=4"],
    ))
    .unwrap();
    let mut coarse =
        Simulation::<2>::new(load("cases/conduction_slab.toml", &["time.dt=2.0"])).unwrap();
    let solves = |records: &[StepRecord]| records.iter().filter(|r| r.thermal.is_some()).count();
    let (rf, rc) = (run(&mut fine), run(&mut coarse));
    assert_eq!((rf.len(), solves(&rf)), (80, 20));
    assert_eq!((rc.len(), solves(&rc)), (20, 20));
    let (tf, tc) = (
        &fine.particles.thermal.temperature,
        &coarse.particles.thermal.temperature,
    );
    let worst = (0..tf.len())
        .filter(|&a| fine.particles.thermal.active[a])
        .map(|a| (tf[a] - tc[a]).abs())
        .fold(0.0, f64::max);
    let t_mean = |t: &[f64]| {
        let active: Vec<f64> = (0..t.len())
            .filter(|&a| fine.particles.thermal.active[a])
            .map(|a| t[a])
            .collect();
        active.iter().sum::<f64>() / active.len() as f64
    };
    println!(
        "slab, interval 4 of 0.5 s against steps of 2 s: largest difference {worst:.3e} K; mean T {:.6} K and {:.6} K",
        t_mean(tf),
        t_mean(tc)
    );
    assert!(worst < 1e-9, "{worst} K");
}

/// The melting block of `cases/melting_block_2d.toml` (heated on its right face, the melt runs
/// down; adaptive steps) with `thermal.interval = 4`: every solve closes its energy balance to
/// 1e-10 of its scale, and over the run the heat that crossed the boundaries equals the change of
/// Σ m h summed over the particles, to 1e-9 of the heat that came in, while the particles that
/// melted moved between the solves.
#[test]
fn a_melting_block_solved_every_fourth_step_conserves_its_heat() {
    let mut sim = Simulation::<2>::new(load(
        "cases/melting_block_2d.toml",
        &["time.t_end=0.4", "thermal.interval=4"],
    ))
    .unwrap();
    let before = stored_heat(&sim);
    let records = run(&mut sim);
    let reports: Vec<_> = records.iter().filter_map(|r| r.thermal.as_ref()).collect();
    let (mut net, mut heat_in, mut worst) = (0.0, 0.0, 0.0f64);
    for r in &reports {
        net += r.thermal_heat_in - r.thermal_heat_out;
        heat_in += r.thermal_heat_in;
        worst = worst.max(r.thermal_energy_balance.abs());
    }
    let stored = stored_heat(&sim) - before;
    let molten = reports.last().map_or(0, |r| r.thermal_molten_once);
    println!(
        "melting block, interval 4: {} steps, {} solves, {molten} molten; worst balance {worst:.2e}; heat in {heat_in:.4e} J/m, net {net:.6e}, Σ m h change {stored:.6e} (rel. {:.2e})",
        records.len(),
        reports.len(),
        (stored - net).abs() / heat_in
    );
    // Every fourth step and the last.
    assert_eq!(reports.len(), records.len().div_ceil(4));
    assert!(molten > 0, "nothing melted");
    assert!(worst < 1e-10, "worst balance {worst}");
    assert!(
        (stored - net).abs() < 1e-9 * heat_in,
        "{stored} against {net}"
    );
}

/// A checkpoint written in the middle of an interval (after 6 scene steps of the 0.5-s slab with
/// `thermal.interval = 4`: two steps into the second interval) and restored into a fresh run must
/// go on to the same temperatures as the run it came from, bit for bit.
#[test]
fn a_restart_in_the_middle_of_an_interval_goes_on_as_the_run() {
    let scene = || {
        load(
            "cases/conduction_slab.toml",
            &["time.dt=0.5", "thermal.interval=4"],
        )
    };
    let mut whole = Simulation::<2>::new(scene()).unwrap();
    for _ in 0..6 {
        whole.step_once().unwrap();
    }
    let checkpoint = whole.checkpoint(0.0);
    let mut resumed = Simulation::<2>::new(scene()).unwrap();
    resumed.restore(&checkpoint).unwrap();
    for _ in 0..6 {
        let (a, b) = (whole.step_once().unwrap(), resumed.step_once().unwrap());
        assert_eq!(
            a.thermal.is_some(),
            b.thermal.is_some(),
            "solve steps differ"
        );
    }
    assert_eq!(
        whole.particles.thermal.temperature,
        resumed.particles.thermal.temperature
    );
}

/// An interval of 0 steps is refused, naming the key.
#[test]
fn an_interval_of_zero_is_refused() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/conduction_slab.toml");
    let err =
        Scene::load(&path, &["thermal.interval=0".to_string()]).expect_err("interval 0 accepted");
    assert!(err.to_string().contains("thermal.interval"), "{err}");
}

/// The step that ends the run solves whatever the count: the slab at 0.5-s steps with
/// `interval = 4` to 5 s (10 steps) solves at steps 4, 8 and 10, so its end state holds the heat
/// of the whole 5 s; and it equals the slab solved at steps of 2, 2 and 1 s, to 1e-9 K.
#[test]
fn the_last_step_of_a_run_always_solves() {
    let mut sim = Simulation::<2>::new(load(
        "cases/conduction_slab.toml",
        &["time.dt=0.5", "thermal.interval=4", "time.t_end=5.0"],
    ))
    .unwrap();
    let records = run(&mut sim);
    let solved: Vec<usize> = (0..records.len())
        .filter(|&i| records[i].thermal.is_some())
        .map(|i| i + 1)
        .collect();
    assert_eq!(solved, vec![4, 8, 10]);
    let mut steps =
        Simulation::<2>::new(load("cases/conduction_slab.toml", &["time.t_end=5.0"])).unwrap();
    for dt in [2.0, 2.0, 1.0] {
        steps.advance(dt).unwrap();
    }
    let (a, b) = (
        &sim.particles.thermal.temperature,
        &steps.particles.thermal.temperature,
    );
    let worst = (0..a.len())
        .filter(|&i| sim.particles.thermal.active[i])
        .map(|i| (a[i] - b[i]).abs())
        .fold(0.0, f64::max);
    println!(
        "slab to 5 s, interval 4: solves at steps {solved:?}; against 2 + 2 + 1 s: {worst:.3e} K"
    );
    assert!(worst < 1e-9, "{worst} K");
}
