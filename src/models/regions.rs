//! Regions of a scene and the particle selectors over them (issue 15, G5): a shape that may ride
//! with a driven body (the arc space of Komen et al. 2018, Eq. 7, moving with the wire), the
//! particles inside it, those on its surface shell, and those touching an isotherm. Heat sources
//! and the arc pressure act on these sets; every step the diagnostics carry their counts.

use crate::neighbours::{Domain, NeighbourList};
use crate::operators::{self, Pairs};
use crate::particles::{Kind, Particles, Vector};
use crate::setup::{Body, SceneError, Shape, body_of_kind};
use serde::{Deserialize, Serialize};

/// A `[[regions]]` entry.
#[derive(Debug, Clone, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct RegionSpec {
    /// Name (diagnostics keys `region_<name>_inside`, `region_<name>_shell`).
    pub name: String,
    /// Where it is at the start: a box, ball, cylinder or half-ellipsoid.
    pub shape: Shape,
    /// A driven body it moves with once motion has started (its `motion.velocity`).
    #[serde(default, skip_serializing_if = "Option::is_none")]
    pub rides_with: Option<String>,
}

impl RegionSpec {
    /// Checks the name, the shape kind and the carrier (`validate_shape` checks the shape's
    /// values); `i` is the entry's index.
    pub fn validate(&self, i: usize, bodies: &[Body]) -> Result<(), SceneError> {
        let key = |s: &str| format!("regions[{i}].{s}");
        super::selection::check_name(&format!("regions[{i}]"), &self.name)?;
        if matches!(
            self.shape,
            Shape::Container { .. } | Shape::Frame { .. } | Shape::Empty {}
        ) {
            return Err(SceneError::invalid(
                key("shape.type"),
                "container, frame or empty",
                "a region is a box, ball, cylinder or half_ellipsoid",
            ));
        }
        if let Some(carrier) = &self.rides_with {
            body_of_kind(bodies, &key("rides_with"), carrier, Kind::Driven)?;
        }
        Ok(())
    }
}

/// A region during a run: its shape at the start and its velocity.
#[derive(Debug, Clone)]
pub struct Region<const D: usize> {
    /// The entry's name.
    pub name: String,
    shape: Shape,
    velocity: Vector<D>,
}

impl<const D: usize> Region<D> {
    /// The region of a validated entry.
    pub fn new(spec: &RegionSpec, bodies: &[Body]) -> Self {
        let velocity = spec
            .rides_with
            .as_ref()
            .and_then(|c| bodies.iter().find(|b| &b.name == c))
            .and_then(|b| b.motion.as_ref())
            .map_or(Vector::<D>::zeros(), |m| m.velocity_vector::<D>());
        Region {
            name: spec.name.clone(),
            shape: spec.shape.clone(),
            velocity,
        }
    }

    /// Its displacement after `moving` seconds of motion [m].
    pub fn offset(&self, moving: f64) -> Vector<D> {
        self.velocity * moving
    }

    /// The indices of the particles inside the region displaced by `offset`.
    pub fn inside(&self, parts: &Particles<D>, offset: &Vector<D>, dx: f64) -> Vec<usize> {
        (0..parts.len())
            .filter(|&i| {
                parts.kind[i] != Kind::Removed && self.shape.contains(&(parts.x[i] - offset), dx)
            })
            .collect()
    }

    /// The indices of the particles on the region's surface shell of thickness `thickness`:
    /// outside the region and inside it grown by `thickness` (semi-axes, radius, box faces; a
    /// half-ellipsoid keeps its flat face, a cylinder grows at its ends too).
    pub fn shell(
        &self,
        parts: &Particles<D>,
        offset: &Vector<D>,
        thickness: f64,
        dx: f64,
    ) -> Vec<usize> {
        let grown = grow(&self.shape, thickness);
        (0..parts.len())
            .filter(|&i| {
                let x = parts.x[i] - offset;
                parts.kind[i] != Kind::Removed
                    && grown.contains(&x, dx)
                    && !self.shape.contains(&x, dx)
            })
            .collect()
    }
}

impl<const D: usize> Region<D> {
    /// Per particle: inside the region displaced by `offset` and grown by `thickness` on every
    /// side — a half-ellipsoid's flat face too, so that the layer of a plate under the arc space
    /// (its footprint) is within.
    pub fn within(
        &self,
        parts: &Particles<D>,
        offset: &Vector<D>,
        thickness: f64,
        dx: f64,
    ) -> Vec<bool> {
        let grown = match grow(&self.shape, thickness) {
            Shape::HalfEllipsoid {
                centre,
                mut semi_axes,
                up,
            } => {
                // Centre moved back by `thickness` across the flat face, the axis along `up`
                // lengthened so that the apex stays `thickness` beyond the original one.
                let face = crate::setup::Face::parse(&up, D);
                let mut centre = centre;
                if let Some(f) = face {
                    centre[f.axis] -= f.side as f64 * thickness;
                    semi_axes[f.axis] += thickness;
                }
                Shape::HalfEllipsoid {
                    centre,
                    semi_axes,
                    up,
                }
            }
            other => other,
        };
        (0..parts.len())
            .map(|i| parts.kind[i] != Kind::Removed && grown.contains(&(parts.x[i] - offset), dx))
            .collect()
    }

