//! Driven bodies and the start trigger (issue 15, G2–G3): prescribed kinematics, a sphere on a
//! conveyor (surface velocity) against rigid-body mechanics, plane Couette flow against a driven
//! plate against its series solution, and motion held until enough particles have melted.

use isph::particles::Kind;
use isph::scene::Scene;
use isph::sim::{Discard, Simulation, Status};
use std::f64::consts::PI;
use std::path::Path;
use std::sync::atomic::AtomicBool;

fn root() -> &'static Path {
    Path::new(env!("CARGO_MANIFEST_DIR"))
}

fn load(file: &str, set: &[&str]) -> Scene {
    let o: Vec<String> = set.iter().map(|s| s.to_string()).collect();
    Scene::load(&root().join(file), &o).unwrap_or_else(|e| panic!("{file}: {e}"))
}

/// A grain at rest on a plate whose surface moves at U (the plate itself fixed: a driven body
/// with velocity 0 and surface_velocity U) is dragged by Coulomb friction μ m g and spun by its
/// torque: v = μ g t, ω R = (5/2) μ g t (I = 2/5 m R²), until the contact point moves with the
/// belt, v + ωR = U, at t_s = 2U/(7 μ g); then it rolls at v = 2U/7, ωR = 5U/7 (rigid-body
/// mechanics of a sphere on a conveyor; rolling friction 0). Checked within 1 %: v and ωR at every
/// step of the sliding phase, and both at 1.1 t_s; the end of sliding within one contact time
/// t_c after t_s (the tangential spring takes that long to stick). The plate is one particle under
/// the grain (the grain moves 5e-7 m while it slides, so the contact normal stays vertical to
/// 5e-4 rad; later the grain would roll off the top of that particle); the contact is stiff
/// (t_c = 1.2e-5 s) so that t_s ≈ 50 t_c.
#[test]
fn a_sphere_on_a_conveyor_ends_rolling_at_two_sevenths_of_the_belt() {
    let (mu, g, u) = (0.3, 9.81, 6e-3);
    let k = 1e5;
    let scene = load(
        "cases/dem_drop.toml",
        &[
            "gravity=[0.0, 0.0, -9.81]",
            "bodies.0.kind=driven",
            "bodies.0.motion={ velocity = [0.0, 0.0, 0.0], surface_velocity = [0.006, 0.0, 0.0] }",
            "bodies.1.velocity=[0.0, 0.0, 0.0]",
            "bodies.1.shape.min=[0.0, 0.0, 0.001]",
            "bodies.1.shape.max=[0.001, 0.001, 0.002]",
            "dem.materials.0.stiffness=1e5",
            "dem.materials.0.restitution=0.1",
        ],
    );
    let mut sim = Simulation::<3>::new(scene).unwrap();
    let dem = sim.dem.as_ref().unwrap();
    let (dt, t_c) = (dem.dt, dem.contact_time);
    sim.scene.time.dt = Some(dt);
    let grain = 1;
    let m = sim.particles.mass[grain];
    let r = 0.5e-3;
    // Start at the static overlap m g / k, at rest.
    sim.particles.x[grain][2] = sim.particles.x[0][2] + 1e-3 - m * g / k;
    let t_s = 2.0 * u / (7.0 * mu * g);
    let mut t_stick = None;
    let mut sliding_steps = 0;
    while sim.t < 1.1 * t_s {
        sim.advance(dt).unwrap();
        let v = sim.particles.v[grain][0];
        // ω R with the lowest point's velocity v + ω × (0, 0, −R): x component v − R ω_y.
        let w_r = -r * sim.particles.dem.omega[grain][1];
        let slip = v + w_r - u;
        if slip < -0.05 * u {
            assert!(
                (v / (mu * g * sim.t) - 1.0).abs() < 0.01,
                "sliding v {v} at {}",
                sim.t
            );
            assert!(
                (w_r / (2.5 * mu * g * sim.t) - 1.0).abs() < 0.01,
                "sliding ωR {w_r}"
            );
            sliding_steps += 1;
        }
        if t_stick.is_none() && slip.abs() < 1e-3 * u {
            t_stick = Some(sim.t);
        }
    }
    let v = sim.particles.v[grain][0];
    let w_r = -r * sim.particles.dem.omega[grain][1];
    let t_stick = t_stick.expect("the grain stops slipping");
    println!(
        "conveyor: sliding ends {t_stick:.5e} s (t_s {t_s:.5e}, t_c {t_c:.3e}), at 1.1 t_s v {v:.5e} ({:.5e}), ωR {w_r:.5e} ({:.5e})",
        2.0 * u / 7.0,
        5.0 * u / 7.0
    );
    assert!(sliding_steps > 1000, "{sliding_steps} sliding steps");
    assert!(
        t_stick >= t_s * 0.99 && t_stick <= t_s + t_c,
        "sliding ends at {t_stick}, t_s {t_s}"
    );
    assert!((v / (2.0 * u / 7.0) - 1.0).abs() < 0.01, "v {v}");
    assert!((w_r / (5.0 * u / 7.0) - 1.0).abs() < 0.01, "ωR {w_r}");
    // The plate stayed where it was: a surface velocity does not move the body.
    assert_eq!(sim.particles.x[0][0], 0.0005);
}

