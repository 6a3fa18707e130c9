//! Scene files: the TOML schema, `--set` overrides and validation.
//!
//! Every struct refuses unknown keys. [`Scene::validate`] checks values and names the key, the value and
//! what is allowed; geometric checks that need particles (bodies outside the domain, overlapping bodies)
//! are done by [`crate::geometry::build`].

use crate::kernel::KernelKind;
use crate::particles::Kind;
pub use crate::setup::{Body, Face, Flow, Material, SceneError, Setup, Shape, positive, vector};
use serde::{Deserialize, Serialize};
use std::path::Path;

fn default_h_over_dx() -> f64 {
    1.3
}

/// A whole scene, as read from TOML.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Scene {
    /// Scene name (defaults to the file stem).
    #[serde(default)]
    pub name: Option<String>,
    /// Free text shown by `isph check`.
    #[serde(default)]
    pub description: Option<String>,
    /// Number of space dimensions, 2 or 3.
    pub dim: usize,
    /// Initial particle spacing [m].
    pub dx: f64,
    /// Smoothing kernel.
    #[serde(default)]
    pub kernel: KernelKind,
    /// Smoothing length over particle spacing, in [1, 3].
    #[serde(default = "default_h_over_dx")]
    pub h_over_dx: f64,
    /// Gravitational acceleration [m/s²], `dim` components (zero if absent).
    #[serde(default)]
    pub gravity: Option<Vec<f64>>,
    /// Simulation box.
    pub domain: DomainSpec,
    /// Time control.
    pub time: TimeSpec,
    /// Materials, referred to by name from the bodies.
    pub materials: Vec<Material>,
    /// Bodies that create particles.
    pub bodies: Vec<Body>,
    /// Fluid physics (pressure scheme); absent = no fluid dynamics.
    #[serde(default)]
    pub fluid: Option<crate::fluid::FluidSpec>,
    /// DEM physics; absent = no DEM.
    #[serde(default)]
    pub dem: Option<crate::dem::DemSpec>,
    /// Thermal physics; absent = no temperature field.
    #[serde(default)]
    pub thermal: Option<crate::thermal::ThermalSpec>,
    /// Reference solution the accuracy of a run is measured against.
    #[serde(default)]
    pub reference: Option<ReferenceSpec>,
    /// Uniform body forces on named bodies ([`crate::models::BodyForce`]).
    #[serde(default)]
    pub body_forces: Vec<crate::models::BodyForceSpec>,
    /// Regions that models act in, each possibly riding with a driven body
    /// ([`crate::models::RegionSpec`]).
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub regions: Vec<crate::models::RegionSpec>,
    /// A droplet emitter at the tip of a driven wire ([`crate::models::DropletSpec`]).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub droplets: Option<crate::models::DropletSpec>,
}

/// The simulation box.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct DomainSpec {
    /// Lower corner [m].
    pub min: Vec<f64>,
    /// Upper corner [m].
    pub max: Vec<f64>,
    /// Periodic flag per axis (all false if absent).
    #[serde(default)]
    pub periodic: Option<Vec<bool>>,
}

/// Time control.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct TimeSpec {
    /// End time [s].
    pub t_end: f64,
    /// Fixed time step [s]; if absent the step follows the CFL number.
    #[serde(default)]
    pub dt: Option<f64>,
    /// CFL number C in dt = C h / u_max, in (0, 1]; default 0.2.
    #[serde(default)]
    pub cfl: Option<f64>,
    /// Simulated time between output frames [s].
    pub output_interval: f64,
    /// Accept a fixed dt beyond a stability limit (for stability studies).
    #[serde(default)]
    pub allow_unstable: bool,
    /// Stop after this many steps even before `t_end`.
    #[serde(default)]
    pub max_steps: Option<u64>,
    /// Hold every motion — fluid, grains, driven bodies — until this many particles have been
    /// fully molten (f_l = 1) at some step; only heat flows before (Komen et al. 2017: 150,
    /// 2018: 120). Needs `[thermal]`.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub start_after_melted: Option<usize>,
}

