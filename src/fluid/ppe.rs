//! ISPH projection: the pressure Poisson equation (PPE) as a sparse symmetric positive-definite
//! system.
//!
//! Unknowns are the pressures of fluid particles off the free surface and of the wall particles
//! (all layers) that have a fluid neighbour. Free-surface fluid particles are Dirichlet (p = P_s,
//! the surface pressure of a pressure load, 0 without one); walls
//! away from the fluid take no part. Each row a is the Brookshaw/Morris Laplacian (Morris et al. 1997, eq. 10),
//! scaled by V_a so that the matrix is symmetric (methods.md §2.3):
//!
//! Σ_b K_ab (p_a − p_b) = s_a,   K_ab = −2 V_a V_b F_ab ≥ 0,   F_ab = r_ab·∇_a W_ab / (r_ab² + η²),
//!
//! with sources
//! - fluid: s_a = −V_a [ρ0 ∇·u*_a / Δt + α (ρ0 − ρ_a) / Δt²] (Cummins & Rudman 1999 for α = 0; the
//!   linearised density-invariant form of Shao & Lo 2003 for α = 1; mixed as Asai et al. 2012),
//!   with ρ_a completed by the surface-plane ghosts in rows next to the free surface;
//! - wall: s_a = Σ_b K_ab ρ0 a_w·r_ab (a_w = g plus the fluid's loads there), which the hydrostatic
//!   extension p = ρ0 a_w·x + c satisfies exactly: the Neumann condition ∂p/∂n = ρ0 (g + f)·n of a
//!   fixed wall (Adami et al. 2012's extrapolation, written
//!   implicitly so the matrix stays symmetric).
//!
//! Rows next to the free surface also see ghosts of the fluid reflected across the local surface
//! plane at p = 2 P_s − p_image ([`super::surface::planes`]; −p_image without a surface pressure),
//! which stand for the air the support is missing. Known pressures go to the right-hand side, so
//! the matrix is the same with or without a surface pressure.
//!
//! A connected group of unknowns that touches no Dirichlet particle (a closed box full of fluid)
//! makes the matrix singular; its highest particle is pinned to p = 0, which fixes the free constant.

use super::surface::ghost_offset;
use crate::linalg::{AssembledRows, CsrAssembly};
use crate::operators::Pairs;
use crate::particles::{Kind, Particles, Vector};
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

impl PpeSystem {
    /// A fill-reducing elimination order of the unknowns from their particles' positions `x`
    /// (indexed by particle), couplings reaching `reach` ([`crate::linalg::nested_dissection`]):
    /// what the projection hands a direct solver.
    pub fn elimination_order<const D: usize>(&self, x: &[Vector<D>], reach: f64) -> Vec<usize> {
        let positions: Vec<Vector<D>> = self.particle_of.iter().map(|&a| x[a]).collect();
        crate::linalg::nested_dissection(&positions, reach)
    }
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
    /// Outward unit surface normals ([`super::surface::normals`]; zero away from the surface).
    pub normal: &'a [Vector<D>],
    /// ∇·u* per particle.
    pub div_u: &'a [f64],
    /// ρ0 per particle.
    pub rho0: &'a [f64],
    /// The acceleration the pressure balances at each wall particle (gravity and the fluid's
    /// loads, [`super::FluidCore::wall_acceleration`]).
    pub wall_acceleration: &'a [Vector<D>],
    /// Pressure on the free surface per particle [Pa] (empty: 0): the value of its Dirichlet
    /// rows, and of the surface plane the ghosts are reflected across.
    pub surface_pressure: &'a [f64],
    /// Weight of the density-error term.
    pub alpha: f64,
    /// Time step.
    pub dt: f64,
    /// Lattice factor of the Brookshaw Laplacian (the matrix is divided by it).
    pub laplacian_factor: f64,
    /// Kernel sum of the ideal lattice, Σ_b V_b W_ab (summation densities are divided by it).
    pub lattice_sum: f64,
}

