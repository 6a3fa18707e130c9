//! Surface tension as the projection's free-surface condition (issue 16, G11).
//!
//! At a free surface under an inviscid gas the normal stress balance is the Young–Laplace law,
//! p = γ κ with κ the sum of the principal curvatures, positive where the fluid is convex
//! (Landau & Lifshitz, *Fluid Mechanics*, §61, eq. 61.3). The projection already imposes a
//! pressure on its free-surface rows (Dirichlet, and on the surface-plane ghosts), so surface
//! tension enters there: each surface particle's Dirichlet value gets γ κ, and the pressure
//! equation carries it into the fluid. This is how grid codes with a sharp free surface apply it
//! (the surface pressure of the MAC and VOF methods, Hirt & Nichols 1981, §IV); the continuum
//! surface force (Brackbill et al. 1992) smears the same jump over the kernel instead.
//!
//! **Curvature.** Of the particle surface, by a weighted least-squares fit: in the frame of the
//! particle's outward normal n (from [`super::surface::normals`]), the surface particles of its
//! support (the particle itself included, weights W(r)) are fitted by a quadratic height function
//! h(s) = c0 + g·s + ½ sᵀ H s over the tangent coordinates s; the principal curvatures are the
//! eigenvalues of −I⁻¹ II with I = 1 + g gᵀ and II = H / √(1 + |g|²) (do Carmo 1976, §3-3). κ has
//! no smoothing length in it, unlike ∇·n; the quadratic misses a circle's quartic term κ³s⁴/8, so
//! its error is second order in Δx/R: +1.05 (Δx/R)² on five points of a circle one spacing apart
//! (weights 1/(1 + |i|), the unit tests), of the size of the Laplace tests' error (+1.8 % at
//! R = 8 Δx, +0.2 % at 16 Δx).
//!
//! **Where the interface is.** A body of particles of spacing Δx fills their cells, so its
//! interface lies Δx/2 beyond the centres of its surface particles: each principal curvature is
//! taken to that parallel surface, k/(1 + k Δx/2) (do Carmo 1976, §3-5, exercise 11). A disc of
//! radius R filled on a lattice then has κ = 1/R, not 1/(R − Δx/2).
//!
//! **In time.** The curvature is that of the surface the particles' velocities at the start of
//! the step lead to, x + Δt u, not of x: an explicit extrapolation of κ to the end of the step,
//! κ(xⁿ) + Δt ∂κ/∂x·u, which gives the capillary term the surface viscosity of order γΔt that
//! Hysing's (2006, §3) semi-implicit treatment has. With κ(xⁿ) the particle-scale capillary waves
//! grow where the viscosity does not damp them: a relaxed 2-D water drop (R = 10 Δx, Ohnesorge
//! number 1.2e-3) oscillating in its n = 2 mode blew up 0.5 s later at the capillary step limit,
//! later at half and a quarter of that step; with the lead it oscillates at Lamb's frequency
//! (`tests/surface_tension.rs`, which runs that drop).
//!
//! **What the fit takes.** The surface particles of the support whose normal has a positive
//! component along n: where it has none the surface is no longer a graph over the tangent plane
//! (the other face of a thin film or jet, another drop about to touch). A curvature is resolved
//! when the fit is fixed and no concave principal radius is below a spacing, k Δx ≥ −1 (the
//! interface's would be below Δx/2, finer than the particles can carry, and k/(1 + k Δx/2) would
//! grow without bound); a convex one at a sharp corner stays, bounded by the offset to 2/Δx, since
//! it is what rounds the corner. An unresolved surface particle (an isolated droplet of a few
//! particles, a jet seen edge-on, a sharp notch) takes the kernel-weighted mean curvature of its
//! resolved surface neighbours, or none without any; the report counts them.

use super::Kind;
use crate::operators::Pairs;
use crate::particles::{Particles, Vector};
use nalgebra::{DMatrix, DVector};
use rayon::prelude::*;
use serde::{Deserialize, Serialize};

/// The `[fluid.surface_tension]` table.
#[derive(Debug, Clone, Copy, PartialEq, Serialize, Deserialize)]
#[serde(deny_unknown_fields)]
pub struct SurfaceTensionSpec {
    /// Surface tension γ [N/m] of the fluid against its gas.
    pub coefficient: f64,
}

