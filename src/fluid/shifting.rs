//! Fickian particle shifting (Lind, Xu, Stansby & Rogers 2012, eqs. 11–13):
//! δr_a = −A h |u_a| Δt ∇C_a with ∇C_a = Σ_b V_b [1 + R (W_ab / W(Δx))ⁿ] ∇_a W_ab, R = 0.2, n = 4.
//! At the free surface only the tangential part is kept, (I − n̂ n̂) δr with n̂ = −∇C/|∇C|; the
//! displacement is capped at 0.1 Δx.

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
    near_surface: &[bool],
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
            if near_surface[a] {
                let g = grad_c.norm();
                if g > 0.0 {
                    let n = -grad_c / g;
                    dr -= n * n.dot(&dr);
                }
            }
            let len = dr.norm();
            if len > CAP * dx {
                dr *= CAP * dx / len;
            }
            dr
        })
        .collect()
}
