//! Fluid dynamics: the pressure schemes behind one interface.
//!
//! - `ppe` ([`ppe`]): the ISPH projection (Cummins & Rudman 1999; Shao & Lo 2003) — predictor,
//!   pressure Poisson equation assembled as a sparse SPD matrix and solved by the `isph-solvers`
//!   crate, corrector, particle shifting.
//!
//! One step of [`Fluid::step`]: summation density (normalised by the ideal-lattice kernel sum, so the
//! initial lattice has ρ = ρ0 exactly) → free surface ([`surface`]) → predictor u* = u + Δt (ν∇²u + g)
//! → PPE ([`ppe`]) → corrector u = u* − Δt ∇p/ρ0 with wall contact → positions x += Δt (uⁿ + uⁿ⁺¹)/2
//! → Fickian shifting ([`shifting`]).
//!
//! What still water needs, found the hard way and kept here so nobody removes it by accident:
//! - volumes and 1/ρ from the rest density ρ0: the summation density of a surface particle is low only
//!   because its support is cut; using it inflates its weights and pushes the surface up;
//! - the kernel-corrected gradient (Bonet & Lok 1999), exact for the hydrostatic field at walls and at
//!   the free surface; the symmetric form destabilises a compressed square lattice;
//! - in ∇·u* the walls move with Δt g, because their PPE rows already impose ∂p/∂n = ρ0 g·n;
//! - mirror ghosts for the air beyond free-surface neighbours in the Laplacian ([`ppe`]);
//! - walls push and never pull; the density-error term counts only compression next to the surface.

pub mod ppe;
pub mod shifting;
pub mod surface;

use crate::scene::SceneError;
use isph_solvers::{Cholesky, LinearSolver, Pcg, Preconditioner};
use serde::{Deserialize, Serialize};

/// Pressure scheme.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum SchemeKind {
    /// ISPH projection with a sparse pressure Poisson equation.
    #[default]
    Ppe,
}

/// Linear solver of the pressure Poisson equation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum SolverKind {
    /// faer sparse Cholesky.
    #[default]
    Cholesky,
    /// Conjugate gradients, Jacobi preconditioner.
    PcgJacobi,
    /// Conjugate gradients, IC(0) preconditioner.
    PcgIc0,
}

impl SolverKind {
    /// The solver object, with `tolerance` and `max_iterations` for the iterative ones.
    pub fn build(self, tolerance: f64, max_iterations: usize) -> Box<dyn LinearSolver> {
        let pcg = |p| {
            let mut s = Pcg::new(p, tolerance);
            s.max_iterations = max_iterations;
            Box::new(s) as Box<dyn LinearSolver>
        };
        match self {
            SolverKind::Cholesky => Box::new(Cholesky::new()),
            SolverKind::PcgJacobi => pcg(Preconditioner::Jacobi),
            SolverKind::PcgIc0 => pcg(Preconditioner::Ic0),
        }
    }
}

/// Source term of the pressure Poisson equation.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum SourceKind {
    /// ∇²p = (ρ0/Δt) ∇·u* (Cummins & Rudman 1999): α = 0.
    DivergenceFree,
    /// (ρ0 − ρ*)/Δt² with ρ* = ρ − Δt ρ0 ∇·u* (Shao & Lo 2003, linearised): α = 1.
    DensityInvariant,
    /// (ρ0/Δt) ∇·u* + α (ρ0 − ρ)/Δt² (Asai et al. 2012), α from `alpha`.
    #[default]
    Mixed,
}

/// Discrete pressure gradient of the corrector.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "snake_case")]
pub enum GradientKind {
    /// Kernel-corrected difference form (Bonet & Lok 1999), exact for linear fields: still water
    /// stays still, at walls and at the free surface.
    #[default]
    Corrected,
    /// Symmetric, momentum-conserving form (Monaghan 1992), repulsive under positive pressure; on a
    /// square lattice under hydrostatic compression its zeroth-order term drives a slow pairing mode.
    Symmetric,
}

fn default_tolerance() -> f64 {
    1e-8
}
fn default_max_iterations() -> usize {
    10_000
}
fn default_alpha() -> f64 {
    0.02
}
fn default_true() -> bool {
    true
}
fn default_shifting_coefficient() -> f64 {
    2.0
}