/// The capillary time-step limit Δt ≤ 0.25 √(ρ h³ / (2π γ)) (Brackbill et al. 1992, eq. 61, with
/// the safety factor of Morris 2000, eq. 41), for density `rho`, smoothing length `h`, tension `gamma`.
pub fn capillary_time_step(rho: f64, h: f64, gamma: f64) -> f64 {
    0.25 * (rho * h * h * h / (2.0 * std::f64::consts::PI * gamma)).sqrt()
}

/// The interface curvature κ (sum of the principal curvatures, positive where the fluid is
/// convex) at each free-surface fluid particle, of the surface the particles' velocities lead to
/// in `dt` (module doc). `normal` are the outward surface normals, `volume` the particles'
/// volumes (their spacing is V^(1/D)).
pub fn interface_curvature<const D: usize>(
    parts: &Particles<D>,
    pairs: &Pairs<D>,
    surface: &[bool],
    normal: &[Vector<D>],
    volume: &[f64],
    dt: f64,
) -> Curvature {
    let fitted: Vec<Option<f64>> = (0..parts.len())
        .into_par_iter()
        .with_min_len(256)
        .map(|a| {
            if !is_surface(parts, surface, normal, a) {
                return None;
            }
            let spacing = volume[a].powf(1.0 / D as f64);
            let mut points = vec![(Vector::<D>::zeros(), pairs.kernel.w(0.0))];
            // Where the step's start velocities lead the surface particles in Δt (module doc),
            // those on the same sheet of the surface only.
            pairs.for_each_term(a, |b, t| {
                if is_surface(parts, surface, normal, b) && normal[b].dot(&normal[a]) > 0.0 {
                    points.push((-t.r_ab + (parts.v[b] - parts.v[a]) * dt, t.w));
                }
            });
            let curvatures = principal_curvatures(&points, &normal[a], spacing)?;
            if curvatures.iter().any(|&k| k * spacing < -1.0) {
                return None;
            }
            // Each principal curvature moved to the interface Δx/2 beyond the particle centres:
            // 1 + k Δx/2 ≥ 1/2, and a convex one is at most 2/Δx however sharp the corner.
            let offset = 0.5 * spacing;
            Some(curvatures.iter().map(|&k| k / (1.0 + k * offset)).sum())
        })
        .collect();
    let unresolved = (0..parts.len())
        .filter(|&a| fitted[a].is_none() && is_surface(parts, surface, normal, a))
        .count();
    // Unresolved surface particles: the kernel-weighted mean of their resolved neighbours.
    let kappa = (0..parts.len())
        .into_par_iter()
        .with_min_len(256)
        .map(|a| {
            if fitted[a].is_some() || !is_surface(parts, surface, normal, a) {
                return fitted[a];
            }
            let (mut sum, mut weight) = (0.0, 0.0);
            pairs.for_each_term(a, |b, t| {
                if let Some(k) = fitted[b] {
                    sum += t.w * k;
                    weight += t.w;
                }
            });
            (weight > 0.0).then(|| sum / weight)
        })
        .collect();
    Curvature { kappa, unresolved }
}

/// The curvature of the free surface ([`interface_curvature`]).
#[derive(Debug, Clone)]
pub struct Curvature {
    /// κ at each particle: `Some` at a surface particle whose fit is resolved or whose resolved
    /// surface neighbours give it, `None` elsewhere.
    pub kappa: Vec<Option<f64>>,
    /// Surface particles whose own fit was unresolved (module doc).
    pub unresolved: usize,
}

/// Whether particle `a` is a free-surface fluid particle with a normal.
fn is_surface<const D: usize>(
    parts: &Particles<D>,
    surface: &[bool],
    normal: &[Vector<D>],
    a: usize,
) -> bool {
    surface[a] && parts.kind[a] == Kind::Fluid && normal[a].norm() > 0.0
}

