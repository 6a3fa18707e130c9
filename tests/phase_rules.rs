//! Per-material phase rules (issue 15, G4): in one scene base metal melts in the thermal sense only
//! (`melts_to = "none"`) while flux becomes fluid; a grain rests on re-solidified slag; bad rules
//! are errors that name the key.

use isph::particles::Kind;
use isph::scene::Scene;
use isph::sim::Simulation;
use isph::thermal::enthalpy::PLATEAU_WIDTH;
use std::path::Path;

/// Two blocks side by side, 2-D, heated uniformly by P = 1e6 W/m³ with no conduction between
/// them (the gap is wider than the kernel support) and no gravity: "plate" (`melts_to = "none"`)
/// and "flux" (the default, fluid).
const TWO_BLOCKS: &str = r#"
dim = 2
dx = 0.001
[domain]
min = [-0.01, -0.01]
max = [0.03, 0.02]
[time]
t_end = 0.04
dt = 1e-3
output_interval = 0.01
[[materials]]
name = "steel"
density = 1000.0
[[materials]]
name = "flux"
density = 1000.0
viscosity = 1e-3
[[bodies]]
name = "plate"
kind = "solid"
material = "steel"
shape = { type = "box", min = [0.0, 0.0], max = [0.005, 0.005] }
[[bodies]]
name = "flux"
kind = "solid"
material = "flux"
shape = { type = "box", min = [0.012, 0.0], max = [0.017, 0.005] }
[fluid]
scheme = "ppe"
solver = "cholesky"
[thermal]
solver = "cholesky"
nonlinear_tolerance = 1e-10
[[thermal.materials]]
material = "steel"
conductivity = 1.0
specific_heat = 1.0
liquid_specific_heat = 2.0
melting_point = 310.0
latent_heat = 10.0
melts_to = "none"
[[thermal.materials]]
material = "flux"
conductivity = 1.0
specific_heat = 1.0
melting_point = 310.0
latent_heat = 10.0
[[thermal.bodies]]
body = "plate"
initial = 300.0
power = 1e6
[[thermal.bodies]]
body = "flux"
initial = 300.0
power = 1e6
"#;

/// The analytic temperature of a body heated uniformly at P from T0 at rest: dh/dt = P/ρ, so
/// T = T0 + P t/(ρ c_s) up to T_m (at t1 = ρ c_s ΔT/P = 10 ms), T_m + δ f_l during the plateau of
/// ρL/P = 10 ms (δ: the enthalpy model's documented plateau width, 1e-3 K), then
/// T_m + δ + P (t − t2)/(ρ c_l).
fn heated(t: f64) -> (f64, f64) {
    let (rho, p, cs, cl, t0, tm, l) = (1000.0, 1e6, 1.0, 2.0, 300.0, 310.0, 10.0);
    let t1 = rho * cs * (tm - t0) / p;
    let t2 = t1 + rho * l / p;
    if t <= t1 {
        (t0 + p * t / (rho * cs), 0.0)
    } else if t <= t2 {
        let fl = (t - t1) / (t2 - t1);
        (tm + PLATEAU_WIDTH * fl, fl)
    } else {
        (tm + PLATEAU_WIDTH + p * (t - t2) / (rho * cl), 1.0)
    }
}

#[test]
fn base_metal_holds_at_its_melting_point_and_keeps_its_kind_while_flux_turns_fluid() {
    let scene = Scene::parse(TWO_BLOCKS, "two blocks", &[]).unwrap();
    scene.validate().unwrap();
    let mut sim = Simulation::<2>::new(scene).unwrap();
    let plate: Vec<usize> = (0..sim.particles.len())
        .filter(|&i| sim.particles.body[i] == 0)
        .collect();
    let flux: Vec<usize> = (0..sim.particles.len())
        .filter(|&i| sim.particles.body[i] == 1)
        .collect();
    let mut plateau_steps = 0;
    for _ in 0..40 {
        sim.step_once().unwrap();
        let (t_exact, fl) = heated(sim.t);
        for &a in &plate {
            let t = sim.particles.thermal.temperature[a];
            assert!(
                (t - t_exact).abs() < 1e-6,
                "t = {:.4}: plate T {t} vs {t_exact}",
                sim.t
            );
            assert_eq!(
                sim.particles.kind[a],
                Kind::Solid,
                "the plate melts to none"
            );
        }
        if fl > 0.0 && fl < 1.0 {
            plateau_steps += 1;
        }
        // The flux is fluid from the step its latent heat is taken up (t = 20 ms), and not before.
        let fluid = flux
            .iter()
            .filter(|&&a| sim.particles.kind[a] == Kind::Fluid)
            .count();
        let expected = if fl >= 1.0 { flux.len() } else { 0 };
        assert_eq!(
            fluid, expected,
            "t = {:.4}: {fluid} flux particles fluid",
            sim.t
        );
    }
    assert!(plateau_steps >= 9, "{plateau_steps} steps on the plateau");
    // Both blocks were fully molten at some step.
    assert!(plate.iter().all(|&a| sim.particles.thermal.molten_once[a]));
    assert!(flux.iter().all(|&a| sim.particles.thermal.molten_once[a]));
}

