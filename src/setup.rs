//! What every physics module may know of the scene besides its own table: dimension, spacing,
//! smoothing length, gravity, materials and bodies ([`Setup`]), and the error type of scene values.
//! The scene ([`crate::scene`]) builds on this and on the modules' tables; the modules build on
//! this alone, so the arrows run one way.

use crate::particles::Kind;
use serde::{Deserialize, Serialize};

/// Errors in a scene: reading, parsing, or a value out of range.
#[derive(Debug, thiserror::Error)]
pub enum SceneError {
    /// The file could not be read.
    #[error("cannot read scene file {path}: {source}")]
    Io {
        /// File path.
        path: String,
        /// Underlying error.
        #[source]
        source: std::io::Error,
    },
    /// Malformed TOML, an unknown key, a missing key or a value of the wrong type (toml's message
    /// carries the line and column).
    #[error("{origin}: {message}")]
    Parse {
        /// Where the text came from (the file, possibly after `--set` overrides).
        origin: String,
        /// Parser message.
        message: String,
    },
    /// A `--set key=value` argument that cannot be applied.
    #[error("--set {arg}: {reason}")]
    Override {
        /// The argument as given.
        arg: String,
        /// Why it cannot be applied.
        reason: String,
    },
    /// A value outside its allowed range.
    #[error("scene key `{key}` = {value}: {allowed}")]
    Invalid {
        /// Dotted key path, e.g. `time.t_end` or `bodies[1].shape.min`.
        key: String,
        /// The value found.
        value: String,
        /// What is allowed.
        allowed: String,
    },
}

impl SceneError {
    /// Shorthand for [`SceneError::Invalid`].
    pub fn invalid(
        key: impl Into<String>,
        value: impl std::fmt::Debug,
        allowed: impl Into<String>,
    ) -> Self {
        SceneError::Invalid {
            key: key.into(),
            value: format!("{value:?}"),
            allowed: allowed.into(),
        }
    }
}

fn default_layers() -> usize {
    3
}
fn default_true() -> bool {
    true
}

/// The shared setup of the physics modules, taken from a validated scene.
#[derive(Debug, Clone)]
pub struct Setup<'a> {
    /// Number of space dimensions.
    pub dim: usize,
    /// Initial particle spacing Δx [m].
    pub dx: f64,
    /// Smoothing length h [m].
    pub h: f64,
    /// Gravity, `dim` components [m/s²].
    pub gravity: Vec<f64>,
    /// The scene's materials (particles refer to them by index).
    pub materials: &'a [Material],
    /// The scene's bodies (particles refer to them by index).
    pub bodies: &'a [Body],
}

impl Setup<'_> {
    /// Index of the material called `name`.
    pub fn material_index(&self, name: &str) -> Option<usize> {
        self.materials.iter().position(|m| m.name == name)
    }
}

/// A material.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Material {
    /// Name used by bodies.
    pub name: String,
    /// Reference density ρ0 [kg/m³].
    pub density: f64,
    /// Dynamic viscosity μ [Pa·s].
    #[serde(default)]
    pub viscosity: f64,
}

/// A body: a shape filled with particles of one kind and material.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Body {
    /// Name shown in `isph check` and in errors.
    pub name: String,
    /// Kind of the particles it creates.
    pub kind: Kind,
    /// Material name.
    pub material: String,
    /// Geometry.
    pub shape: Shape,
    /// Initial velocity [m/s] (zero if absent).
    #[serde(default)]
    pub velocity: Option<Vec<f64>>,
    /// Initial flow field over the body (replaces `velocity`).
    #[serde(default)]
    pub flow: Option<Flow>,
}

/// Initial flow fields with an analytic solution.
#[derive(Debug, Clone, Copy, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Flow {
    /// 2-D Taylor–Green vortex over the body's box (period L = its x extent, from its lower corner):
    /// u = −U cos(2πx/L) sin(2πy/L), v = U sin(2πx/L) cos(2πy/L),
    /// p = −ρ U² (cos(4πx/L) + cos(4πy/L)) / 4 (Taylor & Green 1937).
    TaylorGreen {
        /// Velocity amplitude U [m/s].
        speed: f64,
    },
}

/// Shapes that generate particle lattices (square/cubic lattice of spacing `dx`).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(tag = "type", rename_all = "snake_case", deny_unknown_fields)]
pub enum Shape {
    /// Box filled with particles at `min + (i + ½) dx`.
    Box {
        /// Lower corner [m].
        min: Vec<f64>,
        /// Upper corner [m].
        max: Vec<f64>,
    },
    /// Walls of `layers` particle layers around the inner box `min..max` (the container's inside),
    /// on the same lattice as a `box` with the same corners; open at the top (last axis) by default.
    Container {
        /// Inner lower corner [m].
        min: Vec<f64>,
        /// Inner upper corner [m].
        max: Vec<f64>,
        /// Number of layers (1 wall layer + dummy layers), ≥ 1; default 3.
        #[serde(default = "default_layers")]
        layers: usize,
        /// No wall on the upper face of the last axis.
        #[serde(default = "default_true")]
        open_top: bool,
    },
    /// Disc (2-D) or sphere (3-D) filled on the lattice.
    Ball {
        /// Centre [m].
        centre: Vec<f64>,
        /// Radius [m].
        radius: f64,
    },
}

/// Checks that `v` is finite and > 0.
pub fn positive(key: &str, v: f64) -> Result<(), SceneError> {
    if v > 0.0 && v.is_finite() {
        Ok(())
    } else {
        Err(SceneError::invalid(key, v, "must be > 0 and finite"))
    }
}

/// Checks that `v` has `dim` finite components.
pub fn vector(key: &str, v: &[f64], dim: usize) -> Result<(), SceneError> {
    if v.len() != dim {
        return Err(SceneError::invalid(
            key,
            v,
            format!("must have {dim} components (dim = {dim})"),
        ));
    }
    if let Some(k) = v.iter().position(|c| !c.is_finite()) {
        return Err(SceneError::invalid(
            format!("{key}[{k}]"),
            v[k],
            "must be finite",
        ));
    }
    Ok(())
}
