//! The density-homogenising pressure step: explicit, matrix-free.
//!
//! **What is reconstructed.** The welding papers that use it (Komen, Shigeta, Tanaka et al. 2017–2021)
//! credit a "density homogenizing algorithm" to Okachi et al., whose description could not be found
//! (methods.md §1.1). The name says what it does — iterate until every particle's density is ρ0 —
//! and this module builds that from published schemes that do exactly this (methods.md §1.3):
//! the predictor–corrector loop of PCISPH (Solenthaler & Pajarola 2009), with its stiffness δ
//! evaluated per particle, the relaxation and the p ≥ 0 clamp of IISPH (Ihmsen et al. 2014), and the
//! stopping rule of both (mean and largest density error). Linearised, the loop is a relaxed Jacobi
//! iteration on the density-invariant PPE of Shao & Lo (2003); so `homogenise` and
//! `ppe` with `source = "density_invariant"` are the local and the global solve of the same
//! condition, which is what `isph compare` lets one weigh.
//!
//! **One step.** Summation density and free surface as in the projection; u* = u + Δt (ν∇²u + g);
//! pressure warm-started from the last step (the first step from the hydrostatic pressure below the
//! top of each body: a Jacobi-type loop needs O(rows²) iterations to build a column's weight up
//! from zero). Then, for k = 0, 1, …:
//! 1. a^p = −(1/ρ0) ∇p in the symmetric form (Monaghan 1992, eq. 3.3), walls with Adami et al.'s
//!    (2012) extrapolated pressure, no less than 0. (The kernel-corrected difference form of the
//!    projection does not work here: with wall pressures extrapolated from the fluid, a fluid
//!    particle's own pressure raises its walls' by as much, so a compressed particle next to a wall
//!    is never pushed off it, and the loop raises its pressure without bound.)
//! 2. predicted positions x* = xⁿ + Δt (u* + Δt a^p) and their summation density ρ* (walls fixed);
//!    the density error e = (ρ* − ρⁿ)/ρ0 + (ρⁿ/ρ0 − 1): the change over the step plus the error the
//!    step starts with (all of it: this is what homogenising the density means; with only the
//!    share α = 0.05 of the PPE cases the tank's floor pressure falls 22 % short), of which only
//!    compression counts for particles near the free surface (their summation density is low because their support is
//!    cut, not because they are rarefied — the same rule as the projection's density term);
//! 3. stop when mean and max of the complementarity error — |e| where p > 0, max(e, 0) where
//!    p = 0 (a particle under pressure must sit at ρ0, one without may be rarefied) — are below
//!    `density_tolerance` and `density_tolerance_max`, after at least one update, or at
//!    `max_iterations` (reported: `homogenise_converged = false`);
//! 4. p ← max(0, p + ω ω_J K_a ρ0 e_a). The free surface needs no flag: its particles are rarefied
//!    and the clamp keeps them at p = 0 (Ihmsen et al. 2014); holding the flagged ones at 0
//!    instead leaves their density uncontrolled, and the row below throws them off.
//!
//! Finally uⁿ⁺¹ = u* + Δt a^p and xⁿ⁺¹ = xⁿ + Δt uⁿ⁺¹ — exactly the positions whose density was
//! checked — then wall contact and shifting as in every scheme.
//!
//! **Stiffness.** K_a = S f ρ0² / (Δt² m_a² (|Σ_b ∇W_ab|² + Σ_b∈fluid |∇W_ab|²)) is the inverse of
//! ∂ρ*_a/∂p_a for the operators used here (S the lattice kernel sum that normalises ρ, f the lattice
//! gradient factor); it is PCISPH's δ (their eq. 8) written per particle. The denominator is held
//! at no less than its ideal-lattice value, so a particle with few neighbours is not given an
//! unbounded stiffness.
//!
//! **Relaxation.** Linearised, step 4 is a relaxed Jacobi iteration on J p = e, which converges only
//! if its step times the largest eigenvalue λ of K J is below 2. On the ideal lattice λ is
//! [`crate::operators::lattice_jacobi_bound`]: 2.6 in 2-D and 4.2 in 3-D for the Wendland kernel at
//! h = 1.3 Δx. IISPH's ω = 0.5 (Ihmsen et al. 2014) assumes the small support of its cubic spline
//! (λ ≈ 2.8 in 3-D at h = Δx); with the wider support here it diverges in 3-D (the still tank of
//! `tank_3d` blew up at t = 0.023 s). So the scene's `relaxation` ω is a fraction of the lattice's
//! stability limit ω_J = 2/λ. The default 0.65 is the step this loop was validated with in 2-D
//! (0.5 there); in 3-D it is 0.31, where the lattice's worst wave shrinks by 0.3 per iteration and
//! a disorder that raises λ by half is still convergent.

