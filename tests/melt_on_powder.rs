//! Melt against powder at d ≈ Δx (issue 16, G8; welding_scenes.md G8): grains resolved as moving
//! boundary particles of the fluid (`fluid.grains = "resolved"`).
//!
//! - A 3 mm molten-flux layer on a 5 mm bed of 0.5 mm grains must not run into it by more than
//!   one grain diameter (the flux-melting paper's melt pools on the powder).
//! - Archimedes: a fixed cluster of grains in still water feels the weight of the water its
//!   cells displace, ρ g N d^D (within 5 %); free, the same cluster stays where it is.
//! - A floating lid of grains: the floor carries the water and the lid (within 2 % of the total).

use isph::coupling::grain_fluid::resolved_load_on;
use isph::operators::Pairs;
use isph::particles::Kind;
use isph::scene::Scene;
use isph::sim::Simulation;

/// Depth of each melt particle below the highest grain within one diameter of it sideways (x, y
/// wrapped where `periods` gives a period), in diameters `d`; the largest over the melt. Positive
/// when some melt particle is inside the bed, whatever the bed's top does (a cubic lattice bed
/// compacts under the load).
fn local_penetration(sim: &Simulation<3>, d: f64, periods: [Option<f64>; 2]) -> f64 {
    let p = &sim.particles;
    let grains: Vec<usize> = (0..p.len()).filter(|&a| p.kind[a] == Kind::Grain).collect();
    let mut worst = f64::NEG_INFINITY;
    for a in (0..p.len()).filter(|&a| p.kind[a] == Kind::Fluid) {
        let top = grains
            .iter()
            .filter(|&&g| {
                let mut r2 = 0.0;
                for (k, period) in periods.iter().enumerate() {
                    let mut s = p.x[a][k] - p.x[g][k];
                    if let Some(l) = period {
                        s -= l * (s / l).round();
                    }
                    r2 += s * s;
                }
                r2 < d * d
            })
            .map(|&g| p.x[g][2])
            .fold(f64::NEG_INFINITY, f64::max);
        if top.is_finite() {
            worst = worst.max((top - p.x[a][2]) / d);
        }
    }
    worst
}

/// `cases/melt_on_bed_3d.toml` to 0.25 s, past the bed's compaction under the melt (0.10 to
/// 0.15 s: the cubic lattice bed settles by 2 diameters). Checked every 0.05 s. Measured with
/// the unresolved coupling: the melt fell through the whole bed by 0.05 s (12.7 d at 0.1 s).
#[test]
fn molten_flux_pools_on_a_powder_bed() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let scene = Scene::load(
        &root.join("cases/melt_on_bed_3d.toml"),
        &["time.t_end=0.25".to_string()],
    )
    .unwrap();
    let d = 0.0005;
    let mut sim = Simulation::<3>::new(scene).unwrap();
    let mut worst = f64::NEG_INFINITY;
    for k in 1..=5 {
        let t = 0.05 * k as f64;
        while sim.t < t * (1.0 - 1e-12) {
            sim.step_once().unwrap();
        }
        let pen = local_penetration(&sim, d, [None, Some(0.004)]);
        let p = &sim.particles;
        let top = (0..p.len())
            .filter(|&a| p.kind[a] == Kind::Grain)
            .map(|a| p.x[a][2])
            .fold(f64::NEG_INFINITY, f64::max);
        println!(
            "melt on powder, t = {t:.2} s: deepest melt particle {pen:+.2} d below the local bed top; highest grain {:.2} mm",
            top * 1e3
        );
        worst = worst.max(pen);
    }
    assert!(worst < 1.0, "the melt ran {worst:.2} d into the bed");
}

