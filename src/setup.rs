//! What every physics module may know of the scene besides its own table: dimension, spacing,
//! smoothing length, gravity, materials and bodies ([`Setup`]), and the error type of scene values.
//! The scene ([`crate::scene`]) builds on this and on the modules' tables; the modules build on
//! this alone, so the arrows run one way.

use crate::particles::{Kind, Vector};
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
    /// Volume expansion coefficient β [1/K] of the Boussinesq buoyancy −β (T − T0) g on its fluid
    /// particles (needs `[thermal]` and `reference_temperature`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub thermal_expansion: Option<f64>,
    /// Reference temperature T0 [K] of the buoyancy.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub reference_temperature: Option<f64>,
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
    /// Prescribed motion of a `driven` body (required for that kind, refused for the others).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub motion: Option<Motion>,
    /// Shapes carved out of this body: lattice sites inside any of them are left out (a wire, an
    /// arc column or a cavity in the powder). Boxes, balls, cylinders and half-ellipsoids.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub exclude: Vec<Shape>,
    /// Shapes this body is kept to: when given, only its sites inside one of them (and outside
    /// every `exclude`) are made — the particles of a frame's body that lie in a region, as the
    /// flux-melting paper selects its arc particles from the powder. Same shapes as `exclude`.
    #[serde(default, skip_serializing_if = "Vec::is_empty")]
    pub within: Vec<Shape>,
}

/// The prescribed motion of a driven body (a welding wire, the arc particles riding with it).
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct Motion {
    /// Velocity of the body [m/s]: its particles move by it every step.
    pub velocity: Vec<f64>,
    /// An apparent velocity of the body's surface [m/s] that only grain contacts and the fluid's
    /// viscosity feel, added to `velocity` there (Komen et al. 2017: the wire feed, given to the
    /// wire particles "only when velocities are computed" while the wire does not move that way).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub surface_velocity: Option<Vec<f64>>,
    /// Whether grains meet the body as a DEM contact partner of radius Δx/2 (default true). False
    /// for a body of plasma the powder lies against (Komen et al. 2017 select their arc particles
    /// from the powder itself): grains neither touch it nor are pushed by it, and they conduct to
    /// it as SPH particles.
    #[serde(default = "default_true", skip_serializing_if = "is_true")]
    pub grain_contacts: bool,
    /// The body's contact radius as a grains' partner [m] (default Δx/2, a lattice site's): a
    /// driven body whose particles were selected from a powder frame (`within`) keeps the
    /// grains' d/2, so that the grains touching it are not pushed off at the start.
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub contact_radius: Option<f64>,
}

fn is_true(b: &bool) -> bool {
    *b
}

impl Body {
    /// Whether grains meet this body's particles as DEM contact partners: every body but a driven
    /// one with `motion.grain_contacts = false`.
    pub fn takes_grain_contacts(&self) -> bool {
        self.motion.as_ref().is_none_or(|m| m.grain_contacts)
    }

    /// The contact radius `motion.contact_radius` sets for a driven body, if any.
    pub fn contact_radius(&self) -> Option<f64> {
        self.motion.as_ref().and_then(|m| m.contact_radius)
    }
}

impl Motion {
    /// The velocity as a `D`-vector.
    pub fn velocity_vector<const D: usize>(&self) -> Vector<D> {
        Vector::<D>::from_fn(|k, _| self.velocity[k])
    }
}

