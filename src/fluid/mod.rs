//! Fluid dynamics: three pressure schemes on the same particles, walls and output.
//!
//! - `ppe` ([`projection`], [`ppe`]): the ISPH projection (Cummins & Rudman 1999; Shao & Lo 2003) —
//!   predictor, pressure Poisson equation assembled as a sparse SPD matrix and solved by the
//!   `isph-solvers` crate, corrector, particle shifting.
//! - `homogenise` ([`homogenise`]): the explicit, matrix-free density-homogenising iteration.
//! - `wcsph` ([`wcsph`]): weakly compressible SPH with the Tait equation of state and δ-SPH, the
//!   explicit reference.
//!
//! What they share lives here: summation density, free-surface flags, the predictor
//! u* = u + Δt (ν∇²u + Π + g), wall contact, shifting and the diagnostics every scheme reports
//! (density error, ∇·u, kinetic energy, pressure iterations), so that `isph compare` compares
//! pressure schemes and nothing else.
//!
//! One projection step: summation density (normalised by the ideal-lattice kernel sum, so the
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
//! - ghosts for the air beyond the free surface in the Laplacian, reflected across the local surface
//!   plane fitted through the surface particles ([`ppe`]): exact for the hydrostatic field;
//! - a separate smoothed surface normal for the shifting's tangential rule ([`surface::normals`]);
//! - next to the surface the density-error term sees the summation density completed by the same
//!   ghosts ([`ppe`]), so the surface rows keep their spacing;
//! - walls enter the gradient with their PPE pressure, unbounded: a "push, never pull" bound sits at
//!   its kink in still water and grows a vertical mode by a fixed factor per step (the 3-D tank broke
//!   up at 11.3 s); wall contact keeps particles out instead.

pub mod capillary;
mod gradient;
pub mod homogenise;
pub mod ppe;
mod predictor;
pub mod projection;
pub mod scheme;
pub mod shifting;
pub mod spec;
pub mod surface;
mod walls;
pub mod wcsph;

pub(crate) use gradient::divergence;
pub use scheme::PressureScheme;
pub use spec::{
    FluidSpec, GradientKind, GrainCoupling, SchemeKind, ShiftingVelocity, SolverKind, SourceKind,
};

use crate::kernel::Kernel;
use crate::models::Loads;
use crate::operators::{self, PairTerm, Pairs};
use crate::particles::{FluidColumns, Kind, Particles, Vector};
use crate::setup::Setup;
use rayon::prelude::*;
use serde::Serialize;

/// Why a fluid step failed.
#[derive(Debug, thiserror::Error)]
pub enum FluidError {
    /// The pressure solve failed.
    #[error("pressure solve failed (step dt = {t_step:.3e} s): {source}")]
    Solver {
        /// The step being taken.
        t_step: f64,
        /// Solver error.
        #[source]
        source: isph_solvers::SolveError,
    },
    /// A fluid particle moved faster than the velocity bound.
    #[error(
        "particle {particle} at {position:?} reached speed {speed:.4e} m/s, beyond the bound {bound:.4e} m/s (fluid.velocity_bound)"
    )]
    VelocityBound {
        /// Particle id.
        particle: usize,
        /// Its position.
        position: Vec<f64>,
        /// Its speed.
        speed: f64,
        /// The bound.
        bound: f64,
    },
}

/// What one fluid step reports; the step's diagnostics record is written from it.
#[derive(Debug, Clone, Serialize)]
pub struct FluidReport {
    /// The scheme's label ([`PressureScheme::label`]).
    pub scheme: String,
    /// Pressure iterations (PCG or the homogenising loop; 0 for explicit schemes).
    pub iterations: usize,
    /// Particles flagged as free surface.
    pub free_surface_particles: usize,
    /// max |ρ/ρ0 − 1| over fluid particles away from the free surface.
    pub density_error_max: f64,
    /// Mean |ρ/ρ0 − 1| over the same particles.
    pub density_error_mean: f64,
    /// max |∇·u| of the new velocity [1/s] over the same particles.
    pub divergence_max: f64,
    /// Mean |∇·u| [1/s].
    pub divergence_mean: f64,
    /// Kinetic energy of the fluid [J (per metre in 2-D)].
    pub kinetic_energy: f64,
    /// What only this scheme reports.
    #[serde(flatten)]
    pub details: Option<SchemeDetails>,
}

/// The part of a [`FluidReport`] that belongs to one scheme.
#[derive(Debug, Clone, Serialize)]
#[serde(untagged)]
pub enum SchemeDetails {
    /// The projection's linear system and phase times.
    Projection(projection::ProjectionReport),
    /// The homogenising loop's convergence.
    Homogenise(homogenise::HomogeniseReport),
}

