//! isph: incompressible SPH with sparse linear algebra at its centre.
//!
//! Data flows one way: [`scene`] (TOML) → [`geometry`] → [`particles`] → [`sim`] (physics modules on
//! a shared [`neighbours`] list) → [`output`] (MCAP, VTK). See the README for the architecture.

// Index loops over particle and axis numbers read like the formulas they implement;
// `!(x > 0.0)` is meant where it appears: it is true for NaN too.
#![allow(clippy::needless_range_loop, clippy::neg_cmp_op_on_partial_ord)]

/// Appends a formatted line to a `String` (a study's or benchmark's table; writing to a `String`
/// cannot fail).
macro_rules! table_line {
    ($table:expr, $($arg:tt)*) => {{
        use std::fmt::Write as _;
        let _ = writeln!($table, $($arg)*);
    }};
}

/// Appends formatted text to a `String`, without a line break.
macro_rules! table_cell {
    ($table:expr, $($arg:tt)*) => {{
        use std::fmt::Write as _;
        let _ = write!($table, $($arg)*);
    }};
}

/// Calls the const-generic function `f::<D>(args…)` for a scene dimension `dim` (2, else 3): the
/// one place where a run-time dimension picks a compile-time one.
#[macro_export]
macro_rules! with_dimension {
    ($dim:expr, $($f:ident)::+ ( $($arg:expr),* $(,)? )) => {
        match $dim {
            2 => $($f)::+::<2>($($arg),*),
            _ => $($f)::+::<3>($($arg),*),
        }
    };
}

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
pub mod state;
pub mod study;
pub mod thermal;
pub mod timestep;
