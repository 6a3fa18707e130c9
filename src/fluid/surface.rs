//! Free-surface detection. A fluid particle is on the free surface when its kernel support is cut:
//! - the divergence of position ∇·r = −Σ_b V_b r_ab·∇_a W_ab falls below a fraction of its value
//!   on the initial lattice (Lee et al. 2008, eq. 27, who use 1.5 of 2 in 2-D), or
//! - the colour gradient |Σ_b V_b ∇_a W_ab|, zero inside, exceeds 0.25/h (a cut support leaves a
//!   net gradient; Marrone et al. 2010 detect surfaces from the same one-sidedness). This catches
//!   particles in corners next to a wall, whose ∇·r the wall particles fill up.
//!
//! On the ideal square lattice with Wendland C2 and h = 1.3 dx, the top row of a flat surface has
//! ∇·r / interior = 0.64 and |ΣV∇W| h = 0.59; the second row 0.96 and 0.045.
//! Fluid particles with very few neighbours count as surface too.

use crate::operators::Pairs;
use crate::particles::{Kind, Particles, Vector};
use rayon::prelude::*;

/// Colour-gradient threshold, times h.
const COLOUR_GRADIENT: f64 = 0.25;

/// Summation density over ρ0 above which a particle counts as compressed, never as free surface.
pub const COMPRESSED: f64 = 1.5;

/// Free-surface flags of the fluid particles; `volume` is V_b, `interior` the lattice ∇·r and
/// `threshold` the fraction of it below which a particle is on the surface.
pub fn detect<const D: usize>(
    parts: &Particles<D>,
    pairs: &Pairs<D>,
    volume: &[f64],
    interior: f64,
    threshold: f64,
) -> Vec<bool> {
    let min_neighbours = if D == 2 { 6 } else { 12 };
    let h = pairs.kernel.h();
    (0..parts.len())
        .into_par_iter()
        .with_min_len(512)
        .map(|a| {
            if parts.kind[a] != Kind::Fluid {
                return false;
            }
            let mut div_r = 0.0;
            let mut colour = Vector::<D>::zeros();
            let mut count = 0;
            pairs.for_each(a, |b, r_ab, r| {
                let kind = parts.kind[b];
                if kind == Kind::Fluid || kind.is_boundary() {
                    div_r -= volume[b] * r * pairs.kernel.dw_dr(r);
                    colour += pairs.kernel.grad(&r_ab, r) * volume[b];
                    count += 1;
                }
            });
            count < min_neighbours
                || div_r < threshold * interior
                || colour.norm() * h > COLOUR_GRADIENT
        })
        .collect()
}

/// Outward unit normals of the fluid near its free surface: n_a = −ḡ_a/|ḡ_a| with the colour
/// gradient g_a = Σ_b V_b ∇_a W_ab over fluid and boundary neighbours (no anti-clumping term),
/// Shepard-smoothed, ḡ_a = Σ_b V_b W_ab g_b / Σ_b V_b W_ab over the fluid particles of a's support
/// (a included) — the separate surface normal of Lind et al. (2012, §4) that the shifting's
/// tangential rule and the PPE's surface plane need. Walls count in g, so at a contact line with a
/// side wall that rises above the water the normal is tangent to the wall. Zero for particles that
/// are not in `near_surface` or whose smoothed gradient vanishes.
pub fn normals<const D: usize>(
    parts: &Particles<D>,
    pairs: &Pairs<D>,
    volume: &[f64],
    near_surface: &[bool],
) -> Vec<Vector<D>> {
    let kernel = pairs.kernel;
    let wanted: Vec<bool> = (0..parts.len())
        .into_par_iter()
        .with_min_len(1024)
        .map(|a| {
            parts.kind[a] == Kind::Fluid
                && (near_surface[a] || pairs.nl.of(a).iter().any(|&b| near_surface[b as usize]))
        })
        .collect();
    let colour: Vec<Vector<D>> = (0..parts.len())
        .into_par_iter()
        .with_min_len(512)
        .map(|a| {
            let mut g = Vector::<D>::zeros();
            if wanted[a] {
                pairs.for_each(a, |b, r_ab, r| {
                    let kind = parts.kind[b];
                    if kind == Kind::Fluid || kind.is_boundary() {
                        g += kernel.grad(&r_ab, r) * volume[b];
                    }
                });
            }
            g
        })
        .collect();
    (0..parts.len())
        .into_par_iter()
        .with_min_len(512)
        .map(|a| {
            if !near_surface[a] || parts.kind[a] != Kind::Fluid {
                return Vector::<D>::zeros();
            }
            let w0 = kernel.w(0.0) * volume[a];
            let (mut g, mut w_sum) = (colour[a] * w0, w0);
            pairs.for_each(a, |b, _, r| {
                if parts.kind[b] == Kind::Fluid {
                    let w = kernel.w(r) * volume[b];
                    g += colour[b] * w;
                    w_sum += w;
                }
            });
            let g = g / w_sum;
            let len = g.norm();
            if len == 0.0 {
                return g;
            }
            let n = -g / len;
            // At a contact line the surface meets a wall at a right angle (the wall is a mirror for
            // the fluid): keep the part of n tangent to the wall. The walls above the water fill one
            // side of a contact-line particle's support and tilt its colour gradient away from the
            // wall. A surface facing the wall's own normal (a film on a floor) is left as it is.
            let mut toward_wall = Vector::<D>::zeros();
            pairs.for_each(a, |b, r_ab, r| {
                if parts.kind[b].is_boundary() {
                    toward_wall += kernel.grad(&r_ab, r) * volume[b];
                }
            });
            let wall_len = toward_wall.norm();
            if wall_len == 0.0 {
                return n;
            }
            let into_fluid = -toward_wall / wall_len;
            let along = n.dot(&into_fluid);
            if along.abs() < std::f64::consts::FRAC_1_SQRT_2 {
                (n - into_fluid * along).normalize()
            } else {
                n
            }
        })
        .collect()
}
