//! The `[dem]` table: contact laws per material, the DEM step, the gas between grains, and the
//! lines `isph check` prints for it.

use super::contact;
use crate::particles::Kind;
use crate::setup::{SceneError, Setup, positive};
use serde::{Deserialize, Serialize};

fn default_steps_per_contact() -> f64 {
    20.0
}
fn default_tangential_ratio() -> f64 {
    2.0 / 7.0
}
fn default_restitution() -> f64 {
    0.5
}
fn default_poisson_ratio() -> f64 {
    0.25
}
fn default_friction() -> f64 {
    0.3
}
fn default_gas_lens() -> f64 {
    0.2
}
fn default_gas_min_gap() -> f64 {
    4e-10
}

/// The `[dem]` table.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DemSpec {
    /// Grain properties per scene material.
    pub materials: Vec<DemMaterial>,
    /// DEM steps per contact duration (t_c / Δt_DEM), default 20.
    #[serde(default = "default_steps_per_contact")]
    pub steps_per_contact: f64,
    /// Fixed DEM step [s] instead of t_c / steps_per_contact.
    #[serde(default)]
    pub dt: Option<f64>,
    /// Accept a fixed DEM step beyond the stability limit.
    #[serde(default)]
    pub allow_unstable: bool,
    /// k_t / k_n (default 2/7: equal normal and tangential periods for solid spheres).
    #[serde(default = "default_tangential_ratio")]
    pub tangential_ratio: f64,
    /// Random displacement of each grain at the start, as a fraction of the free gap Δx − d to its
    /// lattice neighbours (in [0, 1); a perfect lattice settles as stacked columns). Deterministic
    /// (seeded by the particle index).
    #[serde(default)]
    pub initial_jitter: f64,
    /// Conductivity k_g of the gas between the grains [W/(m·K)] for the gas-lens heat path with
    /// `[thermal]` (default 0: none; air ≈ 0.026 at 300 K).
    #[serde(default)]
    pub gas_conductivity: f64,
    /// Gas-lens thickness over the grain radius (default 0.2, MFiX).
    #[serde(default = "default_gas_lens")]
    pub gas_lens: f64,
    /// Smallest gap of the gas path [m] (default 4e-10, MFiX).
    #[serde(default = "default_gas_min_gap")]
    pub gas_min_gap: f64,
    /// Grains that nothing disturbs stop being integrated (default: none sleeps).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub sleep: Option<SleepSpec>,
}

/// `[dem.sleep]`: when a grain that nothing disturbs sleeps (welding_scenes.md G15). A grain is
/// calm in a scene step when its speed and rim speed |ω| R are below `speed`, no fluid particle is
/// in its neighbour list, no external force acts on it and it lies farther than `distance` from
/// every moving driven particle; after `steps` calm steps in a row it sleeps: at rest, not
/// integrated, a fixed partner of the grains that touch it. It wakes when one of these no longer
/// holds or a touching grain moves faster than `speed`.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SleepSpec {
    /// Speed below which a grain is calm [m/s].
    pub speed: f64,
    /// Calm scene steps in a row before a grain sleeps.
    pub steps: u32,
    /// No grain sleeps within this distance of a moving driven particle (the wire, the arc) [m].
    pub distance: f64,
}

/// DEM properties of one scene material (its density is the scene material's).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DemMaterial {
    /// Name of a `[[materials]]` entry.
    pub material: String,
    /// Grain diameter [m].
    pub diameter: f64,
    /// Normal stiffness k_n [N/m] (or give `collision_time`).
    #[serde(default)]
    pub stiffness: Option<f64>,
    /// Grain–grain contact duration t_c [s], from which k_n = m* (π² + ln² e) / t_c².
    #[serde(default)]
    pub collision_time: Option<f64>,
    /// Coefficient of restitution e in (0, 1].
    #[serde(default = "default_restitution")]
    pub restitution: f64,
    /// Coulomb friction coefficient μ.
    #[serde(default = "default_friction")]
    pub friction: f64,
    /// Rolling friction coefficient μ_r.
    #[serde(default)]
    pub rolling_friction: f64,
    /// Young's modulus E of the real grain material [Pa]. With it the contact-spot heat path
    /// takes the Hertz radius of the real material under the contact's spring force instead of
    /// the overlap of the softened DEM spring ([`crate::coupling::grain_heat`]).
    #[serde(default)]
    pub youngs_modulus: Option<f64>,
    /// Poisson's ratio ν of the real grain material, with `youngs_modulus` (default 0.25, the
    /// middle of silicate glasses' and oxide ceramics' 0.2–0.3).
    #[serde(default = "default_poisson_ratio")]
    pub poisson_ratio: f64,
}

