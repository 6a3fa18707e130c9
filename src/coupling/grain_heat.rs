//! Heat paths between grains (methods.md §5.4) for the implicit thermal step: conduction through
//! the contact spot, H_c = 2 k̄ a (Batchelor & O'Brien 1977), and through the gas lens around the
//! contact, H_g = k_g ∫ 2π r dr / max(gap(r), s_min) (Rong & Horio 1999; Cheng, Yu & Zulli 1999;
//! the MFiX form, `des_thermo_cond_mod.f`).
//!
//! The gap between two spheres of radius R a distance d apart, at radius r from their axis, is
//! d − 2√(R² − r²); with u = √(R² − r²) the integral is 2π ∫ u du / (d − 2u), in closed form
//! 2π [−u/2 − (d/4) ln(d − 2u)] (this module's own antiderivative, checked against a midpoint sum
//! in the tests). Where the gap falls below s_min the integrand is u / s_min. The lens of fluid
//! around a grain has radius (1 + `lens`) R; it ends where it meets the partner's surface
//! (r_out), and no heat flows beyond it. The inner limit is the contact circle (touching) or the
//! axis. Unequal partners (a grain on a wall particle) take the equal-sphere form at their mean
//! radius.

use crate::dem::DemSpec;
use crate::operators::Pairs;
use crate::particles::{Kind, Particles};
use crate::setup::Setup;
use crate::thermal::paths::PairPaths;
use rayon::prelude::*;

/// Interstitial-gas parameters of the `[dem]` table.
#[derive(Debug, Clone, Copy)]
pub struct GasGap {
    /// Gas conductivity k_g [W/(m·K)] (0: no gas path).
    pub conductivity: f64,
    /// Lens thickness as a fraction of the grain radius (MFiX: 0.2).
    pub lens: f64,
    /// Smallest gap s_min [m] (MFiX `DES_MIN_COND_DIST`: 4e-10 m).
    pub min_gap: f64,
}

/// Contact-spot factor 2 a, the contact conductance over the harmonic-mean solid conductivity, of
/// spheres of radii `ra`, `rb` whose centres are `dist` apart (0 when not touching), with
/// δ = R_a + R_b − d:
/// - `real` = None: the geometric radius of the overlap, a = √(R* δ), R* = R_a R_b/(R_a + R_b);
/// - `real` = Some(h): the Hertz radius of the real material under the force of the DEM's spring,
///   a = (3 F R* C / 4)^{1/3} with F = k_n δ, C = (1 − ν_a²)/E_a + (1 − ν_b²)/E_b = 1/E* and the
///   pair's R* ([`HertzPair`]; Vargas & McCarthy 2001, AIChE J. 47:1052, H_c = 2 k_s (3 F R*/4E*)^{1/3}).
///   A softened spring (k_n lowered 10²–10⁴×, as DEM does for its step) carries the real weight
///   of the bed with an overlap that much larger, so √(R* δ) overstates the spot; the force of an
///   enduring contact is what the softening keeps. (Zhou, Yu & Zulli 2009's a_real = a_sim
///   (E*_sim/E*_real)^{1/5}, methods.md §5.4, corrects a Hertzian DEM of reduced E; a linear
///   spring has no E*_sim.)
pub fn contact_factor(ra: f64, rb: f64, dist: f64, real: Option<HertzPair>) -> f64 {
    let overlap = ra + rb - dist;
    if ra <= 0.0 || rb <= 0.0 || overlap <= 0.0 {
        return 0.0;
    }
    match real {
        None => 2.0 * (ra * rb / (ra + rb) * overlap).sqrt(),
        Some(h) => 2.0 * (0.75 * h.kn * overlap * h.reduced_radius * h.compliance).cbrt(),
    }
}

/// The Hertz contact of a pair ([`contact_factor`]).
#[derive(Debug, Clone, Copy)]
pub struct HertzPair {
    /// Stiffness of the pair's DEM spring [N/m].
    pub kn: f64,
    /// C = 1/E* = Σ (1 − ν²)/E over the two bodies [1/Pa].
    pub compliance: f64,
    /// R* [m]: R_a R_b/(R_a + R_b) between grains, the grain's radius on a wall (flat).
    pub reduced_radius: f64,
}

