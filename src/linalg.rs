//! The choice of sparse linear solver, shared by every module that assembles a system (the
//! pressure Poisson equation, the implicit thermal step); the solvers themselves are in the
//! `isph-solvers` crate; and the assembly step both share, rows of (column, value) → CSR.

use crate::particles::Vector;
pub use isph_solvers::merge_row;
use isph_solvers::{Cholesky, LinearSolver, Pcg, Preconditioner};
use serde::{Deserialize, Serialize};
use sprs::CsMat;

/// Sparse linear solver of a symmetric positive-definite system (the PPE, the implicit thermal step).
#[derive(Debug, Clone, Copy, PartialEq, Eq, Serialize, Deserialize, Default)]
#[serde(rename_all = "kebab-case")]
pub enum SolverKind {
    /// Chosen by the system at each solve ([`AutoSolver`]): the default when a scene names none.
    #[default]
    Auto,
    /// faer sparse Cholesky, factorised sequentially (fastest on few cores).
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
    /// Every fixed solver (not `auto`), in the order of the benchmark tables.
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
            SolverKind::Auto => "auto",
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
            SolverKind::Auto => Box::new(AutoSolver::new(tolerance, max_iterations)),
            SolverKind::Cholesky => Box::new(Cholesky::new()),
            SolverKind::CholeskyParallel => Box::new(Cholesky::parallel()),
            SolverKind::PcgJacobi => pcg(Preconditioner::Jacobi),
            SolverKind::PcgIc0 => pcg(Preconditioner::Ic0),
            SolverKind::PcgAmg => pcg(Preconditioner::Amg),
        }
    }
}

/// The solver `auto` picks per system, from the crossovers `isph bench ppe` measured on this
/// machine (2 cores; still-water tanks, from p = 0 to 1e-8): sequential Cholesky for compact 2-D
/// systems up to [`AutoSolver::DIRECT_MAX`] unknowns (at 10^4 it ties with AMG-PCG, 34 ms each;
/// at 10^5 AMG-PCG takes 0.66 of its time), AMG-PCG above, and AMG-PCG for every system with
/// more than [`AutoSolver::COMPACT_ROW`] non-zeros per row (3-D stencils: a Cholesky factor of
/// 1.6 × 10^4 unknowns already takes 9× AMG-PCG's time with AMD, 3-5× with the nested-dissection
/// order; at 1.2 × 10^5 ninety times with AMD, and the order cuts the factor to 0.27 of that).
pub struct AutoSolver {
    direct: Cholesky,
    iterative: Pcg,
    /// The solver of the last system, for reports.
    last: &'static str,
}

impl AutoSolver {
    /// Most unknowns for which a compact system goes to Cholesky.
    pub const DIRECT_MAX: usize = 30_000;
    /// Most non-zeros per row of a compact (2-D) system; the 3-D PPE has about 70.
    pub const COMPACT_ROW: usize = 40;

    /// AMG-PCG with `tolerance` and `max_iterations` for the systems it takes.
    pub fn new(tolerance: f64, max_iterations: usize) -> Self {
        let mut iterative = Pcg::new(Preconditioner::Amg, tolerance);
        iterative.max_iterations = max_iterations;
        AutoSolver {
            direct: Cholesky::new(),
            iterative,
            last: "none",
        }
    }

    /// True when `a` goes to the direct solver.
    pub fn direct_for(a: &CsMat<f64>) -> bool {
        let n = a.rows();
        n <= Self::DIRECT_MAX && a.nnz() <= Self::COMPACT_ROW * n.max(1)
    }
}

impl LinearSolver for AutoSolver {
    fn solve(
        &mut self,
        a: &CsMat<f64>,
        b: &[f64],
        x: &mut [f64],
    ) -> Result<isph_solvers::SolveStats, isph_solvers::SolveError> {
        if Self::direct_for(a) {
            self.last = "cholesky";
            self.direct.solve(a, b, x)
        } else {
            self.last = "pcg-amg";
            self.iterative.solve(a, b, x)
        }
    }

    fn name(&self) -> String {
        format!("auto({}, {:.0e})", self.last, self.iterative.tolerance)
    }

    fn set_ordering(&mut self, order: Option<Vec<usize>>) {
        self.direct.set_ordering(order);
    }

    fn uses_ordering(&self, a: &CsMat<f64>) -> bool {
        Self::direct_for(a)
    }

