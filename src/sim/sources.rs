//! The heat sources of a run ([`crate::models::HeatSource`]): built from the scene's
//! `[[heat_sources]]` and applied at the start of each step, before the thermal step reads them.

use super::StepRecord;
use crate::models::{HeatSource, Loads, Region};
use crate::operators::Pairs;
use crate::particles::{Particles, Vector};
use crate::scene::Scene;
use crate::thermal::Thermal;

/// The scene's heat sources (none without `[thermal]`).
pub(super) fn heat_sources(scene: &Scene) -> Vec<HeatSource> {
    let Some(thermal) = &scene.thermal else {
        return Vec::new();
    };
    let regions: Vec<String> = scene.regions.iter().map(|r| r.name.clone()).collect();
    scene
        .heat_sources
        .iter()
        .map(|s| HeatSource::new(s, &regions, &scene.materials, thermal.ambient))
        .collect()
}

/// Everything the sources read at the start of a step.
pub(super) struct SourceInput<'a, const D: usize> {
    pub(super) parts: &'a Particles<D>,
    pub(super) pairs: &'a Pairs<'a, D>,
    pub(super) regions: &'a [Region<D>],
    /// Time the regions have been moving [s].
    pub(super) moving: f64,
    pub(super) thermal: &'a Thermal<D>,
    pub(super) dx: f64,
}

/// Adds every source's heat loads for the current state to `loads` and its count and power to
/// the step's record (`heat_<name>_count`, `heat_<name>_power` [W]).
pub(super) fn apply_heat_sources<const D: usize>(
    sources: &[HeatSource],
    input: &SourceInput<D>,
    loads: &mut Loads<D>,
    record: &mut StepRecord,
) {
    if sources.is_empty() {
        return;
    }
    let placed: Vec<(&Region<D>, Vector<D>)> = input
        .regions
        .iter()
        .map(|r| (r, r.offset(input.moving)))
        .collect();
    let conductivity = |a: usize| input.thermal.conductivity_now(input.parts, a);
    for source in sources {
        let report = source.apply(
            input.parts,
            input.pairs,
            &placed,
            input.dx,
            &conductivity,
            loads,
        );
        let name = source.name();
        record
            .sources
            .insert(format!("heat_{name}_count"), report.count as f64);
        record
            .sources
            .insert(format!("heat_{name}_power"), report.power);
    }
}
