//! The DEM state of one particle from its kind and material, at set-up and when appended.

use super::{Dem, DemMaterial, DemSpec, contact, grain_mass};
use crate::particles::{Kind, Particles, Vector};
use crate::setup::Setup;
use contact::{PairLaw, V3};

/// The DEM state a particle takes from its kind and material.
pub(super) struct ParticleState<'a> {
    /// Contact radius: d/2 for grains, Δx/2 for walls, solids and driven bodies, 0 otherwise.
    pub(super) radius: f64,
    /// Moment of inertia (grains) [kg m²].
    pub(super) inertia: f64,
    /// For a grain of a DEM material: that material, the sphere's mass and the grain–grain pair
    /// law with its damping ratio.
    pub(super) grain: Option<(&'a DemMaterial, f64, (PairLaw, f64))>,
}

/// The DEM state of a particle of `kind` and scene material `material`.
pub(super) fn particle_state<'a>(
    spec: &'a DemSpec,
    setup: &Setup,
    kind: Kind,
    material: u16,
) -> ParticleState<'a> {
    let none = |radius| ParticleState {
        radius,
        inertia: 0.0,
        grain: None,
    };
    let mi = material as usize;
    match kind {
        Kind::Grain => {
            let name = &setup.materials[mi].name;
            let Some(m) = spec.materials.iter().find(|m| &m.material == name) else {
                return none(0.0);
            };
            let dim = setup.dim;
            let r = 0.5 * m.diameter;
            let mass = grain_mass(dim, m.diameter, setup.materials[mi].density);
            let (kn, zeta) = m.law(mass);
            let kt = spec.tangential_ratio * kn;
            // Dashpots for the grain–grain pair (m* = m/2); a wall contact scales them by √2
            // (m* = m) in `contact_law`.
            let reduced = 0.5 * mass;
            let law = PairLaw {
                kn,
                kt,
                eta_n: contact::dashpot(kn, reduced, zeta),
                eta_t: contact::dashpot(kt, reduced, zeta),
                friction: m.friction,
                rolling: m.rolling_friction,
                reduced_radius: 0.5 * r,
            };
            ParticleState {
                radius: r,
                inertia: if dim == 2 { 0.5 } else { 0.4 } * mass * r * r,
                grain: Some((m, mass, (law, zeta))),
            }
        }
        Kind::Wall | Kind::Solid | Kind::Driven => none(0.5 * setup.dx),
        _ => none(0.0),
    }
}

impl<const D: usize> Dem<D> {
    /// Gives particles appended since the last call their DEM state
    /// ([`crate::sim::Simulation::append`]): contact radius, inertia, spin 0, a grain's sphere
    /// mass and pair law, and the acceleration of gravity (nothing touches them yet); the contact
    /// rows of the particles already there are kept with their springs.
    pub fn grow(&mut self, spec: &DemSpec, setup: &Setup, parts: &mut Particles<D>) {
        let from = self.is_grain.len();
        for a in from..parts.len() {
            let state = particle_state(spec, setup, parts.kind[a], parts.material[a]);
            parts.dem.radius.push(state.radius);
            parts.dem.inertia.push(state.inertia);
            parts.dem.omega.push(V3::zeros());
            let law = state.grain.map(|(_, mass, law)| {
                parts.mass[a] = mass;
                law
            });
            self.is_grain.push(law.is_some());
            self.laws.push(law);
            self.external_force.push(Vector::<D>::zeros());
            self.acc.push(self.gravity);
            self.alpha.push(V3::zeros());
        }
        let n = parts.len();
        for start in [&mut self.pair_start, &mut self.reverse_start] {
            if let Some(&last) = start.last() {
                start.resize(n + 1, last);
            }
        }
    }
}
