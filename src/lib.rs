//! isph: incompressible SPH with sparse linear algebra at its centre.
//!
//! Data flows one way: [`scene`] (TOML) → [`geometry`] → [`particles`] → [`sim`] (physics modules on
//! a shared [`neighbours`] list) → [`output`] (MCAP, VTK). See the README for the architecture.

// Index loops over particle and axis numbers read like the formulas they implement.
#![allow(clippy::needless_range_loop)]

pub mod bench;
pub mod geometry;
pub mod kernel;
pub mod neighbours;
pub mod output;
pub mod particles;
pub mod run;
pub mod scene;
pub mod sim;
pub mod timestep;
