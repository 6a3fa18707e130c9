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
