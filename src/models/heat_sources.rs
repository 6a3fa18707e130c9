//! Heat sources on selected particles (issue 16, G6): a power shared over a selection, a film
//! term toward a reference temperature, emission to an ambient, the electron cooling and ion
//! heating of an arc's current, and the radiation of the particles above an isotherm handed to
//! those touching it. They enter the implicit thermal step as per-particle loads ([`HeatLoad`]),
//! the film and emission linearised in its Newton loop like a face's convection and radiation,
//! and are counted there as heat across the boundary.
//!
//! The selections: `inside` / `shell` a region, `exposed` (a cut support open to the outside,
//! [`super::exposed`]) within the region grown by one spacing, or `isotherm` (below the isotherm
//! temperature with a neighbour at or above it within 1.5 Δx), each narrowed to `materials`.
//! Every particle's face area is S = Δx^(D−1) (the lattice face; the papers do not say which
//! area their S is).

use super::selection::{Selection, Selector};
use super::{Loads, Region};
use crate::operators::Pairs;
use crate::particles::{Particles, Vector};
use crate::setup::{Material, SceneError};
use serde::{Deserialize, Serialize};

/// Stefan–Boltzmann constant σ [W/(m²·K⁴)] (CODATA 2018, exact).
pub const STEFAN_BOLTZMANN: f64 = 5.670_374_419e-8;
/// Boltzmann constant over the elementary charge, k_B/e [V/K] (CODATA 2018, exact).
const BOLTZMANN_PER_CHARGE: f64 = 8.617_333_262e-5;
/// Reach of "touching" an isotherm, in spacings: the nearest lattice neighbours and their
/// diagonals (√2 Δx), with room for a jittered bed's contacts.
const ISOTHERM_REACH: f64 = 1.5;

/// The per-particle heat loads of one step (all zero where no source acts): Q_a = P + H (T_ref −
/// T) + E (T_amb⁴ − T⁴), stored as P, H, H T_ref, E, E T_amb⁴ so that sources add.
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct HeatLoad {
    /// Power [W (per metre in 2-D)].
    pub power: f64,
    /// Film conductance H = h S [W/K].
    pub film: f64,
    /// H T_ref [W].
    pub film_target: f64,
    /// Emission coefficient E = ε σ S [W/K⁴].
    pub emission: f64,
    /// E T_amb⁴ [W].
    pub emission_target: f64,
}

impl HeatLoad {
    /// The heat rate at temperature `t` [W].
    pub fn rate(&self, t: f64) -> f64 {
        self.power + self.film_target - self.film * t + self.emission_target
            - self.emission * t.powi(4)
    }
}

/// A reference temperature: constant, or `[[r, T], …]` against the horizontal distance r from
/// the region's axis (linear in between, held beyond the ends).
#[derive(Debug, Clone, PartialEq, Serialize, Deserialize)]
#[serde(untagged)]
pub enum Profile {
    /// T [K].
    Constant(f64),
    /// `[[r, T], …]`, r ascending [m, K].
    Table(Vec<[f64; 2]>),
}

impl Profile {
    /// Checks a constant or a table of [r, v] with r ≥ 0 ascending: every value finite and > 0
    /// (≥ 0 with `zero_allowed`).
    pub fn check(&self, zero_allowed: bool) -> Result<(), String> {
        let fine = |v: f64| v.is_finite() && (v > 0.0 || (zero_allowed && v == 0.0));
        match self {
            Profile::Constant(v) if fine(*v) => Ok(()),
            Profile::Constant(_) => Err("must be finite and positive".into()),
            Profile::Table(pts) => {
                if pts.is_empty()
                    || pts.iter().any(|p| !(fine(p[1]) && p[0] >= 0.0))
                    || pts.windows(2).any(|w| w[1][0] <= w[0][0])
                {
                    Err("a table of [r, value] with r >= 0 ascending and positive values".into())
                } else {
                    Ok(())
                }
            }
        }
    }

    /// The value at distance `r` from the axis.
    pub fn at(&self, r: f64) -> f64 {
        match self {
            Profile::Constant(t) => *t,
            Profile::Table(pts) => crate::setup::piecewise_linear(pts, r),
        }
    }
}