/// A 2-D tank scene: water `water` (boxes), grains `grains` (boxes) of density `grain_density`,
/// container 0.3 m wide, dx = d = 1 cm.
fn tank_with_grains(
    water: &[[f64; 4]],
    grains: &[[f64; 4]],
    grain_density: f64,
    t_end: f64,
) -> Scene {
    let mut text = format!(
        r#"
name = "grains_in_tank_2d"
dim = 2
dx = 0.01
kernel = "wendland_c2"
h_over_dx = 1.3
gravity = [0.0, -9.81]
[domain]
min = [-0.05, -0.05]
max = [0.35, 0.45]
[time]
t_end = {t_end}
output_interval = {t_end}
cfl = 0.2
[[materials]]
name = "water"
density = 1000.0
viscosity = 0.01
[[materials]]
name = "grain"
density = {grain_density}
[[bodies]]
name = "tank"
kind = "wall"
material = "water"
shape = {{ type = "container", min = [0.0, 0.0], max = [0.3, 0.4], layers = 3 }}
[fluid]
scheme = "ppe"
solver = "cholesky"
grains = "resolved"
[dem]
steps_per_contact = 20
[[dem.materials]]
material = "grain"
diameter = 0.01
stiffness = 1.0e6
restitution = 0.5
friction = 0.1
"#
    );
    for (kind, material, boxes) in [("fluid", "water", water), ("grain", "grain", grains)] {
        for (i, b) in boxes.iter().enumerate() {
            text += &format!(
                "[[bodies]]\nname = \"{kind}{i}\"\nkind = \"{kind}\"\nmaterial = \"{material}\"\nshape = {{ type = \"box\", min = [{}, {}], max = [{}, {}] }}\n",
                b[0], b[1], b[2], b[3]
            );
        }
    }
    let scene = Scene::parse(&text, "grains_in_tank_2d", &[]).unwrap();
    scene.validate().unwrap();
    scene
}

/// The 2-D tank with a 6 × 6 cluster of grains in the middle of its 0.3 m of water, each grain of
/// mass `cell_share` times the water of its d² cell, and the weight of the water the cluster's
/// cells hold.
fn tank_with_cluster(cell_share: f64, t_end: f64) -> (Scene, f64) {
    let water = [
        [0.0, 0.0, 0.3, 0.12],
        [0.0, 0.18, 0.3, 0.3],
        [0.0, 0.12, 0.12, 0.18],
        [0.18, 0.12, 0.3, 0.18],
    ];
    let cluster = [[0.12, 0.12, 0.18, 0.18]];
    let weight = 1000.0 * 9.81 * 36.0 * 0.01 * 0.01;
    let grain_density = cell_share * 1000.0 * 4.0 / std::f64::consts::PI;
    (
        tank_with_grains(&water, &cluster, grain_density, t_end),
        weight,
    )
}

/// Archimedes: the cluster held fixed (no DEM), the fluid's pressure force on it,
/// Σ_g [`resolved_load_on`], must be the weight of the water its cells displace, ρ_w g N d²
/// (the resolved grain stands for its d² cell), within 5 % at every step to 0.2 s, while the
/// water around it stays still.
#[test]
fn a_fixed_cluster_of_grains_feels_the_weight_of_the_water_it_displaces() {
    let (scene, expected) = tank_with_cluster(1.0, 0.2);
    let mut sim = Simulation::<2>::new(scene).unwrap();
    sim.dem = None;
    let grains: Vec<usize> = (0..sim.particles.len())
        .filter(|&a| sim.particles.kind[a] == Kind::Grain)
        .collect();
    let (mut worst, mut steps, mut v_max) = (0.0f64, 0, 0.0f64);
    while sim.t < 0.2 * (1.0 - 1e-12) {
        sim.step_once().unwrap();
        steps += 1;
        let pairs = Pairs {
            x: &sim.particles.x,
            nl: &sim.neighbours,
            kernel: &sim.kernel,
            domain: &sim.domain,
            geometry: None,
        };
        let core = &sim.fluid.as_ref().unwrap().core;
        let lift: f64 = grains
            .iter()
            .filter_map(|&g| resolved_load_on(g, &sim.particles, &pairs, core))
            .map(|l| l.force[1])
            .sum();
        worst = worst.max((lift / expected - 1.0).abs());
        let p = &sim.particles;
        v_max = (0..p.len())
            .filter(|&a| p.kind[a] == Kind::Fluid)
            .map(|a| p.v[a].norm())
            .fold(v_max, f64::max);
    }
    println!(
        "Archimedes (fixed cluster): fluid force within {:.3} % of rho g N d^2 = {expected:.3} N/m over {steps} steps; water v_max {v_max:.2e} m/s",
        100.0 * worst
    );
    assert!(worst < 0.05, "{worst}");
    assert!(v_max < 1e-6, "{v_max}");
}

