//! What moves or grows by prescription rather than by physics: driven bodies, the start trigger,
//! particles appended during a run, and the regions that ride with driven bodies.

use super::{Simulation, StepRecord};
use crate::particles::Particles;

impl<const D: usize> Simulation<D> {
    /// Appends the particles of `new` (their positions, velocities, masses, densities, pressures,
    /// kinds, materials and bodies) to the run, and has every module give them its state: fluid
    /// ρ0 and μ, DEM radius, inertia and law (a grain's sphere mass), thermal enthalpy — their
    /// body's initial state, or `temperature` [K] for all of them. Their enthalpy is counted as
    /// advected in ([`Simulation::appended_enthalpy`]). Returns their indices.
    pub fn append(
        &mut self,
        new: &Particles<D>,
        temperature: Option<f64>,
    ) -> std::ops::Range<usize> {
        let from = self.particles.len();
        for i in 0..new.len() {
            self.particles.push(
                new.x[i],
                new.v[i],
                new.mass[i],
                new.rho[i],
                new.kind[i],
                new.material[i],
                new.body[i],
            );
            if let Some(p) = self.particles.p.last_mut() {
                *p = new.p[i];
            }
        }
        let setup = self.scene.setup();
        if let Some(fluid) = &self.fluid {
            fluid.grow(&setup, &mut self.particles);
        }
        if let (Some(dem), Some(spec)) = (&mut self.dem, &self.scene.dem) {
            dem.grow(spec, &setup, &mut self.particles);
        }
        if let Some(thermal) = &self.thermal {
            self.appended_enthalpy += thermal.grow(&setup, &mut self.particles, temperature);
        }
        self.appended += new.len();
        debug_assert!(
            self.particles.columns_agree(),
            "a module column was not grown"
        );
        from..self.particles.len()
    }

    /// Moves the driven particles by their prescribed velocity over a step of `dt`.
    pub(super) fn move_driven(&mut self, dt: f64) {
        use crate::particles::Kind;
        let p = &mut self.particles;
        for i in 0..p.len() {
            if p.kind[i] == Kind::Driven {
                p.x[i] += p.v[i] * dt;
            }
        }
    }

    /// Ends the hold of `time.start_after_melted`: from the next step every module moves its
    /// particles, and the driven bodies take their prescribed velocity.
    pub(super) fn start_motion(&mut self) {
        use crate::particles::Kind;
        self.motion_started = Some(self.t);
        let p = &mut self.particles;
        for i in 0..p.len() {
            if p.kind[i] == Kind::Driven
                && let Some(m) = &self.scene.bodies[p.body[i] as usize].motion
            {
                p.v[i] = m.velocity_vector::<D>();
            }
        }
    }

    /// Writes the mean position of each travelling driven body into `record`.
    pub(super) fn record_driven(&self, record: &mut StepRecord) {
        use crate::particles::Kind;
        let p = &self.particles;
        for (b, body) in self.scene.bodies.iter().enumerate() {
            let travels = body
                .motion
                .as_ref()
                .is_some_and(|m| m.velocity.iter().any(|&v| v != 0.0));
            if !travels {
                continue;
            }
            let mine: Vec<usize> = (0..p.len())
                .filter(|&i| p.body[i] as usize == b && p.kind[i] == Kind::Driven)
                .collect();
            if mine.is_empty() {
                continue;
            }
            for (k, axis) in ["x", "y", "z"].iter().enumerate().take(D) {
                let mean = mine.iter().map(|&i| p.x[i][k]).sum::<f64>() / mine.len() as f64;
                record
                    .driven
                    .insert(format!("driven_{}_{axis}", body.name), mean);
            }
        }
    }

    /// Writes the region counts of the current state into `record`.
    pub(super) fn count_regions(&self, record: &mut StepRecord) {
        for region in &self.regions {
            let offset = region.offset(self.motion_started.map_or(0.0, |s| self.t - s));
            let dx = self.scene.dx;
            let name = &region.name;
            let inside = region.inside(&self.particles, &offset, dx).len();
            let shell = region.shell(&self.particles, &offset, dx, dx).len();
            record
                .regions
                .insert(format!("region_{name}_inside"), inside);
            record.regions.insert(format!("region_{name}_shell"), shell);
        }
    }
}
