//! Heat sources on selected particles (issue 16, G6), each against a number that does not come
//! from the implementation: the arc power of Komen et al. 2018 (U_arc = 5781.8 W) whatever the
//! particles sharing it, Newton's law for a lumped body under a film, Richardson–Dushman at the
//! reference values of welding_scenes.md, the ion heating I V_i of a 250 A arc, and the isotherm
//! radiation of Komen et al. 2017 received as it is emitted.

use isph::models::ArcCurrentSpec;
use isph::scene::Scene;
use isph::sim::{Simulation, StepRecord};

fn scene(text: &str) -> Scene {
    let scene = Scene::parse(text, "heat sources", &[]).unwrap();
    scene.validate().unwrap();
    scene
}

/// A flux box at Δx = 1 mm around an empty arc space (the weld-pool paper's half-ellipsoid with
/// semi-axes `axes` [mm]) that takes U_arc on its shell.
fn arc_space_scene(axes: [f64; 3]) -> String {
    let semi = format!(
        "[{}, {}, {}]",
        axes[0] * 1e-3,
        axes[1] * 1e-3,
        axes[2] * 1e-3
    );
    format!(
        r#"
dim = 3
dx = 0.001
[domain]
min = [0.0, 0.0, 0.0]
max = [0.02, 0.02, 0.012]
[time]
t_end = 0.003
dt = 1e-3
output_interval = 0.003
[[materials]]
name = "flux"
density = 3230.0
[[bodies]]
name = "flux"
kind = "solid"
material = "flux"
shape = {{ type = "box", min = [0.0, 0.0, 0.0], max = [0.02, 0.02, 0.011] }}
exclude = [{{ type = "half_ellipsoid", centre = [0.01, 0.01, 0.005], semi_axes = {semi}, up = "z+" }}]
[[regions]]
name = "arc_space"
shape = {{ type = "half_ellipsoid", centre = [0.01, 0.01, 0.005], semi_axes = {semi}, up = "z+" }}
[thermal]
solver = "cholesky"
ambient = 300.0
[[thermal.materials]]
material = "flux"
conductivity = 4.0
specific_heat = 1000.0
[[heat_sources]]
name = "arc"
select = "shell"
region = "arc_space"
materials = ["flux"]
power = 5781.8
"#
    )
}

/// Komen et al. 2018, Eq. 5: U_arc = 5781.8 W shared over the N_arc particles on the arc-space
/// surface. Whatever N_arc (two sizes of arc space), the shares sum to U_arc to 1e-12 every step,
/// and the stored enthalpy grows by U_arc Δt (the thermal energy balance to 1e-10).
#[test]
fn the_arc_power_is_shared_without_loss_whatever_the_count() {
    let mut counts = Vec::new();
    for axes in [[4.3, 4.3, 4.5], [3.0, 3.0, 3.0]] {
        let mut sim = Simulation::<3>::new(scene(&arc_space_scene(axes))).unwrap();
        for _ in 0..3 {
            let e0 = sim.thermal.as_ref().unwrap().stored_energy(&sim.particles);
            let r = sim.step_once().unwrap();
            let e1 = sim.thermal.as_ref().unwrap().stored_energy(&sim.particles);
            let shares: f64 = sim.loads.heat.iter().map(|h| h.power).sum();
            let given = sim.loads.heat.iter().filter(|h| h.power > 0.0).count();
            assert!(
                (shares / 5781.8 - 1.0).abs() < 1e-12,
                "Σ P_a {shares} W over {given}"
            );
            assert_eq!(given as f64, r.sources["heat_arc_count"]);
            let th = r.thermal.as_ref().unwrap();
            assert!(th.thermal_energy_balance.abs() < 1e-10, "{th:?}");
            let gained = (e1 - e0) / (5781.8 * r.dt);
            assert!((gained - 1.0).abs() < 1e-10, "ΔE / U Δt = {gained}");
            counts.push(given);
        }
    }
    println!("arc power shared over {counts:?} particles");
    assert!(
        counts[0] != counts[3],
        "the two arc spaces select different counts"
    );
}

/// A 2-D block whose every particle is under a film: the whole block is the region, so each
/// particle relaxes alone and the block stays uniform.
fn film_scene(film: &str) -> String {
    format!(
        r#"
dim = 2
dx = 0.01
[domain]
min = [0.0, 0.0]
max = [0.04, 0.04]
[time]
t_end = 200.0
dt = 5.0
output_interval = 200.0
[[materials]]
name = "slab"
density = 1000.0
[[bodies]]
name = "slab"
kind = "solid"
material = "slab"
shape = {{ type = "box", min = [0.0, 0.0], max = [0.04, 0.04] }}
[[regions]]
name = "all"
shape = {{ type = "box", min = [0.0, 0.0], max = [0.04, 0.04] }}
[thermal]
solver = "cholesky"
theta = 0.5
initial = 300.0
[[thermal.materials]]
material = "slab"
conductivity = 1.0e6
specific_heat = 1000.0
[[heat_sources]]
name = "film"
select = "inside"
region = "all"
film = {film}
"#
    )
}

