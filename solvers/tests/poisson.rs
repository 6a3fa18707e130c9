//! Manufactured Poisson problems in 2-D and 3-D: the standard (2d+1)-point Laplacian on the unit
//! square/cube with Dirichlet walls is exact for u = Π x_k(1 − x_k) (quadratic in each variable, so
//! the second differences have no truncation error). The discrete solution therefore equals u at the
//! nodes up to solver error, which is what these tests measure.

#![allow(clippy::needless_range_loop)]

use isph_solvers::{Cholesky, LinearSolver, Pcg, Preconditioner, SolveError};
use sprs::{CsMat, TriMat};

/// −Δ_h on an m^dim interior grid (h = 1/(m+1)), and the rhs for u = Π x(1−x): −Δu = 2 Σ_k Π_{j≠k}.
fn poisson(dim: usize, m: usize) -> (CsMat<f64>, Vec<f64>, Vec<f64>) {
    let h = 1.0 / (m + 1) as f64;
    let n = m.pow(dim as u32);
    let mut tri = TriMat::with_capacity((n, n), (2 * dim + 1) * n);
    let mut b = vec![0.0; n];
    let mut u = vec![0.0; n];
    for i in 0..n {
        let mut idx = vec![0usize; dim];
        let mut r = i;
        for c in idx.iter_mut() {
            *c = r % m;
            r /= m;
        }
        let xs: Vec<f64> = idx.iter().map(|&c| (c + 1) as f64 * h).collect();
        let q: Vec<f64> = xs.iter().map(|x| x * (1.0 - x)).collect();
        u[i] = q.iter().product();
        b[i] = (0..dim)
            .map(|k| 2.0 * (0..dim).filter(|&j| j != k).map(|j| q[j]).product::<f64>())
            .sum();
        tri.add_triplet(i, i, 2.0 * dim as f64 / (h * h));
        let mut stride = 1;
        for k in 0..dim {
            if idx[k] > 0 {
                tri.add_triplet(i, i - stride, -1.0 / (h * h));
            }
            if idx[k] + 1 < m {
                tri.add_triplet(i, i + stride, -1.0 / (h * h));
            }
            stride *= m;
        }
    }
    (tri.to_csr(), b, u)
}

fn max_diff(a: &[f64], b: &[f64]) -> f64 {
    a.iter()
        .zip(b)
        .map(|(x, y)| (x - y).abs())
        .fold(0.0, f64::max)
}

#[test]
fn all_solvers_reproduce_the_manufactured_solution() {
    for (dim, m) in [(2, 60), (3, 18)] {
        let (a, b, u) = poisson(dim, m);
        let mut direct = vec![0.0; b.len()];
        let s = Cholesky::new().solve(&a, &b, &mut direct).unwrap();
        // Direct solve: only round-off, κ ≈ 1e3 here, so 1e-12 of max|u| (= 4^-dim).
        assert!(
            max_diff(&direct, &u) < 1e-12,
            "{dim}-D Cholesky error {}",
            max_diff(&direct, &u)
        );
        assert!(s.residual < 1e-12, "{dim}-D residual {}", s.residual);
        assert!(
            s.factor_nnz > a.nnz() / 2,
            "{dim}-D factor nnz {}",
            s.factor_nnz
        );
        for pre in [
            Preconditioner::Jacobi,
            Preconditioner::Ic0,
            Preconditioner::Amg,
        ] {
            let tol = 1e-10;
            let mut x = vec![0.0; b.len()];
            let st = Pcg::new(pre, tol).solve(&a, &b, &mut x).unwrap();
            // ‖x − x*‖ ≤ κ · tol · ‖x*‖ in the worst case; κ(A) ≈ 4 m²/π² ≈ 1.5e3 → 1e-6 relative bound,
            // the observed error is far smaller.
            let err = max_diff(&x, &direct);
            assert!(
                err < 1e-6 * 0.25f64.powi(dim as i32),
                "{dim}-D {pre:?}: {err:e}"
            );
            assert!(
                st.residual <= 1.01 * tol,
                "{dim}-D {pre:?}: residual {}",
                st.residual
            );
            assert!(st.iterations > 1);
        }
    }
}

#[test]
fn ic0_needs_fewer_iterations_than_jacobi() {
    // IC(0) roughly halves the iteration count on the 5-point Laplacian (Meijerink & van der Vorst 1977).
    let (a, b, _) = poisson(2, 80);
    let it = |p| {
        let mut x = vec![0.0; b.len()];
        Pcg::new(p, 1e-10).solve(&a, &b, &mut x).unwrap().iterations
    };
    let (j, ic) = (it(Preconditioner::Jacobi), it(Preconditioner::Ic0));
    assert!((ic as f64) < 0.7 * j as f64, "IC0 {ic} vs Jacobi {j}");
}

