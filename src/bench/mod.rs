//! Benchmarks behind `isph bench`: each reports its baseline measured in the same run.

pub mod tables;

use crate::kernel::{Kernel, KernelKind};
use crate::neighbours::{Domain, NeighbourList};
use crate::particles::Vector;
use std::time::Instant;

/// One row of the neighbour-search benchmark.
#[derive(Debug, Clone)]
pub struct NeighbourRow {
    /// Dimension.
    pub dim: usize,
    /// Particles.
    pub n: usize,
    /// Mean neighbours per particle.
    pub mean_neighbours: f64,
    /// Cell-list build [s] (median of the repetitions).
    pub build_s: f64,
    /// One traversal (density summation Σ m W) [s].
    pub traverse_s: f64,
    /// The exact list filtered from Verlet candidates with a skin of 0.1 radius [s] (median).
    pub filter_s: f64,
    /// The candidates' build (radius 1.1 × 2.6 dx, in index order) [s] (median).
    pub candidates_s: f64,
    /// Brute-force pair test at the same n [s], when measured.
    pub brute_s: Option<f64>,
}

/// A jittered lattice of about `n` particles at unit spacing in a cube/square; deterministic.
pub fn jittered_lattice<const D: usize>(n: usize, jitter: f64) -> (Vec<Vector<D>>, Domain<D>) {
    let side = (n as f64).powf(1.0 / D as f64).round().max(1.0) as usize;
    let total = side.pow(D as u32);
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    let mut rand = move || {
        // xorshift64*: reproducible jitter without a dependency.
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        (state.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut x = Vec::with_capacity(total);
    for m in 0..total {
        let mut r = m;
        let mut p = Vector::<D>::zeros();
        for k in 0..D {
            p[k] = (r % side) as f64 + 0.5 + jitter * (rand() - 0.5);
            r /= side;
        }
        x.push(p);
    }
    let dom = Domain {
        min: Vector::<D>::zeros(),
        max: Vector::<D>::from_element(side as f64),
        periodic: [false; D],
    };
    (x, dom)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Density summation Σ_b W_ab over a neighbour list (unit masses): the traversal every SPH step
/// does at least once.
pub fn density_sum<const D: usize>(
    x: &[Vector<D>],
    nl: &NeighbourList,
    k: &Kernel<D>,
    dom: &Domain<D>,
) -> Vec<f64> {
    let pairs = crate::operators::Pairs {
        x,
        nl,
        kernel: k,
        domain: dom,
        geometry: None,
    };
    pairs.density_sum(&vec![1.0; x.len()])
}

/// Build + one traversal at each size in `sizes`, h = 1.3 dx (support 2.6 dx); brute force where
/// n ≤ `brute_max`.
pub fn neighbours<const D: usize>(sizes: &[usize], brute_max: usize) -> Vec<NeighbourRow> {
    let h = 1.3;
    let kernel = Kernel::<D>::new(KernelKind::WendlandC2, h);
    let mut rows = Vec::new();
    for &n in sizes {
        let (x, dom) = jittered_lattice::<D>(n, 0.2);
        let reps = if x.len() <= 100_000 { 7 } else { 3 };
        let mut builds = Vec::new();
        let mut travs = Vec::new();
        let mut filters = Vec::new();
        let mut candidate_builds = Vec::new();
        let mut entries = 0;
        for _ in 0..reps {
            let t0 = Instant::now();
            let nl = NeighbourList::build(&x, kernel.support(), &dom);
            builds.push(t0.elapsed().as_secs_f64());
            let t0 = Instant::now();
            let candidates = NeighbourList::build_in_index_order(&x, 1.1 * kernel.support(), &dom);
            candidate_builds.push(t0.elapsed().as_secs_f64());
            let t0 = Instant::now();
            let exact = candidates.within(&x, kernel.support(), &dom);
            filters.push(t0.elapsed().as_secs_f64());
            assert_eq!(exact.entries(), nl.entries(), "filtered list differs");
            let t1 = Instant::now();
            let rho = density_sum(&x, &nl, &kernel, &dom);
            travs.push(t1.elapsed().as_secs_f64());
            std::hint::black_box(rho);
            entries = nl.entries();
        }
        let brute_s = (x.len() <= brute_max).then(|| {
            let t0 = Instant::now();
            let nl = NeighbourList::brute_force(&x, kernel.support(), &dom);
            let rho = density_sum(&x, &nl, &kernel, &dom);
            std::hint::black_box(rho);
            t0.elapsed().as_secs_f64()
        });
        rows.push(NeighbourRow {
            dim: D,
            n: x.len(),
            mean_neighbours: entries as f64 / x.len() as f64,
            build_s: median(builds),
            traverse_s: median(travs),
            filter_s: median(filters),
            candidates_s: median(candidate_builds),
            brute_s,
        });
    }
    rows
}

/// One row of the PPE benchmark: one solver on one pressure system, from a zero start.
#[derive(Debug, Clone)]
pub struct PpeRow {
    /// Dimension.
    pub dim: usize,
    /// Solver label.
    pub solver: String,
    /// PPE unknowns.
    pub unknowns: usize,
    /// Stored nonzeros of the matrix.
    pub nnz: usize,
    /// Symbolic analysis or preconditioner set-up [s].
    pub setup_s: f64,
    /// Numeric factorisation [s] (Cholesky).
    pub factor_s: f64,
    /// Triangular solves or iterations [s].
    pub solve_s: f64,
    /// Iterations (1 for Cholesky).
    pub iterations: usize,
    /// Relative residual reached.
    pub residual: f64,
}

impl PpeRow {
    /// Set-up, factorisation and solve together [s].
    pub fn total_s(&self) -> f64 {
        self.setup_s + self.factor_s + self.solve_s
    }
}

/// A still-water tank whose fluid column holds about `n` particles (square/cube column, dx = 1 cm).
pub fn tank_scene(
    dim: usize,
    n: usize,
    solver: &str,
) -> Result<crate::scene::Scene, crate::scene::SceneError> {
    let dx = 0.01;
    let side = ((n as f64).powf(1.0 / dim as f64).round() * dx).max(4.0 * dx);
    let v = |x: f64, z: f64| -> String {
        if dim == 2 {
            format!("[{x}, {z}]")
        } else {
            format!("[{x}, {x}, {z}]")
        }
    };
    let g = if dim == 2 {
        "[0.0, -9.81]"
    } else {
        "[0.0, 0.0, -9.81]"
    };
    let text = format!(
        r#"name = "bench_tank"
dim = {dim}
dx = {dx}
gravity = {g}
[domain]
min = {dmin}
max = {dmax}
[time]
t_end = 1.0
output_interval = 1.0
[[materials]]
name = "water"
density = 1000.0
viscosity = 1.0e-3
[[bodies]]
name = "water"
kind = "fluid"
material = "water"
shape = {{ type = "box", min = {zero}, max = {top} }}
[[bodies]]
name = "tank"
kind = "wall"
material = "water"
shape = {{ type = "container", min = {zero}, max = {wall}, layers = 3 }}
[fluid]
solver = "{solver}"
tolerance = 1e-8
"#,
        dmin = v(-0.05, -0.05),
        dmax = v(side + 0.05, side + 0.1),
        zero = v(0.0, 0.0),
        top = v(side, side),
        wall = v(side, side + 0.05),
    );
    let scene = crate::scene::Scene::parse(&text, "bench tank", &[])?;
    scene.validate()?;
    Ok(scene)
}

/// The pressure system of the first step of a still-water tank of about `n` fluid particles
/// ([`tank_scene`]), the matrix every solver of the PPE table is given, with the unknowns'
/// positions (for the fill-reducing order a run hands to a direct solver).
pub fn ppe_system<const D: usize>(n: usize) -> Result<PpeBench<D>, crate::sim::SimError> {
    let scene = tank_scene(D, n, "cholesky")?;
    let mut sim = crate::sim::Simulation::<D>::new(scene)?;
    let dt = sim.next_dt();
    let sys = sim.pressure_system(dt).ok_or_else(|| {
        crate::sim::SimError::Scene(crate::scene::SceneError::invalid(
            "fluid.scheme",
            "ppe",
            "the bench tank has no pressure system",
        ))
    })?;
    Ok(PpeBench {
        sys,
        x: sim.particles.x,
        reach: sim.kernel.support(),
    })
}

/// A pressure system of the benchmark and where its unknowns are.
pub struct PpeBench<const D: usize> {
    /// The system.
    pub sys: crate::fluid::ppe::PpeSystem,
    /// The particles' positions.
    pub x: Vec<Vector<D>>,
    /// The kernel support: the reach of a matrix coupling.
    pub reach: f64,
}

/// Solves the system with a fresh `solver` (no cached analysis) from p = 0, tolerance 1e-8. A
/// solver that takes an elimination order gets the one a run hands it
/// ([`crate::fluid::ppe::PpeSystem::elimination_order`]), its time counted in the set-up.
pub fn ppe_solve<const D: usize>(
    bench: &PpeBench<D>,
    solver: crate::linalg::SolverKind,
) -> Result<PpeRow, isph_solvers::SolveError> {
    let sys = &bench.sys;
    let mut s = solver.build(1e-8, 10_000);
    let t0 = Instant::now();
    if s.uses_ordering(&sys.a) {
        s.set_ordering(Some(sys.elimination_order(&bench.x, bench.reach)));
    }
    let ordering_s = t0.elapsed().as_secs_f64();
    let mut x = vec![0.0; sys.b.len()];
    let st = s.solve(&sys.a, &sys.b, &mut x)?;
    Ok(PpeRow {
        dim: D,
        solver: s.name(),
        unknowns: st.unknowns,
        nnz: st.nnz,
        setup_s: st.setup_s + ordering_s,
        factor_s: st.factor_s,
        solve_s: st.solve_s,
        iterations: st.iterations,
        residual: st.residual,
    })
}

/// One thermal step of [`thermal_step`].
#[derive(Debug, Clone)]
pub struct ThermalRow {
    /// Dimension.
    pub dim: usize,
    /// Solver name.
    pub solver: String,
    /// Unknowns (particles).
    pub unknowns: usize,
    /// Pair terms, mirror ghosts and face loads [s].
    pub terms_s: f64,
    /// Matrix assembly over all nonlinear iterations [s].
    pub assembly_s: f64,
    /// Linear solves over all nonlinear iterations [s].
    pub solve_s: f64,
    /// Whole thermal step [s].
    pub step_s: f64,
    /// Nonlinear iterations.
    pub nonlinear_iterations: u64,
    /// Linear iterations summed over them.
    pub linear_iterations: u64,
}

/// A steel block of about `n` particles (dx = 1 mm) at 300 K whose faces are held at 1800 K, with
/// the base metal's conductivity table 30–73 W/(m·K) over 300–1800 K (so the matrix changes every
/// step and every nonlinear iteration), stepped at 100 times the forward-Euler limit.
pub fn thermal_scene(
    dim: usize,
    n: usize,
    solver: &str,
) -> Result<crate::scene::Scene, crate::scene::SceneError> {
    let dx = 0.001;
    let side = ((n as f64).powf(1.0 / dim as f64).round() * dx).max(8.0 * dx);
    let v = |x: f64| -> String { vec![format!("{x}"); dim].join(", ") };
    let faces = if dim == 2 {
        r#"["x-", "x+", "y-", "y+"]"#
    } else {
        r#"["x-", "x+", "y-", "y+", "z-", "z+"]"#
    };
    // Forward Euler on the 5/7-point stencil: dt ≤ ρ c dx² / (2 D k_max).
    let dt = 100.0 * 7800.0 * 500.0 * dx * dx / (2.0 * dim as f64 * 73.0);
    let text = format!(
        r#"name = "bench_thermal"
dim = {dim}
dx = {dx}
[domain]
min = [{lo}]
max = [{hi}]
[time]
t_end = {t_end}
dt = {dt}
output_interval = {t_end}
[[materials]]
name = "steel"
density = 7800.0
[[bodies]]
name = "block"
kind = "solid"
material = "steel"
shape = {{ type = "box", min = [{zero}], max = [{top}] }}
[thermal]
solver = "{solver}"
tolerance = 1e-10
[[thermal.materials]]
material = "steel"
conductivity = [[300.0, 30.0], [1800.0, 73.0]]
specific_heat = 500.0
[[thermal.bodies]]
body = "block"
initial = 300.0
[[thermal.boundaries]]
body = "block"
faces = {faces}
temperature = 1800.0
"#,
        lo = v(-0.005),
        hi = v(side + 0.005),
        zero = v(0.0),
        top = v(side),
        t_end = 10.0 * dt,
    );
    let scene = crate::scene::Scene::parse(&text, "bench thermal", &[])?;
    scene.validate()?;
    Ok(scene)
}

/// Times the second thermal step of [`thermal_scene`] (the first fills the symbolic cache).
pub fn thermal_step<const D: usize>(
    n: usize,
    solver: &str,
) -> Result<ThermalRow, crate::sim::SimError> {
    let scene = thermal_scene(D, n, solver)?;
    let mut sim = crate::sim::Simulation::<D>::new(scene)?;
    sim.step_once()?;
    let r = sim.step_once()?;
    let th = r.thermal.as_ref();
    let f = |f: fn(&crate::thermal::ThermalReport) -> f64| th.map_or(f64::NAN, f);
    Ok(ThermalRow {
        dim: D,
        solver: solver.to_string(),
        unknowns: th.map_or(0, |t| t.thermal_unknowns),
        terms_s: f(|t| t.wall_thermal_terms_s),
        assembly_s: f(|t| t.wall_thermal_assemble_s),
        solve_s: f(|t| t.wall_thermal_solve_s),
        step_s: f(|t| t.wall_thermal_s),
        nonlinear_iterations: th.map_or(0, |t| t.thermal_nonlinear_iterations as u64),
        linear_iterations: th.map_or(0, |t| t.thermal_linear_iterations as u64),
    })
}

/// One row of [`dem_step`].
#[derive(Debug, Clone)]
pub struct DemRow {
    /// Grains.
    pub grains: usize,
    /// Contacts at the end.
    pub contacts: usize,
    /// DEM sub-steps timed.
    pub substeps: usize,
    /// Neighbour list builds [s] (one per scene step).
    pub neighbours_s: f64,
    /// Contact candidate refreshes [s].
    pub slots_s: f64,
    /// Force evaluations [s].
    pub forces_s: f64,
    /// The DEM part of the steps [s].
    pub dem_s: f64,
    /// Whole steps [s].
    pub total_s: f64,
}

/// A 3-D bed of about `n` flux grains (d = 0.5 mm, k = 100 N/m, μ = 0.1) packed simple-cubic with
/// 0.1 % overlap in a walled box under gravity — every grain touching its six neighbours, as in
/// a settled bed — timed over `steps` scene steps (up to `dem::MAX_STEPS_PER_LIST` DEM steps
/// each) after one warm-up step.
/// `kernel_list` builds the neighbour list at the kernel support 2h (what a scene with a fluid or
/// a thermal table uses; the baseline) instead of the DEM's own radius.
pub fn dem_step(n: usize, steps: usize, kernel_list: bool) -> Result<DemRow, crate::sim::SimError> {
    let d = 0.0005;
    let dx = 0.999 * d;
    let side = ((n as f64).powf(1.0 / 3.0).round() * dx).max(4.0 * dx);
    let text = format!(
        r#"name = "bench_dem"
dim = 3
dx = {dx}
h_over_dx = 1.3
gravity = [0.0, 0.0, -9.81]
[domain]
min = [-0.002, -0.002, -0.002]
max = [{m}, {m}, {m}]
[time]
t_end = 1.0
output_interval = 1.0
[[materials]]
name = "flux"
density = 3230.0
[[bodies]]
name = "bed"
kind = "grain"
material = "flux"
shape = {{ type = "box", min = [0.0, 0.0, 0.0], max = [{side}, {side}, {side}] }}
[[bodies]]
name = "box"
kind = "wall"
material = "flux"
shape = {{ type = "container", min = [0.0, 0.0, 0.0], max = [{side}, {side}, {top}], layers = 1 }}
[dem]
[[dem.materials]]
material = "flux"
diameter = {d}
stiffness = 100.0
restitution = 0.5
friction = 0.1
rolling_friction = 0.05
"#,
        m = side + 0.003,
        top = side + dx,
    );
    let scene = crate::scene::Scene::parse(&text, "bench dem", &[])?;
    scene.validate()?;
    let mut sim = crate::sim::Simulation::<3>::new(scene)?;
    if kernel_list && let Some(spec) = sim.scene.dem.clone() {
        let support = sim.kernel.support();
        sim.dem = Some(crate::dem::Dem::new(
            &spec,
            &sim.scene.setup(),
            &mut sim.particles,
            Some(support),
        )?);
    }
    sim.step_once()?;
    let mut row = DemRow {
        grains: 0,
        contacts: 0,
        substeps: 0,
        neighbours_s: 0.0,
        slots_s: 0.0,
        forces_s: 0.0,
        dem_s: 0.0,
        total_s: 0.0,
    };
    for _ in 0..steps {
        let r = sim.step_once()?;
        row.neighbours_s += r.wall_neighbours_s;
        row.total_s += r.wall_step_s;
        if let Some(d) = &r.dem {
            row.grains = d.dem_grains;
            row.contacts = d.dem_contacts;
            row.substeps += d.dem_substeps;
            row.slots_s += d.wall_dem_slots_s;
            row.forces_s += d.wall_dem_forces_s;
            row.dem_s += d.wall_dem_s;
        }
    }
    Ok(row)
}