/// Per body, the surface velocity of its motion (zero for bodies without one), indexed like the
/// scene's bodies: what a contact or the viscosity adds to a driven particle's velocity.
pub fn surface_velocities<const D: usize>(bodies: &[Body]) -> Vec<Vector<D>> {
    bodies
        .iter()
        .map(|b| {
            let s = b.motion.as_ref().and_then(|m| m.surface_velocity.as_ref());
            Vector::<D>::from_fn(|k, _| s.map_or(0.0, |s| s[k]))
        })
        .collect()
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
    /// Cylinder of `radius` around the axis from `base` along `axis` for `length` (a rectangle in
    /// 2-D). Its lattice has a site on the axis (a Ø 3Δx wire is 3 × 3 sites) and, along an axis
    /// that is a coordinate axis, sites at base + (j + ½) Δx, so `length` = n Δx gives n layers.
    Cylinder {
        /// Centre of the base face [m].
        base: Vec<f64>,
        /// Direction of the axis (normalised when used).
        axis: Vec<f64>,
        /// Radius [m].
        radius: f64,
        /// Length along the axis [m].
        length: f64,
    },
    /// The half of the ellipsoid Σ ((x − c)_k / l_k)² ≤ 1 on the `up` side of its centre plane
    /// (Komen et al. 2018, Eq. 7: the arc space). Its lattice has sites on the centre axis and
    /// layers at c + (j + ½) Δx along `up`.
    HalfEllipsoid {
        /// Centre [m] (on the flat face).
        centre: Vec<f64>,
        /// Semi-axes l_k along the coordinate axes [m].
        semi_axes: Vec<f64>,
        /// The side kept: `x+`, `x-`, `y+`, `y-`, `z+`, `z-`.
        up: String,
    },
    /// No particles at the start: a body that particles join during the run (the droplets of a
    /// `[droplets]` emitter).
    Empty {},
    /// The particles of one body in a frame of an earlier run file, positions and velocities bit
    /// for bit (a settled powder bed to start a welding run from).
    Frame {
        /// The run file (`isph run` output); relative paths are relative to the scene file.
        file: String,
        /// The body's name in that run's scene.
        body: String,
        /// The frame's time [s]: the last frame at or before it (default: the last frame).
        #[serde(default)]
        time: Option<f64>,
    },
}

/// `v` normalised (a validated shape's axis is not zero).
pub fn unit<const D: usize>(v: &[f64]) -> Vector<D> {
    let a = Vector::<D>::from_fn(|k, _| v[k]);
    a / a.norm()
}

/// Relative slack of the inside tests, so that sites on a shape's boundary count as inside
/// whatever the round-off.
const BOUNDARY_SLACK: f64 = 1e-9;

impl Shape {
    /// The cylinder's bounding box (the box of its two end discs), `dim` components; `None` for
    /// the other shapes.
    pub fn cylinder_bounds(&self, dim: usize) -> Option<(Vec<f64>, Vec<f64>)> {
        let Shape::Cylinder {
            base,
            axis,
            radius,
            length,
        } = self
        else {
            return None;
        };
        let norm = axis.iter().map(|a| a * a).sum::<f64>().sqrt();
        Some(
            (0..dim)
                .map(|k| {
                    let a = axis[k] / norm;
                    let reach = radius * (1.0 - a * a).max(0.0).sqrt();
                    let end = base[k] + length * a;
                    (base[k].min(end) - reach, base[k].max(end) + reach)
                })
                .unzip(),
        )
    }

    /// True if `x` lies in the closed volume of the shape (boundary included) on a lattice of
    /// spacing `dx` (a container's walls are `layers` spacings thick). A frame or an empty body has
    /// no volume: false.
    pub fn contains<const D: usize>(&self, x: &Vector<D>, dx: f64) -> bool {
        let eps = BOUNDARY_SLACK;
        let in_box = |min: &[f64], max: &[f64], pad_lo: f64, pad_hi: &dyn Fn(usize) -> f64| {
            (0..D).all(|k| {
                let tol = eps * (max[k] - min[k] + pad_lo + pad_hi(k));
                x[k] >= min[k] - pad_lo - tol && x[k] <= max[k] + pad_hi(k) + tol
            })
        };
        match self {
            Shape::Box { min, max } => in_box(min, max, 0.0, &|_| 0.0),
            Shape::Container {
                min,
                max,
                layers,
                open_top,
            } => {
                let pad = *layers as f64 * dx;
                let top = |k: usize| if *open_top && k == D - 1 { 0.0 } else { pad };
                let inner = (0..D).all(|k| x[k] > min[k] && x[k] < max[k]);
                in_box(min, max, pad, &top) && !inner
            }
            Shape::Ball { centre, radius } => {
                let c = Vector::<D>::from_fn(|k, _| centre[k]);
                (x - c).norm() <= radius * (1.0 + eps)
            }
            Shape::Cylinder {
                base,
                axis,
                radius,
                length,
            } => {
                let a = unit::<D>(axis);
                let r = x - Vector::<D>::from_fn(|k, _| base[k]);
                let t = r.dot(&a);
                let perp = (r - a * t).norm();
                t >= -eps * length && t <= length * (1.0 + eps) && perp <= radius * (1.0 + eps)
            }
            Shape::HalfEllipsoid {
                centre,
                semi_axes,
                up,
            } => {
                let Some(face) = Face::parse(up, D) else {
                    return false;
                };
                let s: f64 = (0..D)
                    .map(|k| ((x[k] - centre[k]) / semi_axes[k]).powi(2))
                    .sum();
                let side = face.side as f64 * (x[face.axis] - centre[face.axis]);
                s <= 1.0 + eps && side >= -eps * semi_axes[face.axis]
            }
            Shape::Frame { .. } | Shape::Empty {} => false,
        }
    }
}