/// Kernel-gradient correction matrix of one particle.
pub(crate) type Correction<const D: usize> = nalgebra::SMatrix<f64, D, D>;

/// How a scheme moves positions once the new velocity is known.
#[derive(Clone, Copy, PartialEq, Eq)]
pub(crate) enum PositionUpdate {
    /// x += Δt (uⁿ + uⁿ⁺¹)/2 (Cummins & Rudman 1999, eq. 18).
    Trapezoid,
    /// x += Δt uⁿ⁺¹: the positions whose density the scheme has checked (homogenise), or the
    /// symplectic-Euler drift (wcsph).
    Forward,
}

/// What a scheme hands to [`FluidCore::finish`].
pub(crate) struct StepEnd<'a, const D: usize> {
    /// The scheme's label, for the report.
    pub scheme: String,
    /// V = m/ρ0.
    pub volume: &'a [f64],
    /// New velocity before wall contact.
    pub velocity: Vec<Vector<D>>,
    /// Free-surface flags and free-surface particles with their neighbours.
    pub surface: Vec<bool>,
    pub near_surface: Vec<bool>,
    /// Outward surface normals of the near-surface particles ([`surface::normals`]).
    pub normal: Vec<Vector<D>>,
    /// Kernel-gradient correction (for the ∇·u diagnostic).
    pub correction: &'a [Correction<D>],
    /// Position update rule.
    pub positions: PositionUpdate,
    /// Pressure iterations of this step (PCG or homogenising loop; 0 for explicit schemes).
    pub iterations: usize,
}

/// The fluid module of a simulation: the state and operators every scheme shares, and the scheme.
pub struct Fluid<const D: usize> {
    /// Shared state and operators.
    pub core: FluidCore<D>,
    /// The pressure scheme ([`scheme::build`]).
    pub(crate) scheme: Box<dyn PressureScheme<D>>,
}

impl<const D: usize> Fluid<D> {
    /// Sets up the fluid module for a scene whose `[fluid]` table is `spec`.
    pub fn new(
        spec: FluidSpec,
        setup: &Setup,
        parts: &mut Particles<D>,
        kernel: &Kernel<D>,
        reference_speed: f64,
    ) -> Self {
        let scheme = scheme::build::<D>(&spec, kernel, setup.dx, reference_speed);
        let core = FluidCore::new(spec, scheme.as_ref(), setup, parts, kernel, reference_speed);
        Fluid { core, scheme }
    }

    /// Gives particles appended since the last call their fluid state
    /// ([`crate::sim::Simulation::append`]).
    pub fn grow(&self, setup: &Setup, parts: &mut Particles<D>) {
        FluidCore::<D>::fill_columns(setup, parts);
    }

    /// The scheme's label ([`PressureScheme::label`]).
    pub fn label(&self) -> String {
        self.scheme.label()
    }

    /// Speed of sound of a compressible scheme [m/s] (`None` for the incompressible ones).
    pub fn sound_speed(&self) -> Option<f64> {
        self.scheme.sound_speed()
    }

    /// The per-particle fields the fluid writes to frames: `free_surface` (1 on the flagged
    /// particles of the last step).
    pub fn frame_fields(&self, parts: &Particles<D>) -> Vec<(String, Vec<f64>)> {
        if parts.fluid.surface.len() != parts.len() {
            return Vec::new();
        }
        let flags = parts
            .fluid
            .surface
            .iter()
            .map(|&s| if s { 1.0 } else { 0.0 })
            .collect();
        vec![("free_surface".to_string(), flags)]
    }

    /// Largest fluid speed [m/s].
    pub fn max_speed(parts: &Particles<D>) -> f64 {
        (0..parts.len())
            .filter(|&i| parts.kind[i] == Kind::Fluid)
            .map(|i| parts.v[i].norm())
            .fold(0.0, f64::max)
    }

    /// The pressure system the scheme would solve in a step of length `dt` ([`PressureScheme::pressure_system`]).
    pub fn pressure_system(
        &mut self,
        parts: &mut Particles<D>,
        pairs: &Pairs<D>,
        loads: &Loads<D>,
        dt: f64,
    ) -> Option<ppe::PpeSystem> {
        self.scheme
            .pressure_system(&mut self.core, parts, pairs, loads, dt)
    }