/// The `[fluid]` table.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FluidSpec {
    /// Pressure scheme.
    #[serde(default)]
    pub scheme: SchemeKind,
    /// PPE solver.
    #[serde(default)]
    pub solver: SolverKind,
    /// Relative residual tolerance of the iterative solvers.
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
    /// Iteration cap of the iterative solvers.
    #[serde(default = "default_max_iterations")]
    pub max_iterations: usize,
    /// PPE source term.
    #[serde(default)]
    pub source: SourceKind,
    /// Weight α of the density-error term for `source = "mixed"`, in [0, 1].
    #[serde(default = "default_alpha")]
    pub alpha: f64,
    /// Free surface where ∇·r falls below this fraction of its interior value (default 0.75 in 2-D,
    /// 0.8 in 3-D: Lee et al. 2008's 1.5 and 2.4).
    #[serde(default)]
    pub free_surface_threshold: Option<f64>,
    /// Pressure gradient of the corrector.
    #[serde(default)]
    pub pressure_gradient: GradientKind,
    /// Artificial viscosity coefficient α (Monaghan 1992) with the reference speed as velocity
    /// scale, in [0, 1]; 0 turns it off.
    #[serde(default)]
    pub artificial_viscosity: f64,
    /// Fickian particle shifting (Lind et al. 2012).
    #[serde(default = "default_true")]
    pub shifting: bool,
    /// Shifting coefficient A in δr = −A h |u| Δt ∇C, in [0, 10].
    #[serde(default = "default_shifting_coefficient")]
    pub shifting_coefficient: f64,
    /// Stop the run when a fluid speed exceeds this [m/s] (default 20 × the reference speed).
    #[serde(default)]
    pub velocity_bound: Option<f64>,
}

impl FluidSpec {
    /// The weight α of the density term (0, 1 or `alpha`).
    pub fn alpha(&self) -> f64 {
        match self.source {
            SourceKind::DivergenceFree => 0.0,
            SourceKind::DensityInvariant => 1.0,
            SourceKind::Mixed => self.alpha,
        }
    }

    /// Checks every value of the table.
    pub fn validate(&self) -> Result<(), SceneError> {
        if !(self.tolerance > 0.0 && self.tolerance < 1.0) {
            return Err(SceneError::invalid(
                "fluid.tolerance",
                self.tolerance,
                "must be in (0, 1)",
            ));
        }
        if self.max_iterations == 0 {
            return Err(SceneError::invalid(
                "fluid.max_iterations",
                0,
                "must be ≥ 1",
            ));
        }
        if !(0.0..=1.0).contains(&self.alpha) {
            return Err(SceneError::invalid(
                "fluid.alpha",
                self.alpha,
                "must be in [0, 1]",
            ));
        }
        if let Some(t) = self.free_surface_threshold
            && !(t > 0.0 && t < 1.0)
        {
            return Err(SceneError::invalid(
                "fluid.free_surface_threshold",
                t,
                "must be in (0, 1)",
            ));
        }
        if !(0.0..=10.0).contains(&self.shifting_coefficient) {
            return Err(SceneError::invalid(
                "fluid.shifting_coefficient",
                self.shifting_coefficient,
                "must be in [0, 10]",
            ));
        }
        if let Some(v) = self.velocity_bound
            && !(v > 0.0 && v.is_finite())
        {
            return Err(SceneError::invalid(
                "fluid.velocity_bound",
                v,
                "must be > 0 and finite",
            ));
        }
        Ok(())
    }
}

use crate::kernel::Kernel;
use crate::operators::{self, Pairs};
use crate::particles::{Kind, Particles, Vector};
use crate::scene::Scene;
use crate::sim::SimError;
use rayon::prelude::*;
use std::time::Instant;