/// What a scene is measured against (`isph compare`, `isph converge`).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum ReferenceSpec {
    /// Still water: the floor pressure of the fluid against ρ g (H − Δx/2) at the end.
    Hydrostatic,
    /// Dam-break surge front against Martin & Moyce (1952): RMS of Z(T) for T ≤ 3.
    DamBreakFront,
    /// Velocity field against the analytic Taylor–Green decay at the end.
    TaylorGreen,
    /// Temperature of a `box` body between faces held at one temperature (the bounded axes are
    /// those with both faces fixed) against the Fourier series: L2 error over the body at the end,
    /// relative to |T_w − T_i|.
    Conduction {
        /// The body.
        body: String,
    },
    /// Temperature of a `box` body with one face held fixed against the semi-infinite erfc
    /// solution (the body must be deep enough for the far face not to matter).
    SemiInfinite {
        /// The body.
        body: String,
    },
    /// Melting front of a `box` body with one face above the melting point against the Neumann
    /// solution (one-phase if the body starts at T_m, else two-phase): relative front error at the
    /// end, the front being the molten volume over the face area.
    Stefan {
        /// The body.
        body: String,
    },
}

impl Scene {
    /// Reads and validates a scene file, applying `--set key=value` overrides first.
    pub fn load(path: &Path, overrides: &[String]) -> Result<Scene, SceneError> {
        let text = std::fs::read_to_string(path).map_err(|source| SceneError::Io {
            path: path.display().to_string(),
            source,
        })?;
        let mut scene = Scene::parse(&text, &path.display().to_string(), overrides)?;
        if scene.name.is_none() {
            scene.name = path.file_stem().map(|s| s.to_string_lossy().into_owned());
        }
        // Run files named by a frame shape are relative to the scene file.
        let dir = path.parent().unwrap_or(Path::new(""));
        for b in &mut scene.bodies {
            if let Shape::Frame { file, .. } = &mut b.shape
                && Path::new(file.as_str()).is_relative()
            {
                *file = dir.join(&*file).to_string_lossy().into_owned();
            }
        }
        scene.validate()?;
        Ok(scene)
    }

    /// Parses TOML text (without validating values). `origin` names the text in messages.
    pub fn parse(text: &str, origin: &str, overrides: &[String]) -> Result<Scene, SceneError> {
        if overrides.is_empty() {
            return toml::from_str(text).map_err(|e| SceneError::Parse {
                origin: origin.to_string(),
                message: e.to_string(),
            });
        }
        let mut table: toml::Table = toml::from_str(text).map_err(|e| SceneError::Parse {
            origin: origin.to_string(),
            message: e.to_string(),
        })?;
        for arg in overrides {
            apply_override(&mut table, arg)?;
        }
        let rewritten = toml::to_string(&table).map_err(|e| SceneError::Parse {
            origin: origin.to_string(),
            message: e.to_string(),
        })?;
        toml::from_str(&rewritten).map_err(|e| SceneError::Parse {
            origin: format!("{origin} (after --set overrides; lines refer to the rewritten scene)"),
            message: e.to_string(),
        })
    }

    /// The scene as TOML (resolved: defaults filled, overrides applied).
    pub fn to_toml(&self) -> String {
        toml::to_string(self).unwrap_or_else(|e| format!("# scene could not be serialised: {e}"))
    }

    /// Smoothing length h = h_over_dx · dx [m].
    pub fn h(&self) -> f64 {
        self.h_over_dx * self.dx
    }

    /// Gravity with `dim` components (zeros if absent).
    pub fn gravity(&self) -> Vec<f64> {
        self.gravity.clone().unwrap_or_else(|| vec![0.0; self.dim])
    }

    /// Periodic flags with `dim` entries.
    pub fn periodic(&self) -> Vec<bool> {
        self.domain
            .periodic
            .clone()
            .unwrap_or_else(|| vec![false; self.dim])
    }

    /// Index of the material called `name`.
    pub fn material_index(&self, name: &str) -> Option<usize> {
        self.materials.iter().position(|m| m.name == name)
    }