/// Mass of a grain of diameter `d` and density `rho` in `dim` dimensions (per metre in 2-D).
pub fn grain_mass(dim: usize, d: f64, rho: f64) -> f64 {
    use std::f64::consts::PI;
    if dim == 2 {
        rho * PI * d * d / 4.0
    } else {
        rho * PI * d * d * d / 6.0
    }
}

impl DemMaterial {
    /// (k_n, ζ) of a grain–grain contact of this material with grains of mass `m`.
    pub fn law(&self, m: f64) -> (f64, f64) {
        let zeta = contact::damping_ratio(self.restitution);
        let k = match (self.stiffness, self.collision_time) {
            (Some(k), _) => k,
            (None, Some(tc)) => {
                let l = self.restitution.ln();
                0.5 * m * (std::f64::consts::PI.powi(2) + l * l) / (tc * tc)
            }
            (None, None) => f64::NAN,
        };
        (k, zeta)
    }
}

impl DemSpec {
    /// Checks values and names against the scene's materials and bodies (rules that join the
    /// `[dem]` table with another are in [`crate::scene::Scene::validate`]).
    pub fn validate(&self, setup: &Setup) -> Result<(), SceneError> {
        if self.materials.is_empty() {
            return Err(SceneError::invalid(
                "dem.materials",
                "[]",
                "at least one [[dem.materials]] entry is needed",
            ));
        }
        if !(self.steps_per_contact >= 5.0 && self.steps_per_contact.is_finite()) {
            return Err(SceneError::invalid(
                "dem.steps_per_contact",
                self.steps_per_contact,
                "must be ≥ 5 (20–50 is usual; fewer misses the contact's peak)",
            ));
        }
        if let Some(dt) = self.dt {
            positive("dem.dt", dt)?;
        }
        if let Some(sleep) = &self.sleep {
            positive("dem.sleep.speed", sleep.speed)?;
            if sleep.steps == 0 {
                return Err(SceneError::invalid(
                    "dem.sleep.steps",
                    sleep.steps,
                    "must be ≥ 1 calm scene step",
                ));
            }
            if !(sleep.distance >= 0.0 && sleep.distance.is_finite()) {
                return Err(SceneError::invalid(
                    "dem.sleep.distance",
                    sleep.distance,
                    "must be ≥ 0 m",
                ));
            }
        }
        if !(0.0..1.0).contains(&self.initial_jitter) {
            return Err(SceneError::invalid(
                "dem.initial_jitter",
                self.initial_jitter,
                "must be in [0, 1)",
            ));
        }
        if !(self.gas_conductivity >= 0.0 && self.gas_conductivity.is_finite()) {
            return Err(SceneError::invalid(
                "dem.gas_conductivity",
                self.gas_conductivity,
                "must be ≥ 0 W/(m·K)",
            ));
        }
        positive("dem.gas_lens", self.gas_lens)?;
        positive("dem.gas_min_gap", self.gas_min_gap)?;
        if !(self.tangential_ratio >= 0.0 && self.tangential_ratio <= 1.0) {
            return Err(SceneError::invalid(
                "dem.tangential_ratio",
                self.tangential_ratio,
                "must be in [0, 1]",
            ));
        }
        let support = 2.0 * setup.h;
        for (i, m) in self.materials.iter().enumerate() {
            let key = |s: &str| format!("dem.materials[{i}].{s}");
            if setup.material_index(&m.material).is_none() {
                return Err(SceneError::invalid(
                    key("material"),
                    &m.material,
                    "must name a [[materials]] entry",
                ));
            }
            positive(&key("diameter"), m.diameter)?;
            // Contacts are found in the neighbour list (radius 2h): a contact reaches (d + Δx)/2
            // to a wall particle and d to a grain; a quarter of the list is left as margin.
            let reach = m.diameter.max(0.5 * (m.diameter + setup.dx));
            if reach > 0.75 * support {
                return Err(SceneError::invalid(
                    key("diameter"),
                    m.diameter,
                    format!(
                        "grains must fit the neighbour list: the contact reach {reach:.4e} m must not exceed 0.75 × 2h = {:.4e} m (raise h_over_dx or lower the diameter)",
                        0.75 * support
                    ),
                ));
            }
            match (m.stiffness, m.collision_time) {
                (Some(k), None) => positive(&key("stiffness"), k)?,
                (None, Some(t)) => positive(&key("collision_time"), t)?,
                _ => {
                    return Err(SceneError::invalid(
                        key("stiffness"),
                        m.stiffness,
                        "give exactly one of stiffness and collision_time",
                    ));
                }
            }
            if !(m.restitution > 0.0 && m.restitution <= 1.0) {
                return Err(SceneError::invalid(
                    key("restitution"),
                    m.restitution,
                    "must be in (0, 1]",
                ));
            }
            for (name, v) in [
                ("friction", m.friction),
                ("rolling_friction", m.rolling_friction),
            ] {
                if !(v >= 0.0 && v.is_finite()) {
                    return Err(SceneError::invalid(key(name), v, "must be ≥ 0 and finite"));
                }
            }
            if let Some(e) = m.youngs_modulus {
                positive(&key("youngs_modulus"), e)?;
            }
            if !(m.poisson_ratio > -1.0 && m.poisson_ratio < 0.5) {
                return Err(SceneError::invalid(
                    key("poisson_ratio"),
                    m.poisson_ratio,
                    "must be in (−1, 0.5)",
                ));
            }
        }
        // One contact-spot model for every grain pair: a grain with the real material's Hertz
        // spot against one with the softened overlap's would mix two spots 5–16× apart.
        if self.materials.iter().any(|m| m.youngs_modulus.is_some())
            && let Some(i) = self
                .materials
                .iter()
                .position(|m| m.youngs_modulus.is_none())
        {
            return Err(SceneError::invalid(
                format!("dem.materials[{i}].youngs_modulus"),
                "none",
                "give youngs_modulus for every [[dem.materials]] entry or for none",
            ));
        }
        for (bi, b) in setup.bodies.iter().enumerate() {
            if b.kind == Kind::Grain && !self.materials.iter().any(|m| m.material == b.material) {
                return Err(SceneError::invalid(
                    format!("bodies[{bi}].material"),
                    &b.material,
                    "a grain body's material needs a [[dem.materials]] entry",
                ));
            }
        }
        Ok(())
    }
}

