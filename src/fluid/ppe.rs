//! ISPH projection: the pressure Poisson equation (PPE) as a sparse symmetric positive-definite
//! system.
//!
//! Unknowns are the pressures of fluid particles off the free surface and of the wall particles
//! (all layers) that have a fluid neighbour. Free-surface fluid particles are Dirichlet (p = 0); walls
//! away from the fluid take no part. Each row a is the Brookshaw/Morris Laplacian (Morris et al. 1997, eq. 10),
//! scaled by V_a so that the matrix is symmetric (methods.md §2.3):
//!
//! Σ_b K_ab (p_a − p_b) = s_a,   K_ab = −2 V_a V_b F_ab ≥ 0,   F_ab = r_ab·∇_a W_ab / (r_ab² + η²),
//!
//! with sources
//! - fluid: s_a = −V_a [ρ0 ∇·u*_a / Δt + α (ρ0 − ρ_a) / Δt²] (Cummins & Rudman 1999 for α = 0; the
//!   linearised density-invariant form of Shao & Lo 2003 for α = 1; mixed as Asai et al. 2012);
//! - wall: s_a = Σ_b K_ab ρ0 g·r_ab, which the hydrostatic extension p = ρ0 g·x + c satisfies exactly:
//!   the Neumann condition ∂p/∂n = ρ0 g·n of a fixed wall (Adami et al. 2012's extrapolation, written
//!   implicitly so the matrix stays symmetric).
//!
//! A connected group of unknowns that touches no Dirichlet particle (a closed box full of fluid)
//! makes the matrix singular; its highest particle is pinned to p = 0, which fixes the free constant.

use crate::operators::Pairs;
use crate::particles::{Kind, Particles, Vector};
use rayon::prelude::*;
use sprs::CsMat;

/// The assembled system and what it maps to.
pub struct PpeSystem {
    /// Matrix (CSR, full symmetric pattern).
    pub a: CsMat<f64>,
    /// Right-hand side.
    pub b: Vec<f64>,
    /// Particle of each unknown.
    pub particle_of: Vec<usize>,
    /// Unknowns pinned to p = 0 to remove a null space.
    pub pinned: usize,
}

/// Role of a particle in the PPE.
#[derive(Clone, Copy, PartialEq, Eq)]
enum Role {
    /// Not part of the pressure problem (grains, driven particles).
    Outside,
    /// Pressure fixed at 0.
    Dirichlet,
    /// Unknown number i.
    Unknown(usize),
}

/// Inputs of the assembly for one step.
pub struct PpeInput<'a, const D: usize> {
    /// Particle state at the start of the step.
    pub parts: &'a Particles<D>,
    /// Pairs at the start of the step.
    pub pairs: &'a Pairs<'a, D>,
    /// V_b = m_b/ρ_b (ρ0 for walls).
    pub volume: &'a [f64],
    /// Free-surface flags.
    pub surface: &'a [bool],
    /// Free-surface particles and their neighbours.
    pub near_surface: &'a [bool],
    /// ∇·u* per particle.
    pub div_u: &'a [f64],
    /// ρ0 per particle.
    pub rho0: &'a [f64],
    /// Gravity.
    pub gravity: Vector<D>,
    /// Weight of the density-error term.
    pub alpha: f64,
    /// Time step.
    pub dt: f64,
    /// Lattice factor of the Brookshaw Laplacian (the matrix is divided by it).
    pub laplacian_factor: f64,
}