    /// What every physics module is given of the scene besides its own table.
    pub fn setup(&self) -> Setup<'_> {
        Setup {
            dim: self.dim,
            dx: self.dx,
            h: self.h(),
            gravity: self.gravity(),
            materials: &self.materials,
            bodies: &self.bodies,
        }
    }

    /// Names of the physics modules this scene enables.
    pub fn enabled_physics(&self) -> Vec<&'static str> {
        let mut v = Vec::new();
        if self.fluid.is_some() {
            v.push("fluid");
        }
        if self.dem.is_some() {
            v.push("dem");
        }
        if self.thermal.is_some() {
            v.push("thermal");
        }
        v
    }

    /// Checks every value that can be checked without building particles.
    pub fn validate(&self) -> Result<(), SceneError> {
        if self.dim != 2 && self.dim != 3 {
            return Err(SceneError::invalid("dim", self.dim, "must be 2 or 3"));
        }
        positive("dx", self.dx)?;
        if !(1.0..=3.0).contains(&self.h_over_dx) {
            return Err(SceneError::invalid(
                "h_over_dx",
                self.h_over_dx,
                "must be in [1, 3] (1.2–1.5 is usual)",
            ));
        }
        if let Some(g) = &self.gravity {
            vector("gravity", g, self.dim)?;
        }
        let d = &self.domain;
        vector("domain.min", &d.min, self.dim)?;
        vector("domain.max", &d.max, self.dim)?;
        for k in 0..self.dim {
            if d.max[k] <= d.min[k] {
                return Err(SceneError::invalid(
                    format!("domain.max[{k}]"),
                    d.max[k],
                    format!("must exceed domain.min[{k}] = {}", d.min[k]),
                ));
            }
        }
        if let Some(p) = &d.periodic {
            if p.len() != self.dim {
                return Err(SceneError::invalid(
                    "domain.periodic",
                    p,
                    format!("must have {} entries (dim)", self.dim),
                ));
            }
            let support = 2.0 * self.h();
            for k in 0..self.dim {
                if p[k] && d.max[k] - d.min[k] < 3.0 * support {
                    return Err(SceneError::invalid(
                        format!("domain.periodic[{k}]"),
                        true,
                        format!(
                            "a periodic axis must be at least 3 kernel supports long ({:.4e} m); it is {:.4e} m",
                            3.0 * support,
                            d.max[k] - d.min[k]
                        ),
                    ));
                }
            }
        }
        let t = &self.time;
        positive("time.t_end", t.t_end)?;
        if let Some(dt) = t.dt {
            positive("time.dt", dt)?;
        }
        if let Some(c) = t.cfl
            && !(c > 0.0 && c <= 1.0)
        {
            return Err(SceneError::invalid("time.cfl", c, "must be in (0, 1]"));
        }
        positive("time.output_interval", t.output_interval)?;
        if t.start_after_melted.is_some() && self.thermal.is_none() {
            return Err(SceneError::invalid(
                "time.start_after_melted",
                t.start_after_melted,
                "counts molten particles: the scene needs a [thermal] table",
            ));
        }
        if t.max_steps == Some(0) {
            return Err(SceneError::invalid("time.max_steps", 0, "must be ≥ 1"));
        }
        if self.materials.is_empty() {
            return Err(SceneError::invalid(
                "materials",
                "[]",
                "at least one [[materials]] entry is needed",
            ));
        }
        for (i, m) in self.materials.iter().enumerate() {
            positive(&format!("materials[{i}].density"), m.density)?;
            if !(m.viscosity >= 0.0 && m.viscosity.is_finite()) {
                return Err(SceneError::invalid(
                    format!("materials[{i}].viscosity"),
                    m.viscosity,
                    "must be ≥ 0 and finite",
                ));
            }
            if self.materials[..i].iter().any(|o| o.name == m.name) {
                return Err(SceneError::invalid(
                    format!("materials[{i}].name"),
                    &m.name,
                    "material names must be unique",
                ));
            }
        }
        if !self.body_forces.is_empty() && self.fluid.is_none() {
            return Err(SceneError::invalid(
                "body_forces",
                self.body_forces.len(),
                "act on fluid particles: the scene needs a [fluid] table",
            ));
        }
        for (i, f) in self.body_forces.iter().enumerate() {
            vector(
                &format!("body_forces[{i}].acceleration"),
                &f.acceleration,
                self.dim,
            )?;
            for name in &f.bodies {
                if !self.bodies.iter().any(|b| &b.name == name) {
                    let names: Vec<&str> = self.bodies.iter().map(|b| b.name.as_str()).collect();
                    return Err(SceneError::invalid(
                        format!("body_forces[{i}].bodies"),
                        name,
                        format!("must name a body, one of {names:?}"),
                    ));
                }
            }
        }
        if self.bodies.is_empty() {
            return Err(SceneError::invalid(
                "bodies",
                "[]",
                "at least one [[bodies]] entry is needed",
            ));
        }
        for (i, b) in self.bodies.iter().enumerate() {
            let key = |s: &str| format!("bodies[{i}].{s}");
            if self.material_index(&b.material).is_none() {
                let names: Vec<&str> = self.materials.iter().map(|m| m.name.as_str()).collect();
                return Err(SceneError::invalid(
                    key("material"),
                    &b.material,
                    format!("must name a material, one of {names:?}"),
                ));
            }
            if self.bodies[..i].iter().any(|o| o.name == b.name) {
                return Err(SceneError::invalid(
                    key("name"),
                    &b.name,
                    "body names must be unique",
                ));
            }
            if let Some(v) = &b.velocity {
                vector(&key("velocity"), v, self.dim)?;
            }
            match (&b.motion, b.kind) {
                (Some(m), Kind::Driven) => {
                    vector(&key("motion.velocity"), &m.velocity, self.dim)?;
                    if let Some(s) = &m.surface_velocity {
                        vector(&key("motion.surface_velocity"), s, self.dim)?;
                    }
                    if b.velocity.is_some() {
                        return Err(SceneError::invalid(
                            key("velocity"),
                            b.velocity.as_ref(),
                            "a driven body moves at its motion.velocity; leave `velocity` out",
                        ));
                    }
                }
                (None, Kind::Driven) => {
                    return Err(SceneError::invalid(
                        key("motion"),
                        "absent",
                        "a driven body needs motion = { velocity = [...] } (and optionally surface_velocity)",
                    ));
                }
                (Some(_), kind) => {
                    return Err(SceneError::invalid(
                        key("motion"),
                        kind.name(),
                        "only bodies of kind `driven` have a prescribed motion",
                    ));
                }
                (None, _) => {}
            }
            if let Some(Flow::TaylorGreen { speed }) = b.flow {
                if !speed.is_finite() {
                    return Err(SceneError::invalid(
                        key("flow.speed"),
                        speed,
                        "must be finite",
                    ));
                }
                if self.dim != 2 || !matches!(b.shape, Shape::Box { .. }) {
                    return Err(SceneError::invalid(
                        key("flow"),
                        "taylor_green",
                        "the Taylor–Green flow needs a 2-D scene and a body of shape `box`",
                    ));
                }
            }
            self.validate_shape(&key("shape"), &b.shape)?;
            for (j, e) in b.exclude.iter().enumerate() {
                let k = key(&format!("exclude[{j}]"));
                if matches!(e, Shape::Container { .. } | Shape::Frame { .. }) {
                    return Err(SceneError::invalid(
                        format!("{k}.type"),
                        if matches!(e, Shape::Frame { .. }) {
                            "frame"
                        } else {
                            "container"
                        },
                        "an excluded shape is a box, ball, cylinder or half_ellipsoid",
                    ));
                }
                self.validate_shape(&k, e)?;
            }
        }
        for (i, r) in self.regions.iter().enumerate() {
            r.validate(i, &self.bodies)?;
            self.validate_shape(&format!("regions[{i}].shape"), &r.shape)?;
            if self.regions[..i].iter().any(|o| o.name == r.name) {
                return Err(SceneError::invalid(
                    format!("regions[{i}].name"),
                    &r.name,
                    "region names must be unique",
                ));
            }
        }
        if let Some(d) = &self.droplets {
            d.validate(&self.bodies, &self.materials)?;
            if self.fluid.is_none() {
                return Err(SceneError::invalid(
                    "droplets",
                    &d.wire,
                    "droplets are fluid particles: the scene needs a [fluid] table",
                ));
            }
        }
        self.check_particle_budget()?;
        if let Some(f) = &self.fluid {
            f.validate()?;
        }
        if let Some(d) = &self.dem {
            d.validate(&self.setup())?;
            if self.fluid.is_some() && self.dim != 3 {
                return Err(SceneError::invalid(
                    "dem",
                    "2-D",
                    "the grain–fluid coupling (Stokes drag of spheres) is a 3-D model; a 2-D scene cannot have both [dem] and [fluid]",
                ));
            }
            if self.thermal.is_some() && self.dim != 3 {
                return Err(SceneError::invalid(
                    "dem",
                    "[dem] with [thermal]",
                    "grain heat transfer (contact conductance 2 k a, Batchelor & O'Brien) is a 3-D model; a 2-D scene cannot have both",
                ));
            }
        }
        if let Some(t) = &self.thermal {
            t.validate(&self.setup())?;
            for (i, m) in t.materials.iter().enumerate() {
                let key = |s: &str| format!("thermal.materials[{i}].{s}");
                if m.melts_to == Some(crate::thermal::spec::MeltsTo::Fluid) && self.fluid.is_none()
                {
                    return Err(SceneError::invalid(
                        key("melts_to"),
                        "fluid",
                        "a melt can only become fluid in a scene with a [fluid] table",
                    ));
                }
                if m.solidifies_to == crate::thermal::spec::SolidifiesTo::Grain
                    && !self
                        .dem
                        .as_ref()
                        .is_some_and(|d| d.materials.iter().any(|g| g.material == m.material))
                {
                    return Err(SceneError::invalid(
                        key("solidifies_to"),
                        "grain",
                        "needs a [[dem.materials]] entry for the material",
                    ));
                }
            }
            if self.fluid.is_none() && self.time.dt.is_none() {
                return Err(SceneError::invalid(
                    "time.dt",
                    "absent",
                    "a thermal scene without [fluid] needs a fixed time.dt (the implicit solve has no stability limit to take it from)",
                ));
            }
        }
        Ok(())
    }
}

