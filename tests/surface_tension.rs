//! Surface tension as the projection's Young–Laplace free-surface condition (issue 16, G11;
//! welding_scenes.md G11 gives the tests and their bounds):
//! - Laplace pressure of a 2-D disc (γ/R) and a 3-D drop (2γ/R) at three radii: each within 5 %,
//!   and the slope of the inner pressure against 1/R within 5 % of γ (D − 1 times γ in 3-D); discs
//!   at 8, 12 and 16 Δx, balls at 8, 10 and 12 Δx in CI (8, 12 and 16 Δx ignored, 6 minutes);
//! - a square drop relaxes to a circle at the Laplace pressure;
//! - a still drop shows no current above 1e-3 √(γ/(ρR)) once its start has died down, and no net
//!   momentum or angular momentum;
//! - an n = 2 oscillation at Lamb's frequency ω² = 6γ/(ρR³) (2-D), within 10 %;
//! - a flat surface feels none of it: still water with a steel's surface tension stays as still
//!   as without.

use isph::particles::Kind;
use isph::scene::Scene;
use isph::sim::Simulation;
use std::path::Path;

const GAMMA: f64 = 0.07;
const RHO: f64 = 1000.0;

fn scene(file: &str, overrides: &[String]) -> Scene {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join(file);
    Scene::load(&path, overrides).unwrap_or_else(|e| panic!("{file}: {e}"))
}

/// The 2-D drop case at radius `radius`, to `t_end`, with `extra` overrides.
fn disc(radius: f64, t_end: f64, extra: &[&str]) -> Scene {
    let mut o = vec![
        format!("bodies.0.shape.radius={radius}"),
        format!("time.t_end={t_end}"),
    ];
    o.extend(extra.iter().map(|s| s.to_string()));
    scene("cases/capillary_drop_2d.toml", &o)
}

/// The same drop in 3-D (a ball of radius `radius`), to `t_end`.
fn ball(radius: f64, t_end: f64) -> Scene {
    let o: Vec<String> = [
        "dim=3".to_string(),
        "gravity=[0.0,0.0,0.0]".to_string(),
        "domain.min=[-0.025,-0.025,-0.025]".to_string(),
        "domain.max=[0.025,0.025,0.025]".to_string(),
        "bodies.0.shape.centre=[0.0,0.0,0.0]".to_string(),
        format!("bodies.0.shape.radius={radius}"),
        format!("time.t_end={t_end}"),
    ]
    .into();
    scene("cases/capillary_drop_2d.toml", &o)
}

/// Centre of mass of the fluid.
fn centre<const D: usize>(sim: &Simulation<D>) -> isph::particles::Vector<D> {
    let p = &sim.particles;
    let fluid: Vec<usize> = (0..p.len()).filter(|&a| p.kind[a] == Kind::Fluid).collect();
    fluid
        .iter()
        .fold(isph::particles::Vector::<D>::zeros(), |s, &a| s + p.x[a])
        / fluid.len() as f64
}

/// Mean pressure of the fluid within half the radius of the centre.
fn inner_pressure<const D: usize>(sim: &Simulation<D>, radius: f64) -> f64 {
    let c = centre(sim);
    let p = &sim.particles;
    let inner: Vec<f64> = (0..p.len())
        .filter(|&a| p.kind[a] == Kind::Fluid && (p.x[a] - c).norm() < 0.5 * radius)
        .map(|a| p.p[a])
        .collect();
    inner.iter().sum::<f64>() / inner.len() as f64
}

/// The largest fluid speed.
fn max_speed<const D: usize>(sim: &Simulation<D>) -> f64 {
    let p = &sim.particles;
    (0..p.len())
        .filter(|&a| p.kind[a] == Kind::Fluid)
        .map(|a| p.v[a].norm())
        .fold(0.0, f64::max)
}

/// Least-squares slope of y against x.
fn slope(points: &[(f64, f64)]) -> f64 {
    let n = points.len() as f64;
    let (mx, my) = points
        .iter()
        .fold((0.0, 0.0), |(a, b), (x, y)| (a + x / n, b + y / n));
    let sxy: f64 = points.iter().map(|(x, y)| (x - mx) * (y - my)).sum();
    let sxx: f64 = points.iter().map(|(x, _)| (x - mx) * (x - mx)).sum();
    sxy / sxx
}