/// The D − 1 principal curvatures (positive where convex along the outward normal `n`) of the
/// surface through weighted points (offset from the particle, weight), fitted by a quadratic
/// height function over the tangent plane (module doc); coordinates are scaled by `spacing` for
/// the conditioning of the fit. None when the points do not fix the fit.
fn principal_curvatures<const D: usize>(
    points: &[(Vector<D>, f64)],
    n: &Vector<D>,
    spacing: f64,
) -> Option<Vec<f64>> {
    let n = n.normalize();
    let tangents = tangent_basis(&n);
    let m = D - 1;
    // Basis: 1, s_i, and s_i s_j for i ≤ j.
    let count = 1 + m + m * (m + 1) / 2;
    if points.len() < count + 1 {
        return None;
    }
    let basis = |s: &[f64]| -> Vec<f64> {
        let mut phi = Vec::with_capacity(count);
        phi.push(1.0);
        phi.extend_from_slice(s);
        for i in 0..m {
            for j in i..m {
                phi.push(s[i] * s[j]);
            }
        }
        phi
    };
    let mut normal_matrix = DMatrix::<f64>::zeros(count, count);
    let mut rhs = DVector::<f64>::zeros(count);
    for (d, w) in points {
        let s: Vec<f64> = tangents.iter().map(|t| t.dot(d) / spacing).collect();
        let height = n.dot(d) / spacing;
        let phi = basis(&s);
        for i in 0..count {
            rhs[i] += w * phi[i] * height;
            for j in 0..count {
                normal_matrix[(i, j)] += w * phi[i] * phi[j];
            }
        }
    }
    // Refuse a fit whose points leave a direction of the basis undetermined (collinear points
    // in 3-D, two points in 2-D): its smallest singular value relative to the largest.
    let singular = normal_matrix.clone().singular_values();
    let (largest, smallest) = singular
        .iter()
        .fold((0.0f64, f64::INFINITY), |(l, s), &v| (l.max(v), s.min(v)));
    if !(largest > 0.0 && smallest > 1e-9 * largest) {
        return None;
    }
    let c = normal_matrix.cholesky()?.solve(&rhs);
    // Gradient and Hessian of the height function, back in metres.
    let gradient = DVector::<f64>::from_fn(m, |i, _| c[1 + i]);
    let mut hessian = DMatrix::<f64>::zeros(m, m);
    let mut k = 1 + m;
    for i in 0..m {
        for j in i..m {
            let v = c[k] / spacing;
            if i == j {
                hessian[(i, i)] = 2.0 * v;
            } else {
                hessian[(i, j)] = v;
                hessian[(j, i)] = v;
            }
            k += 1;
        }
    }
    // Shape operator −I⁻¹ II of the graph (do Carmo 1976, §3-3): its eigenvalues are the principal
    // curvatures, convex positive since the surface bends away from n.
    let first = DMatrix::<f64>::identity(m, m) + &gradient * gradient.transpose();
    let second = hessian / (1.0 + gradient.norm_squared()).sqrt();
    let shape = -(first.try_inverse()? * second);
    // I⁻¹ II is similar to a symmetric matrix (I is SPD), so its eigenvalues are real; for
    // m ≤ 2 they follow from the trace and the determinant.
    Some(match m {
        1 => vec![shape[(0, 0)]],
        2 => {
            let half_trace = 0.5 * (shape[(0, 0)] + shape[(1, 1)]);
            let det = shape[(0, 0)] * shape[(1, 1)] - shape[(0, 1)] * shape[(1, 0)];
            let root = (half_trace * half_trace - det).max(0.0).sqrt();
            vec![half_trace + root, half_trace - root]
        }
        _ => return None,
    })
}

/// D − 1 orthonormal vectors perpendicular to the unit vector `n`.
fn tangent_basis<const D: usize>(n: &Vector<D>) -> Vec<Vector<D>> {
    let mut basis: Vec<Vector<D>> = Vec::with_capacity(D - 1);
    // Gram–Schmidt over the coordinate axes, the one most aligned with n left out.
    let skip = (0..D)
        .max_by(|&i, &j| n[i].abs().total_cmp(&n[j].abs()))
        .unwrap_or(0);
    for axis in (0..D).filter(|&i| i != skip) {
        let mut t = Vector::<D>::zeros();
        t[axis] = 1.0;
        t -= n * n.dot(&t);
        for b in &basis {
            t -= b * b.dot(&t);
        }
        basis.push(t.normalize());
    }
    basis
}

#[cfg(test)]
mod tests {
    use super::*;

    fn circle_points(radius: f64, spacing: f64, count: i32) -> Vec<(Vector<2>, f64)> {
        // Points on a circle of radius `radius` centred below the origin, arc length `spacing`.
        (-count..=count)
            .map(|i| {
                let theta = i as f64 * spacing / radius;
                let x = Vector::<2>::new(radius * theta.sin(), radius * theta.cos() - radius);
                (x, 1.0 / (1.0 + i.abs() as f64))
            })
            .collect()
    }

