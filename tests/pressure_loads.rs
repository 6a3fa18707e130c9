//! Pressure loads (issue 16, G7): the arc pressure of Komen et al. 2018, Eq. 8 (3500 Pa on the
//! grains on the arc-space surface, along r̂ from the centre of the heat source) on a free grain,
//! and a uniform pressure on the free surface of still water, which the floor must carry.

use isph::particles::Kind;
use isph::scene::Scene;
use isph::sim::Simulation;

fn scene(text: &str) -> Scene {
    let scene = Scene::parse(text, "pressure loads", &[]).unwrap();
    scene.validate().unwrap();
    scene
}

/// A single 0.5 mm flux grain (3230 kg/m³) at zero gravity just outside a ball around the arc
/// centre: after one step it moves at P S / m Δt along r̂, S = π d²/4 and m = ρ π d³/6, i.e.
/// a = 1.5 P / (ρ d) = 3251 m/s² (331 g), to round-off. A grain further out is not pushed.
#[test]
fn a_grain_on_the_arc_shell_accelerates_at_p_s_over_m() {
    let text = r#"
dim = 3
dx = 0.0005
[domain]
min = [0.0, 0.0, 0.0]
max = [0.01, 0.01, 0.01]
[time]
t_end = 1e-5
dt = 1e-6
output_interval = 1e-5
[[materials]]
name = "flux"
density = 3230.0
[[bodies]]
name = "near"
kind = "grain"
material = "flux"
shape = { type = "box", min = [0.0065, 0.0055, 0.0050], max = [0.0070, 0.0060, 0.0055] }
[[bodies]]
name = "far"
kind = "grain"
material = "flux"
shape = { type = "box", min = [0.0010, 0.0010, 0.0010], max = [0.0015, 0.0015, 0.0015] }
[[regions]]
name = "arc_space"
shape = { type = "ball", centre = [0.005, 0.005, 0.005], radius = 0.0015 }
[[pressure_loads]]
name = "arc"
select = "shell"
region = "arc_space"
materials = ["flux"]
pressure = 3500.0
[dem]
steps_per_contact = 50
[[dem.materials]]
material = "flux"
diameter = 0.0005
stiffness = 100.0
restitution = 0.5
friction = 0.1
"#;
    let mut sim = Simulation::<3>::new(scene(text)).unwrap();
    let x0 = sim.particles.x.clone();
    let r = sim.step_once().unwrap();
    let dt = r.dt;
    let centre = isph::particles::Vector::<3>::new(0.005, 0.005, 0.005);
    let (near, far) = (0, 1);
    let r_hat = (x0[near] - centre).normalize();
    let d: f64 = 0.0005;
    let expected = 1.5 * 3500.0 / (3230.0 * d);
    let v = sim.particles.v[near];
    println!(
        "grain on the shell: |a| = {:.4} m/s² (1.5 P/(ρ d) = {expected:.4}), along r̂ to {:.1e}",
        v.norm() / dt,
        (v.normalize() - r_hat).norm()
    );
    assert!((v.norm() / dt / expected - 1.0).abs() < 1e-9);
    assert!((v.normalize() - r_hat).norm() < 1e-12);
    assert_eq!(sim.particles.v[far].norm(), 0.0);
    assert_eq!(r.sources["pressure_arc_count"], 1.0);
    let force = 3500.0 * std::f64::consts::PI * d * d / 4.0;
    assert!((r.sources["pressure_arc_force"] / force - 1.0).abs() < 1e-12);
    assert_eq!(sim.particles.kind[near], Kind::Grain);
}

/// Still water 0.1 m deep, periodic along x (no contact lines), Δx = 5 mm, with a uniform P =
/// 500 Pa on its free surface (the arc's pressure on a pool, on the
/// exposed particles of the top row, the value of the projection's Dirichlet surface rows): the
/// floor carries it, p_floor = ρ g (H − Δx/2) + P (the hydrostatic reference of the still-water
/// checks plus P, by the vertical force balance) within 1 %, and the water stays at rest (as a
/// force P S on the top row instead, the row fell at 50 m/s² and the tank broke up in 0.1 s).
#[test]
fn a_pressurised_tank_carries_the_pressure_to_its_floor() {
    let text = r#"
dim = 2
dx = 0.005
kernel = "wendland_c2"
h_over_dx = 1.3
gravity = [0.0, -9.81]
[domain]
min = [0.0, -0.02]
max = [0.1, 0.3]
periodic = [true, false]
[time]
t_end = 1.0
output_interval = 1.0
cfl = 0.2
[[materials]]
name = "water"
density = 1000.0
viscosity = 1.0e-3
[[bodies]]
name = "water"
kind = "fluid"
material = "water"
shape = { type = "box", min = [0.0, 0.0], max = [0.1, 0.1] }
[[bodies]]
name = "floor"
kind = "wall"
material = "water"
shape = { type = "box", min = [0.0, -0.015], max = [0.1, 0.0] }
[[regions]]
name = "above"
shape = { type = "box", min = [-1.0, 0.09], max = [1.0, 0.2] }
[[pressure_loads]]
name = "arc"
select = "exposed"
region = "above"
materials = ["water"]
pressure = 500.0
direction = "into_surface"
[fluid]
scheme = "ppe"
solver = "cholesky"
"#;
    let mut sim = Simulation::<2>::new(scene(text)).unwrap();
    let mut pushed = 0.0;
    while sim.t < 1.0 * (1.0 - 1e-12) {
        let r = sim.step_once().unwrap();
        pushed = r.sources["pressure_arc_count"];
    }
    let p = &sim.particles;
    let bottom: Vec<usize> = (0..p.len())
        .filter(|&a| p.kind[a] == Kind::Fluid && p.x[a][1] < 0.005)
        .collect();
    // The still-water checks' floor pressure: the lowest row's mean extrapolated to the floor along
    // the hydrostatic slope (`study::accuracy`).
    let n = bottom.len() as f64;
    let row_p = bottom.iter().map(|&a| p.p[a]).sum::<f64>() / n;
    let row_y = bottom.iter().map(|&a| p.x[a][1]).sum::<f64>() / n;
    let floor = row_p + 1000.0 * 9.81 * row_y;
    let expected = 1000.0 * 9.81 * (0.1 - 0.0025) + 500.0;
    let fastest = p.v.iter().map(|v| v.norm()).fold(0.0, f64::max);
    println!(
        "pressurised tank: floor {floor:.2} Pa vs {expected:.2} ({:+.3} %), {pushed} surface particles pushed, fastest {fastest:.2e} m/s",
        100.0 * (floor / expected - 1.0)
    );
    assert_eq!(pushed, 20.0, "the top row");
    assert!((floor / expected - 1.0).abs() < 0.01, "floor {floor} Pa");
    assert!(fastest < 1e-3 * (9.81f64 * 0.1).sqrt(), "{fastest} m/s");
}