/// What a scene material's grains bring to the Hertz contact spot: their DEM pair stiffness k_n
/// and the real material's compliance (1 − ν²)/E.
#[derive(Debug, Clone, Copy)]
pub struct RealContact {
    /// Normal stiffness of a contact between two grains of the material in the DEM [N/m].
    pub kn: f64,
    /// (1 − ν²)/E of the real material [1/Pa].
    pub compliance: f64,
}

/// ∫ 2π r dr / max(gap, s_min) over the lens [m]: the gas-path conductance over k_g of two
/// spheres of radii `ra`, `rb` whose centres are `dist` apart.
pub fn gas_factor(ra: f64, rb: f64, dist: f64, gas: &GasGap) -> f64 {
    let r = 0.5 * (ra + rb);
    if r <= 0.0 || dist <= 0.0 {
        return 0.0;
    }
    // The lens sphere (radius A about one centre) meets the partner (radius r) on the circle of
    // radius r_out: x = (A² − r² + d²)/(2d) along the axis, r_out² = A² − x².
    let lens = (1.0 + gas.lens) * r;
    if dist >= lens + r {
        return 0.0;
    }
    let x = (lens * lens - r * r + dist * dist) / (2.0 * dist);
    let r_out = (lens * lens - x * x).max(0.0).sqrt().min(r);
    // Touching: the integral starts at the contact circle, radius √(R² − (d/2)²).
    let r_in = if dist < 2.0 * r {
        (r * r - 0.25 * dist * dist).sqrt()
    } else {
        0.0
    };
    if r_out <= r_in {
        return 0.0;
    }
    let u = |s: f64| (r * r - s * s).max(0.0).sqrt();
    let (u_lo, u_hi) = (u(r_out), u(r_in));
    // gap(u) = d − 2u < s_min above u_c.
    let u_c = 0.5 * (dist - gas.min_gap);
    let antiderivative = |v: f64| -0.5 * v - 0.25 * dist * (dist - 2.0 * v).ln();
    let two_pi = 2.0 * std::f64::consts::PI;
    let open_hi = u_hi.min(u_c);
    let mut total = 0.0;
    if open_hi > u_lo {
        total += two_pi * (antiderivative(open_hi) - antiderivative(u_lo));
    }
    let capped_lo = u_lo.max(u_c);
    if u_hi > capped_lo {
        total += two_pi * (u_hi * u_hi - capped_lo * capped_lo) / (2.0 * gas.min_gap);
    }
    total
}

impl GasGap {
    /// The gas parameters of a `[dem]` table.
    pub fn of(spec: &DemSpec) -> Self {
        GasGap {
            conductivity: spec.gas_conductivity,
            lens: spec.gas_lens,
            min_gap: spec.gas_min_gap,
        }
    }
}

/// Pairs with a grain conduct as the DEM's spheres do (methods.md §5.4): a grain and a grain,
/// wall or solid particle through their contact spot, H_c = 2 k̄ a with a = √(R* δ) (Batchelor &
/// O'Brien 1977), and through the gas lens between them ([`gas_factor`]); an unresolved grain
/// (d ≪ Δx) in a liquid at Nu = 2, h = Nu k_f / d over the sphere's area π d², shared among its
/// fluid neighbours with weights V_f W_gf / Σ V_f W_gf (the same from both sides, so the pair
/// stays symmetric). A resolved grain (`fluid.grains = "resolved"`, d ≈ Δx) and a fluid particle
/// conduct as two SPH particles: Nu = 2 is the sub-grid closure of a sphere immersed in liquid
/// all round. Fully immersed on the lattice it already conducts 2.3× the SPH continuum
/// (`tests/melt_on_powder.rs`, first step); a grain touching one molten neighbour passes that
/// neighbour all of 2π d k_f, which held the reduced flux-melting scene's melt front at the
/// flux's melting point (issue 17).
#[derive(Debug, Clone)]
pub struct GrainHeat {
    /// The gas path (the contact radii are the DEM's, [`crate::particles::DemColumns`]).
    pub gas: GasGap,
    /// Per scene material, its grains' [`RealContact`] where its `[[dem.materials]]` entry gives
    /// `youngs_modulus` (None: the geometric contact spot).
    pub real: Vec<Option<RealContact>>,
}

