//! The pressure-scheme contract: what a scheme owns (its options, solver, state between steps,
//! time-step limit and report) and the one place that maps a scheme name to its implementation.
//!
//! A fourth scheme is one file with a struct that implements [`PressureScheme`], one variant of
//! [`SchemeKind`] and one arm in [`build`] and [`validate_options`].

use super::homogenise::Homogenise;
use super::projection::Projection;
use super::spec::{FluidSpec, SchemeKind};
use super::wcsph::Wcsph;
use super::{FluidCore, FluidError, FluidReport};
use crate::kernel::Kernel;
use crate::models::Loads;
use crate::operators::Pairs;
use crate::particles::Particles;
use crate::setup::SceneError;
use crate::state::{StateError, StateReader, StateWriter};

/// A pressure scheme: one step of the fluid on the shared state and operators of [`FluidCore`].
pub trait PressureScheme<const D: usize>: Send {
    /// Name and main setting, e.g. `ppe:cholesky`, `homogenise:0.001`, `wcsph:c0=28.3`.
    fn label(&self) -> String;

    /// Speed of sound of a compressible scheme [m/s] (its acoustic time-step limit and the
    /// velocity scale of its artificial viscosity); `None` for an incompressible one.
    fn sound_speed(&self) -> Option<f64> {
        None
    }

    /// Artificial viscosity coefficient when the scene sets none.
    fn default_artificial_viscosity(&self) -> f64 {
        0.0
    }

    /// True when the scheme's density is the summation density: a flagged surface particle whose
    /// summation density is well above ρ0 is then compressed, not at a free surface.
    fn summation_density(&self) -> bool {
        true
    }

    /// Writes the scheme's state between steps that the particles do not hold into a checkpoint
    /// (none by default).
    fn write_state(&self, _w: &mut StateWriter) {}

    /// Reads what [`PressureScheme::write_state`] wrote.
    fn read_state(&mut self, _r: &mut StateReader) -> Result<(), StateError> {
        Ok(())
    }

    /// The pressure system the scheme would solve in a step of length `dt` from this state
    /// (benchmarks, matrix export); `None` for a scheme without one. Leaves the particles'
    /// derived fields (density) as a step would, their positions and velocities untouched.
    fn pressure_system(
        &self,
        _core: &mut FluidCore<D>,
        _parts: &mut Particles<D>,
        _pairs: &Pairs<D>,
        _loads: &Loads<D>,
        _dt: f64,
    ) -> Option<super::ppe::PpeSystem> {
        None
    }

    /// One step of length `dt` on the pairs of the current positions.
    fn step(
        &mut self,
        core: &mut FluidCore<D>,
        parts: &mut Particles<D>,
        pairs: &Pairs<D>,
        loads: &Loads<D>,
        dt: f64,
    ) -> Result<FluidReport, FluidError>;
}

/// The scheme `spec.scheme` with its options, for `kernel` on a lattice of spacing `dx`;
/// `reference_speed` sets the default sound speed of `wcsph`.
pub fn build<const D: usize>(
    spec: &FluidSpec,
    kernel: &Kernel<D>,
    dx: f64,
    reference_speed: f64,
) -> Box<dyn PressureScheme<D>> {
    match spec.scheme {
        SchemeKind::Ppe => Box::new(Projection::new(spec)),
        SchemeKind::Homogenise => Box::new(Homogenise::new(spec, kernel, dx)),
        SchemeKind::Wcsph => Box::new(Wcsph::new(spec, reference_speed)),
    }
}

/// Speed of sound of the scene's scheme for a scene whose reference speed is `reference_speed`
/// (`None` for the incompressible schemes), before the scheme is built (`isph check`).
pub fn sound_speed(spec: &FluidSpec, reference_speed: f64) -> Option<f64> {
    match spec.scheme {
        SchemeKind::Wcsph => Some(Wcsph::sound_speed_of(spec, reference_speed)),
        SchemeKind::Ppe | SchemeKind::Homogenise => None,
    }
}

/// The `[fluid]` keys a scheme's positional options set on the command line, in order
/// (`ppe:cholesky:1e-8` sets `solver` and `tolerance`).
pub fn positional_options(kind: SchemeKind) -> &'static [&'static str] {
    match kind {
        SchemeKind::Ppe => &["solver", "tolerance"],
        SchemeKind::Homogenise => &["density_tolerance"],
        SchemeKind::Wcsph => &["sound_speed"],
    }
}

/// Checks the options of every scheme: `isph compare` runs one scene under each, so an option
/// is checked whichever scheme the scene names.
pub fn validate_options(spec: &FluidSpec) -> Result<(), SceneError> {
    Projection::validate_options(spec)?;
    Homogenise::validate_options(spec)?;
    Wcsph::validate_options(spec)
}