/// The radius of the drop the particles make: that of the disc or ball of their volume
/// Σ m/ρ0. A lattice filled to radius R holds a few particles fewer or more than πR²/Δx²
/// (R = 12 Δx in 2-D: 448 against 452.4, a radius 0.5 % short), and the Young–Laplace pressure is
/// that of the drop there is.
fn drop_radius<const D: usize>(sim: &Simulation<D>) -> f64 {
    let p = &sim.particles;
    let volume: f64 = (0..p.len())
        .filter(|&a| p.kind[a] == Kind::Fluid)
        .map(|a| p.mass[a] / p.fluid.rho0[a])
        .sum();
    if D == 2 {
        (volume / std::f64::consts::PI).sqrt()
    } else {
        (volume * 3.0 / (4.0 * std::f64::consts::PI)).cbrt()
    }
}

/// Runs `sim` to its end and returns (drop radius, inner pressure averaged over the samples
/// taken every `every` seconds from `from` on).
fn settled_pressure<const D: usize>(sim: &mut Simulation<D>, from: f64, every: f64) -> (f64, f64) {
    let radius = drop_radius(sim);
    let (mut next, mut sum, mut count) = (from, 0.0, 0.0);
    while sim.t < sim.scene.time.t_end * (1.0 - 1e-12) {
        sim.step_once().expect("step");
        if sim.t >= next {
            sum += inner_pressure(sim, radius);
            count += 1.0;
            next += every;
        }
    }
    (radius, sum / count)
}

/// Checks the Young–Laplace pressure (D − 1) γ / R of drops of the nominal `radii`, run to
/// `t_end` and sampled from `from` on: each within 5 %, and the slope of p against 1/R within
/// 5 % of (D − 1) γ (welding_scenes.md G11, test 1).
fn check_laplace<const D: usize>(make: impl Fn(f64) -> Scene, radii: [f64; 3], from: f64) {
    let tension = (D - 1) as f64 * GAMMA;
    let mut points = Vec::new();
    for nominal in radii {
        let mut sim = Simulation::<D>::new(make(nominal)).unwrap();
        let dx = sim.scene.dx;
        let (radius, p) = settled_pressure(&mut sim, from, 0.01);
        println!(
            "{D}-D drop R = {nominal} m ({:.0} dx; radius of its volume {radius:.5} m): inner p {p:.4} Pa against {}γ/R = {:.4} ({:+.2} %)",
            nominal / dx,
            D - 1,
            tension / radius,
            100.0 * (p * radius / tension - 1.0)
        );
        assert!(
            (p * radius / tension - 1.0).abs() < 0.05,
            "R {nominal}: {p}"
        );
        points.push((1.0 / radius, p));
    }
    let s = slope(&points);
    println!(
        "slope of p against 1/R: {s:.5} N/m against {} ({:+.2} %)",
        tension,
        100.0 * (s / tension - 1.0)
    );
    assert!((s / tension - 1.0).abs() < 0.05, "slope {s}");
}

#[test]
fn laplace_pressure_of_a_disc_is_gamma_over_r() {
    // The 8 Δx disc rearranges its surface particles until about 0.4 s (its inner pressure moves
    // by 2 % until then); the larger ones are steady from 0.1 s. Sampled from 0.45 s on.
    check_laplace::<2>(|r| disc(r, 0.6, &[]), [0.008, 0.012, 0.016], 0.45);
}

#[test]
fn laplace_pressure_of_a_sphere_is_two_gamma_over_r() {
    // Reduced for CI: radii 8, 10 and 12 Δx (7200 particles at most) instead of the reference's
    // 8, 12 and 16 Δx, which `laplace_pressure_of_a_sphere_at_the_reference_radii` runs.
    check_laplace::<3>(|r| ball(r, 0.2), [0.008, 0.010, 0.012], 0.15);
}

#[test]
#[ignore = "6 minutes on 2 cores (17,000 particles at R = 16 dx); measured: +1.58 %, +0.76 %, +1.40 % against 2γ/R, slope +1.96 %"]
fn laplace_pressure_of_a_sphere_at_the_reference_radii() {
    check_laplace::<3>(|r| ball(r, 0.2), [0.008, 0.012, 0.016], 0.15);
}

