//! Preconditioned conjugate gradients (Hestenes & Stiefel 1952; Saad 2003, Alg. 9.1).

use crate::amg::Amg;
use crate::ic0::Ic0;
use crate::vecops::{dot, norm, spmv, zip_apply};
use crate::{LinearSolver, SolveError, SolveStats, check_input, relative_residual};
use sprs::CsMat;
use std::time::Instant;

/// Preconditioner of [`Pcg`].
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Preconditioner {
    /// Inverse diagonal.
    Jacobi,
    /// Incomplete Cholesky with zero fill.
    Ic0,
    /// One smoothed-aggregation AMG V-cycle ([`Amg`]).
    Amg,
}

/// Strength threshold θ of the AMG preconditioner ([`Amg`]): chosen on the PPE matrices of
/// `isph bench ppe --export` (2-D and 3-D tanks of 10^4 unknowns): θ = 0.1–0.3 give the same
/// hierarchy and 10–14 iterations to 1e-8; 0.5 coarsens half as fast for one iteration less.
pub const AMG_STRENGTH: f64 = 0.25;

/// Jacobi sweeps before and after each coarse correction of the AMG V-cycle: two sweeps take
/// 12–13 iterations to 1e-8 on the `isph bench ppe --export` matrices, one sweep 16–18, for about
/// the same time at 10^5 unknowns (2-D 0.27 vs 0.33 s, 3-D 1.17 vs 1.12 s, set-up included).
pub const AMG_SWEEPS: usize = 2;

/// Conjugate gradients with a preconditioner, a relative tolerance ‖r‖ ≤ tol ‖b‖ and an iteration cap.
#[derive(Debug, Clone)]
pub struct Pcg {
    /// Preconditioner.
    pub preconditioner: Preconditioner,
    /// Relative residual tolerance.
    pub tolerance: f64,
    /// Iteration cap.
    pub max_iterations: usize,
    /// Start from the `x` passed in (the previous solution) instead of zero.
    pub warm_start: bool,
}

impl Pcg {
    /// PCG with the given preconditioner and tolerance, a cap of 10 000 iterations, warm start on.
    pub fn new(preconditioner: Preconditioner, tolerance: f64) -> Self {
        Pcg {
            preconditioner,
            tolerance,
            max_iterations: 10_000,
            warm_start: true,
        }
    }
}

enum Built {
    Jacobi(Vec<f64>),
    Ic0(Ic0),
    Amg(Box<Amg>),
}

impl Built {
    fn apply(&mut self, r: &[f64], z: &mut [f64]) -> Result<(), SolveError> {
        match self {
            Built::Jacobi(inv) => {
                z.copy_from_slice(r);
                zip_apply(z, inv, |zi, di| zi * di);
            }
            Built::Ic0(f) => f.apply(r, z),
            Built::Amg(m) => m.apply(r, z)?,
        }
        Ok(())
    }
}

impl LinearSolver for Pcg {
    fn name(&self) -> String {
        let p = match self.preconditioner {
            Preconditioner::Jacobi => "jacobi",
            Preconditioner::Ic0 => "ic0",
            Preconditioner::Amg => "amg",
        };
        format!("pcg-{p}({:.0e})", self.tolerance)
    }

    fn solve(
        &mut self,
        a: &CsMat<f64>,
        b: &[f64],
        x: &mut [f64],
    ) -> Result<SolveStats, SolveError> {
        let mut stats = check_input(a, b, x, self.warm_start)?;
        let n = b.len();
        // The residual of the start first: a warm start that already meets the tolerance (still
        // water, a frozen thermal field) needs no preconditioner set-up at all — so the set-up's
        // checks (positive diagonal, IC(0) and AMG breakdowns) run only when iterations are needed.
        let nb = norm(b);
        if nb == 0.0 {
            x.iter_mut().for_each(|v| *v = 0.0);
            return Ok(stats);
        }
        let mut r = vec![0.0; n];
        if self.warm_start {
            spmv(a, x, &mut r);
            zip_apply(&mut r, b, |ri, bi| bi - ri);
        } else {
            x.iter_mut().for_each(|v| *v = 0.0);
            r.copy_from_slice(b);
        }
        let target = self.tolerance * nb;
        let mut rnorm = norm(&r);
        if rnorm <= target {
            stats.residual = rnorm / nb;
            return Ok(stats);
        }
        let t0 = Instant::now();
        let mut pre = match self.preconditioner {
            Preconditioner::Jacobi => {
                let mut inv = vec![0.0; n];
                for (i, row) in a.outer_iterator().enumerate() {
                    let d = row.get(i).copied().unwrap_or(0.0);
                    if !(d > 0.0) {
                        return Err(SolveError::NotPositiveDefinite {
                            detail: format!("diagonal entry {i} is {d} (must be > 0)"),
                        });
                    }
                    inv[i] = 1.0 / d;
                }
                Built::Jacobi(inv)
            }
            Preconditioner::Ic0 => {
                let f = Ic0::new(a)?;
                stats.factor_nnz = f.nnz();
                Built::Ic0(f)
            }
            Preconditioner::Amg => Built::Amg(Box::new(Amg::new(a, AMG_STRENGTH, AMG_SWEEPS)?)),
        };
        stats.setup_s = t0.elapsed().as_secs_f64();
        let t1 = Instant::now();
        let mut z = vec![0.0; n];
        let mut p = vec![0.0; n];
        let mut ap = vec![0.0; n];
        pre.apply(&r, &mut z)?;
        p.copy_from_slice(&z);
        let mut rz = dot(&r, &z);
        let mut it = 0;
        while rnorm > target {
            if it >= self.max_iterations {
                return Err(SolveError::NoConvergence {
                    iterations: it,
                    residual: rnorm / nb,
                    tolerance: self.tolerance,
                });
            }
            spmv(a, &p, &mut ap);
            let pap = dot(&p, &ap);
            if !(pap > 0.0) {
                return Err(SolveError::NotPositiveDefinite {
                    detail: format!("pᵀAp = {pap:e} at iteration {it}"),
                });
            }
            let alpha = rz / pap;
            zip_apply(x, &p, |xi, pi| xi + alpha * pi);
            zip_apply(&mut r, &ap, |ri, api| ri - alpha * api);
            rnorm = norm(&r);
            pre.apply(&r, &mut z)?;
            let rz_new = dot(&r, &z);
            let beta = rz_new / rz;
            rz = rz_new;
            zip_apply(&mut p, &z, |pi, zi| zi + beta * pi);
            it += 1;
        }
        stats.iterations = it;
        stats.solve_s = t1.elapsed().as_secs_f64();
        stats.residual = relative_residual(a, b, x);
        Ok(stats)
    }
}
