//! Fickian particle shifting (Lind, Xu, Stansby & Rogers 2012, eqs. 11–13):
//! δr_a = −A h |u_a| Δt ∇C_a with ∇C_a = Σ_b V_b [1 + R (W_ab / W(Δx))ⁿ] ∇_a W_ab, R = 0.2, n = 4.
//! Free-surface particles keep only the tangential part, (I − n̂ n̂) δr, with n̂ the separate
//! smoothed surface normal of [`super::surface::normals`] (not −∇C/|∇C|: δr is parallel to ∇C, so
//! that projection leaves nothing); the rows below shift fully (Lind et al. 2012, §4; methods.md §2.6).
//! The displacement is capped at 0.1 Δx. The fields carried by a shifted particle are corrected by
//! a first-order Taylor step, φ' = φ + δr·∇φ ([`taylor_velocity`]).

use crate::operators::Pairs;
use crate::particles::{Kind, Particles, Vector};
use rayon::prelude::*;

/// Anti-clumping term R of Lind et al. (2012).
const R: f64 = 0.2;
/// Exponent n of Lind et al. (2012).
const N: i32 = 4;
/// Largest shift as a fraction of Δx.
const CAP: f64 = 0.1;

/// Shifts for the fluid particles (zero for other kinds); the velocity scale of a particle is
/// max(|u_a|, `speed_floor`).
#[allow(clippy::too_many_arguments)]
pub fn displacements<const D: usize>(
    parts: &Particles<D>,
    speed_floor: f64,
    pairs: &Pairs<D>,
    volume: &[f64],
    surface: &[bool],
    normal: &[Vector<D>],
    coefficient: f64,
    dx: f64,
    dt: f64,
) -> Vec<Vector<D>> {
    let k = pairs.kernel;
    let w_dx = k.w(dx);
    let h = k.h();
    (0..parts.len())
        .into_par_iter()
        .with_min_len(512)
        .map(|a| {
            if parts.kind[a] != Kind::Fluid {
                return Vector::<D>::zeros();
            }
            let mut grad_c = Vector::<D>::zeros();
            pairs.for_each(a, |b, r_ab, r| {
                let kind = parts.kind[b];
                if kind == Kind::Fluid || kind.is_boundary() {
                    let ratio = k.w(r) / w_dx;
                    grad_c += k.grad(&r_ab, r) * (volume[b] * (1.0 + R * ratio.powi(N)));
                }
            });
            let mut dr = grad_c * (-coefficient * h * parts.v[a].norm().max(speed_floor) * dt);
            if surface[a] {
                let n = normal[a];
                dr -= n * n.dot(&dr);
            }
            let len = dr.norm();
            if len > CAP * dx {
                dr *= CAP * dx / len;
            }
            dr
        })
        .collect()
}

/// Velocities of the shifted particles, u' = u + (δr·∇) u (Lind et al. 2012, eq. 14), with the
/// kernel-corrected gradient ∇u_a = Σ_b V_b C_a ∇_a W_ab ⊗ (u_b − u_a) over fluid and boundary
/// neighbours (boundaries with the velocity they have, at rest for walls), at the pairs of the step.
pub fn taylor_velocity<const D: usize>(
    parts: &Particles<D>,
    pairs: &Pairs<D>,
    volume: &[f64],
    correction: &[super::Correction<D>],
    u: &[Vector<D>],
    shift: &[Vector<D>],
) -> Vec<Vector<D>> {
    (0..parts.len())
        .into_par_iter()
        .with_min_len(512)
        .map(|a| {
            if parts.kind[a] != Kind::Fluid || shift[a] == Vector::<D>::zeros() {
                return u[a];
            }
            let mut along = Vector::<D>::zeros();
            pairs.for_each(a, |b, r_ab, r| {
                let kind = parts.kind[b];
                if kind == Kind::Fluid || kind.is_boundary() {
                    let g = correction[a] * pairs.kernel.grad(&r_ab, r);
                    along += (u[b] - u[a]) * (volume[b] * g.dot(&shift[a]));
                }
            });
            u[a] + along
        })
        .collect()
}