impl GrainHeat {
    /// The heat paths of a scene's `[dem]` table.
    pub fn of(spec: &DemSpec, setup: &Setup) -> Self {
        let contacts = spec.material_contacts(setup);
        let real = setup
            .materials
            .iter()
            .map(|sm| {
                let i = spec.materials.iter().position(|m| m.material == sm.name)?;
                let m = &spec.materials[i];
                let e = m.youngs_modulus?;
                Some(RealContact {
                    kn: contacts[i].kn,
                    compliance: (1.0 - m.poisson_ratio * m.poisson_ratio) / e,
                })
            })
            .collect();
        GrainHeat {
            gas: GasGap::of(spec),
            real,
        }
    }

    /// The Hertz contact between a and b ([`contact_factor`]) when a grain of the pair has a
    /// modulus (then every DEM material has one: the scene check): two grains (k_n of their DEM
    /// contact: their material's, or the series stiffness of two), or a grain on a wall, solid or
    /// driven particle — a flat wall (R* = R_grain) of the grain's stiffness, of its own material's
    /// compliance when that material has a modulus, rigid otherwise. None for other pairs.
    fn real_pair<const D: usize>(
        &self,
        parts: &Particles<D>,
        a: usize,
        b: usize,
    ) -> Option<HertzPair> {
        let of = |i: usize| self.real.get(parts.material[i] as usize).copied().flatten();
        let on_wall = |g: usize, w: usize| {
            of(g).map(|r| HertzPair {
                kn: r.kn,
                compliance: r.compliance + of(w).map_or(0.0, |rw| rw.compliance),
                reduced_radius: parts.dem.radius[g],
            })
        };
        match (parts.kind[a] == Kind::Grain, parts.kind[b] == Kind::Grain) {
            (true, true) => {
                let (ca, cb) = (of(a)?, of(b)?);
                let kn = if parts.material[a] == parts.material[b] {
                    ca.kn
                } else {
                    crate::dem::contact::harmonic_mean(ca.kn, cb.kn)
                };
                let (ra, rb) = (parts.dem.radius[a], parts.dem.radius[b]);
                Some(HertzPair {
                    kn,
                    compliance: ca.compliance + cb.compliance,
                    reduced_radius: ra * rb / (ra + rb),
                })
            }
            (true, false) => on_wall(a, b),
            (false, true) => on_wall(b, a),
            (false, false) => None,
        }
    }
}

impl<const D: usize> PairPaths<D> for GrainHeat {
    /// Per grain, Σ_f V_f W_gf over its active fluid neighbours (zeros when grains are resolved).
    fn prepare(
        &self,
        parts: &Particles<D>,
        pairs: &Pairs<D>,
        volume: &[f64],
        active: &[bool],
    ) -> Vec<f64> {
        if parts.fluid.resolved_grains {
            // Resolved grains conduct to the fluid as SPH particles: no Nu = 2 shares.
            return vec![0.0; parts.len()];
        }
        (0..parts.len())
            .into_par_iter()
            .with_min_len(256)
            .map(|g| {
                let mut sum = 0.0;
                if active[g] && parts.kind[g] == Kind::Grain {
                    pairs.for_each(g, |f, _, r| {
                        if active[f] && parts.kind[f] == Kind::Fluid {
                            sum += volume[f] * pairs.kernel.w(r);
                        }
                    });
                }
                sum
            })
            .collect()
    }

