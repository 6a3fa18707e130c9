//! The weld-bead rule (issue 15, G10 bead; Komen et al. 2017, l.49): behind a travelling wire the
//! plate's footprint columns rise by the bead height, ahead of it nothing moves, and the powder on
//! top is pushed up, not passed through.

use isph::particles::Kind;
use isph::scene::Scene;
use isph::sim::Simulation;

/// A 12 × 4 × 1.5 mm plate (Δx 0.5 mm) in a box of walls, under two layers of flux grains (d 0.5 mm, the papers'
/// k 100 N/m); its footprint columns |y − 2 mm| < 0.75 mm for 1 < x < 11 mm, through the whole
/// thickness, are the bead body. A wire travels at 40 mm/s in +x above the powder from x = 1 mm;
/// lag 2 mm, height 1 mm, duration 25 ms.
const BEAD_SCENE: &str = r#"
dim = 3
dx = 0.0005
gravity = [0.0, 0.0, -9.81]
[domain]
min = [-0.001, -0.001, -0.001]
max = [0.013, 0.005, 0.006]
[time]
t_end = 0.25
dt = 5e-4
output_interval = 0.05
[[materials]]
name = "flux"
density = 3230.0
[[materials]]
name = "steel"
density = 7800.0
[[bodies]]
name = "plate"
kind = "wall"
material = "steel"
shape = { type = "box", min = [0.0, 0.0, 0.0], max = [0.012, 0.004, 0.0015] }
exclude = [{ type = "box", min = [0.001, 0.00125, 0.0], max = [0.011, 0.00275, 0.0015] }]
[[bodies]]
name = "bead"
kind = "driven"
material = "steel"
motion = { velocity = [0.0, 0.0, 0.0] }
shape = { type = "box", min = [0.001, 0.00125, 0.0], max = [0.011, 0.00275, 0.0015] }
[[bodies]]
name = "powder"
kind = "grain"
material = "flux"
shape = { type = "box", min = [0.0, 0.0, 0.0015], max = [0.012, 0.004, 0.0025] }
[[bodies]]
name = "box"
kind = "wall"
material = "flux"
shape = { type = "container", min = [0.0, 0.0, 0.0], max = [0.012, 0.004, 0.004], layers = 1 }
[[bodies]]
name = "wire"
kind = "driven"
material = "steel"
motion = { velocity = [0.04, 0.0, 0.0] }
shape = { type = "cylinder", base = [0.001, 0.002, 0.003], axis = [0.0, 0.0, 1.0], radius = 0.00075, length = 0.0015 }
[bead]
body = "bead"
carrier = "wire"
height = 0.001
lag = 0.002
duration = 0.025
[dem]
steps_per_contact = 20
[[dem.materials]]
material = "flux"
diameter = 0.0005
stiffness = 100.0
restitution = 0.5
friction = 0.1
"#;

/// After 0.25 s the wire's axis is at x = 11 mm: a column at x started rising at
/// t = (x + lag − 1 mm)/U and is done 25 ms later, so every bead particle with x ≤ 8 mm has risen
/// by exactly the height (its top layer at the plate's top + 1.0 mm, to round-off), the
/// particles with x > 9 mm are where they started, bit for bit, and those between are on their
/// way at height/duration (within one step's rise). No grain overlaps a bead particle by more than 5 % of d at any step
/// (the moving-partner bound of the wire test in tests/driven.rs).
#[test]
fn the_bead_rises_behind_the_wire_and_lifts_the_powder() {
    let scene = Scene::parse(BEAD_SCENE, "bead", &[]).unwrap();
    scene.validate().unwrap();
    let mut sim = Simulation::<3>::new(scene).unwrap();
    let p = &sim.particles;
    let bead: Vec<usize> = (0..p.len()).filter(|&i| p.body[i] == 1).collect();
    let grains: Vec<usize> = (0..p.len()).filter(|&i| p.kind[i] == Kind::Grain).collect();
    assert_eq!(bead.len(), 20 * 3 * 3);
    let start: Vec<_> = bead.iter().map(|&i| p.x[i]).collect();
    let plate_top = 0.0015;
    let reach = 0.25e-3 + 0.25e-3;
    let mut worst = 0.0f64;
    let mut last = None;
    while sim.t < 0.25 * (1.0 - 1e-12) {
        last = Some(sim.step_once().unwrap());
        let p = &sim.particles;
        for &g in &grains {
            for &b in &bead {
                worst = worst.max((reach - (p.x[g] - p.x[b]).norm()) / 0.5e-3);
            }
        }
    }
    let p = &sim.particles;
    let (mut done, mut still, mut rising) = (0, 0, 0);
    let mut top = f64::NEG_INFINITY;
    for (k, &i) in bead.iter().enumerate() {
        let (x0, x) = (start[k], p.x[i]);
        assert_eq!(
            [x[0], x[1]],
            [x0[0], x0[1]],
            "a bead particle moved sideways"
        );
        let rise = x[2] - x0[2];
        if x0[0] <= 0.008 {
            assert!(
                (rise - 0.001).abs() < 1e-12,
                "column at x = {} rose {rise}",
                x0[0]
            );
            top = top.max(x[2] + 0.25e-3);
            done += 1;
        } else if x0[0] > 0.009 {
            assert_eq!(x, x0, "a bead particle ahead of the lag moved");
            still += 1;
        } else {
            let t_start = (x0[0] + 0.002 - 0.001) / 0.04;
            let expected = 0.001 * ((sim.t - t_start) / 0.025).clamp(0.0, 1.0);
            // The rule acts from the first step that starts with the axis past the lag, so the
            // rise may lag the continuous one by up to one step's worth, rate × Δt.
            assert!(
                (rise - expected).abs() <= 0.001 / 0.025 * 5e-4 + 1e-12,
                "column at x = {} rose {rise}, {expected} expected",
                x0[0]
            );
            rising += 1;
        }
    }
    let record = last.unwrap();
    println!(
        "bead at t = {:.3} s: {done} risen, {rising} rising, {still} still; top {:.4e} m \
         (plate top + 1 mm = {:.4e}); worst grain overlap {:.2} % of d; record {:?} / {:?}",
        sim.t,
        top,
        plate_top + 0.001,
        worst * 100.0,
        record.bead_started,
        record.bead_complete
    );
    assert!(done > 0 && still > 0 && rising > 0);
    assert!((top - (plate_top + 0.001)).abs() < 1e-12);
    assert_eq!(record.bead_complete, Some(done));
    assert!(
        worst < 0.05,
        "a grain overlapped the bead by {:.2} % of d",
        worst * 100.0
    );
}

/// A bead that names a moving body, or a carrier that does not travel, is refused by key.
#[test]
fn bad_bead_tables_name_their_key() {
    for (set, key) in [
        ("bodies.1.motion.velocity=[0.0, 0.0, 0.01]", "bead.body"),
        ("bodies.4.motion.velocity=[0.0, 0.0, -0.1]", "bead.carrier"),
        ("bead.carrier=\"plate\"", "bead.carrier"),
        ("bead.duration=0.0", "bead.duration"),
        ("bead.lag=-1.0", "bead.lag"),
    ] {
        let scene = Scene::parse(BEAD_SCENE, "bad bead", &[set.to_string()]).unwrap();
        let err = scene.validate().unwrap_err().to_string();
        assert!(err.contains(key), "{set}: {err}");
    }
}