/// A face: axis and side (−1 lower, +1 upper).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub struct Face {
    /// Axis 0, 1, 2.
    pub axis: usize,
    /// −1 for the lower face (`x-`), +1 for the upper.
    pub side: i8,
}

impl Face {
    /// Parses `x-` … `z+` for a `dim`-dimensional scene.
    pub fn parse(s: &str, dim: usize) -> Option<Face> {
        let mut c = s.chars();
        let axis = match c.next()? {
            'x' => 0,
            'y' => 1,
            'z' => 2,
            _ => return None,
        };
        let side = match c.next()? {
            '-' => -1,
            '+' => 1,
            _ => return None,
        };
        (c.next().is_none() && axis < dim).then_some(Face { axis, side })
    }
}

/// The index of the body named `name` (under scene key `key`), which must be of kind `kind`.
pub fn body_of_kind(
    bodies: &[Body],
    key: &str,
    name: &str,
    kind: Kind,
) -> Result<usize, SceneError> {
    match bodies.iter().position(|b| b.name == name) {
        Some(i) if bodies[i].kind == kind => Ok(i),
        Some(i) => Err(SceneError::invalid(
            key,
            name,
            format!(
                "must name a body of kind `{}`; it is `{}`",
                kind.name(),
                bodies[i].kind.name()
            ),
        )),
        None => {
            let names: Vec<&str> = bodies.iter().map(|b| b.name.as_str()).collect();
            Err(SceneError::invalid(
                key,
                name,
                format!("must name a body, one of {names:?}"),
            ))
        }
    }
}

/// Checks that `v` is finite and > 0.
pub fn positive(key: &str, v: f64) -> Result<(), SceneError> {
    if v > 0.0 && v.is_finite() {
        Ok(())
    } else {
        Err(SceneError::invalid(key, v, "must be > 0 and finite"))
    }
}

/// Checks that `v` lies in [lo, hi]; `hint` follows the range in the message.
pub fn in_range(key: &str, v: f64, lo: f64, hi: f64, hint: &str) -> Result<(), SceneError> {
    if (lo..=hi).contains(&v) {
        Ok(())
    } else {
        Err(SceneError::invalid(
            key,
            v,
            format!("must be in [{lo}, {hi}]{hint}"),
        ))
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

/// The value of a scene table `[[x, y], …]` (x ascending, at least one point) at `x`: linear
/// between points, held at the end values beyond them.
pub fn piecewise_linear(points: &[[f64; 2]], x: f64) -> f64 {
    let (first, last) = (points[0], points[points.len() - 1]);
    if x <= first[0] {
        return first[1];
    }
    if x >= last[0] {
        return last[1];
    }
    let i = points.partition_point(|p| p[0] <= x).max(1);
    let (a, b) = (points[i - 1], points[i]);
    a[1] + (b[1] - a[1]) * (x - a[0]) / (b[0] - a[0])
}
