//! What joins two physics modules, so that neither imports the other: the two-way mechanical
//! coupling of DEM grains and the SPH fluid ([`grain_fluid`]) and the heat paths of grains in the
//! thermal system ([`grain_heat`]). The simulation loop calls these; the modules only offer the
//! hooks (the DEM's external loads and drag reactions, the thermal module's [`PairPaths`]).
//!
//! [`PairPaths`]: crate::thermal::paths::PairPaths

pub mod grain_fluid;
pub mod grain_heat;
