//! Heat conduction through liquid with a free surface (issue 16, item 7): a still layer heated
//! from its floor, its top a free surface (no flux), against the series solution of the insulated
//! slab — the same error (to 1 %) whether the particles are a fluid (whose summation density is
//! cut at the surface) or a solid. With volumes m/ρ from the summation density the fluid's top
//! row erred 2.57e-3 of ΔT against the solid's 3.21e-3: its surface pairs conducted faster.

use isph::particles::Kind;
use isph::scene::Scene;
use isph::sim::Simulation;
use std::f64::consts::PI;

/// A 0.1 m layer at 300 K, its floor face held at 400 K from t = 0, Δx = 5 mm, periodic along x;
/// α = k/(ρc) = 5e-3 m²/s, so α t/L² = 0.5 at t = 1 s.
fn layer(kind: &str) -> String {
    let fluid = if kind == "fluid" {
        "[fluid]\nscheme = \"ppe\"\nsolver = \"cholesky\"\n"
    } else {
        ""
    };
    format!(
        r#"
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
dt = 9.0e-4
[[materials]]
name = "liquid"
density = 1000.0
viscosity = 1.0e-3
[[bodies]]
name = "layer"
kind = "{kind}"
material = "liquid"
shape = {{ type = "box", min = [0.0, 0.0], max = [0.1, 0.1] }}
[[bodies]]
name = "floor"
kind = "wall"
material = "liquid"
shape = {{ type = "box", min = [0.0, -0.015], max = [0.1, 0.0] }}
{fluid}
[thermal]
solver = "cholesky"
initial = 300.0
[[thermal.materials]]
material = "liquid"
conductivity = 5.0e3
specific_heat = 1000.0
[[thermal.boundaries]]
body = "layer"
faces = ["y-"]
temperature = 400.0
"#
    )
}

/// T(z, t) of the slab 0 < z < L held at T1 at z = 0, insulated at z = L, from T0:
/// T1 − (T1 − T0) Σ 4/((2n+1)π) sin(λ_n z) e^{−λ_n² α t}, λ_n = (2n+1)π/(2L).
fn insulated_slab(z: f64, t: f64) -> f64 {
    let (l, alpha) = (0.1, 5.0e-3);
    let sum: f64 = (0..200)
        .map(|n| {
            let m = (2 * n + 1) as f64;
            let lam = m * PI / (2.0 * l);
            4.0 / (m * PI) * (lam * z).sin() * (-lam * lam * alpha * t).exp()
        })
        .sum();
    400.0 - 100.0 * sum
}

/// Largest |T − T_exact| over the layer's particles after 1 s, as a fraction of 100 K, and the
/// same for the top row.
fn error(kind: &str) -> (f64, f64) {
    let scene = Scene::parse(&layer(kind), "heated layer", &[]).unwrap();
    scene.validate().unwrap();
    let mut sim = Simulation::<2>::new(scene).unwrap();
    while sim.t < 1.0 * (1.0 - 1e-12) {
        sim.step_once().unwrap();
    }
    let p = &sim.particles;
    let (mut worst, mut top) = (0.0f64, 0.0f64);
    for a in (0..p.len()).filter(|&a| p.kind[a] != Kind::Wall) {
        let e = (p.thermal.temperature[a] - insulated_slab(p.x[a][1], sim.t)).abs() / 100.0;
        worst = worst.max(e);
        if p.x[a][1] > 0.095 {
            top = top.max(e);
        }
    }
    (worst, top)
}

#[test]
fn a_free_surface_does_not_change_the_conduction_of_a_liquid_layer() {
    let (solid, solid_top) = error("solid");
    let (fluid, fluid_top) = error("fluid");
    println!(
        "heated layer after 1 s: largest error {:.3e} (solid) vs {:.3e} (fluid) of ΔT; top row {:.3e} vs {:.3e}",
        solid, fluid, solid_top, fluid_top
    );
    assert!(solid < 0.01, "the solid layer itself is off by {solid}");
    assert!(
        (fluid - solid).abs() < 0.01 * solid,
        "fluid {fluid} vs solid {solid}"
    );
}
