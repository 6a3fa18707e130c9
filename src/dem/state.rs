//! The DEM state of one particle from its kind and material, at set-up and when appended.

use super::{Dem, DemMaterial, DemSpec, contact, grain_mass};
use crate::particles::{Kind, Particles, Vector};
use crate::setup::Setup;
use contact::{PairLaw, V3};

/// The `dem_material` of a particle that is not a grain of a DEM material.
pub(super) const NO_MATERIAL: u16 = u16::MAX;

/// The DEM state a particle takes from its kind and material.
pub(super) struct ParticleState<'a> {
    /// Contact radius: d/2 for grains, Δx/2 for walls, solids and driven bodies, 0 otherwise.
    pub(super) radius: f64,
    /// Moment of inertia (grains) [kg m²].
    pub(super) inertia: f64,
    /// For a grain of a DEM material: that material, the sphere's mass and the grain–grain pair
    /// law with its damping ratio.
    pub(super) grain: Option<(&'a DemMaterial, f64, (PairLaw, f64))>,
    /// The index of that material in `[[dem.materials]]` (`NO_MATERIAL` for other particles).
    pub(super) dem_material: u16,
}

/// The DEM state of a particle of `kind`, scene material `material` and scene body `body`.
pub(super) fn particle_state<'a>(
    spec: &'a DemSpec,
    setup: &Setup,
    kind: Kind,
    material: u16,
    body: u16,
) -> ParticleState<'a> {
    let none = |radius| ParticleState {
        radius,
        inertia: 0.0,
        grain: None,
        dem_material: NO_MATERIAL,
    };
    let mi = material as usize;
    match kind {
        Kind::Grain => {
            let name = &setup.materials[mi].name;
            let Some(index) = spec.materials.iter().position(|m| &m.material == name) else {
                return none(0.0);
            };
            let m = &spec.materials[index];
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
                dem_material: index as u16,
            }
        }
        Kind::Driven
            if setup
                .bodies
                .get(body as usize)
                .is_some_and(|b| !b.takes_grain_contacts()) =>
        {
            // No contact partner: a boundary partner needs a radius (`pairs::refresh_slots`).
            none(0.0)
        }
        Kind::Driven => none(
            (setup.bodies.get(body as usize))
                .and_then(|b| b.contact_radius())
                .unwrap_or(0.5 * setup.dx),
        ),
        Kind::Wall | Kind::Solid => none(0.5 * setup.dx),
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
            let state =
                particle_state(spec, setup, parts.kind[a], parts.material[a], parts.body[a]);
            parts.dem.radius.push(state.radius);
            parts.dem.inertia.push(state.inertia);
            parts.dem.omega.push(V3::zeros());
            parts.dem.calm.push(0);
            let law = state.grain.map(|(_, mass, law)| {
                parts.mass[a] = mass;
                law
            });
            self.is_grain.push(law.is_some());
            self.dem_material.push(state.dem_material);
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

/// The laws of contacts between grains of two different DEM materials and the shortest contact
/// among the pairs of materials present.
pub(super) struct MixedLaws {
    /// Row-major by material index ([`contact::combined_law`]).
    pub(super) laws: Vec<PairLaw>,
    /// Number of `[[dem.materials]]` entries.
    pub(super) materials: usize,
    /// Shortest contact duration and stability limit of a pair of two materials that both have
    /// grains (∞ without one) [s].
    pub(super) contact_time: f64,
    pub(super) stable_dt: f64,
}

impl MixedLaws {
    /// The table for the scene's DEM materials; `dem_material` says which have grains.
    pub(super) fn new(spec: &DemSpec, setup: &Setup, dem_material: &[u16]) -> Self {
        let contacts = spec.material_contacts(setup);
        let materials = contacts.len();
        let mut present = vec![false; materials];
        for &k in dem_material {
            if let Some(p) = present.get_mut(k as usize) {
                *p = true;
            }
        }
        let (mut contact_time, mut stable_dt) = (f64::INFINITY, f64::INFINITY);
        let mut laws = Vec::with_capacity(materials * materials);
        for (i, ci) in contacts.iter().enumerate() {
            for (j, cj) in contacts.iter().enumerate() {
                let (law, zeta) = contact::combined_law(ci, cj, spec.tangential_ratio);
                if i != j && present[i] && present[j] {
                    let reduced = ci.mass * cj.mass / (ci.mass + cj.mass);
                    contact_time = contact_time.min(contact::contact_time(law.kn, reduced, zeta));
                    stable_dt = stable_dt.min(contact::stable_step(law.kn, reduced, zeta));
                }
                laws.push(law);
            }
        }
        MixedLaws {
            laws,
            materials,
            contact_time,
            stable_dt,
        }
    }
}