#[test]
fn warm_start_from_the_solution_takes_no_iterations() {
    let (a, b, _) = poisson(2, 30);
    let mut x = vec![0.0; b.len()];
    Cholesky::new().solve(&a, &b, &mut x).unwrap();
    let st = Pcg::new(Preconditioner::Jacobi, 1e-8)
        .solve(&a, &b, &mut x)
        .unwrap();
    assert_eq!(st.iterations, 0);
    let mut cold = Pcg::new(Preconditioner::Jacobi, 1e-8);
    cold.warm_start = false;
    assert!(cold.solve(&a, &b, &mut x).unwrap().iterations > 10);
}

#[test]
fn symbolic_analysis_is_reused_only_for_the_same_pattern() {
    let (a, b, _) = poisson(2, 20);
    let mut chol = Cholesky::new();
    let mut x = vec![0.0; b.len()];
    assert!(!chol.solve(&a, &b, &mut x).unwrap().reused_symbolic);
    let scaled = a.map(|v| 2.0 * v);
    let st = chol.solve(&scaled, &b, &mut x).unwrap();
    assert!(st.reused_symbolic);
    let (a2, b2, _) = poisson(2, 21);
    let mut x2 = vec![0.0; b2.len()];
    assert!(!chol.solve(&a2, &b2, &mut x2).unwrap().reused_symbolic);
    // After reuse the answer is still the solution of the scaled system.
    let mut x3 = vec![0.0; b.len()];
    chol.solve(&scaled, &b, &mut x3).unwrap();
    let mut x4 = vec![0.0; b.len()];
    Cholesky::new().solve(&scaled, &b, &mut x4).unwrap();
    assert!(max_diff(&x3, &x4) < 1e-14);
}

#[test]
fn a_primed_solver_analyses_as_the_one_whose_key_it_got() {
    // A run restarted from a checkpoint has a fresh solver; primed with the analysis key of the
    // interrupted run's solver, it must give that solver's bits for a system of the cached
    // pattern, although the caller now hands in another order.
    let (a, b, _) = poisson(2, 20);
    let n = b.len();
    let forward: Vec<usize> = (0..n).collect();
    let backward: Vec<usize> = (0..n).rev().collect();
    let mut used = Cholesky::new();
    used.set_ordering(Some(forward.clone()));
    let mut x = vec![0.0; n];
    used.solve(&a, &b, &mut x).unwrap();
    let key = used.analysis_key().expect("an analysis is cached");
    assert_eq!(key.order.as_deref(), Some(forward.as_slice()));
    // The next system repeats the pattern: the old analysis is reused whatever the new order.
    let scaled = a.map(|v| 3.0 * v);
    used.set_ordering(Some(backward.clone()));
    let mut x_used = vec![0.0; n];
    assert!(
        used.solve(&scaled, &b, &mut x_used)
            .unwrap()
            .reused_symbolic
    );
    let bits = |fresh: &mut Cholesky| {
        fresh.set_ordering(Some(backward.clone()));
        let mut x = vec![0.0; n];
        fresh.solve(&scaled, &b, &mut x).unwrap();
        x
    };
    let mut primed = Cholesky::new();
    primed.prime_analysis(key);
    let x_primed = bits(&mut primed);
    let same = |p: &[f64]| {
        p.iter()
            .zip(&x_used)
            .all(|(p, q)| p.to_bits() == q.to_bits())
    };
    assert!(same(&x_primed), "the primed solver's bits differ");
    // Without the key the fresh solver analyses with the new order: other round-off.
    let x_fresh = bits(&mut Cholesky::new());
    assert!(
        !same(&x_fresh),
        "the orders gave the same bits: the test sees nothing"
    );
    assert!(max_diff(&x_fresh, &x_used) < 1e-12);
}

fn solvers() -> Vec<Box<dyn LinearSolver>> {
    vec![
        Box::new(Cholesky::new()),
        Box::new(Pcg::new(Preconditioner::Jacobi, 1e-8)),
        Box::new(Pcg::new(Preconditioner::Ic0, 1e-8)),
        Box::new(Pcg::new(Preconditioner::Amg, 1e-8)),
    ]
}

#[test]
fn not_positive_definite_is_an_error() {
    let (a, b, _) = poisson(2, 10);
    let neg = a.map(|v| -v);
    for mut s in solvers() {
        let mut x = vec![0.0; b.len()];
        let e = s.solve(&neg, &b, &mut x).unwrap_err();
        assert!(
            matches!(e, SolveError::NotPositiveDefinite { .. }),
            "{}: {e}",
            s.name()
        );
    }
    // Indefinite but with a positive diagonal: [[1, 2], [2, 1]] has eigenvalues 3 and −1.
    let mut t = TriMat::new((2, 2));
    t.add_triplet(0, 0, 1.0);
    t.add_triplet(0, 1, 2.0);
    t.add_triplet(1, 0, 2.0);
    t.add_triplet(1, 1, 1.0);
    let ind: CsMat<f64> = t.to_csr();
    for mut s in solvers() {
        let mut x = vec![0.0; 2];
        let e = s.solve(&ind, &[1.0, -1.0], &mut x).unwrap_err();
        assert!(
            matches!(e, SolveError::NotPositiveDefinite { .. }),
            "{}: {e}",
            s.name()
        );
    }
}

