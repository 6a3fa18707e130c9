//! The stop rules on the state after a step, and the one escape a run survives: a lone fluid
//! particle flung out of the domain.

use super::{SimError, Simulation};

impl<const D: usize> Simulation<D> {
    /// Takes out of the run the fluid particles that left the domain alone — no fluid neighbour in
    /// the step's list, i.e. spray flung out of the water (a 2 m dam break throws single particles
    /// past 8 m) — so that one droplet does not end a run: each becomes [`Kind::Removed`], with no
    /// mass or velocity, parked at the nearest point of the box, outside every physics (and
    /// inactive in the thermal system). Returns how many this step; the diagnostics carry the total
    /// (`removed_particles`). Water leaving in bulk, or any other kind, still stops the run.
    pub(super) fn remove_lone_escapers(&mut self) -> usize {
        use crate::particles::Kind;
        let p = &self.particles;
        let lone: Vec<usize> = (0..p.len())
            .filter(|&i| {
                p.kind[i] == Kind::Fluid
                    && p.x[i].iter().all(|c| c.is_finite())
                    && !self.domain.contains(&p.x[i])
                    && self.neighbours.particles() == p.len()
                    && !self
                        .neighbours
                        .of(i)
                        .iter()
                        .any(|&j| p.kind[j as usize] == Kind::Fluid)
            })
            .collect();
        for &i in &lone {
            let p = &mut self.particles;
            p.kind[i] = Kind::Removed;
            p.mass[i] = 0.0;
            p.v[i] = crate::particles::Vector::<D>::zeros();
            p.p[i] = 0.0;
            for k in 0..D {
                p.x[i][k] = p.x[i][k].clamp(self.domain.min[k], self.domain.max[k]);
            }
            if let Some(active) = self.particles.thermal.active.get_mut(i) {
                *active = false;
            }
        }
        lone.len()
    }

    /// Stop rules on the state after a step: non-finite values and particles outside the domain.
    pub(super) fn check_state(&self) -> Result<(), SimError> {
        let p = &self.particles;
        for i in 0..p.len() {
            let bad = if !p.x[i].iter().all(|c| c.is_finite()) {
                Some("position")
            } else if !p.v[i].iter().all(|c| c.is_finite()) {
                Some("velocity")
            } else if !p.p[i].is_finite() {
                Some("pressure")
            } else if !p.rho[i].is_finite() {
                Some("density")
            } else {
                None
            };
            if let Some(field) = bad {
                return Err(SimError::NonFinite {
                    field,
                    particle: i,
                    position: p.x[i].iter().copied().collect(),
                    t: self.t,
                    step: self.step,
                });
            }
            if self.thermal.is_some()
                && p.thermal.active[i]
                && !p.thermal.temperature[i].is_finite()
            {
                return Err(SimError::NonFinite {
                    field: "temperature",
                    particle: i,
                    position: p.x[i].iter().copied().collect(),
                    t: self.t,
                    step: self.step,
                });
            }
            if !self.domain.contains(&p.x[i]) {
                return Err(SimError::LeftDomain {
                    particle: i,
                    position: p.x[i].iter().copied().collect(),
                    t: self.t,
                    step: self.step,
                });
            }
        }
        Ok(())
    }
}