    /// The fit's bound: a quadratic height function misses the circle's quartic term
    /// κ³s⁴/8 (z = R − √(R² − s²), Taylor), so κ is second order in the points' spacing d:
    /// |κR − 1| ≤ 2 (d/R)², 3.1 % at R = 8 d, inside the Laplace test's 5 % (welding_scenes.md G11).
    fn fit_bound(radius: f64, spacing: f64) -> f64 {
        2.0 * (spacing / radius).powi(2)
    }

    #[test]
    fn a_circle_has_curvature_one_over_its_radius_to_second_order() {
        // ±2 points either side, as a particle's support (2.6 Δx) holds on a surface row.
        for radius in [0.008, 0.02, 0.05, 0.3] {
            let error = |d: f64| {
                let k = principal_curvatures(
                    &circle_points(radius, d, 2),
                    &Vector::<2>::new(0.0, 1.0),
                    d,
                )
                .unwrap();
                k[0] * radius - 1.0
            };
            let (coarse, fine) = (error(1e-3), error(5e-4));
            assert!(coarse.abs() < fit_bound(radius, 1e-3), "{radius}: {coarse}");
            let order = (coarse / fine).log2();
            assert!((order - 2.0).abs() < 0.1, "{radius}: order {order}");
        }
    }

    #[test]
    fn a_concave_surface_has_negative_curvature() {
        // The same circle seen from outside: the fluid's outward normal points to its centre.
        let (r, d) = (0.02, 0.001);
        let k =
            principal_curvatures(&circle_points(r, d, 2), &Vector::<2>::new(0.0, -1.0), d).unwrap();
        assert!((k[0] * r + 1.0).abs() < fit_bound(r, d), "{}", k[0]);
    }

    #[test]
    fn a_sphere_and_a_cylinder_have_their_principal_curvatures() {
        // Points of a sphere of radius R (and of a cylinder of radius R along y) around its top.
        let (r, d) = (0.02, 0.001);
        let mut sphere = Vec::new();
        let mut cylinder = Vec::new();
        for i in -2i32..=2 {
            for j in -2i32..=2 {
                let (x, y) = (i as f64 * d, j as f64 * d);
                let w = 1.0 / (1.0 + (i * i + j * j) as f64);
                let z = (r * r - x * x - y * y).sqrt() - r;
                sphere.push((Vector::<3>::new(x, y, z), w));
                let z = (r * r - x * x).sqrt() - r;
                cylinder.push((Vector::<3>::new(x, y, z), w));
            }
        }
        let up = Vector::<3>::new(0.0, 0.0, 1.0);
        let bound = fit_bound(r, d);
        let k = principal_curvatures(&sphere, &up, d).unwrap();
        assert!(k.iter().all(|k| (k * r - 1.0).abs() < bound), "{k:?}");
        let mut k = principal_curvatures(&cylinder, &up, d).unwrap();
        k.sort_by(f64::total_cmp);
        assert!(
            k[0].abs() * r < bound && (k[1] * r - 1.0).abs() < bound,
            "{k:?}"
        );
    }

    #[test]
    fn a_tilted_plane_is_flat_and_collinear_points_fix_no_surface() {
        let tilt = Vector::<3>::new(0.3, -0.2, 1.0).normalize();
        let (t1, t2) = {
            let b = tangent_basis(&tilt);
            (b[0], b[1])
        };
        let plane: Vec<(Vector<3>, f64)> = (-2i32..=2)
            .flat_map(|i| (-2i32..=2).map(move |j| (i, j)))
            .map(|(i, j)| (t1 * (i as f64 * 1e-3) + t2 * (j as f64 * 1e-3), 1.0))
            .collect();
        let k = principal_curvatures(&plane, &Vector::<3>::new(0.0, 0.0, 1.0), 1e-3).unwrap();
        assert!(k.iter().all(|k| k.abs() < 1e-9), "{k:?}");
        let line: Vec<(Vector<3>, f64)> = (-4i32..=4)
            .map(|i| (Vector::<3>::new(i as f64 * 1e-3, 0.0, 0.0), 1.0))
            .collect();
        assert!(principal_curvatures(&line, &Vector::<3>::new(0.0, 0.0, 1.0), 1e-3).is_none());
    }
}