/// A grain dropped onto a 3 × 3 layer of re-solidified slag — particles that melted and froze
/// again, so their kind is `solid` (as the thermal step leaves them; set directly here, since the
/// unit under test is the DEM's partner rule) — comes to rest on it instead of falling through:
/// within 1 % of d of one diameter above the layer (less the static overlap m g/k = 1.3e-8 m).
/// Twice: slag that was a grain (contact radius d/2) and slag that was fluid from the start (no
/// contact radius of its own: it takes Δx/2 like any solid).
#[test]
fn a_grain_rests_on_resolidified_slag() {
    for first_kind in ["grain", "fluid"] {
        grain_on_slag(first_kind);
    }
}

fn grain_on_slag(first_kind: &str) {
    let root = Path::new(env!("CARGO_MANIFEST_DIR"));
    let base = std::fs::read_to_string(root.join("cases/dem_drop.toml")).unwrap();
    let text = base.replace(
        "name = \"wall\"\nkind = \"wall\"\nmaterial = \"glass\"\nshape = { type = \"box\", min = [0.0, 0.0, 0.0], max = [0.001, 0.001, 0.001] }",
        &format!("name = \"slag\"\nkind = \"{first_kind}\"\nmaterial = \"glass\"\nshape = {{ type = \"box\", min = [-0.001, -0.001, 0.0], max = [0.002, 0.002, 0.001] }}"),
    );
    assert_ne!(text, base);
    let overrides: Vec<String> = [
        "gravity=[0.0, 0.0, -9.81]",
        "bodies.1.velocity=[0.0, 0.0, 0.0]",
        "dem.materials.0.restitution=0.1",
        "time.dt=1e-4",
    ]
    .iter()
    .map(|s| s.to_string())
    .collect();
    let scene = Scene::parse(&text, "grain on slag", &overrides).unwrap();
    scene.validate().unwrap();
    let mut sim = Simulation::<3>::new(scene).unwrap();
    let slag: Vec<usize> = (0..sim.particles.len())
        .filter(|&i| sim.particles.body[i] == 0)
        .collect();
    assert_eq!(slag.len(), 9);
    for &a in &slag {
        sim.particles.kind[a] = Kind::Solid;
    }
    let grain = (0..sim.particles.len())
        .find(|&i| sim.particles.body[i] == 1)
        .unwrap();
    let top = sim.particles.x[slag[4]][2];
    for _ in 0..2000 {
        sim.step_once().unwrap();
    }
    let m = sim.particles.mass[grain];
    let rest = top + 0.001 - m * 9.81 / 1000.0;
    let z = sim.particles.x[grain][2];
    println!(
        "grain on slag: z {z:.6e}, expected {rest:.6e}, v {:.2e}",
        sim.particles.v[grain].norm()
    );
    assert!(
        (z - rest).abs() < 0.01 * 0.001,
        "grain at {z}, rest at {rest}"
    );
    assert!(sim.particles.v[grain].norm() < 1e-4);
    for &a in &slag {
        assert_eq!(sim.particles.v[a].norm(), 0.0, "slag moved");
    }
}