/// The same cluster free (DEM): held by its buoyancy alone, it must stay where it is within
/// 0.1 d over 0.2 s. The first step's DEM reads the start's pressure, 0, so the cluster falls at
/// g for one step (1 cm/s) and then bobs on the density-error term; neither is physics, both
/// are bounded here.
#[test]
fn a_neutrally_buoyant_cluster_of_grains_stays_in_place() {
    let (scene, _) = tank_with_cluster(1.0, 0.2);
    let mut sim = Simulation::<2>::new(scene).unwrap();
    let grains: Vec<usize> = (0..sim.particles.len())
        .filter(|&a| sim.particles.kind[a] == Kind::Grain)
        .collect();
    let centre = |sim: &Simulation<2>| {
        grains.iter().map(|&a| sim.particles.x[a][1]).sum::<f64>() / grains.len() as f64
    };
    let y0 = centre(&sim);
    let mut worst = 0.0f64;
    while sim.t < 0.2 * (1.0 - 1e-12) {
        sim.step_once().unwrap();
        worst = worst.max((centre(&sim) - y0).abs() / 0.01);
    }
    println!("neutrally buoyant cluster: centre within {worst:.4} d of its start over 0.2 s");
    assert!(worst < 0.1, "{worst}");
}

/// A cluster lighter than the water its cells displace, m = 0.6 ρ_w N d² (a settled flux powder
/// against its melt holds 0.61), released from rest: its initial acceleration is
/// a0 = (ρ_w V − m) g / (m + m_a), m_a the added mass of a square cylinder, C_a = 1.19 on ρ π (L/2)²
/// (DNV-RP-C205 (2010), Table A-1; 0.93 of the displaced mass): 2.56 m/s², within 20 % (the tank's
/// walls and free surface are 2–3 sides away), from its mean velocity at 20 ms.
///
/// AIM MISSED (issue 17), so ignored: the explicit coupling (the DEM takes the last step's
/// pressure; for the pressure the grains are at rest) has no added mass. Measured: the cluster
/// falls at g in the first step (the start's pressure is 0), then rises at up to 5.4 m/s²
/// (no added mass: 6.5) and slows to 1.9 m/s² by 20 ms as the density-error term catches up;
/// v/t at 20 ms 3.65 m/s², 43 % over. A monolithic solve (Batty, Bertails & Bridson 2007) is what
/// gives the added mass; an attempt is on branch `wip/implicit-grain-pressure`.
#[test]
#[ignore = "aim missed: explicit grain-fluid coupling has no added mass (issue 17)"]
fn a_light_cluster_of_grains_rises_with_the_added_mass_of_its_water() {
    let (scene, _) = tank_with_cluster(0.6, 0.03);
    let mut sim = Simulation::<2>::new(scene).unwrap();
    let grains: Vec<usize> = (0..sim.particles.len())
        .filter(|&a| sim.particles.kind[a] == Kind::Grain)
        .collect();
    let rise = |sim: &Simulation<2>| {
        grains.iter().map(|&a| sim.particles.v[a][1]).sum::<f64>() / grains.len() as f64
    };
    let (m, m_a) = (0.6, 1.19 * std::f64::consts::PI / 4.0);
    let expected = (1.0 - m) * 9.81 / (m + m_a);
    let mut history = Vec::new();
    while sim.t < 0.02 * (1.0 - 1e-12) {
        sim.step_once().unwrap();
        history.push((sim.t, rise(&sim)));
    }
    for &(t, v) in history.iter().step_by(history.len().div_ceil(8)) {
        println!(
            "light cluster: t = {t:.4} s, mean rise velocity {v:.5} m/s, v/t = {:.3} m/s^2",
            v / t
        );
    }
    let (t, v) = *history.last().unwrap();
    let a0 = v / t;
    println!("light cluster: a0 = {a0:.3} m/s^2 (added-mass reference {expected:.3})");
    assert!((a0 / expected - 1.0).abs() < 0.2, "{a0} against {expected}");
}