/// A driven body's particles are at x0 + v t after N steps (to round-off), whatever the steps.
#[test]
fn a_driven_body_moves_by_its_velocity() {
    let scene = load(
        "cases/dem_drop.toml",
        &[
            "bodies.0.kind=driven",
            "bodies.0.motion={ velocity = [0.005, -0.001, 0.002] }",
            "bodies.1.velocity=[0.0, 0.0, 0.0]",
        ],
    );
    let mut sim = Simulation::<3>::new(scene).unwrap();
    let x0 = sim.particles.x[0];
    for k in 0..700 {
        sim.advance(1e-6 * (1.0 + (k % 7) as f64)).unwrap();
    }
    let expected = x0 + nalgebra::Vector3::new(0.005, -0.001, 0.002) * sim.t;
    let err = (sim.particles.x[0] - expected).norm();
    println!(
        "driven after {} steps, t = {:.4e} s: |x − x0 − v t| = {err:.2e} m",
        sim.step, sim.t
    );
    assert!(err < 1e-15, "{err}");
}

/// Plane Couette start-up: fluid at rest between a wall at y = 0 and a plate at y = H whose surface
/// moves at U (cases/poiseuille_2d.toml without the body force, its upper plate driven). The
/// series solution u(y, t) = U y/H − Σ_n 2U/(nπ) (−1)^(n+1) sin(nπ y/H) e^(−n²π² ν t/H²), the
/// walls' no-slip planes half a spacing in front of their first layers (y = 0 and H = 1 mm).
/// Bound: 2 % of U at every fluid particle, on both velocity components at t = 0.1125 and 0.225 s (the Poiseuille test's, same
/// resolution).
#[test]
fn couette_flow_against_a_driven_plate_follows_the_series_solution() {
    let (u, h, nu) = (2.5e-5, 1e-3, 1e-6);
    let exact = |y: f64, t: f64| -> f64 {
        let mut s = u * y / h;
        for n in 1..400 {
            let nf = n as f64;
            let sign = if n % 2 == 1 { 1.0 } else { -1.0 };
            s -= 2.0 * u / (nf * PI)
                * sign
                * (nf * PI * y / h).sin()
                * (-nf * nf * PI * PI * nu * t / (h * h)).exp();
        }
        s
    };
    for t in [0.1125, 0.225] {
        let end = format!("time.t_end={t}");
        let scene = load(
            "cases/poiseuille_2d.toml",
            &[
                "gravity=[0.0, 0.0]",
                "bodies.2.kind=driven",
                "bodies.2.motion={ velocity = [0.0, 0.0], surface_velocity = [2.5e-5, 0.0] }",
                &end,
            ],
        );
        let mut sim = Simulation::<2>::new(scene).unwrap();
        let x0 = sim.particles.x.clone();
        let out = sim.run(&mut Discard, &AtomicBool::new(false)).unwrap();
        assert_eq!(out.status, Status::Completed, "{:?}", out.status);
        let p = &sim.particles;
        let mut worst = 0.0f64;
        for i in (0..p.len()).filter(|&i| p.kind[i] == Kind::Fluid) {
            worst = worst.max((p.v[i][0] - exact(p.x[i][1], t)).abs() / u);
            worst = worst.max(p.v[i][1].abs() / u);
        }
        println!(
            "Couette at t = {t} s: largest |u − u_exact| = {:.3} % of U",
            100.0 * worst
        );
        assert!(worst < 0.02, "t = {t}: {worst}");
        assert!(
            (0..p.len())
                .filter(|&i| p.body[i] == 2)
                .all(|i| p.x[i] == x0[i]),
            "the plate moved"
        );
    }
}