    /// One step of length `dt` of the scene's pressure scheme on the pairs of the current positions.
    pub fn step(
        &mut self,
        parts: &mut Particles<D>,
        pairs: &Pairs<D>,
        loads: &Loads<D>,
        dt: f64,
    ) -> Result<FluidReport, FluidError> {
        self.scheme.step(&mut self.core, parts, pairs, loads, dt)
    }
}

/// State kept between steps and the operators every scheme shares.
pub struct FluidCore<const D: usize> {
    /// Settings from the scene.
    pub spec: FluidSpec,
    gravity: Vector<D>,
    /// Σ_b V_b W_ab on the ideal lattice (summation densities are divided by it).
    pub(crate) lattice_sum: f64,
    /// ∇·r of an interior particle on the ideal lattice (D × the gradient moment).
    lattice_div_r: f64,
    /// Lattice factors of the gradient/divergence (∇·r / D) and of the Brookshaw Laplacian: the
    /// operators are divided by them so that on the initial lattice they are exact for linear and
    /// quadratic fields, and the PPE Laplacian matches the divergence of the gradient.
    pub(crate) gradient_factor: f64,
    laplacian_factor: f64,
    threshold: f64,
    /// Velocity above which the run stops [m/s].
    pub velocity_bound: f64,
    /// Artificial viscosity coefficient and its velocity scale [m/s]: the reference speed, or c0
    /// for a compressible scheme.
    artificial_viscosity: f64,
    velocity_scale: f64,
    /// The density is the summation density ([`PressureScheme::summation_density`]).
    density_is_summation: bool,
    /// Per scene body, the apparent surface velocity of a driven body (viscosity only).
    surface_velocity: Vec<Vector<D>>,
    dx: f64,
}

impl<const D: usize> FluidCore<D> {
    /// The shared state for `scheme` on a scene whose `[fluid]` table is `spec`.
    fn new(
        spec: FluidSpec,
        scheme: &dyn PressureScheme<D>,
        setup: &Setup,
        parts: &mut Particles<D>,
        kernel: &Kernel<D>,
        reference_speed: f64,
    ) -> Self {
        let g = &setup.gravity;
        let gravity = Vector::<D>::from_fn(|k, _| g[k]);
        parts.fluid = FluidColumns {
            resolved_grains: spec.grains == GrainCoupling::Resolved,
            ..FluidColumns::default()
        };
        Self::fill_columns(setup, parts);
        let threshold = spec
            .free_surface_threshold
            .unwrap_or(if D == 2 { 0.75 } else { 0.8 });
        let velocity_bound = spec
            .velocity_bound
            .unwrap_or(20.0 * reference_speed.max(1e-3));
        let lattice_div_r = operators::lattice_position_divergence(kernel, setup.dx);
        FluidCore {
            lattice_sum: operators::lattice_kernel_sum(kernel, setup.dx),
            lattice_div_r,
            gradient_factor: lattice_div_r / D as f64,
            laplacian_factor: operators::lattice_laplacian_moment(kernel, setup.dx),
            threshold,
            gravity,
            velocity_bound,
            artificial_viscosity: spec
                .artificial_viscosity
                .unwrap_or(scheme.default_artificial_viscosity()),
            velocity_scale: scheme.sound_speed().unwrap_or(reference_speed),
            density_is_summation: scheme.summation_density(),
            surface_velocity: crate::setup::surface_velocities::<D>(setup.bodies),
            dx: setup.dx,
            spec,
        }
    }

    /// Fills the fluid columns of the particles that have none yet (all at set-up, the appended
    /// ones later): their material's ρ0 and μ, no surface flag.
    fn fill_columns(setup: &Setup, parts: &mut Particles<D>) {
        let from = parts.fluid.rho0.len();
        for a in from..parts.len() {
            let m = &setup.materials[parts.material[a] as usize];
            parts.fluid.rho0.push(m.density);
            parts.fluid.mu.push(m.viscosity);
            parts.fluid.surface.push(false);
        }
    }

    /// Summation density of the fluid particles normalised by the lattice sum (so the initial
    /// lattice has ρ = ρ0 exactly), boundaries counted with [`density_mass`]; ρ0 for the others.
    fn summation_density(&self, parts: &mut Particles<D>, pairs: &Pairs<D>) {
        let rho: Vec<f64> = (0..parts.len())
            .into_par_iter()
            .with_min_len(512)
            .map(|a| {
                if parts.kind[a] != Kind::Fluid {
                    return parts.fluid.rho0[a];
                }
                mass_sum(parts, pairs, a, |_, t| t.w) / self.lattice_sum
            })
            .collect();
        parts.rho = rho;
    }