#[test]
fn non_finite_input_is_an_error() {
    let (a, b, _) = poisson(2, 10);
    let mut bad_b = b.clone();
    bad_b[7] = f64::NAN;
    let bad_a = a.map(|v| if *v > 400.0 { f64::INFINITY } else { *v });
    for mut s in solvers() {
        let mut x = vec![0.0; b.len()];
        let e = s.solve(&a, &bad_b, &mut x).unwrap_err();
        assert!(
            matches!(
                e,
                SolveError::NonFinite {
                    what: "rhs",
                    index: 7,
                    ..
                }
            ),
            "{}: {e}",
            s.name()
        );
        let e = s.solve(&bad_a, &b, &mut x).unwrap_err();
        assert!(
            matches!(e, SolveError::NonFinite { what: "matrix", .. }),
            "{}: {e}",
            s.name()
        );
    }
}

#[test]
fn iteration_cap_reports_the_residual_reached() {
    let (a, b, _) = poisson(2, 50);
    let mut pcg = Pcg::new(Preconditioner::Jacobi, 1e-12);
    pcg.max_iterations = 5;
    let mut x = vec![0.0; b.len()];
    match pcg.solve(&a, &b, &mut x) {
        Err(SolveError::NoConvergence {
            iterations,
            residual,
            tolerance,
        }) => {
            assert_eq!(iterations, 5);
            assert!(
                residual > 1e-12 && residual.is_finite() && tolerance == 1e-12,
                "{residual}"
            );
        }
        other => panic!("expected NoConvergence, got {other:?}"),
    }
}

#[test]
fn size_mismatch_is_an_error() {
    let (a, b, _) = poisson(2, 5);
    for mut s in solvers() {
        let mut x = vec![0.0; b.len() + 1];
        assert!(matches!(s.solve(&a, &b, &mut x), Err(SolveError::Shape(_))));
    }
}

#[test]
fn results_do_not_depend_on_the_thread_count() {
    // 150² = 22,500 unknowns: above the length where the kernels go parallel.
    let (a, b, _) = poisson(2, 150);
    let run = |threads| {
        let pool = rayon::ThreadPoolBuilder::new()
            .num_threads(threads)
            .build()
            .unwrap();
        pool.install(|| {
            [Preconditioner::Jacobi, Preconditioner::Amg].map(|p| {
                let mut x = vec![0.0; b.len()];
                Pcg::new(p, 1e-10).solve(&a, &b, &mut x).unwrap();
                x
            })
        })
    };
    assert_eq!(run(1), run(2));
}

/// Smoothed-aggregation AMG-PCG: the manufactured solution to the tolerance's accuracy, and an
/// iteration count that hardly grows when the grid is refined (the point of multigrid: IC(0)'s
/// count doubles with each halving of h). Bound from the aim: ≤ 1.5× the count of a grid
/// with 16× fewer unknowns in 2-D (8× in 3-D).
#[test]
fn amg_iterations_hardly_grow_under_refinement() {
    for (dim, coarse, fine) in [(2, 64, 256), (3, 16, 32)] {
        let mut counts = Vec::new();
        for m in [coarse, fine] {
            let (a, b, u) = poisson(dim, m);
            let mut x = vec![0.0; b.len()];
            let mut solver = Pcg::new(Preconditioner::Amg, 1e-10);
            solver.warm_start = false;
            let s = solver.solve(&a, &b, &mut x).unwrap();
            let scale = 0.25f64.powi(dim as i32);
            assert!(
                max_diff(&x, &u) < 1e-7 * scale,
                "{dim}-D m = {m}: error {} after {} iterations",
                max_diff(&x, &u),
                s.iterations
            );
            let mut ic0 = vec![0.0; b.len()];
            let mut solver = Pcg::new(Preconditioner::Ic0, 1e-10);
            solver.warm_start = false;
            let t = solver.solve(&a, &b, &mut ic0).unwrap();
            println!(
                "{dim}-D {} unknowns: AMG {} iterations, IC(0) {}",
                b.len(),
                s.iterations,
                t.iterations
            );
            counts.push(s.iterations);
        }
        assert!(
            counts[1] as f64 <= 1.5 * counts[0] as f64,
            "{dim}-D: {} iterations on the fine grid against {} on the coarse one",
            counts[1],
            counts[0]
        );
    }
}