/// `time.start_after_melted`: a layer of grains whose middle one touches a wall particle held at
/// 2000 K (it heats by contact conduction), with a wire above them.
/// Until the count of fully molten particles reaches N no position changes (bit for bit) and the
/// wire stays; the step after the count is reached the wire moves at its velocity and the grains
/// fall. The diagnostics say when.
#[test]
fn motion_waits_for_the_melt_trigger() {
    let base = std::fs::read_to_string(root().join("cases/dem_drop.toml")).unwrap();
    let text = base.replace(
        "name = \"grain\"\nkind = \"grain\"\nmaterial = \"glass\"\nvelocity = [0.0, 0.0, -0.1]\nshape = { type = \"box\", min = [0.0, 0.0, 0.003], max = [0.001, 0.001, 0.004] }",
        "name = \"grain\"\nkind = \"grain\"\nmaterial = \"glass\"\nshape = { type = \"box\", min = [-0.001, -0.001, 0.00099], max = [0.002, 0.002, 0.00199] }\n\n[[bodies]]\nname = \"wire\"\nkind = \"driven\"\nmaterial = \"steel\"\nmotion = { velocity = [0.005, 0.0, 0.0] }\nshape = { type = \"box\", min = [0.0, 0.0, 0.0035], max = [0.001, 0.001, 0.0045] }",
    ) + r#"
[[materials]]
name = "steel"
density = 7800.0

[thermal]
[[thermal.materials]]
material = "glass"
conductivity = 1.0
specific_heat = 100.0
melting_point = 350.0
latent_heat = 10.0
[[thermal.bodies]]
body = "wall"
initial = 2000.0
fixed = true
[[thermal.bodies]]
body = "grain"
initial = 300.0
"#;
    assert!(text.contains("name = \"wire\""));
    let scene = Scene::parse(
        &text,
        "trigger",
        &[
            "gravity=[0.0, 0.0, -9.81]".into(),
            "time.dt=1e-4".into(),
            "time.start_after_melted=1".into(),
            "dem.gas_conductivity=0.05".into(),
        ],
    )
    .unwrap();
    scene.validate().unwrap();
    let mut sim = Simulation::<3>::new(scene).unwrap();
    let x0 = sim.particles.x.clone();
    let wire: Vec<usize> = (0..sim.particles.len())
        .filter(|&i| sim.particles.kind[i] == Kind::Driven)
        .collect();
    assert_eq!(wire.len(), 1);
    let mut held_steps = 0;
    loop {
        let record = sim.step_once().unwrap();
        let molten = sim
            .particles
            .thermal
            .molten_once
            .iter()
            .filter(|&&m| m)
            .count();
        if record.motion_held == Some(true) {
            held_steps += 1;
            assert_eq!(molten, 0);
            for (a, b) in sim.particles.x.iter().zip(&x0) {
                assert!(
                    a.iter()
                        .zip(b.iter())
                        .all(|(p, q)| p.to_bits() == q.to_bits())
                );
            }
            assert!(sim.step < 100_000, "nothing melted");
            continue;
        }
        assert_eq!(record.motion_held, Some(false));
        assert!(molten >= 1);
        // The trigger step itself moved nothing; the next step moves the wire.
        assert_eq!(sim.particles.x, x0);
        let start = sim.t;
        assert_eq!(sim.motion_started, Some(start));
        let w = wire[0];
        sim.step_once().unwrap();
        let dx = sim.particles.x[w][0] - x0[w][0];
        assert!(
            (dx - 0.005 * (sim.t - start)).abs() < 1e-18,
            "wire moved {dx}"
        );
        break;
    }
    println!(
        "trigger: {held_steps} steps held, motion from t = {:.4e} s",
        sim.motion_started.unwrap()
    );
    assert!(held_steps > 5, "{held_steps}");
}

