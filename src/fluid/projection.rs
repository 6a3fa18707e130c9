//! The ISPH projection step (Cummins & Rudman 1999; Shao & Lo 2003; methods.md §2.2): predictor,
//! the pressure Poisson equation of [`super::ppe`] solved by the scene's linear solver, corrector
//! u = u* − Δt ∇p/ρ0, positions x += Δt (uⁿ + uⁿ⁺¹)/2, shifting.

use super::FluidError;
use super::{Fluid, GradientKind, PositionUpdate, StepEnd, divergence, kick, ppe};
use crate::models::Loads;
use crate::operators::Pairs;
use crate::particles::Particles;
use std::time::Instant;

impl<const D: usize> Fluid<D> {
    /// One projection step of length `dt` on the pairs of the current positions.
    pub(crate) fn step_projection(
        &mut self,
        parts: &mut Particles<D>,
        pairs: &Pairs<D>,
        loads: &Loads<D>,
        dt: f64,
    ) -> Result<serde_json::Value, FluidError> {
        let t_start = Instant::now();
        let n = parts.len();
        self.summation_density(parts, pairs);
        let volume = self.rest_volumes(parts);
        let (surface, near_surface, normal) = self.free_surface(parts, pairs, &volume);
        let u_star = self.predictor(parts, pairs, loads, dt);
        let correction = self.correction(parts, pairs, &volume);
        // The divergence pairs with the gradient: the uncorrected form (divided by the lattice factor)
        // with the symmetric gradient, the corrected form with the corrected gradient. A mismatched
        // pair makes the projection non-normal and lets wall modes grow.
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

        let t0 = Instant::now();
        let sys = ppe::assemble(&ppe::PpeInput {
            parts,
            pairs,
            volume: &volume,
            surface: &surface,
            normal: &normal,
            div_u: &div_u,
            rho0: &self.rho0,
            gravity: self.gravity,
            alpha: self.spec.alpha(),
            dt,
            laplacian_factor: self.laplacian_factor,
            lattice_sum: self.lattice_sum,
        });
        let t_assembly = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let mut p: Vec<f64> = sys.particle_of.iter().map(|&a| parts.p[a]).collect();
        let stats = self
            .solver
            .solve(&sys.a, &sys.b, &mut p)
            .map_err(|e| FluidError::Solver {
                t_step: dt,
                source: e,
            })?;
        let t_solve = t1.elapsed().as_secs_f64();

        let t2 = Instant::now();
        parts.p.iter_mut().for_each(|v| *v = 0.0);
        for (i, &a) in sys.particle_of.iter().enumerate() {
            parts.p[a] = p[i];
        }
        // Corrector: u = u* − Δt ∇p/ρ0.
        let accel = match self.spec.pressure_gradient {
            GradientKind::Corrected => {
                self.corrected_pressure_acceleration(parts, pairs, &volume, &correction, &parts.p)
            }
            GradientKind::Symmetric => {
                // Walls enter with max(p_w, 0) (Adami et al. 2012): the hydrostatic extension is
                // negative above the waterline. Free-surface particles use the corrected form: with
                // p = 0 on them the symmetric form sees only the pressure below, gives half the
                // support and lets the surface sink.
                let clamped: Vec<f64> = parts.p.iter().map(|p| p.max(0.0)).collect();
                let symmetric =
                    self.symmetric_pressure_acceleration(parts, pairs, &clamped, &self.rho0);
                let corrected = self.corrected_pressure_acceleration(
                    parts,
                    pairs,
                    &volume,
                    &correction,
                    &parts.p,
                );
                (0..n)
                    .map(|a| {
                        if surface[a] {
                            corrected[a]
                        } else {
                            symmetric[a]
                        }
                    })
                    .collect()
            }
        };
        let velocity = kick(parts, &u_star, &accel, dt);
        let mut report = self.finish(
            parts,
            pairs,
            dt,
            StepEnd {
                volume: &volume,
                velocity,
                surface,
                near_surface,
                normal,
                correction: &correction,
                positions: PositionUpdate::Trapezoid,
                iterations: stats.iterations,
            },
        )?;
        let t_rest = t_pre + t2.elapsed().as_secs_f64();
        crate::output::merge_report(
            &mut report,
            serde_json::json!({
                "unknowns": stats.unknowns,
                "nnz": stats.nnz,
                "factor_nnz": stats.factor_nnz,
                "pinned": sys.pinned,
                "residual": stats.residual,
                "reused_symbolic": stats.reused_symbolic,
                "wall_assembly_s": t_assembly,
                "wall_solve_s": t_solve,
                "wall_solve_setup_s": stats.setup_s,
                "wall_solve_factor_s": stats.factor_s,
                "wall_rest_s": t_rest,
            }),
        );
        Ok(report)
    }
}