    fn pair(
        &self,
        parts: &Particles<D>,
        pairs: &Pairs<D>,
        a: usize,
        b: usize,
        r: f64,
        volume: &[f64],
        fluid_sum: &[f64],
        conductivity: &(dyn Fn(usize) -> f64 + Sync),
    ) -> Option<(f64, f64)> {
        let (ka, kb) = (parts.kind[a], parts.kind[b]);
        if ka != Kind::Grain && kb != Kind::Grain {
            return None;
        }
        if (ka == Kind::Grain && kb == Kind::Fluid) || (ka == Kind::Fluid && kb == Kind::Grain) {
            if parts.fluid.resolved_grains {
                // A resolved grain (d ≈ Δx) is a particle of the melt's continuum: the pair
                // conducts as SPH particles do (Komen et al. 2017, Eq. 4).
                return None;
            }
            // Grain in a liquid: h = Nu k_f / d over π d², Nu = 2 (Re ≪ 1).
            let (g, f) = if ka == Kind::Grain { (a, b) } else { (b, a) };
            let d = 2.0 * parts.dem.radius[g];
            let sum = fluid_sum[g];
            if sum <= 0.0 || d <= 0.0 {
                return Some((0.0, 0.0));
            }
            let share = volume[f] * pairs.kernel.w(r) / sum;
            return Some((
                0.0,
                2.0 * std::f64::consts::PI * d * conductivity(f) * share,
            ));
        }
        let sphere = |i: usize| {
            parts.dem.radius[i] > 0.0
                && matches!(
                    parts.kind[i],
                    Kind::Grain | Kind::Wall | Kind::Solid | Kind::Driven
                )
        };
        if !(sphere(a) && sphere(b)) {
            return None;
        }
        // Contact spot (× k̄ in the thermal conductance) and gas lens.
        let (ra, rb) = (parts.dem.radius[a], parts.dem.radius[b]);
        let gas = if self.gas.conductivity > 0.0 {
            self.gas.conductivity * gas_factor(ra, rb, r, &self.gas)
        } else {
            0.0
        };
        Some((contact_factor(ra, rb, r, self.real_pair(parts, a, b)), gas))
    }

    /// Grains take a face temperature through contacts with wall particles, not ghosts.
    fn skips_mirrors(&self, parts: &Particles<D>, a: usize) -> bool {
        parts.kind[a] == Kind::Grain
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The MFiX integral by a midpoint sum over r (10⁶ points), independent of the closed form.
    fn brute(r: f64, dist: f64, gas: &GasGap) -> f64 {
        let lens = (1.0 + gas.lens) * r;
        if dist >= lens + r {
            return 0.0;
        }
        let x = (lens * lens - r * r + dist * dist) / (2.0 * dist);
        let r_out = (lens * lens - x * x).sqrt().min(r);
        let r_in = if dist < 2.0 * r {
            (r * r - 0.25 * dist * dist).sqrt()
        } else {
            0.0
        };
        let n = 1_000_000;
        let h = (r_out - r_in) / n as f64;
        (0..n)
            .map(|k| {
                let s = r_in + (k as f64 + 0.5) * h;
                let gap = dist - 2.0 * (r * r - s * s).sqrt();
                2.0 * std::f64::consts::PI * s * h / gap.max(gas.min_gap)
            })
            .sum()
    }

    /// Closed form against the midpoint sum: separated, just apart, and overlapping by 0.5 % of d.
    /// Tolerance 1e-3: the midpoint sum's error at the logarithmic peak near the contact circle.
    #[test]
    fn gas_factor_matches_the_integral() {
        let gas = GasGap {
            conductivity: 0.026,
            lens: 0.2,
            min_gap: 4e-10,
        };
        let r = 2.5e-4;
        for dist in [2.1 * r, 2.0001 * r, 1.99 * r] {
            let exact = gas_factor(r, r, dist, &gas);
            let sum = brute(r, dist, &gas);
            assert!(
                (exact - sum).abs() < 1e-3 * sum,
                "d/R {}: {exact} vs {sum}",
                dist / r
            );
        }
        assert_eq!(gas_factor(r, r, 2.3 * r, &gas), 0.0);
        // The path grows as the grains close.
        assert!(gas_factor(r, r, 2.0 * r, &gas) > gas_factor(r, r, 2.1 * r, &gas));
    }
}
