//! The heat sources of a run ([`crate::models::HeatSource`]): built from the scene's
//! `[[heat_sources]]` and applied at the start of each step, before the thermal step reads them.

use super::StepRecord;
use crate::dem::Dem;
use crate::models::{HeatSource, Loads, Lorentz, PressureLoad, Region};
use crate::operators::Pairs;
use crate::particles::Kind;
use crate::particles::{Particles, Vector};
use crate::scene::Scene;
use crate::thermal::Thermal;

/// The scene's heat sources (none without `[thermal]`).
pub(super) fn heat_sources(scene: &Scene) -> Vec<HeatSource> {
    let Some(thermal) = &scene.thermal else {
        return Vec::new();
    };
    let regions = scene.region_names();
    scene
        .heat_sources
        .iter()
        .map(|s| HeatSource::new(s, &regions, &scene.materials, thermal.ambient))
        .collect()
}

/// The scene's pressure loads.
pub(super) fn pressure_loads(scene: &Scene) -> Vec<PressureLoad> {
    let regions = scene.region_names();
    scene
        .pressure_loads
        .iter()
        .map(|s| PressureLoad::new(s, &regions, &scene.materials))
        .collect()
}

/// The scene's Lorentz force, its current tabulated across the domain's horizontal extent.
pub(super) fn lorentz(scene: &Scene) -> Option<Lorentz> {
    let regions = scene.region_names();
    let d = &scene.domain;
    let reach = (0..scene.dim.saturating_sub(1))
        .map(|k| (d.max[k] - d.min[k]).powi(2))
        .sum::<f64>()
        .sqrt();
    scene
        .lorentz
        .as_ref()
        .map(|l| Lorentz::new(l, &regions, &scene.materials, reach))
}

/// The run's regions with their offsets after `moving` seconds of motion.
fn placed<const D: usize>(regions: &[Region<D>], moving: f64) -> Vec<(&Region<D>, Vector<D>)> {
    regions.iter().map(|r| (r, r.offset(moving))).collect()
}

/// Adds the Lorentz force and every pressure load's acceleration to `loads`, its count and total force to the step's
/// record (`pressure_<name>_count`, `pressure_<name>_force` [N]), and hands the grains' loads to
/// the DEM as its external force (F = m a, every sub-step).
#[allow(clippy::too_many_arguments)]
pub(super) fn apply_force_models<const D: usize>(
    pressure: &[PressureLoad],
    lorentz: Option<&Lorentz>,
    parts: &Particles<D>,
    pairs: &Pairs<D>,
    regions: &[Region<D>],
    moving: f64,
    dx: f64,
    loads: &mut Loads<D>,
    dem: Option<&mut Dem<D>>,
    record: &mut StepRecord,
) {
    if pressure.is_empty() && lorentz.is_none() {
        return;
    }
    let at = placed(regions, moving);
    if let Some(l) = lorentz {
        l.apply(parts, &at, loads);
    }
    for load in pressure {
        let report = load.apply(parts, pairs, &at, dx, loads);
        let name = load.name();
        record
            .sources
            .insert(format!("pressure_{name}_count"), report.count as f64);
        record
            .sources
            .insert(format!("pressure_{name}_force"), report.force);
    }
    if let Some(dem) = dem {
        for (a, f) in dem.external_force.iter_mut().enumerate() {
            *f = if parts.kind[a] == Kind::Grain {
                loads
                    .acceleration
                    .get(a)
                    .copied()
                    .unwrap_or(Vector::<D>::zeros())
                    * parts.mass[a]
            } else {
                Vector::<D>::zeros()
            };
        }
    }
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
/// the step's record (`heat_<name>_count`, `heat_<name>_power` [W], for an isotherm
/// `heat_<name>_emitters`).
pub(super) fn apply_heat_sources<const D: usize>(
    sources: &[HeatSource],
    input: &SourceInput<D>,
    loads: &mut Loads<D>,
    record: &mut StepRecord,
) {
    if sources.is_empty() {
        return;
    }
    let placed = placed(input.regions, input.moving);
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
        if let Some(n) = report.emitters {
            record
                .sources
                .insert(format!("heat_{name}_emitters"), n as f64);
        }
    }
}