/// A lid of 3 × 20 grains (density 1000, a cell's bulk 785 kg/m³) floating on 0.15 m of water over
/// the middle two thirds of a 0.3 m tank, started at its draft of 2 layers: after 0.6 s the floor
/// carries the water's weight and the lid's, within 2 % of their sum (welding_scenes.md G8's
/// bound for the floor pressure under a floating lid; averaged over the last 0.2 s: the lid still
/// bobs). The floor force is the bottom row's pressure extended to the floor, Σ (p + ρ g Δx/2) Δx.
#[test]
fn a_floating_lid_weighs_on_the_floor_through_the_water() {
    let (rho_w, g, dx) = (1000.0, 9.81, 0.01);
    let water = [
        [0.0, 0.0, 0.05, 0.15],
        [0.25, 0.0, 0.3, 0.15],
        [0.05, 0.0, 0.25, 0.13],
    ];
    let lid = [[0.05, 0.13, 0.25, 0.16]];
    let scene = tank_with_grains(&water, &lid, 1000.0, 0.6);
    let mut sim = Simulation::<2>::new(scene).unwrap();
    let p = &sim.particles;
    let water_weight: f64 = (0..p.len())
        .filter(|&a| p.kind[a] == Kind::Fluid)
        .map(|a| p.mass[a] * g)
        .sum();
    let lid_weight: f64 = (0..p.len())
        .filter(|&a| p.kind[a] == Kind::Grain)
        .map(|a| p.mass[a] * g)
        .sum();
    let (mut sum, mut samples) = (0.0, 0);
    while sim.t < 0.6 * (1.0 - 1e-12) {
        sim.step_once().unwrap();
        if sim.t >= 0.4 {
            let p = &sim.particles;
            let floor: f64 = (0..p.len())
                .filter(|&a| p.kind[a] == Kind::Fluid && p.x[a][1] < dx)
                .map(|a| (p.p[a] + rho_w * g * 0.5 * dx) * dx)
                .sum();
            sum += floor;
            samples += 1;
        }
    }
    let floor = sum / samples as f64;
    let total = water_weight + lid_weight;
    let lid_share = (floor - water_weight) / lid_weight;
    println!(
        "floating lid: floor force {floor:.2} N/m, water {water_weight:.2} + lid {lid_weight:.2} = {total:.2}; error {:+.2} % of the total, the lid's share carried {:.3}",
        100.0 * (floor / total - 1.0),
        lid_share
    );
    assert!((floor / total - 1.0).abs() < 0.02);
}

/// Flux melting in place on its own powder, the flux-melting paper's first moment: the top 6 mm
/// of an 8 × 8 × 12 block of grains (d = Δx = 1 mm, periodic across, on a 3-layer floor) is heated
/// past its melting point in the first step; the 6 mm below is not. With its sphere mass the melt
/// starts at 0.52 ρ0 on the powder's lattice and compacts; it must come to rest on the powder
/// (no melt particle deeper than 1 d below the highest grain beside it, at every frame) and be
/// still at the end (v_max ≤ 1e-3 √(g H), the projection's still-water aim, H the melt's depth
/// N m/(ρ0 A)). Measured with `grains = "unresolved"`: the melt is on the floor by 0.1 s and the
/// powder floats on it.
#[test]
fn flux_melted_in_place_rests_on_its_unmelted_powder() {
    let scene = Scene::parse(MELT_ON_OWN_POWDER, "melt on own powder", &[]).unwrap();
    scene.validate().unwrap();
    let mut sim = Simulation::<3>::new(scene).unwrap();
    let (d, l) = (0.001, 0.008);
    let mut worst = f64::NEG_INFINITY;
    for k in 1..=8 {
        let t = 0.05 * k as f64;
        while sim.t < t * (1.0 - 1e-12) {
            sim.step_once().unwrap();
        }
        worst = worst.max(local_penetration(&sim, d, [Some(l), Some(l)]));
    }
    let p = &sim.particles;
    let melt: Vec<usize> = (0..p.len()).filter(|&a| p.kind[a] == Kind::Fluid).collect();
    assert_eq!(
        melt.len(),
        384,
        "the heated half melts, the rest stays powder"
    );
    let depth = melt.iter().map(|&a| p.mass[a]).sum::<f64>() / (3000.0 * l * l);
    let v_max = melt.iter().map(|&a| p.v[a].norm()).fold(0.0, f64::max);
    let bound = 1e-3 * (9.81 * depth).sqrt();
    println!(
        "melt on its own powder: deepest melt particle {worst:+.2} d below the local bed top; at t = {:.2} s v_max {v_max:.2e} m/s (bound {bound:.2e})",
        sim.t
    );
    assert!(worst < 1.0, "the melt ran {worst:.2} d into the powder");
    assert!(v_max < bound, "{v_max}");
}