/// The papers' wire (Ø 1.5 mm, 3 × 3 sites) driven at 5 mm/s through a bed of flux grains (d 0.5
/// mm, k 100 N/m, the papers' values) for 2 mm; the powder is carved out around the wire to its
/// corner sites (0.74 mm from the axis) plus the contact reach d/2 + dx/2, 1.3 mm: no grain overlaps a wire particle by more than 5 %
/// of d at any step (checked from the positions), and grains are pushed aside, not passed through
/// (at the end none lies inside the wire's footprint above z = 1 mm).
#[test]
fn a_wire_driven_through_a_bed_pushes_the_grains_aside() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("tests/scenes/wire_through_bed.toml")).unwrap();
    let (worst, inside, _) = wire_through_bed(&text);
    assert!(worst < 0.05, "overlap {worst} d");
    assert_eq!(inside, 0);
}

/// The same through a bed whose grains sleep where nothing disturbs them (`[dem.sleep]` at 1e-5
/// m/s, no sleep within 1 mm of the wire): the wire's wake wakes what it reaches, and the same
/// bounds hold. The bed is small and the wire stirs all of it: its grains sleep at times, not
/// for long.
#[test]
fn a_wire_driven_through_a_sleeping_bed_pushes_the_grains_aside() {
    let root = std::path::Path::new(env!("CARGO_MANIFEST_DIR"));
    let text = std::fs::read_to_string(root.join("tests/scenes/wire_through_bed.toml")).unwrap()
        + "\n[dem.sleep]\nspeed = 1e-5\nsteps = 20\ndistance = 0.001\n";
    let (worst, inside, asleep) = wire_through_bed(&text);
    assert!(worst < 0.05, "overlap {worst} d");
    assert_eq!(inside, 0);
    assert!(asleep > 0.0, "no grain ever slept");
}

/// Runs the wire-through-bed scene `text` to its 0.4 s: the largest grain–wire overlap over d at
/// any step, the grains inside the wire's footprint above z = 1 mm at the end, and the largest
/// share of the grains asleep at once.
fn wire_through_bed(text: &str) -> (f64, usize, f64) {
    let scene = Scene::parse(text, "wire through bed", &[]).unwrap();
    scene.validate().unwrap();
    let mut sim = Simulation::<3>::new(scene).unwrap();
    let p = &sim.particles;
    let wire: Vec<usize> = (0..p.len())
        .filter(|&i| p.kind[i] == Kind::Driven)
        .collect();
    let grains: Vec<usize> = (0..p.len()).filter(|&i| p.kind[i] == Kind::Grain).collect();
    assert_eq!(wire.len(), 9 * 8);
    let reach = 0.25e-3 + 0.5 * 0.000525;
    let mut worst = 0.0f64;
    let mut most_asleep = 0.0f64;
    while sim.t < 0.4 * (1.0 - 1e-12) {
        let record = sim.step_once().unwrap();
        // The step record carries the wire's position: its axis travels at 5 mm/s.
        let x = record.driven["driven_wire_x"];
        assert!((x - (0.00105 + 0.005 * sim.t)).abs() < 1e-12, "wire at {x}");
        let p = &sim.particles;
        let asleep = grains
            .iter()
            .filter(|&&g| p.dem.calm.get(g).is_some_and(|&c| c >= 20))
            .count();
        most_asleep = most_asleep.max(asleep as f64 / grains.len() as f64);
        for &g in &grains {
            for &w in &wire {
                worst = worst.max((reach - (p.x[g] - p.x[w]).norm()) / 0.5e-3);
            }
        }
    }
    let p = &sim.particles;
    let axis = (0.00105 + 0.005 * sim.t, 0.001575);
    let mean_x = wire.iter().map(|&w| p.x[w][0]).sum::<f64>() / wire.len() as f64;
    assert!(
        (mean_x - axis.0).abs() < 1e-12,
        "wire axis at {mean_x}, {} expected",
        axis.0
    );
    let inside = grains
        .iter()
        .filter(|&&g| {
            let x = p.x[g];
            let r = ((x[0] - axis.0).powi(2) + (x[1] - axis.1).powi(2)).sqrt();
            r < 0.75e-3 && x[2] > 1e-3
        })
        .count();
    println!(
        "wire through bed: largest grain-wire overlap {:.4} d, {inside} grains inside the wire, at most {most_asleep:.3} of them asleep",
        worst.max(0.0)
    );
    (worst, inside, most_asleep)
}