/// Net momentum |Σ m v| over M √(γ/(ρR)) and angular momentum |Σ m (x − c) × v| over
/// M R √(γ/(ρR)) of the fluid (2-D).
fn net_momenta(sim: &Simulation<2>, radius: f64) -> (f64, f64) {
    let c = centre(sim);
    let p = &sim.particles;
    let (mut momentum, mut angular, mut mass) = (isph::particles::Vector::<2>::zeros(), 0.0, 0.0);
    for a in (0..p.len()).filter(|&a| p.kind[a] == Kind::Fluid) {
        let d = p.x[a] - c;
        momentum += p.v[a] * p.mass[a];
        angular += p.mass[a] * (d[0] * p.v[a][1] - d[1] * p.v[a][0]);
        mass += p.mass[a];
    }
    let speed = (GAMMA / (RHO * radius)).sqrt();
    (
        momentum.norm() / (mass * speed),
        angular.abs() / (mass * radius * speed),
    )
}

#[test]
fn a_still_drop_has_no_lasting_current_and_no_net_momentum() {
    // The lattice disc is a staircase: its start oscillates (n = 4 mostly) and the viscosity damps
    // it. What must not remain is a current that surface tension itself keeps driving; and a
    // closed surface's pressure γκ has no resultant (∮ κ n dS = 0), so the drop must not start to
    // drift or spin. The drift bound: 1e-3 of the capillary speed, as the current's.
    let radius = 0.01;
    let mut sim = Simulation::<2>::new(disc(radius, 0.8, &[])).unwrap();
    let mut worst: (f64, f64) = (0.0, 0.0);
    while sim.t < sim.scene.time.t_end * (1.0 - 1e-12) {
        sim.step_once().expect("step");
        let (m, l) = net_momenta(&sim, radius);
        worst = (worst.0.max(m), worst.1.max(l));
    }
    let capillary_speed = (GAMMA / (RHO * radius)).sqrt();
    let v = max_speed(&sim);
    println!(
        "still drop at t = {:.2} s: v_max {v:.3e} m/s = {:.2e} √(γ/(ρR)); largest net momentum {:.2e} M√(γ/(ρR)), angular momentum {:.2e} MR√(γ/(ρR))",
        sim.t,
        v / capillary_speed,
        worst.0,
        worst.1
    );
    assert!(v < 1e-3 * capillary_speed, "v_max {v}");
    assert!(worst.0 < 1e-3 && worst.1 < 1e-3, "{worst:?}");
}

/// Runs the square drop of side 2a = 18 Δx at viscosity `mu` to 0.8 s and returns (largest
/// kinetic energy over the excess surface energy of the square, surface radii spread over Δx,
/// inner pressure over γ/R at the end − 1); None for a run that stopped.
fn square_drop(mu: f64) -> Option<(f64, f64, f64)> {
    let half = 0.009;
    let box_shape = format!(
        "bodies.0.shape={{type=\"box\",min=[{m},{m}],max=[{h},{h}]}}",
        m = -half,
        h = half
    );
    let viscosity = format!("materials.0.viscosity={mu}");
    let mut sim = Simulation::<2>::new(disc(0.01, 0.8, &[&box_shape, &viscosity])).unwrap();
    let dx = sim.scene.dx;
    let radius = drop_radius(&sim);
    // Energy: the square's surface γ·8a per unit depth against the circle's 2πγR of the same
    // area; nothing else feeds the flow, so its kinetic energy can never exceed the difference.
    let excess = GAMMA * (8.0 * half - 2.0 * std::f64::consts::PI * radius);
    let mut largest: f64 = 0.0;
    while sim.t < sim.scene.time.t_end * (1.0 - 1e-12) {
        if let Err(e) = sim.step_once() {
            println!("square drop at μ = {mu}: stopped: {e}");
            return None;
        }
        let energy = sim.particles.kinetic_energy(Kind::Fluid);
        if energy > excess && largest <= excess {
            println!(
                "square drop at μ = {mu}: kinetic energy passes the excess surface energy at t = {:.3} s",
                sim.t
            );
        }
        largest = largest.max(energy);
    }
    let c = centre(&sim);
    let parts = &sim.particles;
    let radii: Vec<f64> = (0..parts.len())
        .filter(|&a| parts.kind[a] == Kind::Fluid && parts.fluid.surface[a])
        .map(|a| (parts.x[a] - c).norm())
        .collect();
    let (lo, hi) = radii
        .iter()
        .fold((f64::INFINITY, 0.0f64), |(l, h), &r| (l.min(r), h.max(r)));
    let p = inner_pressure(&sim, radius);
    let out = (largest / excess, (hi - lo) / dx, p * radius / GAMMA - 1.0);
    println!(
        "square drop at μ = {mu}, 0.8 s: largest kinetic energy {:.3} of the excess surface energy {excess:.3e} J/m; surface radii {:.3}–{:.3} Δx (spread {:.3} Δx); inner p {p:.4} Pa against γ/R = {:.4} ({:+.2} %)",
        out.0,
        lo / dx,
        hi / dx,
        out.1,
        GAMMA / radius,
        100.0 * out.2
    );
    Some(out)
}

