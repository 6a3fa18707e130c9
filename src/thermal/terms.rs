//! The heat-exchange terms of one step: SPH conduction between pairs (or the paths a model
//! claims, [`super::paths`]), mirror ghosts of fixed-temperature faces, and the face loads (flux,
//! convection, radiation) of exposed particles.

use super::spec::Face;
use super::{STEFAN_BOLTZMANN, Thermal};
use crate::models::HeatLoad;
use crate::operators::Pairs;
use crate::particles::{Particles, Vector};
use rayon::prelude::*;

/// A Dirichlet face plane of a body.
#[derive(Debug, Clone, Copy)]
pub(super) struct Plane {
    pub(super) body: u16,
    pub(super) axis: usize,
    /// Coordinate of the plane along `axis`.
    pub(super) at: f64,
    /// −1: the body lies above the plane (face `x-`), +1: below (face `x+`).
    pub(super) side: f64,
    pub(super) temperature: f64,
}

impl Plane {
    /// Distance from the plane into the body (negative outside).
    pub(super) fn depth<const D: usize>(&self, x: &Vector<D>) -> f64 {
        -self.side * (x[self.axis] - self.at)
    }
}

/// A face condition on exposed particles.
#[derive(Debug, Clone, Copy)]
pub(super) struct Surface {
    pub(super) body: u16,
    pub(super) face: Face,
    pub(super) flux: f64,
    pub(super) convection: f64,
    pub(super) emissivity: f64,
}

/// One heat-exchange term of a particle: heat rate (w k̄ + g) (σ T_b + c − T_a), geometry `w` and
/// the fixed conductance `g` (the gas path between grains) for the step. A real pair has σ = 1,
/// c = 0; a mirror ghost of b has σ = ∓1 and c = 2 T̄_w or 0.
#[derive(Debug, Clone, Copy)]
pub(super) struct Term {
    pub(super) b: u32,
    pub(super) w: f64,
    pub(super) g: f64,
    pub(super) sigma: f64,
    pub(super) c: f64,
    /// Crosses the boundary (ghost or reservoir), for the energy balance.
    pub(super) boundary: bool,
}

impl Term {
    /// Conductance of the term with conductivities `ka`, `kb`: w k̄ + g.
    #[inline]
    pub(super) fn conductance(&self, ka: f64, kb: f64) -> f64 {
        self.w * harmonic(ka, kb) + self.g
    }
}

/// Face terms and heat-source loads of one particle for the step: Σ P (fluxes times areas and
/// sources), Σ h A and Σ h A T_ref of the films and convection, Σ ε σ A and Σ ε σ A T_amb⁴ of
/// the radiation; the heat rate at T is flux + convection_target − convection T +
/// radiation_target − radiation T⁴.
#[derive(Debug, Clone, Copy, Default)]
pub(super) struct FaceLoad {
    pub(super) flux: f64,
    pub(super) convection: f64,
    pub(super) convection_target: f64,
    pub(super) radiation: f64,
    pub(super) radiation_target: f64,
}

impl FaceLoad {
    /// The heat rate into the particle at temperature `t` [W].
    pub(super) fn rate(&self, t: f64) -> f64 {
        self.flux + self.convection_target - self.convection * t + self.radiation_target
            - self.radiation * t.powi(4)
    }
}

impl<const D: usize> Thermal<D> {
    /// Heat-exchange terms and face loads of every particle for the step's geometry.
    pub(super) fn terms(
        &self,
        parts: &Particles<D>,
        pairs: &Pairs<D>,
        volume: &[f64],
        heat: &[HeatLoad],
    ) -> (Vec<Vec<Term>>, Vec<FaceLoad>) {
        let n = parts.len();
        let support = pairs.kernel.support();
        let lambda = self.laplacian_factor;
        let pair_w = |a: usize, b: usize, r: f64| {
            -2.0 * volume[a] * volume[b] * pairs.kernel.laplacian_factor(r) / lambda
        };
        let prepared = match &self.pair_paths {
            Some(paths) => paths.prepare(parts, pairs, volume, &parts.thermal.active),
            None => Vec::new(),
        };
        let conductivity = |f: usize| {
            let phase = self.phase(parts, f);
            phase.conductivity_of(
                parts.thermal.temperature[f],
                phase.liquid_fraction(parts.thermal.enthalpy[f]),
                parts.thermal.molten_once[f],
            )
        };
        let rows: Vec<(Vec<Term>, FaceLoad)> = (0..n)
            .into_par_iter()
            .with_min_len(256)
            .map(|a| {
                if !parts.thermal.active[a] || parts.thermal.fixed[a] {
                    return (Vec::new(), FaceLoad::default());
                }
                let mut terms = Vec::with_capacity(pairs.nl.of(a).len() + 4);
                pairs.for_each(a, |b, _, r| {
                    if !parts.thermal.active[b] || r <= 0.0 {
                        return;
                    }
                    let claimed = self.pair_paths.as_ref().and_then(|paths| {
                        paths.pair(parts, pairs, a, b, r, volume, &prepared, &conductivity)
                    });
                    let (w, g) = claimed.unwrap_or_else(|| (pair_w(a, b, r), 0.0));
                    if w == 0.0 && g == 0.0 {
                        return;
                    }
                    terms.push(Term {
                        b: b as u32,
                        w,
                        g,
                        sigma: 1.0,
                        c: 0.0,
                        boundary: parts.thermal.fixed[b],
                    });
                });
                self.mirror_terms(a, parts, pairs, &pair_w, support, &mut terms);
                let mut load = self.face_load(a, parts, pairs, volume[a]);
                if let Some(h) = heat.get(a) {
                    load.flux += h.power;
                    load.convection += h.film;
                    load.convection_target += h.film_target;
                    load.radiation += h.emission;
                    load.radiation_target += h.emission_target;
                }
                (terms, load)
            })
            .collect();
        rows.into_iter().unzip()
    }

