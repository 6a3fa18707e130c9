//! Body forces and sources: models that add loads to particles each step, the droplet emitter
//! that adds particles, the weld-bead rule that lifts them, and the regions those models act in.
//!
//! Every step [`Loads`] starts at zero; couplings (the DEM drag reaction) and models
//! ([`BodyForce`]) add to it, and each pressure scheme's predictor reads the sum. Loads add, never
//! overwrite, so any number of forces act at once.

mod bead;
mod body_force;
mod buoyancy;
mod droplets;
mod heat_sources;
mod lorentz;
mod pressure_loads;
mod regions;
mod selection;

pub use bead::{Bead, BeadSpec};
pub use body_force::{BodyForce, BodyForceSpec};
pub use buoyancy::Buoyancy;
pub use droplets::{DropletSpec, Emitter};
pub use heat_sources::{
    ArcCurrentSpec, FilmSpec, HeatLoad, HeatSource, HeatSourceSpec, IsothermSpec, Profile,
    STEFAN_BOLTZMANN, SourceReport,
};
pub use lorentz::{CurrentField, CurrentShape, Lorentz, LorentzSpec, MU_0, bessel_j, kou_sun};
pub use pressure_loads::{PressureLoad, PressureLoadSpec, PressureReport, PushDirection};
pub use regions::{Region, RegionSpec, exposed, touching_isotherm};
pub use selection::{Selection, Selector};

use crate::particles::{Particles, Vector};
use crate::setup::Material;

/// The scene's force models that need no neighbours: its `[[body_forces]]` and the materials'
/// buoyancy.
#[derive(Debug, Clone)]
pub struct Forces<const D: usize> {
    body_forces: Vec<BodyForce<D>>,
    buoyancy: Option<Buoyancy<D>>,
}

impl<const D: usize> Forces<D> {
    /// The models of a scene with bodies named `body_names` (in their order).
    pub fn new(
        specs: &[BodyForceSpec],
        body_names: &[&str],
        materials: &[Material],
        gravity: Vector<D>,
    ) -> Self {
        Forces {
            body_forces: specs
                .iter()
                .map(|f| BodyForce::new(f, body_names))
                .collect(),
            buoyancy: Buoyancy::new(materials, gravity),
        }
    }

    /// Adds every model's acceleration to `loads`.
    pub fn apply(&self, parts: &Particles<D>, loads: &mut Loads<D>) {
        for force in &self.body_forces {
            force.apply(parts, loads);
        }
        if let Some(b) = &self.buoyancy {
            b.apply(parts, loads);
        }
    }
}

/// The loads of one step, per particle.
#[derive(Debug, Clone, Default)]
pub struct Loads<const D: usize> {
    /// Acceleration [m/s²] beyond gravity and the fluid's own pressure and viscous forces.
    pub acceleration: Vec<Vector<D>>,
    /// Heat [`HeatLoad`] per particle for the thermal step (empty when no source acts).
    pub heat: Vec<HeatLoad>,
    /// Pressure [Pa] on the fluid's free surface per particle: the Dirichlet value of the
    /// projection's free-surface rows (empty when none acts).
    pub surface_pressure: Vec<f64>,
}

impl<const D: usize> Loads<D> {
    /// Zero loads for `n` particles (the start of a step).
    pub fn reset(&mut self, n: usize) {
        self.acceleration.clear();
        self.acceleration.resize(n, Vector::<D>::zeros());
        self.heat.clear();
        self.surface_pressure.clear();
    }

    /// Adds `p` [Pa] to particle `a`'s surface pressure (the column grows to the acceleration's
    /// length on first use).
    pub fn add_surface_pressure(&mut self, a: usize, p: f64) {
        if self.surface_pressure.len() < self.acceleration.len() {
            self.surface_pressure.resize(self.acceleration.len(), 0.0);
        }
        if let Some(sum) = self.surface_pressure.get_mut(a) {
            *sum += p;
        }
    }

    /// Adds `load` to particle `a`'s heat load (the heat column grows to the acceleration's
    /// length on first use).
    pub fn add_heat(&mut self, a: usize, load: &HeatLoad) {
        if self.heat.len() < self.acceleration.len() {
            self.heat
                .resize(self.acceleration.len(), HeatLoad::default());
        }
        if let Some(sum) = self.heat.get_mut(a) {
            sum.power += load.power;
            sum.film += load.film;
            sum.film_target += load.film_target;
            sum.emission += load.emission;
            sum.emission_target += load.emission_target;
        }
    }

    /// Adds a per-particle acceleration field (entries past the loads' length are an error of the
    /// caller and ignored).
    pub fn add_acceleration(&mut self, field: &[Vector<D>]) {
        for (sum, a) in self.acceleration.iter_mut().zip(field) {
            *sum += a;
        }
    }
}