impl Scene {
    /// Checks one shape's values; `key` is its key path (`bodies[2].shape`).
    fn validate_shape(&self, key: &str, shape: &Shape) -> Result<(), SceneError> {
        let key = |s: &str| format!("{key}.{s}");
        match shape {
            Shape::Box { min, max } | Shape::Container { min, max, .. } => {
                vector(&key("min"), min, self.dim)?;
                vector(&key("max"), max, self.dim)?;
                for k in 0..self.dim {
                    if max[k] <= min[k] {
                        return Err(SceneError::invalid(
                            key(&format!("max[{k}]")),
                            max[k],
                            format!("must exceed {}", key(&format!("min[{k}] = {}", min[k]))),
                        ));
                    }
                    if (max[k] - min[k]) / self.dx < 0.5 {
                        return Err(SceneError::invalid(
                            key(&format!("max[{k}]")),
                            max[k],
                            format!(
                                "the box is thinner than half a particle spacing (dx = {}) along axis {k}",
                                self.dx
                            ),
                        ));
                    }
                }
                if let Shape::Container { layers, .. } = shape
                    && !(1..=10).contains(layers)
                {
                    return Err(SceneError::invalid(
                        key("layers"),
                        layers,
                        "must be in 1..=10",
                    ));
                }
            }
            Shape::Ball { centre, radius } => {
                vector(&key("centre"), centre, self.dim)?;
                positive(&key("radius"), *radius)?;
            }
            Shape::Cylinder {
                base,
                axis,
                radius,
                length,
            } => {
                vector(&key("base"), base, self.dim)?;
                vector(&key("axis"), axis, self.dim)?;
                if axis.iter().all(|a| *a == 0.0) {
                    return Err(SceneError::invalid(key("axis"), axis, "must not be zero"));
                }
                positive(&key("radius"), *radius)?;
                positive(&key("length"), *length)?;
            }
            Shape::HalfEllipsoid {
                centre,
                semi_axes,
                up,
            } => {
                vector(&key("centre"), centre, self.dim)?;
                vector(&key("semi_axes"), semi_axes, self.dim)?;
                for (k, l) in semi_axes.iter().enumerate() {
                    positive(&key(&format!("semi_axes[{k}]")), *l)?;
                }
                if Face::parse(up, self.dim).is_none() {
                    return Err(SceneError::invalid(
                        key("up"),
                        up,
                        format!(
                            "must be one of x+, x-, y+, y-{}",
                            if self.dim == 3 { ", z+, z-" } else { "" }
                        ),
                    ));
                }
            }
            Shape::Frame { file, body, time } => {
                if file.is_empty() {
                    return Err(SceneError::invalid(
                        key("file"),
                        file,
                        "must name a run file",
                    ));
                }
                if body.is_empty() {
                    return Err(SceneError::invalid(
                        key("body"),
                        body,
                        "must name a body of that run",
                    ));
                }
                if let Some(t) = time
                    && !(t.is_finite() && *t >= 0.0)
                {
                    return Err(SceneError::invalid(
                        key("time"),
                        t,
                        "must be ≥ 0 and finite",
                    ));
                }
            }
        }
        Ok(())
    }
}

