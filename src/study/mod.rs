//! Studies: validation against reference data, scheme comparisons (cost against accuracy). Each
//! study runs scenes through the library and returns numbers; the CLI prints them and writes the
//! CSV and PNG files.

pub mod accuracy;
pub mod collapse;
pub mod compare;
pub mod converge;
pub mod heat;
pub mod lobovsky;
pub mod reference;
pub mod still_water;
pub mod validate;