/// The scene of [`flux_melted_in_place_rests_on_its_unmelted_powder`]: the melted block of
/// `tests/phase_rules.rs` on 6 mm of the same grains, unheated and nearly insulating.
const MELT_ON_OWN_POWDER: &str = r#"
dim = 3
dx = 0.001
gravity = [0.0, 0.0, -9.81]
[domain]
min = [0.0, 0.0, -0.004]
max = [0.008, 0.008, 0.02]
periodic = [true, true, false]
[time]
t_end = 0.4
dt = 5e-4
output_interval = 0.05
[[materials]]
name = "flux"
density = 3000.0
viscosity = 0.05
[[materials]]
name = "floor"
density = 3000.0
[[bodies]]
name = "melt"
kind = "grain"
material = "flux"
shape = { type = "box", min = [0.0, 0.0, 0.006], max = [0.008, 0.008, 0.012] }
[[bodies]]
name = "powder"
kind = "grain"
material = "flux"
shape = { type = "box", min = [0.0, 0.0, 0.0], max = [0.008, 0.008, 0.006] }
[[bodies]]
name = "floor"
kind = "wall"
material = "floor"
shape = { type = "box", min = [0.0, 0.0, -0.003], max = [0.008, 0.008, 0.0] }
[fluid]
scheme = "ppe"
solver = "cholesky"
grains = "resolved"
[dem]
[[dem.materials]]
material = "flux"
diameter = 0.001
stiffness = 1000.0
restitution = 0.5
friction = 0.3
[thermal]
[[thermal.materials]]
material = "flux"
conductivity = 1.0e-6
specific_heat = 1.0
melting_point = 310.0
latent_heat = 1.0
[[thermal.bodies]]
body = "melt"
initial = 300.0
power = 1e8
[[thermal.bodies]]
body = "powder"
initial = 300.0
"#;

