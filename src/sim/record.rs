//! The diagnostics record of one step: the loop's own figures and each module's typed report,
//! written to the run file as one JSON object (the modules' keys side by side).

use crate::dem::DemReport;
use crate::fluid::FluidReport;
use crate::thermal::ThermalReport;
use serde::Serialize;

/// What one step reports.
#[derive(Debug, Clone, Default, Serialize)]
pub struct StepRecord {
    /// Step number (1 for the first step).
    pub step: u64,
    /// Simulated time at the end of the step [s].
    pub t: f64,
    /// Step length [s].
    pub dt: f64,
    /// Particles (all kinds).
    pub particles: usize,
    /// Entries of the step's neighbour list.
    pub neighbour_entries: usize,
    /// Builds of the neighbour candidates so far (with `neighbour_skin = 0`: of the list itself).
    pub neighbour_builds: u64,
    /// Wall time of the neighbour search [s].
    pub wall_neighbours_s: f64,
    /// The DEM's report, when the scene has `[dem]`.
    #[serde(flatten)]
    pub dem: Option<DemReport>,
    /// The fluid's report, when the scene has `[fluid]`.
    #[serde(flatten)]
    pub fluid: Option<FluidReport>,
    /// The thermal module's report, when the scene has `[thermal]` and the step solved it (every
    /// step unless `thermal.interval` > 1).
    #[serde(flatten)]
    pub thermal: Option<ThermalReport>,
    /// With `time.start_after_melted`: whether motion is still held after this step.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub motion_held: Option<bool>,
    /// Per region, the particles inside it and on its one-spacing surface shell at the end of
    /// the step (`region_<name>_inside`, `region_<name>_shell`).
    #[serde(flatten)]
    pub regions: std::collections::BTreeMap<String, usize>,
    /// Per heat source, the particles it acted on and the heat rate it gave them at the step's
    /// starting temperatures [W] (`heat_<name>_count`, `heat_<name>_power`).
    #[serde(flatten)]
    pub sources: std::collections::BTreeMap<String, f64>,
    /// Per driven body that travels (a non-zero `motion.velocity`: the wire, the arc), the mean
    /// position of its particles at the end of the step [m] (`driven_<name>_x`, `_y`, `_z`).
    #[serde(flatten)]
    pub driven: std::collections::BTreeMap<String, f64>,
    /// Particles appended so far ([`crate::sim::Simulation::append`]; only once there are some).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub appended_particles: Option<usize>,
    /// Their enthalpy when appended, advected into the run [J].
    #[serde(skip_serializing_if = "Option::is_none")]
    pub appended_enthalpy: Option<f64>,
    /// With `[bead]`: bead particles whose rise has begun, and those that have risen fully.
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bead_started: Option<usize>,
    /// (See `bead_started`.)
    #[serde(skip_serializing_if = "Option::is_none")]
    pub bead_complete: Option<usize>,
    /// Lone fluid particles taken out of the run so far (only once there are some).
    #[serde(skip_serializing_if = "Option::is_none")]
    pub removed_particles: Option<usize>,
    /// Wall time of the whole step [s].
    pub wall_step_s: f64,
}

impl StepRecord {
    /// The record as the JSON object the run file holds (keys sorted).
    pub fn to_json(&self) -> serde_json::Value {
        // A struct of numbers, strings and flags always serialises.
        serde_json::to_value(self).expect("a step record serialises")
    }
}