/// The fluid module of a simulation: state kept between steps and the step itself.
pub struct Fluid<const D: usize> {
    /// Settings from the scene.
    pub spec: FluidSpec,
    gravity: Vector<D>,
    solver: Box<dyn LinearSolver>,
    /// Σ_b V_b W_ab on the ideal lattice (summation densities are divided by it).
    lattice_sum: f64,
    /// ∇·r of an interior particle on the ideal lattice (D × the gradient moment).
    lattice_div_r: f64,
    /// Lattice factors of the gradient/divergence (∇·r / D) and of the Brookshaw Laplacian: the
    /// operators are divided by them so that on the initial lattice they are exact for linear and
    /// quadratic fields, and the PPE Laplacian matches the divergence of the gradient.
    gradient_factor: f64,
    laplacian_factor: f64,
    threshold: f64,
    /// ρ0 and μ per particle (from its material).
    rho0: Vec<f64>,
    mu: Vec<f64>,
    /// Velocity above which the run stops [m/s].
    pub velocity_bound: f64,
    /// Velocity scale of the scene [m/s] (artificial viscosity).
    velocity_scale: f64,
    dx: f64,
    /// Free-surface flags of the last step.
    pub surface: Vec<bool>,
}

impl<const D: usize> Fluid<D> {
    /// Sets up the fluid module for a scene whose `[fluid]` table is `spec`.
    pub fn new(
        spec: FluidSpec,
        scene: &Scene,
        parts: &Particles<D>,
        kernel: &Kernel<D>,
        reference_speed: f64,
    ) -> Self {
        let g = scene.gravity();
        let gravity = Vector::<D>::from_fn(|k, _| g[k]);
        let rho0: Vec<f64> = parts
            .material
            .iter()
            .map(|&m| scene.materials[m as usize].density)
            .collect();
        let mu: Vec<f64> = parts
            .material
            .iter()
            .map(|&m| scene.materials[m as usize].viscosity)
            .collect();
        let solver = spec.solver.build(spec.tolerance, spec.max_iterations);
        let threshold = spec
            .free_surface_threshold
            .unwrap_or(if D == 2 { 0.75 } else { 0.8 });
        let velocity_bound = spec
            .velocity_bound
            .unwrap_or(20.0 * reference_speed.max(1e-3));
        let lattice_div_r = operators::lattice_position_divergence(kernel, scene.dx);
        Fluid {
            lattice_sum: operators::lattice_kernel_sum(kernel, scene.dx),
            lattice_div_r,
            gradient_factor: lattice_div_r / D as f64,
            laplacian_factor: operators::lattice_laplacian_moment(kernel, scene.dx),
            threshold,
            gravity,
            solver,
            rho0,
            mu,
            velocity_bound,
            velocity_scale: reference_speed,
            dx: scene.dx,
            surface: vec![false; parts.len()],
            spec,
        }
    }

    /// Wall contact: a fluid particle closer than 0.75 Δx to wall particles (at rest the nearest is Δx
    /// away) loses the part of its velocity that moves it further in, along n̂ = the mean direction
    /// away from those wall particles. This is the no-penetration condition applied kinematically;
    /// it matters for the free-surface particles of a thin front, which carry no pressure to hold
    /// them off a wall, and it adds no energy (unlike a repulsive force).
    fn wall_contact(
        &self,
        parts: &Particles<D>,
        pairs: &Pairs<D>,
        a: usize,
        v: Vector<D>,
    ) -> Vector<D> {
        let r0 = 0.75 * self.dx;
        let mut n = Vector::<D>::zeros();
        pairs.for_each(a, |b, r_ab, r| {
            if parts.kind[b].is_boundary() && r < r0 && r > 0.0 {
                n += r_ab / r * (r0 - r);
            }
        });
        let len = n.norm();
        if len == 0.0 {
            return v;
        }
        let n = n / len;
        let vn = v.dot(&n);
        if vn < 0.0 { v - n * vn } else { v }
    }

    /// Name of the scheme and solver, e.g. `ppe:cholesky`.
    pub fn label(&self) -> String {
        format!("ppe:{}", self.solver.name())
    }

    /// Largest fluid speed [m/s].
    pub fn max_speed(parts: &Particles<D>) -> f64 {
        (0..parts.len())
            .filter(|&i| parts.kind[i] == Kind::Fluid)
            .map(|i| parts.v[i].norm())
            .fold(0.0, f64::max)
    }