/// `melts_to = "fluid"` without a `[fluid]` table and `solidifies_to = "grain"` for a material with
/// non-grain bodies or without a DEM entry are errors that name the key.
#[test]
fn bad_phase_rules_name_their_key() {
    let no_fluid = TWO_BLOCKS
        .replace("[fluid]\nscheme = \"ppe\"\nsolver = \"cholesky\"\n", "")
        .replace(
            "melting_point = 310.0\nlatent_heat = 10.0\n[[thermal.bodies]]",
            "melting_point = 310.0\nlatent_heat = 10.0\nmelts_to = \"fluid\"\n[[thermal.bodies]]",
        );
    let err = Scene::parse(&no_fluid, "no fluid", &[])
        .unwrap()
        .validate()
        .unwrap_err();
    assert!(
        err.to_string().contains("thermal.materials[1].melts_to"),
        "{err}"
    );
    let to_grain = TWO_BLOCKS.replace(
        "melts_to = \"none\"",
        "melts_to = \"fluid\"\nsolidifies_to = \"grain\"",
    );
    let err = Scene::parse(&to_grain, "to grain", &[])
        .unwrap()
        .validate()
        .unwrap_err();
    assert!(
        err.to_string()
            .contains("thermal.materials[0].solidifies_to"),
        "{err}"
    );
    let unknown = TWO_BLOCKS.replace("melts_to = \"none\"", "melts_to = \"gas\"");
    let err = Scene::parse(&unknown, "unknown", &[]).unwrap_err();
    assert!(err.to_string().contains("melts_to"), "{err}");
}

/// Σ_b W(|x_b|) over a cubic lattice of spacing `s` around a site, by brute force.
fn lattice_w_sum(kernel: &isph::kernel::Kernel<3>, s: f64) -> f64 {
    let n = (kernel.support() / s).ceil() as i64 + 1;
    let mut sum = 0.0;
    for i in -n..=n {
        for j in -n..=n {
            for k in -n..=n {
                let r = s * ((i * i + j * j + k * k) as f64).sqrt();
                sum += kernel.w(r);
            }
        }
    }
    sum
}

/// The mass rule of a grain that melts into fluid (README, "melts_to"): it keeps its sphere's
/// mass m = ρ0 π d³/6, so the melt is at rest at the spacing s = (π/6)^(1/3) d where m/s³ = ρ0 —
/// 0.806 d, the powder shrinking as it melts. The fluid's summation density there, with the
/// kernel and normalisation of the initial lattice (h = 1.3 Δx, Σ m W / Σ_Δx ΔxᵈW), must be ρ0
/// within 2 %, for the papers' flux (d = 0.5 mm on Δx = 0.525 mm) and for d = Δx. (On the powder's
/// own lattice, before it has compacted, it reads (π/6)(d/Δx)³: 0.45 and 0.52 ρ0, printed.)
#[test]
fn a_melted_grain_is_at_rest_density_at_the_compacted_spacing() {
    for (d, dx) in [(0.5e-3, 0.525e-3), (1e-3, 1e-3)] {
        let kernel = isph::kernel::Kernel::<3>::new(isph::kernel::KernelKind::WendlandC2, 1.3 * dx);
        let norm = lattice_w_sum(&kernel, dx) * dx.powi(3);
        let mass = std::f64::consts::PI / 6.0 * d * d * d; // per unit ρ0
        let s = (std::f64::consts::PI / 6.0).cbrt() * d;
        let compacted = mass * lattice_w_sum(&kernel, s) / norm;
        let loose = mass * lattice_w_sum(&kernel, dx) / norm;
        println!(
            "melt of d = {d}: ρ/ρ0 {compacted:.4} at s = {:.3} dx, {loose:.4} on the powder lattice",
            s / dx
        );
        assert!(
            (compacted - 1.0).abs() < 0.02,
            "compacted melt at {compacted} ρ0"
        );
    }
}