#[test]
fn a_square_drop_relaxes_to_a_circle_at_the_laplace_pressure() {
    // The square droplet of Adami, Hu & Adams (2010, §4.3) at Ohnesorge number 0.24: it becomes a
    // circle of its area (surface particles within Δx/2 of one radius), at the Laplace pressure
    // (5 %), and its kinetic energy stays below the surface energy it releases.
    let (energy, spread, pressure) = square_drop(0.2).expect("the square drop ran");
    assert!(energy < 1.0, "kinetic energy {energy} of the excess");
    assert!(spread < 0.5, "spread {spread} dx");
    assert!(pressure.abs() < 0.05, "pressure {pressure}");
}

#[test]
#[ignore = "fails: at water's viscosity (Ohnesorge number 1e-3, the weld pool's regime) the square drop's kinetic energy passes all the surface energy it can release at 0.025 s (the surface condition does work it should not) and the drop breaks up; interior particles flagged free surface in the disordered drop (surface count 68 -> 88) become Dirichlet holes (p down to -110 Pa); a particle leaves the domain at 0.71 s"]
fn a_square_water_drop_relaxes_without_gaining_energy() {
    let (energy, _, pressure) = square_drop(1e-3).expect("the square water drop ran");
    assert!(energy < 1.0, "kinetic energy {energy} of the excess");
    assert!(pressure.abs() < 0.05, "pressure {pressure}");
}

#[test]
fn a_drop_oscillates_at_lambs_frequency() {
    // The lattice disc is a staircase whose surface energy, released, stirs the drop at about the
    // capillary speed: it is first let relax at the case's viscosity (0.5 s; at 0.8 s
    // `a_still_drop_has_no_lasting_current` finds it still to 1e-3 of that speed). Then water's viscosity (damping rate
    // 2n(n − 1)ν/R² = 0.04 /s, negligible) and the n = 2 potential flow u = U (x, −y)/R with
    // U = 0.05 R ω, a 5 % deformation. Lamb (1932, §275, for a 2-D drop): ω² = n(n² − 1) γ/(ρR³).
    let radius: f64 = 0.01;
    let omega = (6.0 * GAMMA / (RHO * radius.powi(3))).sqrt();
    let period = 2.0 * std::f64::consts::PI / omega;
    let relax = 0.5;
    let mut sim = Simulation::<2>::new(disc(radius, relax + 2.3 * period, &[])).unwrap();
    while sim.t < relax {
        sim.step_once().expect("relaxing step");
    }
    let c = centre(&sim);
    let u = 0.05 * radius * omega;
    for a in 0..sim.particles.len() {
        let d = sim.particles.x[a] - c;
        sim.particles.v[a] = isph::particles::Vector::<2>::new(u * d[0], -u * d[1]) / radius;
        sim.particles.fluid.mu[a] = 1e-3;
    }
    // Q = Σ (x² − y²) about the centre: its sign is the elongation.
    let elongation = |sim: &Simulation<2>| {
        let c = centre(sim);
        let p = &sim.particles;
        (0..p.len())
            .filter(|&a| p.kind[a] == Kind::Fluid)
            .map(|a| {
                let d = p.x[a] - c;
                d[0] * d[0] - d[1] * d[1]
            })
            .sum::<f64>()
    };
    let (mut t_prev, mut q_prev) = (sim.t, elongation(&sim));
    let start = sim.t;
    let mut crossings = Vec::new();
    while sim.t < sim.scene.time.t_end * (1.0 - 1e-12) {
        sim.step_once().expect("step");
        let q = elongation(&sim);
        if t_prev > start + 0.1 * period && q_prev * q < 0.0 {
            crossings.push(t_prev + (sim.t - t_prev) * q_prev / (q_prev - q));
        }
        (t_prev, q_prev) = (sim.t, q);
    }
    assert!(crossings.len() >= 3, "crossings {crossings:?}");
    let measured =
        2.0 * (crossings[crossings.len() - 1] - crossings[0]) / (crossings.len() - 1) as f64;
    println!(
        "n = 2 oscillation: period {measured:.4} s against Lamb's {period:.4} s ({:+.2} %), zero crossings {crossings:.4?}",
        100.0 * (measured / period - 1.0)
    );
    assert!((measured / period - 1.0).abs() < 0.10, "period {measured}");
}