use super::scheme::PressureScheme;
use super::spec::FluidSpec;
use super::{
    FluidCore, FluidError, FluidReport, PositionUpdate, SchemeDetails, StepEnd, in_fluid_problem,
    kick, mass_sum,
};
use crate::kernel::Kernel;
use crate::models::Loads;
use crate::operators::Pairs;
use crate::particles::{Kind, Particles, Vector};
use crate::setup::SceneError;
use crate::state::{StateError, StateReader, StateWriter};
use rayon::prelude::*;
use serde::Serialize;

/// Pressure updates every step takes, converged or not: a stale warm-start pressure would keep
/// pushing after the compression that raised it is gone (rarefaction is never "an error" to the
/// stopping rule), and would throw water that rebounds from a wall (Solenthaler & Pajarola 2009
/// take at least 3).
const MIN_ITERATIONS: usize = 1;

/// The density-homogenising scheme: its stopping rule, relaxation and whether the warm-start
/// pressure has been set up.
pub struct Homogenise {
    /// Stop when the mean and the largest density error are below these.
    tolerance_mean: f64,
    tolerance_max: f64,
    /// Iteration cap.
    max_iterations: usize,
    /// Relaxation ω of the pressure update, as a fraction of `jacobi_limit`.
    relaxation: f64,
    /// ω_J = 2/λ, the relaxed Jacobi iteration's stability limit on the ideal lattice (module doc).
    jacobi_limit: f64,
    /// Σ_b |∇_a W_ab|² on the ideal lattice (floor of the stiffness denominator).
    lattice_gradient_square: f64,
    /// The first step's hydrostatic warm start has been made.
    initialised: bool,
}

/// What the homogenising loop reports beyond every scheme's [`FluidReport`].
#[derive(Debug, Clone, Serialize)]
pub struct HomogeniseReport {
    /// Both tolerances were met before the iteration cap.
    pub homogenise_converged: bool,
    /// Mean and largest density error of the predicted state at the last iteration.
    pub predicted_compression_mean: f64,
    pub predicted_compression_max: f64,
}

impl Homogenise {
    /// The scheme with the scene's options, for `kernel` on a lattice of spacing `dx`.
    pub fn new<const D: usize>(spec: &FluidSpec, kernel: &Kernel<D>, dx: f64) -> Self {
        Homogenise {
            tolerance_mean: spec.density_tolerance,
            tolerance_max: spec
                .density_tolerance_max
                .unwrap_or(10.0 * spec.density_tolerance),
            max_iterations: spec.max_iterations.unwrap_or(100),
            relaxation: spec.relaxation,
            jacobi_limit: 2.0 / crate::operators::lattice_jacobi_bound(kernel, dx),
            lattice_gradient_square: crate::operators::lattice_gradient_square_sum(kernel, dx),
            initialised: false,
        }
    }