/// A grain (d 0.5 mm) beside a driven site (Δx = 0.525 mm) with `motion` = { `motion` }, no
/// gravity, run to `t_end`.
fn grain_beside_a_driven_site(motion: &str, t_end: f64) -> String {
    format!(
        r#"
dim = 3
dx = 0.000525
gravity = [0.0, 0.0, 0.0]
[domain]
min = [-0.003, -0.002, -0.002]
max = [0.006, 0.002, 0.002]
[time]
t_end = {t_end}
output_interval = {t_end}
[[materials]]
name = "flux"
density = 3230.0
[[materials]]
name = "plasma"
density = 1.0
[[bodies]]
name = "grain"
kind = "grain"
material = "flux"
shape = {{ type = "box", min = [0.0, 0.0, 0.0], max = [0.000525, 0.000525, 0.000525] }}
[[bodies]]
name = "arc"
kind = "driven"
material = "plasma"
motion = {{ {motion} }}
shape = {{ type = "box", min = [-0.00105, 0.0, 0.0], max = [-0.000525, 0.000525, 0.000525] }}
[dem]
steps_per_contact = 20
[[dem.materials]]
material = "flux"
diameter = 0.0005
stiffness = 100.0
restitution = 0.5
friction = 0.1
"#
    )
}

/// The simulation of [`grain_beside_a_driven_site`] and its grain's index.
fn grain_and_site(motion: &str, t_end: f64) -> (Simulation<3>, usize) {
    let text = grain_beside_a_driven_site(motion, t_end);
    let scene = Scene::parse(&text, "grain beside a driven site", &[]).unwrap();
    scene.validate().unwrap();
    let sim = Simulation::<3>::new(scene).unwrap();
    let g = (0..sim.particles.len())
        .find(|&a| sim.particles.kind[a] == Kind::Grain)
        .unwrap();
    (sim, g)
}

/// `motion.grain_contacts = false` takes a driven body out of the DEM contacts (an arc column of
/// plasma the powder lies against): a single driven site crossing a grain at rest at 0.1 m/s (no
/// gravity) pushes it ahead with contacts — a spring–dashpot collision with a partner of infinite
/// mass leaves the grain faster than the partner (restitution 0.5: 1.5 × 0.1 m/s, within 3 %
/// for the sub-stepped contact) — and without
/// them passes through it, the grain left exactly where it was, at rest.
#[test]
fn a_driven_body_without_grain_contacts_passes_through_the_powder() {
    let run = |contacts: bool| -> (f64, f64) {
        let motion = format!("velocity = [0.1, 0.0, 0.0], grain_contacts = {contacts}");
        let (mut sim, g) = grain_and_site(&motion, 0.02);
        let x0 = sim.particles.x[g][0];
        while sim.t < 0.02 * (1.0 - 1e-12) {
            sim.step_once().unwrap();
        }
        (sim.particles.x[g][0] - x0, sim.particles.v[g].norm())
    };
    let (moved, speed) = run(true);
    println!("with contacts: grain moved {moved:.4e} m, speed {speed:.4e} m/s");
    assert!((speed / 0.15 - 1.0).abs() < 0.03, "pushed to {speed} m/s");
    let (moved, speed) = run(false);
    println!("without: grain moved {moved:.4e} m, speed {speed:.4e} m/s");
    assert_eq!((moved, speed), (0.0, 0.0));
}