/// A film term: heat-transfer coefficient `coefficient`, or the series path of a gas gap and the
/// particle, h = k_a k_g / (k_a δ + k_g Δx) (Komen et al. 2018, Eq. 5–6), toward `temperature`.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct FilmSpec {
    /// h [W/(m²·K)] (instead of the gas path).
    #[serde(default)]
    pub coefficient: Option<f64>,
    /// Conductivity of the gas k_g [W/(m·K)] (the CO of the arc space).
    #[serde(default)]
    pub gas_conductivity: Option<f64>,
    /// Thickness of the gas layer δ [m] (0.09 mm for the flux, 0.13 mm for the metal).
    #[serde(default)]
    pub gap: Option<f64>,
    /// The gas temperature T_ref [K]: a number or a radial table.
    pub temperature: Profile,
}

/// The arc's current into the selected metal surface (Komen et al. 2018, Eq. 6): a Gaussian
/// density j(r) ∝ exp(−r²/2σ²) normalised so that Σ_a j_a S_a = I, thermionic electron emission
/// j_e = A_R T² exp(−φ/(k_B T/e)) (Richardson–Dushman) capped at j, ion current j_i = j − j_e;
/// P_a = (j_i V_i − j_e φ) S_a. Evaluated at the step's starting temperature.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ArcCurrentSpec {
    /// Current I [A].
    pub current: f64,
    /// Gaussian radius σ [m].
    pub sigma: f64,
    /// Work function φ [V] (iron 4.5).
    pub work_function: f64,
    /// Ionisation potential V_i of the arc gas [V] (CO 14.01).
    pub ionisation_potential: f64,
    /// Richardson constant A_R [A/(m²·K²)] (1.2e6).
    pub richardson: f64,
}

impl ArcCurrentSpec {
    /// Thermionic emission A_R T² exp(−φ e/(k_B T)) [A/m²] (Richardson–Dushman).
    pub fn thermionic(&self, t: f64) -> f64 {
        self.richardson * t * t * (-self.work_function / (BOLTZMANN_PER_CHARGE * t)).exp()
    }

    /// Heat per area at current density `j` and temperature `t`: (j − j_e) V_i − j_e φ with j_e
    /// capped at j [W/m²].
    pub fn heat_flux(&self, j: f64, t: f64) -> f64 {
        let je = self.thermionic(t).min(j);
        (j - je) * self.ionisation_potential - je * self.work_function
    }
}

/// Radiation from the particles at or above an isotherm to those touching it (Komen et al. 2017,
/// Eq. 4): each emitter gives `emitted`; the total is shared equally by the receivers. Emitters
/// that are not reservoirs lose what they give.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct IsothermSpec {
    /// T_b [K] (2500).
    pub temperature: f64,
    /// Power per emitter P₁ [W] (4π sr × 1.82e9 W/(m³ sr) × V).
    pub emitted: f64,
}

/// A `[[heat_sources]]` entry.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct HeatSourceSpec {
    /// Name (diagnostics `heat_<name>_power`, `heat_<name>_count`, for an isotherm also
    /// `heat_<name>_emitters`).
    pub name: String,
    /// Which particles: `inside`, `shell`, `exposed`, `isotherm`.
    pub select: Selection,
    /// The `[[regions]]` entry (every selection but `isotherm`).
    #[serde(default)]
    pub region: Option<String>,
    /// Only particles of these materials (default: every thermal particle).
    #[serde(default)]
    pub materials: Vec<String>,
    /// Total power shared equally over the selection [W (per metre in 2-D)].
    #[serde(default)]
    pub power: f64,
    /// A film term.
    #[serde(default)]
    pub film: Option<FilmSpec>,
    /// Emissivity ε of the emission ε σ S (T_amb⁴ − T⁴).
    #[serde(default)]
    pub emissivity: f64,
    /// T_amb of the emission [K] (default `thermal.ambient`).
    #[serde(default)]
    pub ambient: Option<f64>,
    /// Electron cooling and ion heating of an arc's current.
    #[serde(default)]
    pub arc_current: Option<ArcCurrentSpec>,
    /// The isotherm of `select = "isotherm"`.
    #[serde(default)]
    pub isotherm: Option<IsothermSpec>,
}

