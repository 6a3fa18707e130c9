//! The `[thermal]` table of a scene: solver, time discretisation, materials, initial states, heat
//! sources and boundary conditions.

use super::enthalpy::{Conductivity, Phase};
use crate::linalg::SolverKind;
pub use crate::setup::Face;
use crate::setup::{Material, SceneError, Setup, Shape, positive};
use serde::{Deserialize, Serialize};

fn default_tolerance() -> f64 {
    1e-12
}
fn default_theta() -> f64 {
    1.0
}
fn default_ambient() -> f64 {
    293.15
}
fn default_iterations() -> usize {
    50
}
fn default_iteration_tolerance() -> f64 {
    1e-6
}
fn default_true() -> bool {
    true
}
fn default_interval() -> usize {
    1
}

/// Implicit heat conduction with latent heat over the particles whose material has thermal
/// properties (all others are adiabatic and carry no temperature).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThermalSpec {
    /// Linear solver of the heat system (`auto`, the default, `cholesky`, `pcg-jacobi`, `pcg-ic0`, `pcg-amg`).
    #[serde(default)]
    pub solver: SolverKind,
    /// Relative residual of the PCG solvers.
    #[serde(default = "default_tolerance")]
    pub tolerance: f64,
    /// PCG iteration cap (default 10 000).
    #[serde(default)]
    pub max_iterations: Option<usize>,
    /// θ of the θ-method: 1 backward Euler (default, monotone), 0.5 Crank–Nicolson.
    #[serde(default = "default_theta")]
    pub theta: f64,
    /// Scene steps per thermal solve (default 1): the heat sources and the implicit solve run on
    /// every `interval`-th step, over the time since the last (welding_scenes.md G15). Between
    /// solves the temperatures are those of the last; the time error is that of a θ-step of
    /// `interval` scene steps.
    #[serde(default = "default_interval")]
    pub interval: usize,
    /// Ambient temperature T∞ of convection and radiation [K].
    #[serde(default = "default_ambient")]
    pub ambient: f64,
    /// Initial temperature of bodies that `[[thermal.bodies]]` does not name [K] (default `ambient`).
    #[serde(default)]
    pub initial: Option<f64>,
    /// Cap on the nonlinear iterations per step (latent heat, radiation, k(T)).
    #[serde(default = "default_iterations")]
    pub nonlinear_iterations: usize,
    /// Stop the nonlinear iteration when the largest energy residual, as a temperature
    /// (|R_a| Δt / (m_a c_a), less the round-off floor of the pair sums), is below this [K].
    #[serde(default = "default_iteration_tolerance")]
    pub nonlinear_tolerance: f64,
    /// Default of the materials' `melts_to`: melting turns solid particles into fluid (f_l = 1)
    /// and back (f_l = 0) where the scene has a `[fluid]` table.
    #[serde(default = "default_true")]
    pub change_kind: bool,
    /// Thermal properties per scene material.
    pub materials: Vec<ThermalMaterial>,
    /// Initial temperature, fixed temperature and volume heating per body.
    #[serde(default)]
    pub bodies: Vec<ThermalBody>,
    /// Conditions on body faces.
    #[serde(default)]
    pub boundaries: Vec<ThermalBoundary>,
}

/// Thermal properties of one scene material.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThermalMaterial {
    /// Name of a `[[materials]]` entry.
    pub material: String,
    /// Conductivity [W/(m·K)]: a number or `[[T, k], …]`.
    pub conductivity: Conductivity,
    /// Specific heat [J/(kg·K)].
    pub specific_heat: f64,
    /// Conductivity of the melt (default: `conductivity`).
    #[serde(default)]
    pub liquid_conductivity: Option<Conductivity>,
    /// Conductivity once solid again after having melted, e.g. re-solidified slag from a flux
    /// powder (default: `conductivity`).
    #[serde(default)]
    pub resolidified_conductivity: Option<Conductivity>,
    /// Specific heat of the melt (default: `specific_heat`).
    #[serde(default)]
    pub liquid_specific_heat: Option<f64>,
    /// Melting point [K] (no phase change if absent).
    #[serde(default)]
    pub melting_point: Option<f64>,
    /// Latent heat of fusion [J/kg].
    #[serde(default)]
    pub latent_heat: f64,
    /// What a fully molten (f_l = 1) particle of this material becomes: `fluid` (the pressure
    /// scheme moves it) or `none` (it keeps its kind: base metal that only stores latent heat, or
    /// molten flux that stays a DEM grain). Default: `fluid` where the scene has `[fluid]` and
    /// `change_kind` is true, else `none`.
    #[serde(default)]
    pub melts_to: Option<MeltsTo>,
    /// What a melt of this material becomes when it is solid again (f_l = 0): `solid` (at rest, a
    /// wall to the fluid and a fixed contact partner to grains; the default) or `grain` (a DEM
    /// grain again; every body of the material must then be of kind `grain`, so that each such
    /// particle has its contact law and its sphere's mass).
    #[serde(default)]
    pub solidifies_to: SolidifiesTo,
}

