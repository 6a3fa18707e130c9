//! What one thermal step reports.

use serde::Serialize;

/// What one thermal step reports (the keys of the step's diagnostics record).
#[derive(Debug, Clone, Serialize)]
#[allow(non_snake_case)]
pub struct ThermalReport {
    /// Linear solver and unknowns.
    pub thermal_solver: String,
    pub thermal_unknowns: usize,
    /// Newton iterations, whether they converged, and the last correction as a temperature [K].
    pub thermal_nonlinear_iterations: usize,
    pub thermal_converged: bool,
    pub thermal_residual_K: f64,
    /// Linear iterations over the step, the last solve's relative residual and reuse of its
    /// symbolic analysis and factor.
    pub thermal_linear_iterations: usize,
    pub thermal_linear_residual: f64,
    pub thermal_reused_symbolic: bool,
    pub thermal_reused_factor: bool,
    /// Heat gained and lost across the boundaries, the change of stored enthalpy [J (per metre in
    /// 2-D)] and the energy balance (stored − net) / scale, the scale the largest of |stored|,
    /// |net| and half the heat moved between particles Σ |m Δh| / 2.
    pub thermal_heat_in: f64,
    pub thermal_heat_out: f64,
    pub thermal_stored_change: f64,
    pub thermal_energy_balance: f64,
    /// Temperature range of the unknowns [K] and the molten volume [m^D].
    pub thermal_t_min: f64,
    pub thermal_t_max: f64,
    pub thermal_liquid_volume: f64,
    /// Particles that changed kind this step, and those fully molten at some step.
    pub thermal_melted: usize,
    pub thermal_molten_once: usize,
    pub thermal_solidified: usize,
    /// Phase times [s]: terms, assembly, solves, the whole step.
    pub wall_thermal_terms_s: f64,
    pub wall_thermal_assemble_s: f64,
    pub wall_thermal_solve_s: f64,
    pub wall_thermal_s: f64,
}