impl HeatSourceSpec {
    /// Checks the entry against the scene's regions and materials; `i` is its index.
    pub fn validate(
        &self,
        i: usize,
        regions: &[String],
        materials: &[Material],
    ) -> Result<(), SceneError> {
        let key = |s: &str| format!("heat_sources[{i}].{s}");
        let positive = |k: &str, v: f64| {
            if v > 0.0 && v.is_finite() {
                Ok(())
            } else {
                Err(SceneError::invalid(key(k), v, "must be > 0 and finite"))
            }
        };
        super::selection::check_name(&format!("heat_sources[{i}]"), &self.name)?;
        Selector::validate(
            &format!("heat_sources[{i}]"),
            self.select,
            self.region.as_ref(),
            &self.materials,
            regions,
            materials,
            true,
        )?;
        if !(self.power >= 0.0 && self.power.is_finite()) {
            return Err(SceneError::invalid(
                key("power"),
                self.power,
                "must be >= 0",
            ));
        }
        if !(0.0..=1.0).contains(&self.emissivity) {
            return Err(SceneError::invalid(
                key("emissivity"),
                self.emissivity,
                "must be in [0, 1]",
            ));
        }
        if let Some(t) = self.ambient {
            positive("ambient", t)?;
        }
        if let Some(f) = &self.film {
            match (f.coefficient, f.gas_conductivity, f.gap) {
                (Some(h), None, None) => positive("film.coefficient", h)?,
                (None, Some(k), Some(g)) => {
                    positive("film.gas_conductivity", k)?;
                    positive("film.gap", g)?;
                }
                _ => {
                    return Err(SceneError::invalid(
                        key("film"),
                        "coefficient / gas_conductivity / gap",
                        "give either `coefficient` or both `gas_conductivity` and `gap`",
                    ));
                }
            }
            f.temperature.check(false).map_err(|why| {
                SceneError::invalid(key("film.temperature"), format!("{:?}", f.temperature), why)
            })?;
        }
        if let Some(c) = &self.arc_current {
            positive("arc_current.current", c.current)?;
            positive("arc_current.sigma", c.sigma)?;
            positive("arc_current.work_function", c.work_function)?;
            positive("arc_current.ionisation_potential", c.ionisation_potential)?;
            positive("arc_current.richardson", c.richardson)?;
        }
        match (&self.isotherm, self.select) {
            (Some(iso), Selection::Isotherm) => {
                positive("isotherm.temperature", iso.temperature)?;
                positive("isotherm.emitted", iso.emitted)?;
            }
            (None, Selection::Isotherm) => {
                return Err(SceneError::invalid(
                    key("isotherm"),
                    "none",
                    "select = \"isotherm\" needs isotherm = { temperature, emitted }",
                ));
            }
            (Some(_), _) => {
                return Err(SceneError::invalid(
                    key("isotherm"),
                    "given",
                    "only select = \"isotherm\" takes an isotherm",
                ));
            }
            (None, _) => {}
        }
        Ok(())
    }
}

/// What a source did in one step: the particles it acted on and the heat rate it gave them at the
/// step's starting temperatures [W].
#[derive(Debug, Clone, Copy, Default, PartialEq)]
pub struct SourceReport {
    /// Particles selected (receivers, for an isotherm).
    pub count: usize,
    /// Heat rate into the selected particles [W (per metre in 2-D)].
    pub power: f64,
    /// For an isotherm: its emitters N_a, the particles at or above its temperature.
    pub emitters: Option<usize>,
}

/// A heat source during a run.
#[derive(Debug, Clone)]
pub struct HeatSource {
    spec: HeatSourceSpec,
    selector: Selector,
    ambient: f64,
}

impl HeatSource {
    /// The source of a validated entry, for a scene whose regions and materials are named so and
    /// whose thermal ambient is `ambient`.
    pub fn new(
        spec: &HeatSourceSpec,
        regions: &[String],
        materials: &[Material],
        ambient: f64,
    ) -> Self {
        HeatSource {
            selector: Selector::new(
                spec.select,
                spec.region.as_ref(),
                &spec.materials,
                regions,
                materials,
            ),
            ambient: spec.ambient.unwrap_or(ambient),
            spec: spec.clone(),
        }
    }

    /// The entry's name.
    pub fn name(&self) -> &str {
        &self.spec.name
    }

    /// The thermal particles of the source's materials among `ids`, in order.
    fn narrow<const D: usize>(&self, parts: &Particles<D>, ids: Vec<usize>) -> Vec<usize> {
        let th = &parts.thermal;
        ids.into_iter()
            .filter(|&a| {
                th.active.get(a).copied().unwrap_or(false) && self.selector.takes(parts, a)
            })
            .collect()
    }