/// What a fully molten particle becomes ([`ThermalMaterial::melts_to`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum MeltsTo {
    /// A fluid particle.
    Fluid,
    /// Its own kind (it melts in the thermal sense only).
    None,
}

/// What a melt becomes when solid again ([`ThermalMaterial::solidifies_to`]).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default, Serialize, Deserialize)]
#[serde(rename_all = "snake_case")]
pub enum SolidifiesTo {
    /// A solid particle at rest.
    #[default]
    Solid,
    /// A DEM grain.
    Grain,
}

impl SolidifiesTo {
    /// The particle kind.
    pub fn kind(self) -> crate::particles::Kind {
        match self {
            SolidifiesTo::Solid => crate::particles::Kind::Solid,
            SolidifiesTo::Grain => crate::particles::Kind::Grain,
        }
    }
}

impl ThermalMaterial {
    /// The resolved phase model.
    pub fn phase(&self) -> Phase {
        Phase {
            k_solid: self.conductivity.clone(),
            k_liquid: self
                .liquid_conductivity
                .clone()
                .unwrap_or_else(|| self.conductivity.clone()),
            k_resolidified: self.resolidified_conductivity.clone(),
            c_solid: self.specific_heat,
            c_liquid: self.liquid_specific_heat.unwrap_or(self.specific_heat),
            melting_point: self.melting_point,
            latent_heat: self.latent_heat,
        }
    }
}

/// Per-body thermal state.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThermalBody {
    /// Name of a `[[bodies]]` entry.
    pub body: String,
    /// Initial temperature [K].
    #[serde(default)]
    pub initial: Option<f64>,
    /// Initial liquid fraction of particles exactly at the melting point (0 solid, 1 liquid).
    #[serde(default)]
    pub liquid_fraction: f64,
    /// Hold the body's particles at `initial` (a heat reservoir).
    #[serde(default)]
    pub fixed: bool,
    /// Volume heat source [W/m³].
    #[serde(default)]
    pub power: f64,
}

/// A condition on faces of a body. `temperature` is a Dirichlet condition on the face planes of a
/// `box` body, imposed by antisymmetric mirror ghosts; `flux`, `convection` and `emissivity` act on
/// the body's exposed particles facing the listed directions.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct ThermalBoundary {
    /// Name of a `[[bodies]]` entry.
    pub body: String,
    /// Faces, from `x-`, `x+`, `y-`, `y+`, `z-`, `z+`.
    pub faces: Vec<String>,
    /// Face temperature [K].
    #[serde(default)]
    pub temperature: Option<f64>,
    /// Heat flux into the body [W/m²].
    #[serde(default)]
    pub flux: f64,
    /// Heat-transfer coefficient to the ambient [W/(m²·K)].
    #[serde(default)]
    pub convection: f64,
    /// Emissivity of radiation to the ambient, in [0, 1].
    #[serde(default)]
    pub emissivity: f64,
}

