//! Heat paths supplied from outside the thermal module: a model that knows better than SPH
//! conduction how heat crosses some pairs (the contact spot and gas lens of two grains,
//! [`crate::coupling::grain_heat`]) claims those pairs; every other pair keeps the SPH form.

use crate::operators::Pairs;
use crate::particles::Particles;

/// Conduction of the pairs a model claims, evaluated on the step's geometry.
pub trait PairPaths<const D: usize>: Send + Sync {
    /// Per-particle data the pairs of this step need, computed once before the rows (e.g. each
    /// grain's Σ_f V_f W_gf over its fluid neighbours). `active`: the particle is in the system.
    fn prepare(
        &self,
        parts: &Particles<D>,
        pairs: &Pairs<D>,
        volume: &[f64],
        active: &[bool],
    ) -> Vec<f64>;

    /// The pair (a, b) at distance `r` as (w, g) — `w` multiplies the pair's harmonic-mean
    /// conductivity, `g` is a conductance of its own [W/K (per metre in 2-D)] — when this model
    /// claims the pair; `None` leaves it to SPH conduction. `conductivity(f)` is particle f's
    /// conductivity in the current iterate.
    #[allow(clippy::too_many_arguments)]
    fn pair(
        &self,
        parts: &Particles<D>,
        pairs: &Pairs<D>,
        a: usize,
        b: usize,
        r: f64,
        volume: &[f64],
        prepared: &[f64],
        conductivity: &(dyn Fn(usize) -> f64 + Sync),
    ) -> Option<(f64, f64)>;

    /// Particle `a` takes no mirror ghosts of its body's fixed-temperature faces (it takes the
    /// face temperature through the claimed pairs instead).
    fn skips_mirrors(&self, parts: &Particles<D>, a: usize) -> bool;
}