/// Per DEM material, and per pair of two materials that both have grain bodies: the grain mass
/// (the reduced mass of a pair), k_n, ζ, the grain–grain contact duration, its stability limit and
/// the DEM step that follows (`dem.dt`, or t_c / steps_per_contact).
pub struct MaterialStep<'a> {
    /// Index in `dem.materials` (of a pair: its stiffer material's).
    pub index: usize,
    pub material: &'a str,
    /// The other material of a pair of two ([`super::contact::combined_law`]).
    pub partner: Option<&'a str>,
    pub diameter: f64,
    pub mass: f64,
    pub stiffness: f64,
    pub damping_ratio: f64,
    pub contact_time: f64,
    pub stable: f64,
    pub step: f64,
}

impl DemSpec {
    /// Per `[[dem.materials]]` entry, what it brings to a contact ([`contact::MaterialContact`]):
    /// k_n, the grain mass ρ of its scene material, restitution and friction coefficients.
    pub fn material_contacts(&self, setup: &Setup) -> Vec<contact::MaterialContact> {
        self.materials
            .iter()
            .map(|m| {
                let density = setup
                    .material_index(&m.material)
                    .map_or(f64::NAN, |i| setup.materials[i].density);
                let mass = grain_mass(setup.dim, m.diameter, density);
                contact::MaterialContact {
                    kn: m.law(mass).0,
                    mass,
                    restitution: m.restitution,
                    friction: m.friction,
                    rolling: m.rolling_friction,
                }
            })
            .collect()
    }