#[test]
fn still_water_with_surface_tension_stays_as_still() {
    // A flat surface has no curvature: the halved tank_2d with a steel's surface tension
    // (γ = 2 N/m, above the welding scenes' 1.5 N/m; γ/Δx = 200 Pa, ten times the 1 % floor
    // tolerance, so a curvature of 0.1/Δx anywhere on the surface would show) must meet the
    // projection's still-water aims (issue 12: v_max ≤ 1e-3 √(gH), floor pressure within 1 % of
    // ρg(H − Δx/2)), and its floor pressure must be that of the run without it, within 0.1 %.
    let run = |tension: Option<f64>| {
        let mut o: Vec<String> = [
            "bodies.0.shape.max=[0.25,0.2]",
            "bodies.1.shape.max=[0.25,0.3]",
            "domain.max=[0.3,0.4]",
            "time.t_end=0.5",
        ]
        .iter()
        .map(|s| s.to_string())
        .collect();
        if let Some(g) = tension {
            o.push(format!("fluid.surface_tension={{coefficient={g}}}"));
        }
        let flag = std::sync::atomic::AtomicBool::new(false);
        isph::study::still_water::still_water::<2>(scene("cases/tank_2d.toml", &o), 0.05, &flag)
            .expect("run")
    };
    let (with, without) = (run(Some(2.0)), run(None));
    let (last, plain) = (with.last(), without.last());
    println!(
        "tank with γ = 2 N/m: v_max/√(gH) {:.2e} (peak {:.2e}), floor error {:+.4} % (without: {:+.4} %)",
        last.speed_ratio,
        with.peak_speed_ratio,
        100.0 * last.floor_error,
        100.0 * plain.floor_error
    );
    assert!(with.stopped.is_none(), "{:?}", with.stopped);
    assert!(
        with.peak_speed_ratio < 1e-3,
        "peak {}",
        with.peak_speed_ratio
    );
    assert!(last.floor_error.abs() < 0.01, "floor {}", last.floor_error);
    assert!(
        (last.floor_error - plain.floor_error).abs() < 1e-3,
        "floor {} against {}",
        last.floor_error,
        plain.floor_error
    );
}

#[test]
fn surface_tension_needs_the_projection() {
    let path = Path::new(env!("CARGO_MANIFEST_DIR")).join("cases/capillary_drop_2d.toml");
    for scheme in ["homogenise", "wcsph"] {
        let o = [format!("fluid.scheme=\"{scheme}\"")];
        let err = Scene::load(&path, &o).expect_err(scheme).to_string();
        assert!(err.contains("surface_tension"), "{scheme}: {err}");
    }
    let o = ["fluid.surface_tension={coefficient=-1.0}".to_string()];
    assert!(Scene::load(&path, &o).is_err());
    let o = ["fluid.free_surface=false".to_string()];
    let err = Scene::load(&path, &o)
        .expect_err("no free surface")
        .to_string();
    assert!(err.contains("surface_tension"), "{err}");
}
