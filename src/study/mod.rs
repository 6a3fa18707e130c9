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

use crate::sim::Simulation;
use std::sync::atomic::{AtomicBool, Ordering};

/// Steps `sim` to its `t_end`, calling `after` after every step; returns why the run stopped
/// early (a stop rule's message, or `interrupted` when `stop` is set), `None` when it completed.
pub fn step_to_end<const D: usize>(
    sim: &mut Simulation<D>,
    stop: &AtomicBool,
    mut after: impl FnMut(&Simulation<D>),
) -> Option<String> {
    let t_end = sim.scene.time.t_end;
    while sim.t < t_end * (1.0 - 1e-12) {
        if stop.load(Ordering::Relaxed) {
            return Some("interrupted".to_string());
        }
        if let Err(e) = sim.step_once() {
            return Some(e.to_string());
        }
        after(sim);
    }
    None
}
