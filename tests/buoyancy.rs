//! Boussinesq buoyancy (issue 16, G9) against the analytic natural convection between two
//! vertical plates at T_h and T_c (Bird, Stewart & Lightfoot, Transport Phenomena, §10.9): in the
//! conduction regime the temperature is linear across the slot and the velocity up the hot side
//! and down the cold side is u(ξ) = ρ g β ΔT b² / (12 μ) (ξ³ − ξ), ξ = y/b from the mid-plane,
//! with no net flow.

use isph::particles::Kind;
use isph::scene::Scene;
use isph::sim::Simulation;

/// The slot: half-width b = 10 mm at Δx = 1 mm, periodic along the vertical x (gravity −x), the
/// mean hydrostatic gradient given as the body force +g (a periodic axis holds no pressure
/// difference); plates at y = 0 (hot) and 2b (cold) as walls, their temperatures as the fluid
/// body's face temperatures at the no-slip planes. ν = 1e-3 m²/s, β ΔT = 0.0122: prefactor
/// 1.0e-3 m/s, peak 3.85e-4 m/s, Re = 4e-3; the slowest start-up mode decays at π² ν / (4 b²)
/// = 24.7 /s, so 0.4 s leaves e^-9.9 of it.
const SLOT: &str = r#"
dim = 2
dx = 0.001
kernel = "wendland_c2"
h_over_dx = 1.3
gravity = [-9.81, 0.0]
[domain]
min = [0.0, -0.004]
max = [0.01, 0.024]
periodic = [true, false]
[time]
t_end = 0.4
output_interval = 0.4
cfl = 0.2
[[materials]]
name = "oil"
density = 1000.0
viscosity = 1.0
thermal_expansion = 1.0e-3
reference_temperature = 300.0
[[materials]]
name = "plate"
density = 1000.0
[[bodies]]
name = "slot"
kind = "fluid"
material = "oil"
shape = { type = "box", min = [0.0, 0.0], max = [0.01, 0.02] }
[[bodies]]
name = "hot"
kind = "wall"
material = "plate"
shape = { type = "box", min = [0.0, -0.003], max = [0.01, 0.0] }
[[bodies]]
name = "cold"
kind = "wall"
material = "plate"
shape = { type = "box", min = [0.0, 0.02], max = [0.01, 0.023] }
[[body_forces]]
bodies = ["slot"]
acceleration = [9.81, 0.0]
[fluid]
scheme = "ppe"
solver = "cholesky"
free_surface = false
[thermal]
solver = "cholesky"
initial = 300.0
[[thermal.materials]]
material = "oil"
conductivity = 1.0e4
specific_heat = 1000.0
[[thermal.boundaries]]
body = "slot"
faces = ["y-"]
temperature = 306.1
[[thermal.boundaries]]
body = "slot"
faces = ["y+"]
temperature = 293.9
"#;

#[test]
fn a_heated_slot_convects_as_the_analytic_cubic() {
    let scene = Scene::parse(SLOT, "slot", &[]).unwrap();
    scene.validate().unwrap();
    let mut sim = Simulation::<2>::new(scene).unwrap();
    while sim.t < 0.4 * (1.0 - 1e-12) {
        sim.step_once().unwrap();
    }
    let (b, prefactor) = (0.01, 1000.0 * 9.81 * 1.0e-3 * 12.2 * 0.01f64.powi(2) / 12.0);
    let fluid: Vec<usize> = (0..sim.particles.len())
        .filter(|&a| sim.particles.kind[a] == Kind::Fluid)
        .collect();
    // Rows by the particles' y (they move along x only, to round-off).
    let mut rows = vec![(0.0, 0.0, 0usize); 20];
    for &a in &fluid {
        let y = sim.particles.x[a][1];
        let row = ((y / 0.001).floor() as usize).min(19);
        rows[row].0 += sim.particles.v[a][0];
        rows[row].1 += y;
        rows[row].2 += 1;
    }
    let peak = prefactor * 2.0 / (3.0 * 3f64.sqrt());
    let (mut worst, mut net, mut measured_peak) = (0.0f64, 0.0, 0.0f64);
    for (u_sum, y_sum, n) in &rows {
        let (u, y) = (u_sum / *n as f64, y_sum / *n as f64);
        let xi = (y - b) / b;
        let exact = prefactor * (xi.powi(3) - xi);
        worst = worst.max((u - exact).abs());
        net += u / 20.0;
        measured_peak = measured_peak.max(u);
        println!("ξ {xi:+.3}: u {u:+.4e} m/s, analytic {exact:+.4e}");
    }
    println!(
        "peak {measured_peak:.4e} vs {peak:.4e} m/s; largest error {:.2} % of the peak; net {:.2e} of it",
        100.0 * worst / peak,
        net / peak
    );
    assert!(
        (measured_peak / peak - 1.0).abs() < 0.03,
        "peak {measured_peak}"
    );
    assert!(worst < 0.03 * peak, "profile error {worst}");
    assert!(net.abs() < 0.03 * peak, "net flow {net}");
}

/// The same slot without expansion (β = 0): the body force that holds the hydrostatic gradient
/// balances gravity at the walls too, and the fluid stays at rest to round-off. With the walls'
/// pressure bound taken from gravity alone (25 Pa over a support along the periodic axis) it slid
/// up its walls at 9e-4 m/s.
#[test]
fn a_slot_without_expansion_stays_at_rest() {
    let text = SLOT.replace("thermal_expansion = 1.0e-3", "thermal_expansion = 0.0");
    let scene = Scene::parse(&text, "still slot", &[]).unwrap();
    let mut sim = Simulation::<2>::new(scene).unwrap();
    while sim.t < 0.1 {
        sim.step_once().unwrap();
    }
    let fastest = sim.particles.v.iter().map(|v| v.norm()).fold(0.0, f64::max);
    println!("still slot after {:.2} s: fastest {fastest:.2e} m/s", sim.t);
    assert!(fastest < 1e-12, "{fastest} m/s");
}