    fn analysis_key(&self) -> Option<isph_solvers::AnalysisKey> {
        self.direct.analysis_key()
    }

    fn prime_analysis(&mut self, key: isph_solvers::AnalysisKey) {
        self.direct.prime_analysis(key);
    }
}

/// The square CSR matrix of `rows` (each sorted by column, [`merge_row`]); an empty row becomes an
/// identity row (an unknown pinned to a fixed value).
pub fn csr_from_rows(rows: Vec<Vec<(usize, f64)>>) -> CsMat<f64> {
    let m = rows.len();
    // Sized once: growing two arrays of ~10^5 entries by doubling cost more than filling them.
    let nnz: usize = rows.iter().map(|r| r.len().max(1)).sum();
    let mut indptr = Vec::with_capacity(m + 1);
    let mut indices = Vec::with_capacity(nnz);
    let mut data = Vec::with_capacity(nnz);
    indptr.push(0);
    for (i, entries) in rows.into_iter().enumerate() {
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

/// A nested-dissection elimination order of unknowns at `points` whose matrix couples only points
/// closer than `reach` (George 1973; the geometric form of Miller, Teng, Thurston & Vavasis 1998):
/// the points are split at the median of the box's longest axis, the slab of width `reach` above
/// the median (which every coupling between the two sides crosses) is eliminated last, and the two
/// sides are ordered the same way, down to blocks of [`DISSECTION_LEAF`]. `order[k]` is the unknown
/// eliminated k-th. On the dam break's PPE (5 000 unknowns) faer's symbolic analysis takes 2.3 ms
/// with it against 4.2-6.0 ms with AMD, for 6-20 % more factor entries. Couplings across a
/// periodic boundary are not seen: they cost fill, not correctness.
pub fn nested_dissection<const D: usize>(points: &[Vector<D>], reach: f64) -> Vec<usize> {
    fn split<const D: usize>(ids: &mut [usize], x: &[Vector<D>], reach: f64, out: &mut Vec<usize>) {
        if ids.len() <= DISSECTION_LEAF {
            out.extend_from_slice(ids);
            return;
        }
        let (mut lo, mut hi) = (Vector::<D>::repeat(f64::MAX), Vector::<D>::repeat(f64::MIN));
        for &i in ids.iter() {
            lo = lo.inf(&x[i]);
            hi = hi.sup(&x[i]);
        }
        let axis = (hi - lo).imax();
        let mid = ids.len() / 2;
        ids.select_nth_unstable_by(mid, |&a, &b| x[a][axis].total_cmp(&x[b][axis]));
        let cut = x[ids[mid]][axis];
        let (mut below, mut slab, mut above) = (Vec::new(), Vec::new(), Vec::new());
        for &i in ids.iter() {
            let c = x[i][axis];
            if c < cut {
                below.push(i);
            } else if c < cut + reach {
                slab.push(i);
            } else {
                above.push(i);
            }
        }
        if below.is_empty() || above.is_empty() {
            // No separator narrower than the block: eliminate it as it is.
            out.extend_from_slice(ids);
            return;
        }
        split(&mut below, x, reach, out);
        split(&mut above, x, reach, out);
        out.extend_from_slice(&slab);
    }
    let mut ids: Vec<usize> = (0..points.len()).collect();
    let mut order = Vec::with_capacity(points.len());
    split(&mut ids, points, reach, &mut order);
    order
}

/// Largest block [`nested_dissection`] does not split further.
pub const DISSECTION_LEAF: usize = 64;

#[cfg(test)]
mod tests {
    use super::*;

    /// A banded 1-D Laplacian-like matrix of `n` unknowns with `band` neighbours on each side
    /// (off-diagonals −1, diagonal 2·band + 0.5: strictly diagonally dominant, hence SPD), as CSR.
    fn banded_laplacian(n: usize, band: usize) -> CsMat<f64> {
        let rows = (0..n).map(|i| {
            let mut row = vec![(i, 2.0 * band as f64 + 0.5)];
            for k in 1..=band {
                if i >= k {
                    row.push((i - k, -1.0));
                }
                if i + k < n {
                    row.push((i + k, -1.0));
                }
            }
            merge_row(row)
        });
        csr_from_rows(rows.collect())
    }

    #[test]
    fn nested_dissection_orders_a_particle_lattice_for_little_fill() {
        // 80 x 80 lattice points, each coupled to the points within 2.6 spacings (an SPH support
        // at h = 1.3 dx), diagonally dominant. The order must be a permutation, give the same
        // solution as AMD, and a factor of comparable size: on the dam break's PPE it had 6-20 %
        // more entries than AMD's (no reordering: 3.7 times AMD's).
        let side = 80;
        let reach = 2.6;
        let points: Vec<Vector<2>> = (0..side * side)
            .map(|k| Vector::<2>::new((k % side) as f64, (k / side) as f64))
            .collect();
        let rows = (0..points.len()).map(|i| {
            let mut row = vec![];
            let mut diag = 0.5;
            for (j, q) in points.iter().enumerate() {
                let r = (q - points[i]).norm();
                if j != i && r < reach {
                    row.push((j, -1.0 / r));
                    diag += 1.0 / r;
                }
            }
            row.push((i, diag));
            merge_row(row)
        });
        let a = csr_from_rows(rows.collect());
        let b: Vec<f64> = (0..points.len()).map(|i| ((i % 11) as f64) - 5.0).collect();
        let order = nested_dissection(&points, reach);
        let mut seen = vec![false; points.len()];
        for &i in &order {
            assert!(!seen[i], "unknown {i} twice");
            seen[i] = true;
        }
        assert!(seen.iter().all(|&s| s), "an unknown is missing");
        let solve = |order: Option<Vec<usize>>| {
            let mut s = Cholesky::new();
            s.set_ordering(order);
            let mut x = vec![0.0; b.len()];
            let stats = s.solve(&a, &b, &mut x).expect("solve");
            (x, stats.factor_nnz)
        };
        let (x_amd, nnz_amd) = solve(None);
        let (x_nd, nnz_nd) = solve(Some(order));
        let dx = x_amd
            .iter()
            .zip(&x_nd)
            .map(|(p, q)| (p - q).abs())
            .fold(0.0, f64::max);
        println!("factor entries: AMD {nnz_amd}, nested dissection {nnz_nd}; |dx| {dx:.1e}");
        assert!(dx < 1e-10, "solutions differ by {dx}");
        assert!(
            (nnz_nd as f64) < 1.5 * nnz_amd as f64,
            "nested dissection {nnz_nd} vs AMD {nnz_amd} factor entries"
        );
    }

    #[test]
    fn solver_names_are_the_scene_keys() {
        // `name` is written by hand beside serde's kebab-case names: they must agree.
        for kind in SolverKind::ALL.into_iter().chain([SolverKind::Auto]) {
            let parsed: SolverKind =
                serde_json::from_value(serde_json::Value::String(kind.name().into()))
                    .expect("a scene key");
            assert_eq!(parsed, kind);
        }
    }

    #[test]
    fn auto_takes_cholesky_for_small_compact_systems_and_amg_otherwise() {
        // (unknowns, neighbours each side, expected solver): compact and small, compact and
        // large, small with 3-D-wide rows (60 non-zeros per row).
        for (n, band, expected) in [
            (2_000, 4, "cholesky"),
            (AutoSolver::DIRECT_MAX + 1, 4, "pcg-amg"),
            (2_000, 30, "pcg-amg"),
        ] {
            let a = banded_laplacian(n, band);
            let b: Vec<f64> = (0..n).map(|i| ((i % 7) as f64) - 3.0).collect();
            let mut x = vec![0.0; n];
            let mut solver = SolverKind::Auto.build(1e-10, 1000);
            let stats = solver.solve(&a, &b, &mut x).expect("solve");
            assert!(
                solver.name().starts_with(&format!("auto({expected}")),
                "{n} unknowns, band {band}: {}",
                solver.name()
            );
            assert!(stats.residual < 1e-9, "residual {}", stats.residual);
        }
    }

    #[test]
    fn rows_become_the_matrix_they_describe() {
        // [[2, -1, 0], [0, 1, 0] (pinned), [-1, 0, 3]] with a duplicate (2, 0) entry merged.
        let rows = vec![
            merge_row(vec![(1, -1.0), (0, 2.0)]),
            vec![],
            merge_row(vec![(2, 3.0), (0, -0.5), (0, -0.5)]),
        ];
        let a = csr_from_rows(rows);
        let dense = a.to_dense();
        let expected = [[2.0, -1.0, 0.0], [0.0, 1.0, 0.0], [-1.0, 0.0, 3.0]];
        for i in 0..3 {
            for j in 0..3 {
                assert_eq!(dense[[i, j]], expected[i][j], "entry ({i}, {j})");
            }
        }
    }
}