    /// The contact figures and DEM step of each material ([`MaterialStep`]).
    pub fn material_steps<'a>(&'a self, setup: &Setup) -> Vec<MaterialStep<'a>> {
        let contacts = self.material_contacts(setup);
        // `mass` as listed (a grain's, or a pair's reduced mass), `reduced` the contact's m*.
        let step = |index: usize, material, partner, diameter, mass, reduced, kn, zeta| {
            let tc = contact::contact_time(kn, reduced, zeta);
            MaterialStep {
                index,
                material,
                partner,
                diameter,
                mass,
                stiffness: kn,
                damping_ratio: zeta,
                contact_time: tc,
                stable: contact::stable_step(kn, reduced, zeta),
                step: self.dt.unwrap_or(tc / self.steps_per_contact),
            }
        };
        // Grain–grain contacts of each material (m* = m/2; a material of no scene material has none).
        let mut steps: Vec<MaterialStep<'a>> = self
            .materials
            .iter()
            .zip(&contacts)
            .enumerate()
            .filter(|(_, (_, c))| c.mass.is_finite())
            .map(|(index, (m, c))| {
                let zeta = contact::damping_ratio(m.restitution);
                step(
                    index,
                    &m.material,
                    None,
                    m.diameter,
                    c.mass,
                    0.5 * c.mass,
                    c.kn,
                    zeta,
                )
            })
            .collect();
        // Pairs of two materials with grain bodies, which the DEM step covers too.
        let has_grains = |m: &DemMaterial| {
            setup
                .bodies
                .iter()
                .any(|b| b.kind == Kind::Grain && b.material == m.material)
        };
        for (i, mi) in self.materials.iter().enumerate() {
            for (j, mj) in self.materials.iter().enumerate().skip(i + 1) {
                if !(has_grains(mi) && has_grains(mj)) {
                    continue;
                }
                let (ci, cj) = (&contacts[i], &contacts[j]);
                let (law, zeta) = contact::combined_law(ci, cj, self.tangential_ratio);
                let reduced = ci.mass * cj.mass / (ci.mass + cj.mass);
                let stiffer = if ci.kn >= cj.kn { i } else { j };
                let d = 0.5 * (mi.diameter + mj.diameter);
                steps.push(step(
                    stiffer,
                    &mi.material,
                    Some(&mj.material),
                    d,
                    reduced,
                    reduced,
                    law.kn,
                    zeta,
                ));
            }
        }
        steps
    }
}

/// Lines for `isph check`: per DEM material (and pair of two) the grain mass, k_n, ζ, the
/// grain–grain contact duration, its stability limit and the DEM step that follows.
pub fn check_lines(spec: &DemSpec, setup: &Setup) -> Vec<String> {
    spec.material_steps(setup)
        .iter()
        .map(|m| match m.partner {
            None => format!(
                "dem `{}`: d = {:e} m, m = {:.4e} kg, k_n = {:.4e} N/m, ζ = {:.4}, t_c = {:.4e} s, stable dt < {:.4e} s, DEM step {:.4e} s",
                m.material, m.diameter, m.mass, m.stiffness, m.damping_ratio, m.contact_time, m.stable, m.step
            ),
            Some(other) => format!(
                "dem `{}` on `{other}`: m* = {:.4e} kg, k_n = {:.4e} N/m, ζ = {:.4}, t_c = {:.4e} s, stable dt < {:.4e} s, DEM step {:.4e} s",
                m.material, m.mass, m.stiffness, m.damping_ratio, m.contact_time, m.stable, m.step
            ),
        })
        .chain(spec.sleep.map(|s| {
            format!(
                "dem sleep: grains calm below {:e} m/s for {} steps sleep, none within {:e} m of a moving driven body",
                s.speed, s.steps, s.distance
            )
        }))
        .collect()
}
