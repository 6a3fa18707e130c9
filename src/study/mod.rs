//! Studies: validation against reference data (and, in later issues, scheme comparisons and
//! convergence). Each study runs scenes through the library and returns numbers; the CLI prints
//! them and writes the CSV and PNG files.

pub mod reference;
pub mod validate;