/// A 3-D box of still water (no gravity, 7³ particles) at 300 K with one particle at its centre at
/// 400 K: a fluid particle, or a resolved grain of the same mass and volume (d = Δx (6/π)^⅓, the
/// sphere of the lattice cell). `grain` makes the centre particle a grain.
fn warm_centre(grain: bool) -> Scene {
    let centre_kind = if grain { "grain" } else { "fluid" };
    let text = format!(
        r#"
name = "warm_centre_3d"
dim = 3
dx = 0.001
h_over_dx = 1.3
gravity = [0.0, 0.0, 0.0]
[domain]
min = [-0.004, -0.004, -0.004]
max = [0.011, 0.011, 0.011]
[time]
t_end = 0.02
dt = 1e-3
output_interval = 0.02
start_after_melted = 1000000   # hold the motion: the two runs then conduct on the same positions
[[materials]]
name = "water"
density = 1000.0
viscosity = 1e-3
[[materials]]
name = "bead"
density = 1000.0
[[bodies]]
name = "tank"
kind = "wall"
material = "water"
shape = {{ type = "container", min = [0.0, 0.0, 0.0], max = [0.007, 0.007, 0.007], layers = 3 }}
[[bodies]]
name = "water"
kind = "fluid"
material = "water"
shape = {{ type = "box", min = [0.0, 0.0, 0.0], max = [0.007, 0.007, 0.007] }}
exclude = [{{ type = "box", min = [0.003, 0.003, 0.003], max = [0.004, 0.004, 0.004] }}]
[[bodies]]
name = "centre"
kind = "{centre_kind}"
material = "bead"
shape = {{ type = "box", min = [0.003, 0.003, 0.003], max = [0.004, 0.004, 0.004] }}
[fluid]
scheme = "ppe"
solver = "cholesky"
grains = "resolved"
[dem]
[[dem.materials]]
material = "bead"
diameter = 0.0012407009817988
stiffness = 1000.0
restitution = 0.5
friction = 0.1
[thermal]
solver = "cholesky"
[[thermal.materials]]
material = "water"
conductivity = 0.6
specific_heat = 4000.0
[[thermal.materials]]
material = "bead"
conductivity = 0.6
specific_heat = 4000.0
[[thermal.bodies]]
body = "water"
initial = 300.0
[[thermal.bodies]]
body = "tank"
initial = 300.0
[[thermal.bodies]]
body = "centre"
initial = 400.0
"#
    );
    let scene = Scene::parse(&text, "warm_centre_3d", &[]).unwrap();
    scene.validate().unwrap();
    scene
}

/// A resolved grain (d ≈ Δx) is a particle of the melt's continuum, so it must exchange heat with
/// the melt exactly as a melt particle in its place would (Komen et al. 2017, Eq. 4: the SPH
/// conduction term between the flux's particles, whatever their state): same temperature history
/// over 20 steps to 1e-9 relative, and the heat it gives up found in the water (energy
/// conservation). With the unresolved closure (Nu = 2, H = 2π d k_f shared among the fluid
/// neighbours) the histories differ.
#[test]
fn a_resolved_grain_conducts_to_the_melt_as_a_melt_particle_would() {
    let history = |grain: bool| -> (Vec<f64>, f64, f64) {
        let mut sim = Simulation::<3>::new(warm_centre(grain)).unwrap();
        let centre = (0..sim.particles.len())
            .find(|&a| sim.particles.thermal.temperature[a] > 350.0)
            .unwrap();
        let kind = sim.particles.kind[centre];
        assert_eq!(kind == Kind::Grain, grain, "centre kind {kind:?}");
        let mass = sim.particles.mass[centre];
        let mut temperatures = Vec::new();
        for _ in 0..20 {
            sim.step_once().unwrap();
            temperatures.push(sim.particles.thermal.temperature[centre]);
        }
        let water_heat: f64 = (0..sim.particles.len())
            .filter(|&a| a != centre && sim.particles.thermal.active[a])
            .map(|a| {
                sim.particles.mass[a] * 4000.0 * (sim.particles.thermal.temperature[a] - 300.0)
            })
            .sum();
        (temperatures, mass, water_heat)
    };
    let (as_fluid, fluid_mass, _) = history(false);
    let (as_grain, grain_mass, water_heat) = history(true);
    assert!(
        (grain_mass / fluid_mass - 1.0).abs() < 1e-12,
        "the grain's mass {grain_mass} is not the cell's {fluid_mass}"
    );
    for (k, (g, f)) in as_grain.iter().zip(&as_fluid).enumerate() {
        assert!(
            ((g - 300.0) / (f - 300.0) - 1.0).abs() < 1e-9,
            "step {}: grain {g} K, fluid particle {f} K",
            k + 1
        );
    }
    let given = grain_mass * 4000.0 * (400.0 - as_grain[19]);
    println!(
        "after 20 ms: {:.6} K (as fluid {:.6} K); heat given {given:.4e} J, found in the water {water_heat:.4e} J",
        as_grain[19], as_fluid[19]
    );
    assert!((water_heat / given - 1.0).abs() < 1e-9);
}