/// Newton's law for a lumped particle under the film term, m c dT/dt = h S (T_ref − T), S = Δx in
/// 2-D: T = T_ref − (T_ref − T0) e^{−t/τ}, τ = ρ c Δx / h, within 1e-3 of T_ref − T0 after 2 τ
/// (Crank–Nicolson at Δt = τ/20 lags e^{−t/τ} by 5.6e-5 of it there). With the gas-gap form, a particle
/// of k_a → ∞ leaves only the gas layer, h → k_g/δ (0.5 W/(m K) over 0.1 mm: 5000 W/(m² K)).
#[test]
fn a_lumped_particle_under_a_film_relaxes_as_newton() {
    for (film, h) in [
        ("{ coefficient = 100.0, temperature = 1000.0 }", 100.0),
        (
            "{ gas_conductivity = 0.5, gap = 1.0e-4, temperature = 1000.0 }",
            5000.0,
        ),
    ] {
        let mut text = film_scene(film);
        let tau = 1000.0 * 1000.0 * 0.01 / h;
        text = text
            .replace("t_end = 200.0", &format!("t_end = {}", 2.0 * tau))
            .replace("dt = 5.0", &format!("dt = {}", tau / 20.0))
            .replace(
                "output_interval = 200.0",
                &format!("output_interval = {}", 2.0 * tau),
            );
        let mut sim = Simulation::<2>::new(scene(&text)).unwrap();
        let mut last: Option<StepRecord> = None;
        while sim.t < 2.0 * tau * (1.0 - 1e-12) {
            last = Some(sim.step_once().unwrap());
        }
        let t = &sim.particles.thermal.temperature;
        let exact = 1000.0 - 700.0 * (-sim.t / tau).exp();
        let worst = t.iter().map(|v| (v - exact).abs()).fold(0.0, f64::max) / 700.0;
        println!(
            "film h = {h}: T {:.4} vs {exact:.4}, error {worst:.2e} of T_ref − T0",
            t[0]
        );
        assert!(worst < 1e-3, "error {worst}");
        let r = last.unwrap();
        assert!(r.thermal.unwrap().thermal_energy_balance.abs() < 1e-10);
    }
}

/// Richardson–Dushman, j_e = A_R T² exp(−eφ/(k_B T)), at φ = 4.5 eV, A_R = 1.2e6 A/(m² K²), against
/// the values of welding_scenes.md (G6, test 3: 21.97, 2.98e5, 4.87e6 A/m²) to their 3–4 digits;
/// the electron current is capped at the arc's: all of a small current as electrons cools by j φ.
#[test]
fn thermionic_emission_follows_richardson_dushman() {
    let arc = ArcCurrentSpec {
        current: 250.0,
        sigma: 1.5e-3,
        work_function: 4.5,
        ionisation_potential: 14.01,
        richardson: 1.2e6,
    };
    for (t, j) in [(2000.0, 21.97), (3000.0, 2.98e5), (3500.0, 4.87e6)] {
        let je = arc.thermionic(t);
        println!("T {t} K: j_e {je:.4e} A/m² (reference {j:.3e})");
        assert!((je / j - 1.0).abs() < 2e-3, "{je} vs {j}");
    }
    assert_eq!(arc.heat_flux(1.0, 3500.0), -4.5);
    assert_eq!(arc.heat_flux(1e7, 300.0), 1e7 * 14.01);
}

