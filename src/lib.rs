//! isph: incompressible SPH with sparse linear algebra at its centre.
//!
//! Data flows one way: [`scene`] (TOML) → [`geometry`] → [`particles`] → [`sim`] (physics modules on
//! a shared [`neighbours`] list) → [`output`] (MCAP, VTK). See the README for the architecture.

// Index loops over particle and axis numbers read like the formulas they implement;
// `!(x > 0.0)` is meant where it appears: it is true for NaN too.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

pub mod bench;
pub mod coupling;
pub mod dem;
pub mod fluid;
pub mod geometry;
pub mod kernel;
pub mod linalg;
pub mod models;
pub mod neighbours;
pub mod operators;
pub mod output;
pub mod particles;
pub mod run;
pub mod scene;
pub mod setup;
pub mod sim;
pub mod study;
pub mod thermal;
pub mod timestep;