    /// Adds the source's loads for the current state to `loads.heat`; `regions` are the run's
    /// regions with their offsets, `conductivity` the particle's conductivity now.
    pub fn apply<const D: usize>(
        &self,
        parts: &Particles<D>,
        pairs: &Pairs<D>,
        regions: &[(&Region<D>, Vector<D>)],
        dx: f64,
        conductivity: &dyn Fn(usize) -> f64,
        loads: &mut Loads<D>,
    ) -> SourceReport {
        let region = self.selector.region(regions);
        if let (Selection::Isotherm, Some(iso)) = (self.selector.selection(), &self.spec.isotherm) {
            return self.isotherm(parts, pairs, iso, dx, loads);
        }
        let selected = self.selector.select(parts, pairs, regions, dx);
        let selected = self.narrow(parts, selected);
        if selected.is_empty() {
            return SourceReport::default();
        }
        let area = dx.powi(D as i32 - 1);
        let share = self.spec.power / selected.len() as f64;
        let axis_distance =
            |a: usize| region.map_or(0.0, |(reg, off)| reg.axis_distance(&parts.x[a], off));
        // Σ_a g(r_a) S_a of the Gaussian current, so that Σ j_a S_a = I exactly.
        let current_norm = self.spec.arc_current.as_ref().map(|c| {
            selected
                .iter()
                .map(|&a| gaussian(axis_distance(a), c.sigma) * area)
                .sum::<f64>()
        });
        let mut report = SourceReport {
            count: selected.len(),
            power: 0.0,
            emitters: None,
        };
        for &a in &selected {
            let t = parts.thermal.temperature[a];
            let mut load = HeatLoad {
                power: share,
                ..HeatLoad::default()
            };
            if let Some(f) = &self.spec.film {
                let h = match (f.coefficient, f.gas_conductivity, f.gap) {
                    (Some(h), _, _) => h,
                    // Series resistances of the gas layer and the particle (Komen et al. 2018, Eq. 5).
                    (None, Some(kg), Some(gap)) => {
                        let ka = conductivity(a);
                        ka * kg / (ka * gap + kg * dx)
                    }
                    _ => 0.0,
                };
                load.film = h * area;
                load.film_target = load.film * f.temperature.at(axis_distance(a));
            }
            if self.spec.emissivity > 0.0 {
                load.emission = self.spec.emissivity * STEFAN_BOLTZMANN * area;
                load.emission_target = load.emission * self.ambient.powi(4);
            }
            if let (Some(c), Some(norm)) = (&self.spec.arc_current, current_norm)
                && norm > 0.0
            {
                let j = c.current * gaussian(axis_distance(a), c.sigma) / norm;
                load.power += c.heat_flux(j, t) * area;
            }
            report.power += load.rate(t);
            loads.add_heat(a, &load);
        }
        report
    }

    /// The isotherm radiation: N_a emitters at or above T_b give P₁ each, shared by the N
    /// receivers below it touching one; nothing moves when either set is empty.
    fn isotherm<const D: usize>(
        &self,
        parts: &Particles<D>,
        pairs: &Pairs<D>,
        iso: &IsothermSpec,
        dx: f64,
        loads: &mut Loads<D>,
    ) -> SourceReport {
        let th = &parts.thermal;
        let receivers = self.narrow(
            parts,
            super::touching_isotherm(
                parts,
                pairs.nl,
                pairs.domain,
                iso.temperature,
                ISOTHERM_REACH * dx,
            ),
        );
        let emitters: Vec<usize> = (0..parts.len())
            .filter(|&a| {
                th.active.get(a).copied().unwrap_or(false) && th.temperature[a] >= iso.temperature
            })
            .collect();
        if receivers.is_empty() || emitters.is_empty() {
            return SourceReport {
                emitters: Some(emitters.len()),
                ..SourceReport::default()
            };
        }
        let total = iso.emitted * emitters.len() as f64;
        let share = total / receivers.len() as f64;
        for &a in &receivers {
            loads.add_heat(
                a,
                &HeatLoad {
                    power: share,
                    ..HeatLoad::default()
                },
            );
        }
        for &a in emitters.iter().filter(|&&a| !th.fixed[a]) {
            loads.add_heat(
                a,
                &HeatLoad {
                    power: -iso.emitted,
                    ..HeatLoad::default()
                },
            );
        }
        SourceReport {
            count: receivers.len(),
            power: total,
            emitters: Some(emitters.len()),
        }
    }
}

/// exp(−r²/2σ²).
fn gaussian(r: f64, sigma: f64) -> f64 {
    (-r * r / (2.0 * sigma * sigma)).exp()
}