/// Assembles the PPE into `assembly`'s storage (hand the matrix back with
/// [`crate::linalg::CsrAssembly::recycle`] after the solve).
pub fn assemble<const D: usize>(inp: &PpeInput<D>, assembly: &mut CsrAssembly) -> PpeSystem {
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
        } else if parts.bounds_fluid(a) && inp.volume[a] > 0.0 {
            // Walls beyond the kernel support of every fluid particle play no part: making them
            // Dirichlet would impose p = 0 inside the wall, below a deep hydrostatic pressure.
            // Nor does a resolved grain whose support the fluid already fills (cell 0).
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
    let floating = floating_groups(parts, inp.pairs, &role, &particle_of);
    let pinned = floating.len();
    let planes =
        super::surface::planes(parts, inp.pairs, inp.surface, inp.normal, inp.volume, |a| {
            parts.kind[a] == Kind::Fluid && matches!(role[a], Role::Unknown(_))
        });
    let laplacian =
        |r: f64, dw_dr: f64| kernel.laplacian_factor_of(r, dw_dr) / inp.laplacian_factor;
    // The Dirichlet value of particle b: its surface pressure (0 unless a pressure load acts).
    let dirichlet = |b: usize| {
        if inp.surface[b] {
            inp.surface_pressure.get(b).copied().unwrap_or(0.0)
        } else {
            0.0
        }
    };
    // The pressure of row a's surface plane: the Shepard mean of its surface neighbours' values.
    let plane_pressure = |a: usize| -> f64 {
        if inp.surface_pressure.is_empty() {
            return 0.0;
        }
        let (mut sum, mut den) = (0.0, 0.0);
        inp.pairs.for_each_term(a, |b, t| {
            if inp.surface[b] && parts.kind[b] == Kind::Fluid {
                let w = t.w;
                sum += dirichlet(b) * w;
                den += w;
            }
        });
        if den > 0.0 { sum / den } else { 0.0 }
    };
    // Weight of the ghost of particle c in the row of particle a, K = −2 V_a V_c F(|x_a − x_c'|)
    // ([`super::surface::ghost_offset`]). `d` is x_c − x_a.
    let ghost = |a: usize, c: usize, d: Vector<D>| -> f64 {
        // Most rows have no plane: decided here, before the call.
        if planes[a].is_none() {
            return 0.0;
        }
        match ghost_offset(parts, inp.volume, planes[a], c, d, kernel.support()) {
            Some(o) => {
                let r = o.norm();
                -2.0 * inp.volume[a] * inp.volume[c] * laplacian(r, kernel.dw_dr(r))
            }
            None => 0.0,
        }
    };
    let mut rows = assembly.rows(particle_of.len(), |ia, entries| {
        let a = particle_of[ia];
        // The particle's own ghost, at p = 2 P_s − p_a, enters the diagonal twice.
        let own_ghost = ghost(a, a, Vector::<D>::zeros());
        let mut diag = 2.0 * own_ghost;
        let mut wall_rhs = 0.0;
        let is_wall = parts.kind[a] != Kind::Fluid;
        // A wall row extends the fluid's hydrostatic field, ρ0 of the fluid it bounds.
        let rho_extension = if parts.kind[a] == Kind::Fluid {
            inp.rho0[a]
        } else {
            super::walls::bounded_fluid_density(parts, inp.pairs, a)
        };
        // Known pressures moved to the right-hand side: Dirichlet neighbours at P_b, and the
        // ghosts at 2 P_s − p_b, P_s the surface pressure of the row's plane.
        let p_plane = plane_pressure(a);
        let mut known = 2.0 * own_ghost * p_plane;
        inp.pairs.for_each_term(a, |b, t| {
            let (r_ab, r) = (t.r_ab, t.r);
            if role[b] == Role::Outside || r == 0.0 {
                return;
            }
            // K_ab = −2 V_a V_b F_ab (Morris et al. 1997, eq. 10, row scaled by V_a).
            let k_ab = -2.0 * inp.volume[a] * inp.volume[b] * laplacian(r, t.dw_dr);
            diag += k_ab;
            // The air beyond the free surface: the ghost of each fluid particle b reflected
            // across the local surface plane, at p = −p_b, adds G (p_a + p_b). Between two rows
            // the weight is the mean of the two reflections (equal when the planes coincide),
            // so the matrix stays symmetric; it stays diagonally dominant, hence SPD.
            let mine = ghost(a, b, -r_ab);
            let g_ab = match role[b] {
                Role::Unknown(_) => 0.5 * (mine + ghost(b, a, r_ab)),
                _ => mine,
            };
            diag += g_ab;
            if let Role::Unknown(ib) = role[b] {
                entries.push((ib, g_ab - k_ab));
            } else {
                known += (k_ab - g_ab) * dirichlet(b);
            }
            known += 2.0 * g_ab * p_plane;
            if is_wall {
                wall_rhs += k_ab * rho_extension * inp.wall_acceleration[a].dot(&r_ab);
            }
        });
        entries.push((ia, diag));
        if parts.kind[a] == Kind::Fluid {
            // s_a = −V_a [ρ0 ∇·u*/Δt + α (ρ0 − ρ)/Δt²] (Asai et al. 2012, eq. 16). Next to a free
            // surface the summation density is completed by the ghosts of the row's surface
            // plane (the air side of the support filled as the Laplacian fills it), so a surface
            // row lifted off the row below reads as expansion and is pulled back, and one pressed
            // onto it reads as compression. Where no plane stands for the missing air, the cut
            // support's deficit is not an expansion and only compression counts (the clamp of
            // PCISPH and IISPH).
            let rho0 = inp.rho0[a];
            let deficit = match planes[a] {
                Some(_) => {
                    // Σ m_c W over the ghosts of the neighbours and of the particle itself.
                    let ghost_mass = |c: usize, d: Vector<D>| {
                        ghost_offset(parts, inp.volume, planes[a], c, d, kernel.support())
                            .map_or(0.0, |o| parts.mass[c] * kernel.w(o.norm()))
                    };
                    let mut ghosts = 0.0;
                    inp.pairs
                        .for_each(a, |c, r_ac, _| ghosts += ghost_mass(c, -r_ac));
                    ghosts += ghost_mass(a, Vector::<D>::zeros());
                    rho0 - parts.rho[a] - ghosts / inp.lattice_sum
                }
                None => {
                    let near_surface = inp.pairs.nl.of(a).iter().any(|&b| inp.surface[b as usize]);
                    let deficit = rho0 - parts.rho[a];
                    if near_surface {
                        deficit.min(0.0)
                    } else {
                        deficit
                    }
                }
            };
            -inp.volume[a]
                * (rho0 * inp.div_u[a] / inp.dt + inp.alpha * deficit / (inp.dt * inp.dt))
                + known
        } else {
            wall_rhs + known
        }
    });
    pin(&floating, &mut rows);
    let (a, b) = rows.into_matrix();
    PpeSystem {
        a,
        b,
        particle_of,
        pinned,
    }
}

