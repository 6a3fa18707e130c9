//! The cell a resolved grain stands for in the fluid's sums (`fluid.grains = "resolved"`,
//! [`isph::coupling::grain_fluid::update_cells`]).
//!
//! A liquid that fills the pores of a powder is at its rest density whatever the powder's packing:
//! a fluid particle (mass ρ0 s³, its share of the packing's space) surrounded by grains must read
//! ρ0 in its summation density, for a packing denser than one grain per d³ (a settled bed of
//! 0.5 mm flux holds 1.17 per d³, packing fraction 0.61) and a looser one, on a disordered
//! packing. Bound 2 % (welding_scenes.md G4: a summation density at ρ0 within 2 %). A fixed d³
//! cell per grain reads (d/s)³: 1.17 and 0.66 here.

use isph::particles::Kind;
use isph::scene::Scene;
use isph::sim::Simulation;

/// A 9³ block of grains of diameter `d` = Δx with a fluid particle at its centre, no gravity.
fn pore_scene(d: f64) -> Scene {
    let s = d;
    let (n, c) = (9.0 * s, 4.0 * s);
    let text = format!(
        r#"
name = "pore_3d"
dim = 3
dx = {s}
h_over_dx = 1.3
gravity = [0.0, 0.0, 0.0]
[domain]
min = [{lo}, {lo}, {lo}]
max = [{hi}, {hi}, {hi}]
[time]
t_end = 1e-4
dt = 1e-4
output_interval = 1e-4
[[materials]]
name = "flux"
density = 3000.0
viscosity = 0.01
[[bodies]]
name = "powder"
kind = "grain"
material = "flux"
shape = {{ type = "box", min = [0.0, 0.0, 0.0], max = [{n}, {n}, {n}] }}
exclude = [{{ type = "box", min = [{c}, {c}, {c}], max = [{c1}, {c1}, {c1}] }}]
[[bodies]]
name = "melt"
kind = "fluid"
material = "flux"
shape = {{ type = "box", min = [{c}, {c}, {c}], max = [{c1}, {c1}, {c1}] }}
[fluid]
scheme = "ppe"
solver = "cholesky"
grains = "resolved"
[dem]
[[dem.materials]]
material = "flux"
diameter = {d}
stiffness = 100.0
restitution = 0.5
friction = 0.1
"#,
        lo = -3.0 * s,
        hi = 12.0 * s,
        c1 = c + s,
    );
    let scene = Scene::parse(&text, "pore_3d", &[]).unwrap();
    scene.validate().unwrap();
    scene
}

/// The centre particle's summation density over ρ0 after one step, the block first stretched
/// about its centre to spacing `s` (the kernel stays at h = 1.3 d), the grains displaced by up to
/// ± `jitter` s along each axis (a fixed pseudo-random sequence), the fluid particle given the
/// mass of its share of the space, ρ0 s³.
fn pore_density(s: f64, d: f64, jitter: f64) -> f64 {
    let mut sim = Simulation::<3>::new(pore_scene(d)).unwrap();
    let mut state = 0x2545_f491_4f6c_dd1du64;
    let mut uniform = move || {
        state ^= state << 13;
        state ^= state >> 7;
        state ^= state << 17;
        (state >> 11) as f64 / (1u64 << 53) as f64 * 2.0 - 1.0
    };
    let p = &mut sim.particles;
    let centre = (0..p.len()).find(|&a| p.kind[a] == Kind::Fluid).unwrap();
    let x_c = p.x[centre];
    p.mass[centre] = 3000.0 * s.powi(3);
    for a in 0..p.len() {
        p.x[a] = x_c + (p.x[a] - x_c) * (s / d);
        if p.kind[a] == Kind::Grain {
            for k in 0..3 {
                p.x[a][k] += jitter * s * uniform();
            }
        }
    }
    sim.step_once().unwrap();
    sim.particles.rho[centre] / 3000.0
}

#[test]
fn a_liquid_in_the_pores_of_a_powder_reads_its_rest_density_whatever_the_packing() {
    let d = 0.0005;
    for (label, s, jitter) in [
        ("settled bed, 1.17 grains per d^3", d / 1.174f64.cbrt(), 0.1),
        ("loose, 0.66 grains per d^3", d * 1.15, 0.1),
        ("lattice, one grain per d^3", d, 0.0),
    ] {
        let rho = pore_density(s, d, jitter);
        println!("{label}: the pore's fluid reads rho/rho0 = {rho:.4}");
        assert!((rho - 1.0).abs() < 0.02, "{label}: rho/rho0 = {rho}");
    }
}
