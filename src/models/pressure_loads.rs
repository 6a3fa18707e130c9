//! Pressure on selected particles (issue 16, G7): F = P S d̂ as an acceleration F/m in the step's
//! loads — the arc pressure of Komen et al. 2018 (Eq. 8: 3500 Pa on the flux and slag grains on
//! the arc-space surface, along r̂ from the centre of the heat source) and the arc's pressure on
//! the pool (Eq. 3, P_arc on the free surface under the arc, pushing into it). S is a grain's
//! cross-section, π d²/4 (d in 2-D), and Δx^(D−1) for any other particle. On fluid particles the
//! pressure is not a force but the Dirichlet value of the projection's free-surface rows
//! ([`Loads::surface_pressure`]): as a force P S on the p = 0 surface row, a pressurised still
//! tank's top row fell at 50 m/s² into the rows below and the tank broke up within 0.1 s, since
//! the pressure equation cannot hold a force on its own Dirichlet rows; as the surface value the
//! floor carries P at once.

use super::selection::{Selection, Selector};
use super::{Loads, Profile, Region};
use crate::operators::Pairs;
use crate::particles::{Kind, Particles, Vector};
use crate::setup::{Material, SceneError};
use serde::{Deserialize, Serialize};

/// The direction the pressure pushes.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum PushDirection {
    /// Along r̂ from the region's centre to the particle (Komen et al. 2018, Eq. 8).
    #[default]
    FromCentre,
    /// Into the body: against the outward normal −Σ_b ∇_a W_ab / |·| over the particles present.
    IntoSurface,
}

/// A `[[pressure_loads]]` entry.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct PressureLoadSpec {
    /// Name (diagnostics `pressure_<name>_count`, `pressure_<name>_force` [N]).
    pub name: String,
    /// Which particles: `inside`, `shell` or `exposed`.
    pub select: Selection,
    /// The `[[regions]]` entry.
    pub region: String,
    /// Only particles of these materials (default: all).
    #[serde(default)]
    pub materials: Vec<String>,
    /// P [Pa]: a number or `[[r, P]]` against the distance from the region's vertical axis.
    pub pressure: Profile,
    /// `from_centre` (default) or `into_surface`.
    #[serde(default)]
    pub direction: PushDirection,
}

impl PressureLoadSpec {
    /// Checks the entry against the scene's regions and materials; `i` is its index.
    pub fn validate(
        &self,
        i: usize,
        regions: &[String],
        materials: &[Material],
    ) -> Result<(), SceneError> {
        let key = format!("pressure_loads[{i}]");
        super::selection::check_name(&key, &self.name)?;
        Selector::validate(
            &key,
            self.select,
            Some(&self.region),
            &self.materials,
            regions,
            materials,
            false,
        )?;
        self.pressure.check(true).map_err(|why| {
            SceneError::invalid(
                format!("{key}.pressure"),
                format!("{:?}", self.pressure),
                why,
            )
        })
    }
}

/// A pressure load during a run.
#[derive(Debug, Clone)]
pub struct PressureLoad {
    spec: PressureLoadSpec,
    selector: Selector,
}

/// What a pressure load did in one step.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct PressureReport {
    /// Particles pushed.
    pub count: usize,
    /// Σ |F| [N (per metre in 2-D)].
    pub force: f64,
}

impl PressureLoad {
    /// The load of a validated entry for a scene whose regions and materials are named so.
    pub fn new(spec: &PressureLoadSpec, regions: &[String], materials: &[Material]) -> Self {
        PressureLoad {
            selector: Selector::new(
                spec.select,
                Some(&spec.region),
                &spec.materials,
                regions,
                materials,
            ),
            spec: spec.clone(),
        }
    }

    /// The entry's name.
    pub fn name(&self) -> &str {
        &self.spec.name
    }

    /// Adds F/m of every selected particle to `loads.acceleration` (a grain's radius is its DEM
    /// radius).
    pub fn apply<const D: usize>(
        &self,
        parts: &Particles<D>,
        pairs: &Pairs<D>,
        regions: &[(&Region<D>, Vector<D>)],
        dx: f64,
        loads: &mut Loads<D>,
    ) -> PressureReport {
        let selected = self.selector.select(parts, pairs, regions, dx);
        let Some((region, offset)) = self.selector.region(regions) else {
            return PressureReport::default();
        };
        let centre = region.centre() + offset;
        let mut report = PressureReport::default();
        for a in selected {
            let p = self
                .spec
                .pressure
                .at(region.axis_distance(&parts.x[a], offset));
            if parts.kind[a] == Kind::Fluid {
                loads.add_surface_pressure(a, p);
                report.count += 1;
                report.force += p * dx.powi(D as i32 - 1);
                continue;
            }
            let d = match self.spec.direction {
                PushDirection::FromCentre => pairs.domain.displacement(&parts.x[a], &centre),
                PushDirection::IntoSurface => {
                    let mut inward = Vector::<D>::zeros();
                    pairs.for_each(a, |b, r_ab, r| {
                        if parts.kind[b] != Kind::Removed && r > 0.0 {
                            inward += pairs.kernel.grad(&r_ab, r);
                        }
                    });
                    // Σ ∇_a W_ab points from a towards its neighbours: into the body.
                    inward
                }
            };
            let len = d.norm();
            if len == 0.0 || parts.mass[a] <= 0.0 {
                continue;
            }
            let r_grain = parts.dem.radius.get(a).copied().unwrap_or(0.0);
            let area = if parts.kind[a] == Kind::Grain && r_grain > 0.0 {
                if D == 2 {
                    2.0 * r_grain
                } else {
                    std::f64::consts::PI * r_grain * r_grain
                }
            } else {
                dx.powi(D as i32 - 1)
            };
            let force = d / len * (p * area);
            if let Some(sum) = loads.acceleration.get_mut(a) {
                *sum += force / parts.mass[a];
            }
            report.count += 1;
            report.force += force.norm();
        }
        report
    }
}