/// Largest number of particles a scene may create (about 40 GB of state and neighbour lists).
pub const MAX_PARTICLES: f64 = 2e8;

impl Scene {
    /// Refuses scenes whose lattices would hold more than [`MAX_PARTICLES`] particles, before any
    /// allocation.
    fn check_particle_budget(&self) -> Result<(), SceneError> {
        let mut total = 0.0;
        for b in &self.bodies {
            let cells = |min: &[f64], max: &[f64], pad: f64| -> f64 {
                (0..self.dim)
                    .map(|k| (max[k] - min[k]) / self.dx + 2.0 * pad + 1.0)
                    .product()
            };
            total += match &b.shape {
                Shape::Box { min, max } => cells(min, max, 0.0),
                Shape::Container {
                    min, max, layers, ..
                } => cells(min, max, *layers as f64),
                Shape::Ball { centre, radius } => {
                    let lo: Vec<f64> = centre.iter().map(|c| c - radius).collect();
                    let hi: Vec<f64> = centre.iter().map(|c| c + radius).collect();
                    cells(&lo, &hi, 1.0)
                }
                Shape::Cylinder {
                    base,
                    radius,
                    length,
                    ..
                } => {
                    let reach = radius + length;
                    let lo: Vec<f64> = base.iter().map(|c| c - reach).collect();
                    let hi: Vec<f64> = base.iter().map(|c| c + reach).collect();
                    cells(&lo, &hi, 1.0)
                }
                Shape::HalfEllipsoid {
                    centre, semi_axes, ..
                } => {
                    let lo: Vec<f64> = centre.iter().zip(semi_axes).map(|(c, l)| c - l).collect();
                    let hi: Vec<f64> = centre.iter().zip(semi_axes).map(|(c, l)| c + l).collect();
                    cells(&lo, &hi, 1.0)
                }
                // A frame holds what the earlier run held, which passed this check.
                Shape::Frame { .. } => 0.0,
            };
        }
        if total.is_nan() || total > MAX_PARTICLES {
            return Err(SceneError::invalid(
                "dx",
                self.dx,
                format!(
                    "the bodies would create about {total:.3e} particles; at most {MAX_PARTICLES:e} are allowed"
                ),
            ));
        }
        Ok(())
    }
}