/// A connected group of unknowns with no Dirichlet neighbour (a closed box full of fluid): its
/// unknowns, and the one pinned to p = 0 (the highest particle's).
struct Floating {
    members: Vec<usize>,
    pinned: usize,
}

/// Finds the connected groups of unknowns with no Dirichlet neighbour.
fn floating_groups<const D: usize>(
    parts: &Particles<D>,
    pairs: &Pairs<D>,
    role: &[Role],
    particle_of: &[usize],
) -> Vec<Floating> {
    let mut group = vec![usize::MAX; particle_of.len()];
    let mut found = Vec::new();
    let mut stack = Vec::new();
    for start in 0..particle_of.len() {
        if group[start] != usize::MAX {
            continue;
        }
        group[start] = start;
        stack.push(start);
        let mut touches_dirichlet = false;
        let mut members = Vec::new();
        let mut highest = start;
        while let Some(i) = stack.pop() {
            members.push(i);
            let a = particle_of[i];
            if parts.x[a][D - 1] > parts.x[particle_of[highest]][D - 1] {
                highest = i;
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
            found.push(Floating {
                members,
                pinned: highest,
            });
        }
    }
    found
}

/// Fixes the free constant of each floating group. Its rows annihilate constants (Neumann walls
/// and interior Laplacian rows sum to zero) and the matrix is symmetric, so the system has a
/// solution only if the group's right-hand side sums to zero: the discrete sources of a closed
/// box need not (its walls' Neumann rows and its fluid's ∇·u* are separate discretisations), so
/// their mean is removed from every row (the least-squares compatible system), and then one
/// unknown is pinned to 0: identity row, its column dropped from the others (it multiplies 0).
/// Pinning without the first part put the whole mismatch on the pinned particle: a pinched liquid
/// column spun up to 6 cm/s around it in one step.
fn pin(floating: &[Floating], rows: &mut AssembledRows) {
    if floating.is_empty() {
        return;
    }
    let m = rows.values.len();
    // Per row: the column removed from it (the pinned unknown of its group), and whether it is
    // the pinned row itself (an identity row).
    let mut dropped = vec![usize::MAX; m];
    let mut identity = vec![false; m];
    for g in floating {
        let mean = g.members.iter().map(|&i| rows.values[i]).sum::<f64>() / g.members.len() as f64;
        for &i in &g.members {
            rows.values[i] -= mean;
            dropped[i] = g.pinned;
        }
        identity[g.pinned] = true;
        rows.values[g.pinned] = 0.0;
    }
    let AssembledRows {
        indptr,
        indices,
        data,
        ..
    } = rows;
    let mut kept = 0;
    let mut start = 0;
    for i in 0..m {
        let end = indptr[i + 1];
        // Every assembled row has an entry, so the identity entry below never overwrites the next
        // row's first one before it is read.
        debug_assert!(end > start);
        let row_start = kept;
        if !identity[i] {
            for k in start..end {
                if indices[k] != dropped[i] {
                    indices[kept] = indices[k];
                    data[kept] = data[k];
                    kept += 1;
                }
            }
        }
        if kept == row_start {
            indices[kept] = i;
            data[kept] = 1.0;
            kept += 1;
        }
        start = end;
        indptr[i + 1] = kept;
    }
    indices.truncate(kept);
    data.truncate(kept);
}