    /// Particle volumes from the rest density, V = m/ρ0: the flow is incompressible, and the
    /// summation density of a particle near the free surface is low only because its support is
    /// cut. Using it would inflate the surface particles' weights and depress the pressure one row
    /// below.
    /// A resolved grain's is the cell it stands for ([`Particles::fluid_mass`]).
    fn rest_volumes(&self, parts: &Particles<D>) -> Vec<f64> {
        (0..parts.len())
            .map(|a| parts.fluid_mass(a) / parts.fluid.rho0[a])
            .collect()
    }

    /// Free-surface flags, the flags of surface particles together with their neighbours, and the
    /// outward surface normals of the latter.
    #[allow(clippy::type_complexity)]
    fn free_surface(
        &self,
        parts: &Particles<D>,
        pairs: &Pairs<D>,
        volume: &[f64],
    ) -> (Vec<bool>, Vec<bool>, Vec<Vector<D>>) {
        let mut surface = if self.spec.free_surface {
            surface::detect(parts, pairs, volume, self.lattice_div_r, self.threshold)
        } else {
            vec![false; parts.len()]
        };
        if self.density_is_summation {
            // Summation density above ρ0 means compressed, not free surface, whatever ∇·r or the
            // colour gradient say: a cut support holds less than a full one (0.6-0.8 ρ0 on a top
            // row), and a p = 0 row could never part it (a melted block settling, tests/phase_rules;
            // WCSPH's continuity density is ≈ ρ0 at a surface, so it is not asked).
            for (a, s) in surface.iter_mut().enumerate() {
                if *s && parts.rho[a] > surface::COMPRESSED * parts.fluid.rho0[a] {
                    *s = false;
                }
            }
        }
        let near_surface: Vec<bool> = (0..parts.len())
            .into_par_iter()
            .with_min_len(1024)
            .map(|a| surface[a] || pairs.nl.of(a).iter().any(|&b| surface[b as usize]))
            .collect();
        let normal = surface::normals(parts, pairs, volume, &near_surface);
        (surface, near_surface, normal)
    }

    /// Kernel-gradient correction of the fluid particles (the only ones whose correction any
    /// operator reads) over fluid and boundary neighbours.
    fn correction(
        &self,
        parts: &Particles<D>,
        pairs: &Pairs<D>,
        volume: &[f64],
    ) -> Vec<Correction<D>> {
        operators::gradient_correction(
            pairs,
            volume,
            |a| parts.kind[a] == Kind::Fluid,
            |b| in_fluid_problem(parts, b),
            self.gradient_factor,
        )
    }

    /// Adds to the fluid pressures the hydrostatic pressure ρ0 |g| d at the depth d below the top
    /// of each particle's body: the start of the explicit schemes, which would otherwise let still
    /// water fall until its compression builds the pressure up.
    fn add_hydrostatic_pressure(&self, parts: &mut Particles<D>) {
        let g = self.gravity.norm();
        if g == 0.0 {
            return;
        }
        let up = -self.gravity / g;
        let bodies = parts
            .body
            .iter()
            .map(|&b| b as usize + 1)
            .max()
            .unwrap_or(0);
        let mut top = vec![f64::NEG_INFINITY; bodies];
        for a in 0..parts.len() {
            if parts.kind[a] == Kind::Fluid {
                let b = parts.body[a] as usize;
                top[b] = top[b].max(parts.x[a].dot(&up));
            }
        }
        for a in 0..parts.len() {
            if parts.kind[a] == Kind::Fluid {
                let depth = top[parts.body[a] as usize] - parts.x[a].dot(&up);
                parts.p[a] += parts.fluid.rho0[a] * g * depth;
            }
        }
    }

