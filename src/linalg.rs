//! The choice of sparse linear solver, shared by every module that assembles a system (the
//! pressure Poisson equation, the implicit thermal step); the solvers themselves are in the
//! `isph-solvers` crate.

use isph_solvers::{Cholesky, LinearSolver, Pcg, Preconditioner};
use serde::{Deserialize, Serialize};

/// Sparse linear solver of a symmetric positive-definite system (the PPE, the implicit thermal step).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum SolverKind {
    /// faer sparse Cholesky.
    #[default]
    Cholesky,
    /// Conjugate gradients, Jacobi preconditioner.
    PcgJacobi,
    /// Conjugate gradients, IC(0) preconditioner.
    PcgIc0,
}

impl SolverKind {
    /// The solver object, with `tolerance` and `max_iterations` for the iterative ones.
    pub fn build(self, tolerance: f64, max_iterations: usize) -> Box<dyn LinearSolver> {
        let pcg = |p| {
            let mut s = Pcg::new(p, tolerance);
            s.max_iterations = max_iterations;
            Box::new(s) as Box<dyn LinearSolver>
        };
        match self {
            SolverKind::Cholesky => Box::new(Cholesky::new()),
            SolverKind::PcgJacobi => pcg(Preconditioner::Jacobi),
            SolverKind::PcgIc0 => pcg(Preconditioner::Ic0),
        }
    }
}