    /// Checks the homogenising loop's options: `density_tolerance`, `density_tolerance_max`,
    /// `relaxation`.
    pub fn validate_options(spec: &FluidSpec) -> Result<(), SceneError> {
        if !(spec.density_tolerance > 0.0 && spec.density_tolerance < 1.0) {
            return Err(SceneError::invalid(
                "fluid.density_tolerance",
                spec.density_tolerance,
                "must be in (0, 1)",
            ));
        }
        if let Some(t) = spec.density_tolerance_max
            && !(t >= spec.density_tolerance && t < 1.0)
        {
            return Err(SceneError::invalid(
                "fluid.density_tolerance_max",
                t,
                "must be in [density_tolerance, 1)",
            ));
        }
        if !(spec.relaxation > 0.0 && spec.relaxation < 1.0) {
            return Err(SceneError::invalid(
                "fluid.relaxation",
                spec.relaxation,
                "must be in (0, 1): a fraction of the lattice's Jacobi stability limit",
            ));
        }
        Ok(())
    }
}

impl<const D: usize> PressureScheme<D> for Homogenise {
    fn write_state(&self, w: &mut StateWriter) {
        w.flags("homogenise.initialised", &[self.initialised]);
    }

    fn read_state(&mut self, r: &mut StateReader) -> Result<(), StateError> {
        self.initialised = r
            .flags("homogenise.initialised")?
            .first()
            .copied()
            .unwrap_or(false);
        Ok(())
    }

    fn label(&self) -> String {
        format!("homogenise:{}", self.tolerance_mean)
    }

