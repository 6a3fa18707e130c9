//! What a DEM step reports, and why one fails.

use serde::Serialize;

/// What one DEM step reports (the keys of the step's diagnostics record).
#[derive(Debug, Clone, Serialize)]
pub struct DemReport {
    /// Solid fraction of the bed's core (the grains' bounding box shrunk by two diameters).
    pub dem_packing_fraction: f64,
    /// DEM sub-steps run (0 when every grain sleeps) and their length [s].
    pub dem_substeps: usize,
    pub dem_dt: f64,
    /// Grains (asleep ones included), and the awake grains' contacts in the step's last force
    /// evaluation (a contact of two grains counts for both).
    pub dem_grains: usize,
    pub dem_contacts: usize,
    /// Largest overlap over the grain diameter.
    pub dem_max_overlap_ratio: f64,
    /// Kinetic energy of the grains (translation and rotation) [J].
    pub dem_kinetic_energy: f64,
    /// Grains asleep after the step ([`super::SleepSpec`]; 0 without sleep) and woken at its start.
    pub dem_asleep: usize,
    pub dem_woken: usize,
    /// Grains with an external (fluid) load and the sum of their mean drag [N].
    pub dem_immersed_grains: usize,
    pub dem_fluid_drag: Vec<f64>,
    /// Phase times [s]: contact candidates, forces, the whole DEM step.
    pub wall_dem_slots_s: f64,
    pub wall_dem_forces_s: f64,
    pub wall_dem_s: f64,
}

/// Why a DEM step failed.
#[derive(Debug, thiserror::Error)]
pub enum DemError {
    /// A grain moved beyond the neighbour list's margin within one step.
    #[error(
        "grain {particle} moved {moved:.3e} m in one step, beyond the neighbour-list margin {margin:.3e} m: shorten time.dt"
    )]
    Margin {
        /// Grain.
        particle: usize,
        /// Distance moved.
        moved: f64,
        /// Allowed.
        margin: f64,
    },
    /// One scene step would take more DEM sub-steps than any run can (a stiffness far beyond the
    /// scene's step: the count would not even fit the loop's counter).
    #[error(
        "a scene step of {dt:.3e} s needs {substeps:.3e} DEM sub-steps (DEM step {dem_dt:.3e} s, drag limit m/(2β) {drag_limit:.3e} s), more than {MAX_SUBSTEPS:e}: lower the grains' stiffness (dem.materials) or the fluid's drag on them, or shorten time.dt"
    )]
    SubSteps {
        /// The scene step [s].
        dt: f64,
        /// The DEM step [s].
        dem_dt: f64,
        /// The shortest explicit-drag limit of the step's grains (∞ without fluid) [s].
        drag_limit: f64,
        /// Sub-steps it would take.
        substeps: f64,
    },
}

/// Most DEM sub-steps of one scene step: the bound the validator puts on a whole run's fixed
/// steps, which a scene of adaptive steps can only meet at run time.
pub const MAX_SUBSTEPS: f64 = 1e9;

/// Most DEM steps a grain-only scene takes per neighbour list (a bed at rest; moving grains
/// shorten the scene step to stay within the list's skin).
pub const MAX_STEPS_PER_LIST: usize = 50;
