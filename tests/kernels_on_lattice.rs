//! Kernel consistency on a regular lattice with h = 1.3 dx, for interior particles (the whole
//! support inside the lattice): zeroth moment Σ_b V_b W_ab = 1 and first moment of the gradient
//! Σ_b V_b (x_b − x_a) ⊗ ∇_a W_ab = I (with the isph convention ∇_a W_ab = r_ab W'/r, r_ab = x_a − x_b;
//! written with x_a − x_b this is the −I of the issue).

use isph::kernel::{Kernel, KernelKind};
use isph::neighbours::{Domain, NeighbourList};
use nalgebra::{SMatrix, SVector};

fn moments<const D: usize>(kind: KernelKind, h_over_dx: f64) -> (f64, f64) {
    let dx = 0.1;
    let side = 16usize;
    let k = Kernel::<D>::new(kind, h_over_dx * dx);
    let mut x = Vec::new();
    for m in 0..side.pow(D as u32) {
        let mut r = m;
        let mut p = SVector::<f64, D>::zeros();
        for c in 0..D {
            p[c] = ((r % side) as f64 + 0.5) * dx;
            r /= side;
        }
        x.push(p);
    }
    let dom = Domain {
        min: SVector::<f64, D>::zeros(),
        max: SVector::<f64, D>::from_element(side as f64 * dx),
        periodic: [false; D],
    };
    let nl = NeighbourList::build(&x, k.support(), &dom);
    let vol = dx.powi(D as i32);
    let (mut err0, mut err1) = (0.0f64, 0.0f64);
    for a in 0..x.len() {
        let interior =
            (0..D).all(|c| x[a][c] > k.support() && x[a][c] < side as f64 * dx - k.support());
        if !interior {
            continue;
        }
        let mut s0 = vol * k.w(0.0);
        let mut s1 = SMatrix::<f64, D, D>::zeros();
        for &b in nl.of(a) {
            let r_ab = x[a] - x[b as usize];
            let r = r_ab.norm();
            s0 += vol * k.w(r);
            s1 += (-r_ab) * k.grad(&r_ab, r).transpose() * vol;
        }
        err0 = err0.max((s0 - 1.0).abs());
        err1 = err1.max((s1 - SMatrix::<f64, D, D>::identity()).abs().max());
    }
    (err0, err1)
}

#[test]
fn lattice_moments_reach_stated_errors() {
    // Errors reached (printed by this test): a lattice sum of a compactly supported C² kernel is a
    // quadrature whose error depends on h/dx; at h = 1.3 dx these are the known magnitudes for
    // Wendland C2 and the cubic spline. Tolerances sit a factor ~2 above the measured values, so a
    // broken normalisation, support or gradient (errors of order 1) cannot pass.
    for (kind, tol0, tol1) in [
        (KernelKind::WendlandC2, 0.015, 0.04),
        (KernelKind::CubicSpline, 5e-3, 0.015),
    ] {
        let (e0_2, e1_2) = moments::<2>(kind, 1.3);
        let (e0_3, e1_3) = moments::<3>(kind, 1.3);
        println!(
            "{kind:?}: 2-D |ΣVW−1| = {e0_2:.3e}, |ΣV r⊗∇W − I| = {e1_2:.3e}; 3-D {e0_3:.3e}, {e1_3:.3e}"
        );
        assert!(
            e0_2 < tol0 && e0_3 < tol0,
            "{kind:?} zeroth moment {e0_2:e} {e0_3:e}"
        );
        assert!(
            e1_2 < tol1 && e1_3 < tol1,
            "{kind:?} gradient moment {e1_2:e} {e1_3:e}"
        );
    }
}

#[test]
fn lattice_error_falls_with_wider_support() {
    // The lattice-sum error is a discretisation error: it must shrink as h/dx grows. Measured for
    // Wendland C2: at h = 2 dx every moment error is below 0.12 of its value at 1.3 dx.
    let coarse = [
        moments::<2>(KernelKind::WendlandC2, 1.3),
        moments::<3>(KernelKind::WendlandC2, 1.3),
    ];
    let wide = [
        moments::<2>(KernelKind::WendlandC2, 2.0),
        moments::<3>(KernelKind::WendlandC2, 2.0),
    ];
    println!(
        "Wendland C2 at h = 2 dx: 2-D {:?}; 3-D {:?}",
        wide[0], wide[1]
    );
    for (c, w) in coarse.iter().zip(&wide) {
        assert!(w.0 < 0.15 * c.0 && w.1 < 0.15 * c.1, "{w:?} vs {c:?}");
    }
}

