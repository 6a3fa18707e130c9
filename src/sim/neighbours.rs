//! The step's neighbour list (its radius, and its rebuild only when the positions it was built
//! from have changed) and where a run ends.

use super::Simulation;
use crate::coupling::grain_fluid;
use crate::neighbours::NeighbourList;
use crate::operators::Pairs;

impl<const D: usize> Simulation<D> {
    /// Radius of the step's neighbour list: the kernel support, or the DEM's (which is the kernel
    /// support unless the scene has grains alone, see [`Simulation::new`]).
    pub fn list_radius(&self) -> f64 {
        self.dem
            .as_ref()
            .map_or(self.kernel.support(), |dem| dem.list_radius)
    }

    /// Makes [`Simulation::neighbours`] the list of the current positions: rebuilt unless the
    /// positions and the radius are exactly those of the last build (the list is a function of
    /// them alone). While a start trigger holds the motion only heat flows, and the list of
    /// particles at rest was built again at every step (half of such a step's cost).
    pub(super) fn refresh_neighbours(&mut self) {
        let radius = self.list_radius();
        let (x, r) = &self.list_built_from;
        if *r == radius && *x == self.particles.x {
            return;
        }
        self.neighbours = NeighbourList::build(&self.particles.x, radius, &self.domain);
        self.list_built_from.0.clone_from(&self.particles.x);
        self.list_built_from.1 = radius;
    }

    /// A run at time `t` after `step` steps has ended: `time.t_end` reached (to round-off) or
    /// `time.max_steps` taken. The loop stops there, and the thermal interval solves that step.
    pub(super) fn run_ends(&self, t: f64, step: u64) -> bool {
        let time = &self.scene.time;
        t >= time.t_end * (1.0 - 1e-12) || step >= time.max_steps.unwrap_or(u64::MAX)
    }

    /// The pressure system the fluid's scheme would solve in a step of length `dt` from the
    /// current state (benchmarks, `isph bench ppe --export`); `None` without a fluid or for a
    /// scheme without one. The state is not advanced (the loads are the body forces only: a DEM
    /// drag reaction is not computed).
    pub fn pressure_system(&mut self, dt: f64) -> Option<crate::fluid::ppe::PpeSystem> {
        self.refresh_neighbours();
        self.body_loads();
        let mut parts = self.particles.clone();
        let pairs = Pairs {
            x: &self.particles.x,
            nl: &self.neighbours,
            kernel: &self.kernel,
            domain: &self.domain,
            geometry: None,
        };
        let fluid = self.fluid.as_mut()?;
        grain_fluid::update_cells(&mut parts, &pairs, fluid.core.lattice_sum);
        fluid.pressure_system(&mut parts, &pairs, &self.loads, dt)
    }
}