    /// Mirror-ghost terms of particle `a` for the Dirichlet planes of its body within the support:
    /// single mirrors (T* = 2 T_w − T_b) and, for planes on different axes, their combinations.
    fn mirror_terms(
        &self,
        a: usize,
        parts: &Particles<D>,
        pairs: &Pairs<D>,
        pair_w: &dyn Fn(usize, usize, f64) -> f64,
        support: f64,
        terms: &mut Vec<Term>,
    ) {
        if self
            .pair_paths
            .as_ref()
            .is_some_and(|paths| paths.skips_mirrors(parts, a))
        {
            return;
        }
        let near: Vec<&Plane> = self
            .planes
            .iter()
            .filter(|p| {
                p.body == parts.body[a] && {
                    let s = p.depth(&pairs.x[a]);
                    s > 0.0 && s < support
                }
            })
            .collect();
        if near.is_empty() {
            return;
        }
        let combos = 1usize << near.len();
        let mut candidates: Vec<usize> = pairs.nl.of(a).iter().map(|&b| b as usize).collect();
        candidates.push(a);
        for mask in 1..combos {
            let set: Vec<&Plane> = (0..near.len())
                .filter(|i| mask & (1 << i) != 0)
                .map(|i| near[i])
                .collect();
            // Only planes on distinct axes combine (two faces of one axis: see the module doc).
            if (1..set.len()).any(|i| set[..i].iter().any(|p| p.axis == set[i].axis)) {
                continue;
            }
            let odd = set.len() % 2 == 1;
            let t_mean = set.iter().map(|p| p.temperature).sum::<f64>() / set.len() as f64;
            for &b in &candidates {
                if !parts.thermal.active[b] || parts.body[b] != parts.body[a] {
                    continue;
                }
                if set.iter().any(|p| p.depth(&pairs.x[b]) <= 0.0) {
                    continue;
                }
                let mut image = pairs.x[b];
                for p in &set {
                    image[p.axis] = 2.0 * p.at - image[p.axis];
                }
                let r = pairs.domain.displacement(&pairs.x[a], &image).norm();
                if r >= support || r == 0.0 {
                    continue;
                }
                terms.push(Term {
                    b: b as u32,
                    w: pair_w(a, b, r),
                    g: 0.0,
                    sigma: if odd { -1.0 } else { 1.0 },
                    c: if odd { 2.0 * t_mean } else { 0.0 },
                    boundary: true,
                });
            }
        }
    }

    /// Σ q A, Σ h A and Σ ε σ A over the faces on which particle `a` is exposed.
    fn face_load(&self, a: usize, parts: &Particles<D>, pairs: &Pairs<D>, volume: f64) -> FaceLoad {
        let mut load = FaceLoad::default();
        let area = volume.powf((D as f64 - 1.0) / D as f64);
        let amb = self.spec.ambient;
        for s in self.surfaces.iter().filter(|s| s.body == parts.body[a]) {
            let mut blocked = false;
            pairs.for_each(a, |_, r_ab, _| {
                // r_ba along the outward normal n = side e_axis.
                let along = -r_ab[s.face.axis] * s.face.side as f64;
                if along > 0.25 * self.dx {
                    let across2 = r_ab.norm_squared() - along * along;
                    if across2 < 0.25 * along * along {
                        blocked = true;
                    }
                }
            });
            if !blocked {
                load.flux += s.flux * area;
                load.convection += s.convection * area;
                load.convection_target += s.convection * area * amb;
                load.radiation += s.emissivity * STEFAN_BOLTZMANN * area;
                load.radiation_target += s.emissivity * STEFAN_BOLTZMANN * area * amb.powi(4);
            }
        }
        load
    }
}

/// Harmonic mean 2 k_a k_b / (k_a + k_b) (Cleary & Monaghan 1999, eq. 9).
#[inline]
pub(super) fn harmonic(ka: f64, kb: f64) -> f64 {
    let s = ka + kb;
    if s > 0.0 { 2.0 * ka * kb / s } else { 0.0 }
}