/// Assembles the PPE.
pub fn assemble<const D: usize>(inp: &PpeInput<D>) -> PpeSystem {
    let parts = inp.parts;
    let n = parts.len();
    let kernel = inp.pairs.kernel;
    // Roles: fluid off the surface and walls next to fluid are unknowns.
    let mut role = vec![Role::Outside; n];
    let mut particle_of = Vec::new();
    for a in 0..n {
        let kind = parts.kind[a];
        role[a] = if kind == Kind::Fluid {
            if inp.surface[a] {
                Role::Dirichlet
            } else {
                Role::Unknown(0)
            }
        } else if kind.is_boundary() {
            // Walls beyond the kernel support of every fluid particle play no part: making them
            // Dirichlet would impose p = 0 inside the wall, below a deep hydrostatic pressure.
            let wet = inp
                .pairs
                .nl
                .of(a)
                .iter()
                .any(|&b| parts.kind[b as usize] == Kind::Fluid);
            if wet { Role::Unknown(0) } else { Role::Outside }
        } else {
            Role::Outside
        };
        if let Role::Unknown(_) = role[a] {
            role[a] = Role::Unknown(particle_of.len());
            particle_of.push(a);
        }
    }
    let pinned = pin_floating_groups(parts, inp.pairs, &mut role, &particle_of);
    let rows: Vec<(Vec<(usize, f64)>, f64)> = particle_of
        .par_iter()
        .with_min_len(256)
        .map(|&a| {
            let Role::Unknown(ia) = role[a] else {
                // Pinned: identity row.
                return (vec![], 0.0);
            };
            let mut entries: Vec<(usize, f64)> = Vec::with_capacity(inp.pairs.nl.of(a).len() + 1);
            let mut diag = 0.0;
            let mut wall_rhs = 0.0;
            inp.pairs.for_each(a, |b, r_ab, r| {
                if role[b] == Role::Outside || r == 0.0 {
                    return;
                }
                // K_ab = −2 V_a V_b F_ab (Morris et al. 1997, eq. 10, row scaled by V_a).
                let k_ab = -2.0 * inp.volume[a] * inp.volume[b] * kernel.laplacian_factor(r)
                    / inp.laplacian_factor;
                diag += k_ab;
                if let Role::Unknown(ib) = role[b] {
                    entries.push((ib, -k_ab));
                } else if parts.kind[b] == Kind::Fluid {
                    // Free-surface neighbour: the air beyond it is missing from the sum. A mirror ghost
                    // at x_b + r_ba with p = −p_a (Shao & Lo 2003's mirror, p linear through p_b = 0)
                    // restores the missing term; it adds to the diagonal only, so A stays SPD.
                    let k_ghost =
                        -2.0 * inp.volume[a] * inp.volume[b] * kernel.laplacian_factor(2.0 * r)
                            / inp.laplacian_factor;
                    diag += 2.0 * k_ghost;
                }
                wall_rhs += k_ab * inp.rho0[a] * inp.gravity.dot(&r_ab);
            });
            entries.push((ia, diag));
            entries.sort_unstable_by_key(|e| e.0);
            let rhs = if parts.kind[a] == Kind::Fluid {
                // s_a = −V_a [ρ0 ∇·u*/Δt + α (ρ0 − ρ)/Δt²] (Asai et al. 2012, eq. 16). Next to a free
                // surface only compression counts: there the summation density is low because the
                // kernel support is cut, not because the fluid expanded, and counting that deficit would
                // pull the surface in (the clamp of PCISPH and IISPH).
                let rho0 = inp.rho0[a];
                let deficit = rho0 - parts.rho[a];
                let near_surface = inp.pairs.nl.of(a).iter().any(|&b| inp.surface[b as usize]);
                let compression = if near_surface {
                    deficit.min(0.0)
                } else {
                    deficit
                };
                -inp.volume[a]
                    * (rho0 * inp.div_u[a] / inp.dt + inp.alpha * compression / (inp.dt * inp.dt))
            } else {
                wall_rhs
            };
            (entries, rhs)
        })
        .collect();
    let mut indptr = Vec::with_capacity(particle_of.len() + 1);
    let mut indices = Vec::new();
    let mut data = Vec::new();
    let mut b = Vec::with_capacity(particle_of.len());
    indptr.push(0);
    for (i, (entries, rhs)) in rows.into_iter().enumerate() {
        if entries.is_empty() {
            indices.push(i);
            data.push(1.0);
        } else {
            for (j, v) in entries {
                indices.push(j);
                data.push(v);
            }
        }
        indptr.push(indices.len());
        b.push(rhs);
    }
    let m = particle_of.len();
    let a = CsMat::new((m, m), indptr, indices, data);
    PpeSystem {
        a,
        b,
        particle_of,
        pinned,
    }
}

/// Finds connected groups of unknowns with no Dirichlet neighbour and pins the highest particle of
/// each (its role becomes Dirichlet while it keeps its unknown slot, filled by an identity row).
fn pin_floating_groups<const D: usize>(
    parts: &Particles<D>,
    pairs: &Pairs<D>,
    role: &mut [Role],
    particle_of: &[usize],
) -> usize {
    let mut group = vec![usize::MAX; particle_of.len()];
    let mut pinned = 0;
    let mut stack = Vec::new();
    for start in 0..particle_of.len() {
        if group[start] != usize::MAX {
            continue;
        }
        group[start] = start;
        stack.push(start);
        let mut touches_dirichlet = false;
        let mut highest = particle_of[start];
        while let Some(i) = stack.pop() {
            let a = particle_of[i];
            if parts.x[a][D - 1] > parts.x[highest][D - 1] {
                highest = a;
            }
            for &b in pairs.nl.of(a) {
                match role[b as usize] {
                    Role::Dirichlet => touches_dirichlet = true,
                    Role::Unknown(j) if group[j] == usize::MAX => {
                        group[j] = start;
                        stack.push(j);
                    }
                    _ => {}
                }
            }
        }
        if !touches_dirichlet {
            role[highest] = Role::Dirichlet;
            pinned += 1;
        }
    }
    pinned
}