    /// One projection step of length `dt` on the pairs of the current positions.
    pub fn step(
        &mut self,
        parts: &mut Particles<D>,
        pairs: &Pairs<D>,
        dt: f64,
    ) -> Result<serde_json::Value, SimError> {
        let t_start = Instant::now();
        let n = parts.len();
        let kernel = pairs.kernel;
        // Summation density normalised by the lattice sum, so the initial lattice has ρ = ρ0 exactly.
        let sum = pairs.density_sum(&parts.mass);
        for a in 0..n {
            parts.rho[a] = if parts.kind[a] == Kind::Fluid {
                sum[a] / self.lattice_sum
            } else {
                self.rho0[a]
            };
        }
        // Particle volumes from the rest density: the flow is incompressible, and the summation
        // density of a particle near the free surface is low only because its support is cut. Using it
        // would inflate the surface particles' weights and depress the pressure one row below.
        let volume: Vec<f64> = (0..n).map(|a| parts.mass[a] / self.rho0[a]).collect();
        let surface = surface::detect(parts, pairs, &volume, self.lattice_div_r, self.threshold);
        // Predictor: u* = u + Δt (ν∇²u + g), Morris et al. (1997) eq. 8; walls are at rest (no-slip)
        // for viscosity. In ∇·u* the walls carry Δt g too: their PPE rows impose ∂p/∂n = ρ0 g·n,
        // which already balances gravity at the wall, so a velocity jump Δt g must not be counted
        // as compression a second time.
        let u_star: Vec<Vector<D>> = (0..n)
            .into_par_iter()
            .with_min_len(512)
            .map(|a| {
                if parts.kind[a] != Kind::Fluid {
                    return if parts.kind[a].is_boundary() {
                        self.gravity * dt
                    } else {
                        Vector::<D>::zeros()
                    };
                }
                let mut visc = Vector::<D>::zeros();
                pairs.for_each(a, |b, _, r| {
                    let kb = parts.kind[b];
                    if r == 0.0 || !(kb == Kind::Fluid || kb.is_boundary()) {
                        return;
                    }
                    let mu_b = if kb == Kind::Fluid {
                        self.mu[b]
                    } else {
                        self.mu[a]
                    };
                    let vb = if kb == Kind::Fluid {
                        parts.v[b]
                    } else {
                        Vector::<D>::zeros()
                    };
                    let c = parts.mass[b] * (self.mu[a] + mu_b) / (self.rho0[a] * self.rho0[b])
                        * kernel.laplacian_factor(r)
                        / self.laplacian_factor;
                    visc += (parts.v[a] - vb) * c;
                    // Artificial viscosity (Monaghan 1992, eq. 4.2) with the scene's velocity scale in
                    // place of the sound speed: damps particle-scale modes, only between approaching pairs.
                    let u_ab = parts.v[a] - vb;
                    let r_ab = pairs.domain.displacement(&pairs.x[a], &pairs.x[b]);
                    let approach = u_ab.dot(&r_ab);
                    if self.spec.artificial_viscosity > 0.0 && approach < 0.0 {
                        let h = kernel.h();
                        let rho_bar = 0.5 * (self.rho0[a] + self.rho0[b]);
                        let pi_ab =
                            -self.spec.artificial_viscosity * self.velocity_scale * h * approach
                                / (rho_bar * (r * r + 0.01 * h * h));
                        visc -= kernel.grad(&r_ab, r) * (parts.mass[b] * pi_ab);
                    }
                });
                parts.v[a] + (visc + self.gravity) * dt
            })
            .collect();
        let in_fluid_problem =
            |b: usize| parts.kind[b] == Kind::Fluid || parts.kind[b].is_boundary();
        let correction =
            operators::gradient_correction(pairs, &volume, in_fluid_problem, self.gradient_factor);
        // The divergence pairs with the gradient: the uncorrected form (divided by the lattice factor)
        // with the symmetric gradient, the corrected form with the corrected gradient. A mismatched
        // pair makes the projection non-normal and lets wall modes grow.
        let plain = nalgebra::SMatrix::<f64, D, D>::identity() / self.gradient_factor;
        let div_operator = match self.spec.pressure_gradient {
            GradientKind::Symmetric => None,
            GradientKind::Corrected => Some(correction.as_slice()),
        };
        let div_u = divergence(
            parts,
            pairs,
            &volume,
            &u_star,
            div_operator,
            self.gradient_factor,
        );
        let t_pre = t_start.elapsed().as_secs_f64();

        let near_surface: Vec<bool> = (0..n)
            .into_par_iter()
            .with_min_len(1024)
            .map(|a| surface[a] || pairs.nl.of(a).iter().any(|&b| surface[b as usize]))
            .collect();
        let t0 = Instant::now();
        let sys = ppe::assemble(&ppe::PpeInput {
            parts,
            pairs,
            volume: &volume,
            surface: &surface,
            near_surface: &near_surface,
            div_u: &div_u,
            rho0: &self.rho0,
            gravity: self.gravity,
            alpha: self.spec.alpha(),
            dt,
            laplacian_factor: self.laplacian_factor,
        });
        let t_assembly = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let mut p: Vec<f64> = sys.particle_of.iter().map(|&a| parts.p[a]).collect();
        let stats = self
            .solver
            .solve(&sys.a, &sys.b, &mut p)
            .map_err(|e| SimError::Solver {
                t_step: dt,
                source: e,
            })?;
        let t_solve = t1.elapsed().as_secs_f64();

        let t2 = Instant::now();
        parts.p.iter_mut().for_each(|v| *v = 0.0);
        for (i, &a) in sys.particle_of.iter().enumerate() {
            parts.p[a] = p[i];
        }
        // Corrector: u = u* − Δt ∇p/ρ. Walls push and never pull. In the symmetric form a wall enters
        // with max(p_w, 0) (Adami et al. 2012): the hydrostatic extension is negative above the
        // waterline. In the difference forms a wall enters with no less than the hydrostatic
        // extrapolation from the fluid particle, max(p_w, p_a + ρ0 g·(x_w − x_a)): equal to p_w in
        // equilibrium, but a fluid particle whose pressure spikes is not drawn into the wall.
        let p_wall_symmetric = |b: usize| parts.p[b].max(0.0);
        let p_wall_difference = |a: usize, b: usize, r_ab: &Vector<D>| {
            parts.p[b].max(parts.p[a] - self.rho0[a] * self.gravity.dot(r_ab))
        };
        let accel: Vec<Vector<D>> = (0..n)
            .into_par_iter()
            .with_min_len(512)
            .map(|a| {
                if parts.kind[a] != Kind::Fluid {
                    return Vector::<D>::zeros();
                }
                let mut g = Vector::<D>::zeros();
                // Free-surface particles always use the corrected form: with p = 0 on them the symmetric
                // form sees only the pressure below, gives half the support and lets the surface sink.
                let symmetric =
                    self.spec.pressure_gradient == GradientKind::Symmetric && !surface[a];
                if symmetric {
                    // ρ_a Σ_b m_b (p_a/ρ_a² + p_b/ρ_b²) ∇_a W_ab (Monaghan 1992, eq. 3.3): conserves momentum
                    // and is repulsive between particles under positive pressure, so they do not clump.
                    let pa = parts.p[a].max(0.0) / (self.rho0[a] * self.rho0[a]);
                    pairs.for_each(a, |b, r_ab, r| {
                        if in_fluid_problem(b) {
                            let pb_raw = if parts.kind[b].is_boundary() {
                                p_wall_symmetric(b)
                            } else {
                                parts.p[b].max(0.0)
                            };
                            let pb = pb_raw / (self.rho0[b] * self.rho0[b]);
                            g += kernel.grad(&r_ab, r) * (parts.mass[b] * (pa + pb));
                        }
                    });
                    -g / self.gradient_factor
                } else {
                    // Σ_b V_b (p_b − p_a) ∇̃_a W_ab, kernel-corrected (Bonet & Lok 1999): exact for linear
                    // p; Lind et al. (2012) pair it with shifting, which keeps particles from clumping.
                    pairs.for_each(a, |b, r_ab, r| {
                        if in_fluid_problem(b) {
                            let pb = if parts.kind[b].is_boundary() {
                                p_wall_difference(a, b, &r_ab)
                            } else {
                                parts.p[b]
                            };
                            g += kernel.grad(&r_ab, r) * (volume[b] * (pb - parts.p[a]));
                        }
                    });
                    let c = if self.spec.pressure_gradient == GradientKind::Corrected || surface[a]
                    {
                        &correction[a]
                    } else {
                        &plain
                    };
                    -(c * g) / self.rho0[a]
                }
            })
            .collect();
        let v_new: Vec<Vector<D>> = (0..n)
            .into_par_iter()
            .with_min_len(512)
            .map(|a| {
                if parts.kind[a] == Kind::Fluid {
                    self.wall_contact(parts, pairs, a, u_star[a] + accel[a] * dt)
                } else {
                    parts.v[a]
                }
            })
            .collect();
        let div_after = divergence(
            parts,
            pairs,
            &volume,
            &v_new,
            div_operator,
            self.gradient_factor,
        );
        let shift = if self.spec.shifting {
            shifting::displacements(
                parts,
                pairs,
                &volume,
                &near_surface,
                self.spec.shifting_coefficient,
                self.dx,
                dt,
            )
        } else {
            vec![Vector::<D>::zeros(); n]
        };
        // Positions: x += Δt (u^n + u^{n+1})/2 (Cummins & Rudman 1999, eq. 18), then the shift.
        for a in 0..n {
            if parts.kind[a] == Kind::Fluid {
                parts.x[a] += (parts.v[a] + v_new[a]) * (0.5 * dt) + shift[a];
                parts.v[a] = v_new[a];
            }
        }
        // Diagnostics over fluid particles off the free surface.
        let (mut max_rho, mut sum_rho, mut max_div, mut count) = (0.0f64, 0.0, 0.0f64, 0usize);
        for a in 0..n {
            if parts.kind[a] == Kind::Fluid && !near_surface[a] {
                let e = (parts.rho[a] / self.rho0[a] - 1.0).abs();
                max_rho = max_rho.max(e);
                sum_rho += e;
                max_div = max_div.max(div_after[a].abs());
                count += 1;
            }
        }
        let t_rest = t_pre + t2.elapsed().as_secs_f64();
        let surface_count = surface.iter().filter(|s| **s).count();
        self.surface = surface;
        for a in 0..n {
            if parts.kind[a] == Kind::Fluid && parts.v[a].norm() > self.velocity_bound {
                return Err(SimError::VelocityBound {
                    particle: a,
                    position: parts.x[a].iter().copied().collect(),
                    speed: parts.v[a].norm(),
                    bound: self.velocity_bound,
                });
            }
        }
        Ok(serde_json::json!({
            "scheme": self.label(),
            "unknowns": stats.unknowns,
            "nnz": stats.nnz,
            "factor_nnz": stats.factor_nnz,
            "pinned": sys.pinned,
            "iterations": stats.iterations,
            "residual": stats.residual,
            "reused_symbolic": stats.reused_symbolic,
            "free_surface_particles": surface_count,
            "density_error_max": max_rho,
            "density_error_mean": if count > 0 { sum_rho / count as f64 } else { 0.0 },
            "divergence_max": max_div,
            "kinetic_energy": parts.kinetic_energy(Kind::Fluid),
            "wall_assembly_s": t_assembly,
            "wall_solve_s": t_solve,
            "wall_solve_setup_s": stats.setup_s,
            "wall_solve_factor_s": stats.factor_s,
            "wall_rest_s": t_rest,
        }))
    }
}

/// ∇·u_a = Σ_b V_b (u_b − u_a)·∇_a W_ab over fluid and wall neighbours (walls at rest).
/// With the kernel-gradient correction `c` of each particle, or (None) divided by the lattice
/// gradient factor `factor`.
fn divergence<const D: usize>(
    parts: &Particles<D>,
    pairs: &Pairs<D>,
    volume: &[f64],
    u: &[Vector<D>],
    c: Option<&[nalgebra::SMatrix<f64, D, D>]>,
    factor: f64,
) -> Vec<f64> {
    (0..parts.len())
        .into_par_iter()
        .with_min_len(512)
        .map(|a| {
            if parts.kind[a] != Kind::Fluid {
                return 0.0;
            }
            let mut s = 0.0;
            pairs.for_each(a, |b, r_ab, r| {
                let kb = parts.kind[b];
                if kb == Kind::Fluid || kb.is_boundary() {
                    let g = pairs.kernel.grad(&r_ab, r);
                    let g = match c {
                        Some(c) => c[a] * g,
                        None => g / factor,
                    };
                    s += volume[b] * (u[b] - u[a]).dot(&g);
                }
            });
            s
        })
        .collect()
}
