//! A uniform body force on named bodies: `[[body_forces]]` with `bodies = [...]` and
//! `acceleration = [...]` [m/s²] — e.g. the mean pressure gradient −(1/ρ) dp/dx that drives a
//! periodic channel, which a periodic domain cannot hold as a pressure difference.

use super::Loads;
use crate::particles::{Kind, Particles, Vector};
use serde::{Deserialize, Serialize};

/// The `[[body_forces]]` table.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct BodyForceSpec {
    /// Names of the `[[bodies]]` whose fluid particles feel the force.
    pub bodies: Vec<String>,
    /// Acceleration [m/s²], one entry per axis.
    pub acceleration: Vec<f64>,
}

/// A uniform acceleration on the fluid particles of some bodies.
#[derive(Debug, Clone)]
pub struct BodyForce<const D: usize> {
    /// Per body index: whether the force acts on it.
    on_body: Vec<bool>,
    acceleration: Vector<D>,
}

impl<const D: usize> BodyForce<D> {
    /// The force of `spec` for a scene whose bodies are named `body_names` (in their order). The
    /// scene has checked the names and the length of the acceleration.
    pub fn new(spec: &BodyForceSpec, body_names: &[&str]) -> Self {
        BodyForce {
            on_body: body_names
                .iter()
                .map(|n| spec.bodies.iter().any(|b| b == n))
                .collect(),
            acceleration: Vector::<D>::from_fn(|k, _| {
                spec.acceleration.get(k).copied().unwrap_or(0.0)
            }),
        }
    }

    /// Adds the acceleration to the fluid particles of the force's bodies.
    pub fn apply(&self, parts: &Particles<D>, loads: &mut Loads<D>) {
        for (a, sum) in loads.acceleration.iter_mut().enumerate() {
            if parts.kind[a] == Kind::Fluid
                && self.on_body.get(parts.body[a] as usize).copied() == Some(true)
            {
                *sum += self.acceleration;
            }
        }
    }
}
