//! Linear stability of the projection step on still water (issue 12): the Jacobian of one step
//! about the state at rest ([`isph::study::stability`]) on the periodic tank, 100 fluid particles
//! over a floor, shifting off (it scales with |u| and has no derivative at rest).

use isph::scene::Scene;
use isph::study::stability::step_jacobian;
use std::path::Path;

/// Largest |λ| of the step map of `cases/tank_periodic_2d.toml` with `overrides`, and Δt.
fn largest_eigenvalue(overrides: &[&str]) -> (f64, f64) {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/tank_periodic_2d.toml");
    let mut o: Vec<String> = vec!["fluid.shifting=false".into()];
    o.extend(overrides.iter().map(|s| s.to_string()));
    let scene = Scene::load(&path, &o).unwrap();
    let step = step_jacobian(&scene).unwrap();
    let eig = step.eigenpairs().unwrap();
    (eig.modes[0].modulus(), step.dt)
}

#[test]
fn a_weightless_block_at_rest_has_no_growing_mode() {
    // Nothing drives a weightless block of fluid at rest, so no mode of the step may grow: |λ| ≤ 1
    // up to the central differences' error (ε = 1e-6 Δx, second order: ~1e-7). The density-error
    // term (weight α) is the only pressure source here. Measured 1 + 4.4e-7 at α = 1; with the
    // "walls push, never pull" bound of the gradient it was 1 + 5.9e-3 per step at any Δt, a
    // vertical row mode next to the floor.
    for alpha in ["0.05", "1.0"] {
        let (lambda, _) = largest_eigenvalue(&[
            "gravity=[0.0, 0.0]",
            "time.dt=5e-4",
            &format!("fluid.alpha={alpha}"),
        ]);
        println!("alpha {alpha}: |λ| - 1 = {:.3e}", lambda - 1.0);
        assert!(lambda < 1.0 + 1e-5, "alpha {alpha}: |λ| = {lambda}");
    }
}

#[test]
fn still_water_growth_vanishes_as_the_step_shrinks() {
    // A consistent scheme's growth per unit time, ln|λ|/Δt, tends to 0 with Δt: every step's
    // error is O(Δt^2) or smaller. A term that multiplies a mode by a fixed factor each step grows
    // it faster the smaller the step. Measured at Courant 0.1 / 0.05 / 0.025: 0.534 / 0.118 /
    // 0.024 per second (the 29 rad/s surface mode, ω = √(g/Δx), at the two smaller steps); with the
    // wall bound 0.844 / 1.691 / rising.
    let rates: Vec<f64> = ["0.1", "0.05", "0.025"]
        .iter()
        .map(|c| {
            let (lambda, dt) = largest_eigenvalue(&[&format!("time.cfl={c}")]);
            let rate = lambda.ln() / dt;
            println!("Courant {c}: dt {dt:.3e} s, largest growth {rate:.3} /s");
            rate
        })
        .collect();
    for w in rates.windows(2) {
        // Halving Δt must at least halve the growth rate (first order in Δt or better).
        assert!(w[1] < 0.5 * w[0].max(0.0) + 1e-3, "growth rates {rates:?}");
    }
}