/// Komen et al. 2018, Eq. 6 on a cold plate (j_e ≈ 0): the current, normalised so that Σ j_a S_a
/// = I over the footprint, heats the plate by I V_i = 250 A × 14.01 V = 3502.5 W to 1e-10, and
/// only particles of the top layer under the arc space take it.
#[test]
fn the_ion_heating_of_the_arc_current_is_i_times_v_i() {
    let text = r#"
dim = 3
dx = 0.0005
[domain]
min = [0.0, 0.0, 0.0]
max = [0.012, 0.012, 0.008]
[time]
t_end = 0.001
dt = 1e-3
output_interval = 0.001
[[materials]]
name = "steel"
density = 7800.0
[[bodies]]
name = "plate"
kind = "solid"
material = "steel"
shape = { type = "box", min = [0.0, 0.0, 0.0], max = [0.012, 0.012, 0.003] }
[[regions]]
name = "arc_space"
shape = { type = "half_ellipsoid", centre = [0.006, 0.006, 0.003], semi_axes = [0.0043, 0.0043, 0.0045], up = "z+" }
[thermal]
solver = "cholesky"
initial = 300.0
[[thermal.materials]]
material = "steel"
conductivity = 30.0
specific_heat = 700.0
[[heat_sources]]
name = "arc_metal"
select = "exposed"
region = "arc_space"
materials = ["steel"]
arc_current = { current = 250.0, sigma = 0.0015, work_function = 4.5, ionisation_potential = 14.01, richardson = 1.2e6 }
"#;
    let mut sim = Simulation::<3>::new(scene(text)).unwrap();
    let r = sim.step_once().unwrap();
    let power = r.sources["heat_arc_metal_power"];
    let count = r.sources["heat_arc_metal_count"] as usize;
    println!("ion heating {power:.10} W over {count} footprint particles (I V_i = 3502.5 W)");
    assert!((power / 3502.5 - 1.0).abs() < 1e-10, "{power} W");
    let heated: Vec<usize> = (0..sim.particles.len())
        .filter(|&a| sim.loads.heat.get(a).is_some_and(|h| h.power != 0.0))
        .collect();
    assert_eq!(heated.len(), count);
    // The footprint: the top layer (z = 2.75 mm) within the arc space's radius and a spacing.
    let x0 = sim.scene.bodies[0].name.clone();
    assert_eq!(x0, "plate");
    for &a in &heated {
        let x = sim.particles.x[a];
        let r = ((x[0] - 0.006).powi(2) + (x[1] - 0.006).powi(2)).sqrt();
        assert!((x[2] - 0.00275).abs() < 1e-9, "particle at z {}", x[2]);
        assert!(r <= 0.0043 + 0.0005 + 1e-9, "particle at r {r}");
    }
    assert!(count > 200, "{count} footprint particles");
}

/// A hot column (above the 2500 K isotherm) in a cold block: the N_a column particles emit P₁ =
/// 1.50 W each (Komen et al. 2017, Eq. 4 with the grain sphere's volume), and the particles
/// touching it receive N_a P₁ between them to 1e-12 each step. As a reservoir the column gives
/// without cooling (the thermal energy balance to 1e-10); as ordinary particles they lose what
/// the receivers gain, so the sources sum to zero.
#[test]
fn isotherm_radiation_is_received_as_it_is_emitted() {
    for fixed in [true, false] {
        let text = format!(
            r#"
dim = 2
dx = 0.001
[domain]
min = [0.0, 0.0]
max = [0.02, 0.02]
[time]
t_end = 0.004
dt = 1e-3
output_interval = 0.004
[[materials]]
name = "flux"
density = 3230.0
[[materials]]
name = "arc"
density = 3230.0
[[bodies]]
name = "flux"
kind = "solid"
material = "flux"
shape = {{ type = "box", min = [0.0, 0.0], max = [0.02, 0.02] }}
exclude = [{{ type = "box", min = [0.009, 0.01], max = [0.011, 0.02] }}]
[[bodies]]
name = "arc"
kind = "solid"
material = "arc"
shape = {{ type = "box", min = [0.009, 0.01], max = [0.011, 0.02] }}
[thermal]
solver = "cholesky"
initial = 300.0
[[thermal.materials]]
material = "flux"
conductivity = 4.0
specific_heat = 1000.0
[[thermal.materials]]
material = "arc"
conductivity = 2.4
specific_heat = 1000.0
[[thermal.bodies]]
body = "arc"
initial = 5000.0
fixed = {fixed}
[[heat_sources]]
name = "arc_radiation"
select = "isotherm"
materials = ["flux"]
isotherm = {{ temperature = 2500.0, emitted = 1.5 }}
"#
        );
        let mut sim = Simulation::<2>::new(scene(&text)).unwrap();
        for _ in 0..4 {
            let r = sim.step_once().unwrap();
            let emitters = (0..sim.particles.len())
                .filter(|&a| sim.particles.material[a] == 1)
                .count();
            let heat = &sim.loads.heat;
            let received: f64 = (0..heat.len())
                .filter(|&a| sim.particles.material[a] == 0)
                .map(|a| heat[a].power)
                .sum();
            let all: f64 = heat.iter().map(|h| h.power).sum();
            let emitted = 1.5 * emitters as f64;
            assert_eq!(emitters, 20, "a 2 × 10 column");
            assert!(
                (received / emitted - 1.0).abs() < 1e-12,
                "{received} W of {emitted}"
            );
            assert_eq!(r.sources["heat_arc_radiation_power"], emitted);
            assert_eq!(r.sources["heat_arc_radiation_emitters"], 20.0, "N_a");
            if fixed {
                let b = r.thermal.as_ref().unwrap().thermal_energy_balance;
                assert!(b.abs() < 1e-10, "balance {b}");
            } else {
                assert!(all.abs() < 1e-12 * emitted, "sources sum to {all} W");
            }
        }
    }
}