/// A driven particle selected from a powder (`within` a region of its frame) keeps the grains'
/// contact radius with `motion.contact_radius = d/2`: a grain touching it at the grains' contact
/// distance d stays exactly at rest (no overlap, no force). With the default partner radius Δx/2
/// (0.2625 mm against d/2 = 0.25 mm) the same grain overlaps it by 12.5 µm and is pushed off. A
/// radius that is no length is refused.
#[test]
fn a_driven_particle_with_the_grains_contact_radius_leaves_a_touching_grain_at_rest() {
    let negative = grain_beside_a_driven_site(
        "velocity = [0.0, 0.0, 0.0], contact_radius = -0.00025",
        0.01,
    );
    let bad = Scene::parse(&negative, "negative", &[]).unwrap();
    let e = bad.validate().unwrap_err().to_string();
    assert!(e.contains("motion.contact_radius"), "{e}");
    let run = |radius: &str| -> f64 {
        let (mut sim, g) = grain_and_site(&format!("velocity = [0.0, 0.0, 0.0]{radius}"), 0.01);
        let p = &mut sim.particles;
        let arc = (0..p.len()).find(|&a| p.kind[a] == Kind::Driven).unwrap();
        p.x[g] = p.x[arc];
        p.x[g][0] += 0.0005;
        while sim.t < 0.01 * (1.0 - 1e-12) {
            sim.step_once().unwrap();
        }
        sim.particles.v[g].norm()
    };
    let touching = run(", contact_radius = 0.00025");
    let lattice = run("");
    println!("grain touching: contact radius d/2 -> {touching:.3e} m/s, dx/2 -> {lattice:.3e} m/s");
    assert_eq!(touching, 0.0);
    assert!(lattice > 1e-3, "{lattice}");
}

/// `within` keeps a body to the part of its shape inside the given shapes (with `exclude` still
/// applied): the sites of a 12³ lattice box inside a ball, counted by brute force over the same
/// lattice, less those in an excluded box.
#[test]
fn a_body_within_a_ball_keeps_the_lattice_sites_inside_it() {
    let dx = 0.001;
    let text = r#"
dim = 3
dx = 0.001
[domain]
min = [-0.002, -0.002, -0.002]
max = [0.014, 0.014, 0.014]
[time]
t_end = 0.001
output_interval = 0.001
[[materials]]
name = "steel"
density = 7800.0
[[bodies]]
name = "block"
kind = "solid"
material = "steel"
shape = { type = "box", min = [0.0, 0.0, 0.0], max = [0.012, 0.012, 0.012] }
within = [{ type = "ball", centre = [0.006, 0.006, 0.006], radius = 0.0045 }]
exclude = [{ type = "box", min = [0.0, 0.0, 0.0], max = [0.012, 0.012, 0.006] }]
"#;
    let scene = Scene::parse(text, "within", &[]).unwrap();
    scene.validate().unwrap();
    let sim = Simulation::<3>::new(scene).unwrap();
    let expected = (0..12usize.pow(3))
        .map(|m| [m % 12, (m / 12) % 12, m / 144].map(|i| (i as f64 + 0.5) * dx))
        .filter(|c| {
            let r2: f64 = c.iter().map(|x| (x - 0.006).powi(2)).sum();
            r2 < 0.0045f64.powi(2) && c[2] > 0.006
        })
        .count();
    println!(
        "within a ball: {} sites, {expected} by brute force",
        sim.particles.len()
    );
    assert!(expected > 100);
    assert_eq!(sim.particles.len(), expected);
}