/// A block of grains (d = Δx = 1 mm, 8 × 8 × 8, periodic in x and y over a 3-layer floor) melted in
/// place in one step (issue 15, G4 test 1). With the sphere mass the melt starts at 0.52 ρ0 on the
/// powder's lattice, falls together and must come to rest as a liquid at ρ0: mass exact (no
/// particle lost), no fluid particle ever below the floor's surface (z = 0, the wall lattice's top
/// row at −Δx/2), at rest at the end (v_max ≤ 1e-3 √(gH), the still-water aim of the projection)
/// and the summation density of the particles deeper than one kernel support below the highest
/// within 2 % of ρ0. Before the compressed-particle rule counted every particle at ρ ≥ ρ0 as
/// interior, two thirds of such a melt stayed flagged free surface (p = 0) at 1.3–1.5 ρ0 and sank
/// into the floor.
#[test]
fn a_melted_block_comes_to_rest_at_rest_density_above_the_floor() {
    let scene = Scene::parse(MELTED_BLOCK, "melted block", &[]).unwrap();
    scene.validate().unwrap();
    let mut sim = Simulation::<3>::new(scene).unwrap();
    let melt: Vec<usize> = (0..sim.particles.len())
        .filter(|&i| sim.particles.body[i] == 0)
        .collect();
    assert_eq!(melt.len(), 512);
    let mass0: f64 = melt.iter().map(|&a| sim.particles.mass[a]).sum();
    let mut lowest = f64::INFINITY;
    while sim.t < 0.4 - 1e-12 {
        sim.step_once().unwrap();
        for &a in &melt {
            lowest = lowest.min(sim.particles.x[a][2]);
        }
    }
    let p = &sim.particles;
    assert_eq!(p.len(), 512 + 192, "particles were removed");
    assert!(melt.iter().all(|&a| p.kind[a] == Kind::Fluid));
    let mass: f64 = melt.iter().map(|&a| p.mass[a]).sum();
    assert_eq!(mass, mass0);
    let rho0 = 3000.0;
    // The depth mass conservation asks for: N m/(ρ0 A).
    let depth = mass / (rho0 * 0.008 * 0.008);
    let top = melt.iter().map(|&a| p.x[a][2]).fold(0.0, f64::max);
    let deep: Vec<usize> = melt
        .iter()
        .copied()
        .filter(|&a| p.x[a][2] < top - 2.6e-3)
        .collect();
    let rho_deep = deep.iter().map(|&a| p.rho[a]).sum::<f64>() / deep.len() as f64 / rho0;
    let v_max = melt.iter().map(|&a| p.v[a].norm()).fold(0.0, f64::max);
    let v_bound = 1e-3 * (9.81 * depth).sqrt();
    println!(
        "melted block at t = {:.3} s: lowest z {lowest:.3e} m, v_max {v_max:.2e} m/s (bound \
         {v_bound:.2e}), ρ/ρ0 {rho_deep:.4} over {} deep particles",
        sim.t,
        deep.len()
    );
    assert!(lowest > 0.0, "a melt particle reached z = {lowest} m");
    assert!(v_max < v_bound, "v_max {v_max} m/s");
    assert!(deep.len() >= 64);
    assert!((rho_deep - 1.0).abs() < 0.02, "deep melt at {rho_deep} ρ0");
}

/// The melted-block scene: grains of flux heated by 1e8 W/m³ with a 1 J/kg latent heat melt in
/// the first step; viscosity 0.05 Pa s (molten flux is 4e-3 Pa s in the papers; the higher value
/// lets the 3 mm layer settle in a few tenths of a second).
const MELTED_BLOCK: &str = r#"
dim = 3
dx = 0.001
gravity = [0.0, 0.0, -9.81]
[domain]
min = [0.0, 0.0, -0.004]
max = [0.008, 0.008, 0.012]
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
name = "block"
kind = "grain"
material = "flux"
shape = { type = "box", min = [0.0, 0.0, 0.0], max = [0.008, 0.008, 0.008] }
[[bodies]]
name = "floor"
kind = "wall"
material = "floor"
shape = { type = "box", min = [0.0, 0.0, -0.003], max = [0.008, 0.008, 0.0] }
[fluid]
scheme = "ppe"
solver = "cholesky"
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
conductivity = 1.0
specific_heat = 1.0
melting_point = 310.0
latent_heat = 1.0
[[thermal.bodies]]
body = "block"
initial = 300.0
power = 1e8
"#;