    /// One density-homogenising step of length `dt`.
    fn step(
        &mut self,
        core: &mut FluidCore<D>,
        parts: &mut Particles<D>,
        pairs: &Pairs<D>,
        loads: &Loads<D>,
        dt: f64,
    ) -> Result<FluidReport, FluidError> {
        let n = parts.len();
        if !self.initialised {
            core.add_hydrostatic_pressure(parts);
            self.initialised = true;
        }
        core.summation_density(parts, pairs);
        let volume = core.rest_volumes(parts);
        let (surface, near_surface, normal) = core.free_surface(parts, pairs, &volume);
        let wall_accel = core.wall_acceleration(parts, pairs, loads);
        let u_star = core.predictor(parts, pairs, loads, &wall_accel, dt);
        let correction = core.correction(parts, pairs, &volume);
        let stiffness = self.stiffness(core, parts, pairs, dt);

        // p ≥ 0 is the free-surface condition; a box full of fluid (free_surface = false) may be
        // in tension anywhere.
        let floor = if core.spec.free_surface {
            0.0
        } else {
            f64::NEG_INFINITY
        };
        let mut p: Vec<f64> = (0..n)
            .map(|a| {
                if parts.kind[a] == Kind::Fluid {
                    parts.p[a].max(floor)
                } else {
                    0.0
                }
            })
            .collect();
        let (tol_mean, tol_max) = (self.tolerance_mean, self.tolerance_max);
        let cap = self.max_iterations;
        let omega = self.relaxation * self.jacobi_limit;
        let mut iterations = 0;
        let (mut accel, mut err_mean, mut err_max, mut converged);
        loop {
            core.extrapolate_wall_pressure(parts, pairs, &wall_accel, &mut p, true);
            accel = core.symmetric_pressure_acceleration(parts, pairs, &p, &parts.fluid.rho0);
            let predicted: Vec<Vector<D>> = (0..n)
                .map(|a| {
                    if parts.kind[a] == Kind::Fluid {
                        parts.x[a] + (u_star[a] + accel[a] * dt) * dt
                    } else {
                        parts.x[a]
                    }
                })
                .collect();
            // Summation density at the predicted positions, over the pairs of the start of the step.
            let rho_star: Vec<f64> = (0..n)
                .into_par_iter()
                .with_min_len(512)
                .map(|a| {
                    if parts.kind[a] != Kind::Fluid {
                        return parts.fluid.rho0[a];
                    }
                    let distance = |b: usize| {
                        let d = pairs.domain.displacement(&predicted[a], &predicted[b]);
                        d.norm()
                    };
                    mass_sum(parts, pairs, a, |b, _| pairs.kernel.w(distance(b)))
                })
                .collect();
            // Density error of the predicted state (module doc): the change over the step plus the
            // deviation the step starts with (only compression near the surface).
            let error: Vec<f64> = (0..n)
                .map(|a| {
                    if parts.kind[a] != Kind::Fluid {
                        return 0.0;
                    }
                    let start = parts.rho[a] / parts.fluid.rho0[a] - 1.0;
                    let change = rho_star[a] / core.lattice_sum / parts.fluid.rho0[a] - start - 1.0;
                    let carried = if near_surface[a] {
                        start.max(0.0)
                    } else {
                        start
                    };
                    change + carried
                })
                .collect();
            let (mut sum, mut max, mut count) = (0.0, 0.0f64, 0usize);
            for a in 0..n {
                if parts.kind[a] == Kind::Fluid {
                    // Complementarity: a particle under pressure must sit at ρ0; one at p = 0 may
                    // be rarefied (it is not held together).
                    let e = if p[a] > floor {
                        error[a].abs()
                    } else {
                        error[a].max(0.0)
                    };
                    sum += e;
                    max = max.max(e);
                    count += 1;
                }
            }
            err_mean = if count > 0 { sum / count as f64 } else { 0.0 };
            err_max = max;
            converged = err_mean <= tol_mean && err_max <= tol_max;
            if (converged && iterations >= MIN_ITERATIONS) || iterations >= cap {
                break;
            }
            // p ← max(0, p + ω ω_J K ρ0 e) (Solenthaler & Pajarola 2009, eq. 8; Ihmsen et al. 2014, eq. 15).
            for a in 0..n {
                if parts.kind[a] == Kind::Fluid {
                    p[a] =
                        (p[a] + omega * stiffness[a] * parts.fluid.rho0[a] * error[a]).max(floor);
                }
            }
            iterations += 1;
        }
        parts.p.copy_from_slice(&p);
        let velocity = kick(parts, &u_star, &accel, dt);
        let mut report = core.finish(
            parts,
            pairs,
            dt,
            StepEnd {
                scheme: PressureScheme::<D>::label(self),
                volume: &volume,
                velocity,
                surface,
                near_surface,
                normal,
                correction: &correction,
                positions: PositionUpdate::Forward,
                iterations,
            },
        )?;
        report.details = Some(SchemeDetails::Homogenise(HomogeniseReport {
            homogenise_converged: converged,
            predicted_compression_mean: err_mean,
            predicted_compression_max: err_max,
        }));
        Ok(report)
    }
}

impl Homogenise {
    /// K_a = S f ρ0² / (Δt² m_a² (|Σ_b ∇W_ab|² + Σ_b∈fluid |∇W_ab|²)) per fluid particle (module doc).
    fn stiffness<const D: usize>(
        &self,
        core: &FluidCore<D>,
        parts: &Particles<D>,
        pairs: &Pairs<D>,
        dt: f64,
    ) -> Vec<f64> {
        let floor = self.lattice_gradient_square;
        (0..parts.len())
            .into_par_iter()
            .with_min_len(512)
            .map(|a| {
                if parts.kind[a] != Kind::Fluid {
                    return 0.0;
                }
                let mut sum = Vector::<D>::zeros();
                let mut sum_sq = 0.0;
                pairs.for_each_term(a, |b, t| {
                    if in_fluid_problem(parts, b) {
                        let g = t.grad;
                        sum += g;
                        if parts.kind[b] == Kind::Fluid {
                            sum_sq += g.norm_squared();
                        }
                    }
                });
                let den = (sum.norm_squared() + sum_sq).max(floor);
                let m = parts.mass[a];
                core.lattice_sum * core.gradient_factor * parts.fluid.rho0[a] * parts.fluid.rho0[a]
                    / (dt * dt * m * m * den)
            })
            .collect()
    }
}