impl ThermalSpec {
    /// Checks values and names against the scene's materials and bodies; errors name the key
    /// (rules that join `[thermal]` with another table are in [`crate::scene::Scene::validate`]).
    pub fn validate(&self, setup: &Setup) -> Result<(), SceneError> {
        positive("thermal.tolerance", self.tolerance)?;
        if !(self.theta >= 0.5 && self.theta <= 1.0) {
            return Err(SceneError::invalid(
                "thermal.theta",
                self.theta,
                "must be in [0.5, 1] (1 backward Euler, 0.5 Crank–Nicolson; below 0.5 the θ-method is only conditionally stable)",
            ));
        }
        if self.interval == 0 {
            return Err(SceneError::invalid(
                "thermal.interval",
                0,
                "must be ≥ 1 (scene steps per thermal solve)",
            ));
        }
        positive("thermal.ambient", self.ambient)?;
        if let Some(t) = self.initial {
            positive("thermal.initial", t)?;
        }
        positive("thermal.nonlinear_tolerance", self.nonlinear_tolerance)?;
        if self.nonlinear_iterations == 0 {
            return Err(SceneError::invalid(
                "thermal.nonlinear_iterations",
                0,
                "must be ≥ 1",
            ));
        }
        if self.materials.is_empty() {
            return Err(SceneError::invalid(
                "thermal.materials",
                "[]",
                "at least one [[thermal.materials]] entry is needed",
            ));
        }
        for (i, m) in self.materials.iter().enumerate() {
            let key = |s: &str| format!("thermal.materials[{i}].{s}");
            if setup.material_index(&m.material).is_none() {
                return Err(SceneError::invalid(
                    key("material"),
                    &m.material,
                    "must name a [[materials]] entry",
                ));
            }
            if self.materials[..i].iter().any(|o| o.material == m.material) {
                return Err(SceneError::invalid(
                    key("material"),
                    &m.material,
                    "each material may have one thermal entry",
                ));
            }
            m.conductivity
                .check()
                .map_err(|e| SceneError::invalid(key("conductivity"), &m.conductivity, e))?;
            if let Some(k) = &m.liquid_conductivity {
                k.check()
                    .map_err(|e| SceneError::invalid(key("liquid_conductivity"), k, e))?;
            }
            positive(&key("specific_heat"), m.specific_heat)?;
            if let Some(c) = m.liquid_specific_heat {
                positive(&key("liquid_specific_heat"), c)?;
            }
            if let Some(t) = m.melting_point {
                positive(&key("melting_point"), t)?;
            }
            if !(m.latent_heat >= 0.0 && m.latent_heat.is_finite()) {
                return Err(SceneError::invalid(
                    key("latent_heat"),
                    m.latent_heat,
                    "must be ≥ 0 and finite",
                ));
            }
            if m.melts_to == Some(MeltsTo::Fluid) && m.melting_point.is_none() {
                return Err(SceneError::invalid(
                    key("melts_to"),
                    "fluid",
                    "needs a melting_point",
                ));
            }
            if m.solidifies_to == SolidifiesTo::Grain
                && let Some(b) = setup
                    .bodies
                    .iter()
                    .find(|b| b.material == m.material && b.kind != crate::particles::Kind::Grain)
            {
                return Err(SceneError::invalid(
                    key("solidifies_to"),
                    "grain",
                    format!(
                        "only grains may become grains again (their sphere's mass and contact law); body `{}` of this material is of kind `{}`",
                        b.name,
                        b.kind.name()
                    ),
                ));
            }
            if m.latent_heat > 0.0 && m.melting_point.is_none() {
                return Err(SceneError::invalid(
                    key("latent_heat"),
                    m.latent_heat,
                    "needs a melting_point",
                ));
            }
        }
        let body_index = |key: String, name: &str| {
            setup
                .bodies
                .iter()
                .position(|b| b.name == name)
                .ok_or_else(|| SceneError::invalid(key, name, "must name a [[bodies]] entry"))
        };
        for (i, b) in self.bodies.iter().enumerate() {
            let key = |s: &str| format!("thermal.bodies[{i}].{s}");
            body_index(key("body"), &b.body)?;
            if let Some(t) = b.initial {
                positive(&key("initial"), t)?;
            }
            if !(0.0..=1.0).contains(&b.liquid_fraction) {
                return Err(SceneError::invalid(
                    key("liquid_fraction"),
                    b.liquid_fraction,
                    "must be in [0, 1]",
                ));
            }
            if !b.power.is_finite() {
                return Err(SceneError::invalid(key("power"), b.power, "must be finite"));
            }
        }
        for (i, c) in self.boundaries.iter().enumerate() {
            let key = |s: &str| format!("thermal.boundaries[{i}].{s}");
            let bi = body_index(key("body"), &c.body)?;
            if c.faces.is_empty() {
                return Err(SceneError::invalid(
                    key("faces"),
                    "[]",
                    "name at least one face",
                ));
            }
            for f in &c.faces {
                if Face::parse(f, setup.dim).is_none() {
                    return Err(SceneError::invalid(
                        key("faces"),
                        f,
                        format!(
                            "faces are x-, x+, y-, y+{} ",
                            if setup.dim == 3 { ", z-, z+" } else { "" }
                        ),
                    ));
                }
            }
            if let Some(t) = c.temperature {
                positive(&key("temperature"), t)?;
                if !matches!(setup.bodies[bi].shape, Shape::Box { .. }) {
                    return Err(SceneError::invalid(
                        key("temperature"),
                        t,
                        "a face temperature needs a body of shape `box` (its faces are the mirror planes)",
                    ));
                }
                if setup.bodies[bi].kind == crate::particles::Kind::Driven {
                    return Err(SceneError::invalid(
                        key("temperature"),
                        t,
                        "a face temperature needs a body at rest (the mirror planes stay where the box starts); hold a driven body at a temperature with [[thermal.bodies]] fixed = true",
                    ));
                }
                if c.flux != 0.0 || c.convection != 0.0 || c.emissivity != 0.0 {
                    return Err(SceneError::invalid(
                        key("temperature"),
                        t,
                        "a face with a fixed temperature takes no flux, convection or emissivity",
                    ));
                }
            }
            if !c.flux.is_finite() {
                return Err(SceneError::invalid(key("flux"), c.flux, "must be finite"));
            }
            if !(c.convection >= 0.0 && c.convection.is_finite()) {
                return Err(SceneError::invalid(
                    key("convection"),
                    c.convection,
                    "must be ≥ 0 and finite",
                ));
            }
            if !(0.0..=1.0).contains(&c.emissivity) {
                return Err(SceneError::invalid(
                    key("emissivity"),
                    c.emissivity,
                    "must be in [0, 1]",
                ));
            }
        }
        Ok(())
    }

    /// Whether a fully molten particle of thermal material `m` becomes fluid, in a scene with
    /// (`with_fluid`) or without a `[fluid]` table.
    pub fn melts_to_fluid(&self, m: &ThermalMaterial, with_fluid: bool) -> bool {
        with_fluid
            && match m.melts_to {
                Some(rule) => rule == MeltsTo::Fluid,
                None => self.change_kind,
            }
    }

    /// The thermal entry of scene material `m` (an index into `materials`), if any.
    pub fn material(&self, materials: &[Material], m: usize) -> Option<&ThermalMaterial> {
        let name = &materials.get(m)?.name;
        self.materials.iter().find(|t| &t.material == name)
    }
}
