//! Boussinesq buoyancy (Komen et al. 2017, Eq. 3, last term): the acceleration −β (T − T0) g on
//! the fluid particles of materials with a `thermal_expansion` β and a `reference_temperature` T0,
//! the density change with temperature kept in the body force only.

use super::Loads;
use crate::particles::{Kind, Particles, Vector};
use crate::setup::Material;

/// The buoyancy of a scene's materials.
#[derive(Debug, Clone)]
pub struct Buoyancy<const D: usize> {
    /// Per material: (β, T0), or none.
    expansion: Vec<Option<(f64, f64)>>,
    gravity: Vector<D>,
}

impl<const D: usize> Buoyancy<D> {
    /// The buoyancy of `materials` under `gravity`; `None` when no material expands.
    pub fn new(materials: &[Material], gravity: Vector<D>) -> Option<Self> {
        let expansion: Vec<Option<(f64, f64)>> = materials
            .iter()
            .map(|m| m.thermal_expansion.zip(m.reference_temperature))
            .collect();
        expansion
            .iter()
            .any(Option::is_some)
            .then_some(Buoyancy { expansion, gravity })
    }

    /// Adds −β (T − T0) g to the fluid particles with a temperature.
    pub fn apply(&self, parts: &Particles<D>, loads: &mut Loads<D>) {
        let th = &parts.thermal;
        for (a, sum) in loads.acceleration.iter_mut().enumerate() {
            if parts.kind[a] != Kind::Fluid || !th.active.get(a).copied().unwrap_or(false) {
                continue;
            }
            if let Some(Some((beta, t0))) = self.expansion.get(parts.material[a] as usize) {
                *sum -= self.gravity * (beta * (th.temperature[a] - t0));
            }
        }
    }
}