    /// Distance of `x` from the region's axis, the vertical line (along the last axis) through
    /// its centre — a ball's or half-ellipsoid's centre, a cylinder's base, a box's middle —
    /// displaced by `offset` [m]: the radius of the papers' radial profiles about the arc.
    pub fn axis_distance(&self, x: &Vector<D>, offset: &Vector<D>) -> f64 {
        let centre = self.centre();
        (0..D - 1)
            .map(|k| (x[k] - offset[k] - centre[k]).powi(2))
            .sum::<f64>()
            .sqrt()
    }

    /// The region's centre at the start: a ball's or half-ellipsoid's centre (the centre of the
    /// heat source of Komen et al. 2018, Eq. 7–8), a cylinder's base, a box's middle.
    pub fn centre(&self) -> Vector<D> {
        let c: Vec<f64> = match &self.shape {
            Shape::Ball { centre, .. } | Shape::HalfEllipsoid { centre, .. } => centre.clone(),
            Shape::Cylinder { base, .. } => base.clone(),
            Shape::Box { min, max } => min.iter().zip(max).map(|(a, b)| 0.5 * (a + b)).collect(),
            _ => vec![0.0; D],
        };
        Vector::<D>::from_fn(|k, _| c.get(k).copied().unwrap_or(0.0))
    }
}

/// `shape` grown outward by `d`.
fn grow(shape: &Shape, d: f64) -> Shape {
    match shape {
        Shape::Box { min, max } => Shape::Box {
            min: min.iter().map(|v| v - d).collect(),
            max: max.iter().map(|v| v + d).collect(),
        },
        Shape::Ball { centre, radius } => Shape::Ball {
            centre: centre.clone(),
            radius: radius + d,
        },
        Shape::Cylinder {
            base,
            axis,
            radius,
            length,
        } => {
            let norm = axis.iter().map(|a| a * a).sum::<f64>().sqrt();
            Shape::Cylinder {
                base: base
                    .iter()
                    .zip(axis)
                    .map(|(b, a)| b - d * a / norm)
                    .collect(),
                axis: axis.clone(),
                radius: radius + d,
                length: length + 2.0 * d,
            }
        }
        Shape::HalfEllipsoid {
            centre,
            semi_axes,
            up,
        } => Shape::HalfEllipsoid {
            centre: centre.clone(),
            semi_axes: semi_axes.iter().map(|l| l + d).collect(),
            up: up.clone(),
        },
        other => other.clone(),
    }
}

/// The thermal particles below `t_b` [K] with a thermal neighbour at or above it within `reach`
/// (Komen et al. 2017, Eq. 4: the particles touching the 2500 K isotherm take the arc radiation).
/// `list` must hold neighbours to at least `reach`.
pub fn touching_isotherm<const D: usize>(
    parts: &Particles<D>,
    list: &NeighbourList,
    domain: &Domain<D>,
    t_b: f64,
    reach: f64,
) -> Vec<usize> {
    let th = &parts.thermal;
    let hot = |i: usize| th.active[i] && th.temperature[i] >= t_b;
    (0..parts.len())
        .filter(|&a| {
            th.active.get(a).copied().unwrap_or(false)
                && th.temperature[a] < t_b
                && list.of(a).iter().any(|&b| {
                    let b = b as usize;
                    hot(b) && domain.displacement(&parts.x[a], &parts.x[b]).norm() <= reach
                })
        })
        .collect()
}

/// The particles exposed to the outside (the melt, slag and cavity surfaces that emit, Komen et al.
/// 2018, Eq. 5–6), of any kind and facing any direction: a cut kernel support — the divergence of
/// position ∇·r = −Σ_b V r_ab·∇W_ab below 0.75 (2-D) / 0.8 (3-D) of its lattice value, the fluid's
/// free-surface test (Lee et al. 2008) with the lattice volume V = Δx^D for every particle — and no
/// particle of the support inside the cone of half-angle atan ½ about the outward normal
/// −Σ_b ∇_a W_ab (the scan region of Marrone et al. 2010; the cone of the thermal face loads, about
/// the local normal instead of an axis). Removed particles neither count nor block.
pub fn exposed<const D: usize>(parts: &Particles<D>, pairs: &Pairs<D>, dx: f64) -> Vec<usize> {
    let kernel = pairs.kernel;
    let interior = operators::lattice_position_divergence(kernel, dx);
    let threshold = if D == 2 { 0.75 } else { 0.8 };
    let volume = dx.powi(D as i32);
    let present = |i: usize| parts.kind[i] != Kind::Removed;
    (0..parts.len())
        .filter(|&a| present(a))
        .filter(|&a| {
            let (mut div_r, mut colour) = (0.0, Vector::<D>::zeros());
            pairs.for_each(a, |b, r_ab, r| {
                if present(b) && r > 0.0 {
                    div_r -= volume * r * kernel.dw_dr(r);
                    colour += kernel.grad(&r_ab, r) * volume;
                }
            });
            if div_r >= threshold * interior {
                return false;
            }
            let len = colour.norm();
            if len == 0.0 {
                return true;
            }
            // Σ ∇_a W_ab points into the body (towards the neighbours); the scan cone is about the
            // opposite direction: a neighbour b is in it when (x_b − x_a)·n < 0.
            let n = colour / len;
            let mut blocked = false;
            pairs.for_each(a, |b, r_ab, _| {
                let d = -r_ab;
                let along = d.dot(&n);
                if present(b)
                    && along < -0.25 * dx
                    && d.norm_squared() - along * along < 0.25 * along * along
                {
                    blocked = true;
                }
            });
            !blocked
        })
        .collect()
}