    /// The end of every scheme's step: wall contact, positions, shifting, the velocity bound and the
    /// diagnostics all schemes report: density error max(|ρ/ρ0 − 1|) and mean over fluid particles
    /// away from the free surface (ρ of the start of the step), ∇·u of the new velocity (corrected
    /// divergence, max and mean over the same particles), kinetic energy, pressure iterations.
    pub(crate) fn finish(
        &mut self,
        parts: &mut Particles<D>,
        pairs: &Pairs<D>,
        dt: f64,
        end: StepEnd<D>,
    ) -> Result<FluidReport, FluidError> {
        let n = parts.len();
        let v_new: Vec<Vector<D>> = (0..n)
            .into_par_iter()
            .with_min_len(512)
            .map(|a| {
                if parts.kind[a] == Kind::Fluid {
                    self.wall_contact(parts, pairs, a, end.velocity[a], dt)
                } else {
                    parts.v[a]
                }
            })
            .collect();
        let div_after = divergence(parts, pairs, end.volume, &v_new, Some(end.correction), 1.0);
        let shift = if self.spec.shifting {
            let speed_floor = match self.spec.shifting_velocity {
                ShiftingVelocity::Particle => 0.0,
                ShiftingVelocity::Max => Fluid::max_speed(parts),
            };
            shifting::displacements(
                parts,
                speed_floor,
                pairs,
                end.volume,
                &end.surface,
                &end.normal,
                self.spec.shifting_coefficient,
                self.dx,
                dt,
            )
        } else {
            vec![Vector::<D>::zeros(); n]
        };
        for a in 0..n {
            if parts.kind[a] == Kind::Fluid {
                let drift = match end.positions {
                    PositionUpdate::Trapezoid => (parts.v[a] + v_new[a]) * (0.5 * dt),
                    PositionUpdate::Forward => v_new[a] * dt,
                };
                parts.x[a] += drift + shift[a];
                parts.v[a] = v_new[a];
            }
        }
        let (mut max_rho, mut sum_rho, mut max_div, mut sum_div, mut count) =
            (0.0f64, 0.0, 0.0f64, 0.0, 0usize);
        for a in 0..n {
            if parts.kind[a] == Kind::Fluid && !end.near_surface[a] {
                let e = (parts.rho[a] / parts.fluid.rho0[a] - 1.0).abs();
                max_rho = max_rho.max(e);
                sum_rho += e;
                max_div = max_div.max(div_after[a].abs());
                sum_div += div_after[a].abs();
                count += 1;
            }
        }
        let mean = |s: f64| if count > 0 { s / count as f64 } else { 0.0 };
        let surface_count = end.surface.iter().filter(|s| **s).count();
        parts.fluid.surface = end.surface;
        for a in 0..n {
            if parts.kind[a] == Kind::Fluid && parts.v[a].norm() > self.velocity_bound {
                return Err(FluidError::VelocityBound {
                    particle: a,
                    position: parts.x[a].iter().copied().collect(),
                    speed: parts.v[a].norm(),
                    bound: self.velocity_bound,
                });
            }
        }
        Ok(FluidReport {
            scheme: end.scheme,
            iterations: end.iterations,
            free_surface_particles: surface_count,
            density_error_max: max_rho,
            density_error_mean: mean(sum_rho),
            divergence_max: max_div,
            divergence_mean: mean(sum_div),
            kinetic_energy: parts.kinetic_energy(Kind::Fluid),
            details: None,
        })
    }
}

/// uⁿ⁺¹ = u* + Δt a^p for fluid particles; the others keep their velocity.
pub(crate) fn kick<const D: usize>(
    parts: &Particles<D>,
    u_star: &[Vector<D>],
    accel: &[Vector<D>],
    dt: f64,
) -> Vec<Vector<D>> {
    (0..parts.len())
        .map(|a| {
            if parts.kind[a] == Kind::Fluid {
                u_star[a] + accel[a] * dt
            } else {
                parts.v[a]
            }
        })
        .collect()
}

/// Fluid particles and the boundaries (walls, solids, driven bodies, resolved grains) that bound
/// them.
pub(crate) fn in_fluid_problem<const D: usize>(parts: &Particles<D>, b: usize) -> bool {
    parts.kind[b] == Kind::Fluid || parts.bounds_fluid(b)
}

/// Σ_b m_b W_ab over fluid particle `a` and its neighbours, boundaries counted with
/// [`density_mass`], W_ab from `weight(b, term)` (the pair's own W, or one at predicted positions).
pub(crate) fn mass_sum<const D: usize>(
    parts: &Particles<D>,
    pairs: &Pairs<D>,
    a: usize,
    weight: impl Fn(usize, &PairTerm<D>) -> f64,
) -> f64 {
    let mut s = parts.mass[a] * pairs.kernel.w(0.0);
    pairs.for_each_term(a, |b, t| s += density_mass(parts, a, b) * weight(b, t));
    s
}

/// The mass neighbour `b` brings to fluid particle `a`'s summation density: a fluid particle
/// its own; a boundary the mass of `a`'s fluid in the volume it stands for, (ρ0_a/ρ0_b) m_b
/// (Adami, Hu & Adams 2012: a wall takes the density of the fluid it bounds, so that a steel
/// plate under molten flux does not read as compressed flux); anything else its own mass.
pub(crate) fn density_mass<const D: usize>(parts: &Particles<D>, a: usize, b: usize) -> f64 {
    if parts.bounds_fluid(b) {
        parts.fluid.rho0[a] / parts.fluid.rho0[b] * parts.fluid_mass(b)
    } else {
        parts.mass[b]
    }
}