/// The largest eigenvalue of D⁻¹J on a periodic lattice of `side`^D sites, by power iteration on
/// the pair sums themselves: J p = −δρ, the change of summation density when every particle moves
/// by a = −Σ_b (p_a + p_b) ∇_a W_ab (the symmetric pressure force, unit mass, density and Δt), and
/// D = Σ_b |∇_a W_ab|², its diagonal on the lattice.
fn periodic_jacobi_eigenvalue<const D: usize>(kind: KernelKind, side: usize) -> f64 {
    let dx = 0.1;
    let k = Kernel::<D>::new(kind, 1.3 * dx);
    let x: Vec<SVector<f64, D>> = (0..side.pow(D as u32))
        .map(|m| {
            let (mut r, mut p) = (m, SVector::<f64, D>::zeros());
            for c in 0..D {
                p[c] = ((r % side) as f64 + 0.5) * dx;
                r /= side;
            }
            p
        })
        .collect();
    let dom = Domain {
        min: SVector::<f64, D>::zeros(),
        max: SVector::<f64, D>::from_element(side as f64 * dx),
        periodic: [true; D],
    };
    let nl = NeighbourList::build(&x, k.support(), &dom);
    let grad = |a: usize, b: usize| {
        let r_ab = dom.displacement(&x[a], &x[b]);
        k.grad(&r_ab, r_ab.norm())
    };
    let n = x.len();
    let diagonal: f64 = nl
        .of(0)
        .iter()
        .map(|&b| grad(0, b as usize).norm_squared())
        .sum();
    let apply = |p: &[f64]| -> Vec<f64> {
        let accel: Vec<SVector<f64, D>> = (0..n)
            .map(|a| {
                nl.of(a)
                    .iter()
                    .map(|&b| -grad(a, b as usize) * (p[a] + p[b as usize]))
                    .sum()
            })
            .collect();
        (0..n)
            .map(|a| {
                let drho: f64 = nl
                    .of(a)
                    .iter()
                    .map(|&b| grad(a, b as usize).dot(&(accel[a] - accel[b as usize])))
                    .sum();
                -drho / diagonal
            })
            .collect()
    };
    // A start with every wave in it; J is symmetric here, so the Rayleigh quotient converges.
    let mut p: Vec<f64> = (0..n).map(|a| ((a * 7919) % 101) as f64 - 50.0).collect();
    let mut lambda = 0.0;
    for _ in 0..200 {
        let q = apply(&p);
        let pp: f64 = p.iter().map(|v| v * v).sum();
        lambda = p.iter().zip(&q).map(|(a, b)| a * b).sum::<f64>() / pp;
        let norm = q.iter().map(|v| v * v).sum::<f64>().sqrt();
        p = q.iter().map(|v| v / norm).collect();
    }
    lambda
}

#[test]
fn jacobi_bound_is_the_lattice_spectrum() {
    // The homogenising loop's relaxation is scaled by 2/λ with λ from the Fourier formula
    // (operators::lattice_jacobi_bound); a periodic lattice, brute force, must find the same top
    // eigenvalue. Its wave numbers are multiples of 2π/(side Δx), so it may sit a little below the
    // supremum over the Brillouin zone (at most 3 % at these sizes), never above it.
    for kind in [KernelKind::WendlandC2, KernelKind::CubicSpline] {
        let bound_2 = isph::operators::lattice_jacobi_bound(&Kernel::<2>::new(kind, 0.13), 0.1);
        let bound_3 = isph::operators::lattice_jacobi_bound(&Kernel::<3>::new(kind, 0.13), 0.1);
        let brute_2 = periodic_jacobi_eigenvalue::<2>(kind, 32);
        let brute_3 = periodic_jacobi_eigenvalue::<3>(kind, 16);
        println!(
            "{kind:?}: 2-D bound {bound_2:.4}, lattice {brute_2:.4}; 3-D {bound_3:.4}, {brute_3:.4}"
        );
        for (bound, brute) in [(bound_2, brute_2), (bound_3, brute_3)] {
            assert!(
                brute <= bound * (1.0 + 1e-9) && brute >= 0.97 * bound,
                "{brute} vs {bound}"
            );
        }
    }
    // The case that made the bound necessary: Wendland C2 in 3-D exceeds 4, so IISPH's ω = 0.5
    // (ω λ < 2 needed) diverges there.
    let wendland_3 =
        isph::operators::lattice_jacobi_bound(&Kernel::<3>::new(KernelKind::WendlandC2, 0.13), 0.1);
    assert!(wendland_3 > 4.0, "{wendland_3}");
}
