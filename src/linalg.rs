//! The choice of sparse linear solver, shared by every module that assembles a system (the
//! pressure Poisson equation, the implicit thermal step); the solvers themselves are in the
//! `isph-solvers` crate; and the assembly step both share, rows of (column, value) → CSR.

use isph_solvers::{Cholesky, LinearSolver, Pcg, Preconditioner};
use serde::{Deserialize, Serialize};
use sprs::CsMat;

/// Sparse linear solver of a symmetric positive-definite system (the PPE, the implicit thermal step).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum SolverKind {
    /// faer sparse Cholesky, factorised sequentially (fastest on few cores).
    #[default]
    Cholesky,
    /// faer sparse Cholesky with faer's parallel factorisation (for many cores).
    CholeskyParallel,
    /// Conjugate gradients, Jacobi preconditioner.
    PcgJacobi,
    /// Conjugate gradients, IC(0) preconditioner.
    PcgIc0,
    /// Conjugate gradients, one smoothed-aggregation AMG V-cycle as preconditioner: iterations
    /// nearly independent of the size (large 2-D and 3-D systems).
    PcgAmg,
}

impl SolverKind {
    /// Every solver, in the order of the benchmark tables.
    pub const ALL: [SolverKind; 5] = [
        SolverKind::Cholesky,
        SolverKind::CholeskyParallel,
        SolverKind::PcgJacobi,
        SolverKind::PcgIc0,
        SolverKind::PcgAmg,
    ];

    /// The name a scene and the command line use (`cholesky`, `pcg-amg`, …).
    pub fn name(self) -> &'static str {
        match self {
            SolverKind::Cholesky => "cholesky",
            SolverKind::CholeskyParallel => "cholesky-parallel",
            SolverKind::PcgJacobi => "pcg-jacobi",
            SolverKind::PcgIc0 => "pcg-ic0",
            SolverKind::PcgAmg => "pcg-amg",
        }
    }

    /// The solver object, with `tolerance` and `max_iterations` for the iterative ones.
    pub fn build(self, tolerance: f64, max_iterations: usize) -> Box<dyn LinearSolver> {
        let pcg = |p| {
            let mut s = Pcg::new(p, tolerance);
            s.max_iterations = max_iterations;
            Box::new(s) as Box<dyn LinearSolver>
        };
        match self {
            SolverKind::Cholesky => Box::new(Cholesky::new()),
            SolverKind::CholeskyParallel => Box::new(Cholesky::parallel()),
            SolverKind::PcgJacobi => pcg(Preconditioner::Jacobi),
            SolverKind::PcgIc0 => pcg(Preconditioner::Ic0),
            SolverKind::PcgAmg => pcg(Preconditioner::Amg),
        }
    }
}

/// Sorts a row's entries by column and adds up entries of the same column (a pair and a mirror
/// ghost of the same particle).
pub fn merge_row(mut entries: Vec<(usize, f64)>) -> Vec<(usize, f64)> {
    entries.sort_unstable_by_key(|e| e.0);
    let mut merged: Vec<(usize, f64)> = Vec::with_capacity(entries.len());
    for (j, v) in entries {
        match merged.last_mut() {
            Some(last) if last.0 == j => last.1 += v,
            _ => merged.push((j, v)),
        }
    }
    merged
}

/// The square CSR matrix of `rows` (each sorted by column, [`merge_row`]); an empty row becomes an
/// identity row (an unknown pinned to a fixed value).
pub fn csr_from_rows(rows: impl ExactSizeIterator<Item = Vec<(usize, f64)>>) -> CsMat<f64> {
    let m = rows.len();
    let mut indptr = Vec::with_capacity(m + 1);
    let mut indices = Vec::new();
    let mut data = Vec::new();
    indptr.push(0);
    for (i, entries) in rows.enumerate() {
        if entries.is_empty() {
            indices.push(i);
            data.push(1.0);
        }
        for (j, v) in entries {
            indices.push(j);
            data.push(v);
        }
        indptr.push(indices.len());
    }
    CsMat::new((m, m), indptr, indices, data)
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn rows_become_the_matrix_they_describe() {
        // [[2, -1, 0], [0, 1, 0] (pinned), [-1, 0, 3]] with a duplicate (2, 0) entry merged.
        let rows = vec![
            merge_row(vec![(1, -1.0), (0, 2.0)]),
            vec![],
            merge_row(vec![(2, 3.0), (0, -0.5), (0, -0.5)]),
        ];
        let a = csr_from_rows(rows.into_iter());
        let dense = a.to_dense();
        let expected = [[2.0, -1.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 3.0]];
        for i in 0..3 {
            for j in 0..3 {
                assert_eq!(dense[[i, j]], expected[i][j], "entry ({i}, {j})");
            }
        }
    }
}