/// A flux without latent heat whose conductivity triples once molten (Komen et al. 2017, l.49:
/// κ × 3 for the molten flux): the melting front passes through a block heated on one half, each
/// particle's conductivity jumping as it crosses T_m. Every implicit step must still converge (the
/// Newton tolerance, 1e-10 K) and close its energy balance to 1e-10, the conservation the thermal
/// step is held to elsewhere (`tests/heat_sources.rs`).
#[test]
fn a_conductivity_that_jumps_at_the_melting_point_keeps_every_step_converged_and_conservative() {
    let text = r#"
dim = 2
dx = 0.001
[domain]
min = [-0.01, -0.01]
max = [0.03, 0.02]
[time]
t_end = 0.1
dt = 1e-3
output_interval = 0.1
[[materials]]
name = "flux"
density = 1000.0
[[bodies]]
name = "hot"
kind = "solid"
material = "flux"
shape = { type = "box", min = [0.0, 0.0], max = [0.005, 0.005] }
[[bodies]]
name = "cold"
kind = "solid"
material = "flux"
shape = { type = "box", min = [0.005, 0.0], max = [0.012, 0.005] }
[thermal]
solver = "cholesky"
nonlinear_tolerance = 1e-10
[[thermal.materials]]
material = "flux"
conductivity = 4.0
liquid_conductivity = 12.0
specific_heat = 10.0
melting_point = 310.0
latent_heat = 0.0
melts_to = "none"
[[thermal.bodies]]
body = "hot"
initial = 300.0
power = 3e6
[[thermal.bodies]]
body = "cold"
initial = 300.0
"#;
    let scene = Scene::parse(text, "jumping conductivity", &[]).unwrap();
    scene.validate().unwrap();
    let mut sim = Simulation::<2>::new(scene).unwrap();
    let (mut unconverged, mut worst) = (0, 0.0f64);
    while sim.t < 0.1 * (1.0 - 1e-12) {
        let record = sim.step_once().unwrap();
        let th = record.thermal.unwrap();
        unconverged += usize::from(!th.thermal_converged);
        worst = worst.max(th.thermal_energy_balance.abs());
    }
    let p = &sim.particles;
    let molten = (0..p.len()).filter(|&a| p.thermal.molten_once[a]).count();
    println!(
        "jumping conductivity: {molten} of {} molten once, {unconverged} steps unconverged, worst balance {worst:.2e}",
        p.len()
    );
    assert!(
        molten > 30 && molten < p.len(),
        "{molten}: the front must cross the block"
    );
    assert_eq!(unconverged, 0);
    assert!(worst < 1e-10, "{worst}");
}

/// A frame's `state` names each particle's state of matter, on the timeline the enthalpy gives
/// analytically ([`heated`]): the plate (`melts_to = "none"`) is solid until T_m (10 ms), mushy on
/// its plateau, molten from 20 ms; the flux the same, fluid once molten. A third block starts fully
/// liquid at T_m and is cooled at −P: it is molten (fluid) while it gives up its latent heat
/// (ρL/P = 10 ms) and re-solidified slag after — not powder, though it was never seen melting.
#[test]
fn frames_name_each_particles_state_of_matter() {
    use isph::thermal::PhaseState;
    let text = TWO_BLOCKS.to_string()
        + r#"
[[bodies]]
name = "pool"
kind = "fluid"
material = "flux"
shape = { type = "box", min = [0.0, 0.012], max = [0.005, 0.017] }
[[thermal.bodies]]
body = "pool"
initial = 310.0
liquid_fraction = 1.0
power = -1e6
"#;
    let scene = Scene::parse(&text, "three blocks", &[]).unwrap();
    scene.validate().unwrap();
    let mut sim = Simulation::<2>::new(scene).unwrap();
    let state_of = |sim: &Simulation<2>, body: u16| -> Vec<Option<PhaseState>> {
        let frame = sim.frame();
        let state = frame
            .field("state")
            .expect("a thermal run's frames carry `state`");
        (0..sim.particles.len())
            .filter(|&i| sim.particles.body[i] == body)
            .map(|i| PhaseState::from_code(state.get(i)))
            .collect()
    };
    let mut seen = [0usize; 3];
    for _ in 0..40 {
        sim.step_once().unwrap();
        let t = sim.t;
        // The steps that end exactly on a kink of the timeline may fall either side by round-off.
        if [0.01, 0.02].iter().any(|k| (t - k).abs() < 1e-9) {
            continue;
        }
        let (_, fl) = heated(t);
        let heating = if fl <= 0.0 {
            PhaseState::Solid
        } else if fl < 1.0 {
            PhaseState::Mushy
        } else {
            PhaseState::Molten
        };
        for body in [0, 1] {
            assert!(
                state_of(&sim, body).iter().all(|s| *s == Some(heating)),
                "t = {t:.4}: body {body} not all {heating:?}"
            );
        }
        // Cooling from the top of the plateau: f_l = 1 − t/10 ms; fluid until f_l reaches 0.
        let cooled = if t < 0.01 {
            PhaseState::Molten
        } else {
            PhaseState::Resolidified
        };
        let pool = state_of(&sim, 2);
        assert!(
            pool.iter().all(|s| *s == Some(cooled)),
            "t = {t:.4}: pool {:?}, expected {cooled:?}",
            pool[0]
        );
        seen[heating as usize % 3] += 1;
    }
    // Every state of the heating timeline was seen.
    assert!(seen.iter().all(|&n| n > 0), "{seen:?}");
}