/// Applies one `key.path=value` override to a TOML table. Numeric path segments index arrays
/// (`bodies.0.shape.max=[1.0, 2.0]`). The value is read as TOML, or as a string if that fails.
fn apply_override(table: &mut toml::Table, arg: &str) -> Result<(), SceneError> {
    let err = |reason: String| SceneError::Override {
        arg: arg.to_string(),
        reason,
    };
    let (path, raw) = arg
        .split_once('=')
        .ok_or_else(|| err("expected key=value".into()))?;
    let path = path.trim();
    if path.is_empty() {
        return Err(err("empty key".into()));
    }
    let value: toml::Value = match toml::from_str::<toml::Table>(&format!("v = {}", raw.trim())) {
        Ok(mut t) => t
            .remove("v")
            .unwrap_or(toml::Value::String(raw.to_string())),
        Err(_) => toml::Value::String(raw.trim().to_string()),
    };
    let segments: Vec<&str> = path.split('.').collect();
    let (last, parents) = segments
        .split_last()
        .ok_or_else(|| err("empty key".into()))?;
    let mut node: &mut toml::Value = table
        .entry(parents.first().copied().unwrap_or(last).to_string())
        .or_insert_with(|| toml::Value::Table(toml::Table::new()));
    if parents.is_empty() {
        *node = value;
        return Ok(());
    }
    for seg in parents.iter().skip(1).chain(std::iter::once(last)) {
        node = match node {
            toml::Value::Table(t) => t
                .entry(seg.to_string())
                .or_insert_with(|| toml::Value::Table(toml::Table::new())),
            toml::Value::Array(a) => {
                let i: usize = seg
                    .parse()
                    .map_err(|_| err(format!("`{seg}` must be an array index")))?;
                let len = a.len();
                a.get_mut(i).ok_or_else(|| {
                    err(format!("index {i} out of range (array has {len} entries)"))
                })?
            }
            _ => return Err(err(format!("`{seg}` is below a value that is not a table"))),
        };
    }
    *node = value;
    Ok(())
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn override_sets_nested_and_indexed_keys() {
        let mut t: toml::Table = toml::from_str("a = 1\n[b]\nc = 2\n[[d]]\ne = [1.0]\n").unwrap();
        apply_override(&mut t, "b.c=3.5").unwrap();
        apply_override(&mut t, "d.0.e=[2.0, 3.0]").unwrap();
        apply_override(&mut t, "name=tank").unwrap();
        assert_eq!(t["b"]["c"].as_float(), Some(3.5));
        assert_eq!(t["d"][0]["e"][1].as_float(), Some(3.0));
        assert_eq!(t["name"].as_str(), Some("tank"));
        assert!(apply_override(&mut t, "d.7.e=1").is_err());
        assert!(apply_override(&mut t, "a.x=1").is_err());
        assert!(apply_override(&mut t, "novalue").is_err());
    }
}
