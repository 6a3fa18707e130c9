//! The choice of sparse linear solver, shared by every module that assembles a system (the
//! pressure Poisson equation, the implicit thermal step); the solvers themselves are in the
//! `isph-solvers` crate; and the assembly step both share, rows of (column, value) → CSR.

use crate::particles::Vector;
use isph_solvers::merge_row_in_place;
use isph_solvers::{Cholesky, LinearSolver, Pcg, Preconditioner};
use rayon::prelude::*;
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

    /// The fixed solver called `name` (as [`SolverKind::name`] writes it).
    pub fn from_name(name: &str) -> Option<Self> {
        Self::ALL.into_iter().find(|k| k.name() == name)
    }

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
/// Before either: a system whose Jacobi-scaled Gershgorin radius is at most
/// [`AutoSolver::JACOBI_RADIUS`] ([`scaled_gershgorin_radius`]: an implicit thermal step whose
/// heat capacity outweighs its conduction, such as grains at the DEM's step) goes to Jacobi-PCG,
/// whose iterations that radius bounds whatever the size and the fill (the 3-D flux bed of
/// `cases/saw_flux_melting_reduced.toml` on its plate: 17 ms of solves a step against Cholesky's
/// 381 ms, `--set thermal.solver=cholesky`, medians of 100 steps).
pub struct AutoSolver {
    direct: Cholesky,
    iterative: Pcg,
    /// Jacobi-PCG for the strongly diagonally dominant systems.
    jacobi: Pcg,
    /// The solver of the last system, for reports.
    last: &'static str,
}

impl AutoSolver {
    /// Most unknowns for which a compact system goes to Cholesky.
    pub const DIRECT_MAX: usize = 30_000;
    /// Most non-zeros per row of a compact (2-D) system; the 3-D PPE has about 70.
    pub const COMPACT_ROW: usize = 40;
    /// Largest Jacobi-scaled Gershgorin radius r sent to Jacobi-PCG: the scaled matrix's condition
    /// number is then at most κ = (1 + r)/(1 − r) = 9, so CG needs at most
    /// ln(2/ε) / ln((√κ + 1)/(√κ − 1)) = 35 iterations to ε = 1e-10 in the energy norm (Saad 2003,
    /// §6.11.3) — the cost of a few AMG V-cycles with their set-up, and no factor.
    pub const JACOBI_RADIUS: f64 = 0.8;

    /// AMG-PCG with `tolerance` and `max_iterations` for the systems it takes.
    pub fn new(tolerance: f64, max_iterations: usize) -> Self {
        let mut iterative = Pcg::new(Preconditioner::Amg, tolerance);
        iterative.max_iterations = max_iterations;
        let mut jacobi = Pcg::new(Preconditioner::Jacobi, tolerance);
        jacobi.max_iterations = max_iterations;
        AutoSolver {
            direct: Cholesky::new(),
            iterative,
            jacobi,
            last: "none",
        }
    }

    /// True when `a` goes to Jacobi-PCG. Stops at the first row over the limit, so a PPE (whose
    /// interior rows have radius 1) costs little more than reading its diagonal, twice a step
    /// (`uses_ordering`, then `solve`).
    pub fn jacobi_for(a: &CsMat<f64>) -> bool {
        scaled_row_radii(a).is_some_and(|mut rows| rows.all(|r| r <= Self::JACOBI_RADIUS))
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
        if Self::jacobi_for(a) {
            self.last = "pcg-jacobi";
            self.jacobi.solve(a, b, x)
        } else if Self::direct_for(a) {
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
        !Self::jacobi_for(a) && Self::direct_for(a)
    }

    fn analysis_key(&self) -> Option<isph_solvers::AnalysisKey> {
        self.direct.analysis_key()
    }

    fn prime_analysis(&mut self, key: isph_solvers::AnalysisKey) {
        self.direct.prime_analysis(key);
    }
}

/// The largest Gershgorin radius of the Jacobi-scaled matrix D^{-1/2} A D^{-1/2}, max_i Σ_{j≠i}
/// |a_ij| / √(a_ii a_jj): its eigenvalues lie in [1 − r, 1 + r] (Gershgorin 1931), so for r < 1
/// its condition number is at most (1 + r)/(1 − r). None when a diagonal entry is not positive.
pub fn scaled_gershgorin_radius(a: &CsMat<f64>) -> Option<f64> {
    scaled_row_radii(a).map(|rows| rows.fold(0.0, f64::max))
}

/// Per row i, Σ_{j≠i} |a_ij| / √(a_ii a_jj), evaluated as the iterator is read; None when a
/// diagonal entry is not positive.
fn scaled_row_radii(a: &CsMat<f64>) -> Option<impl Iterator<Item = f64> + '_> {
    let mut inverse_root = Vec::with_capacity(a.rows());
    for (i, row) in a.outer_iterator().enumerate() {
        let d = row.get(i).copied().unwrap_or(0.0);
        if !(d > 0.0) {
            return None;
        }
        inverse_root.push(1.0 / d.sqrt());
    }
    Some(a.outer_iterator().enumerate().map(move |(i, row)| {
        row.iter()
            .filter(|&(j, _)| j != i)
            .map(|(j, v)| v.abs() * inverse_root[i] * inverse_root[j])
            .sum::<f64>()
    }))
}

/// Rows per parallel task of a [`CsrAssembly`].
const ASSEMBLY_CHUNK: usize = 256;

/// Reusable storage for assembling a square CSR matrix row by row, in parallel: each chunk's
/// scratch rows and the matrix arrays are kept between assemblies (a finished matrix is handed
/// back with [`CsrAssembly::recycle`]), so an assembly every step allocates nothing once grown and
/// writes into pages already mapped. Building the 3-D tank's PPE (1.2 M entries) from freshly
/// allocated rows took 10-17 ms of a 40-45 ms assembly, most of it in page faults.
#[derive(Default)]
pub struct CsrAssembly {
    chunks: Vec<RowChunk>,
    indptr: Vec<usize>,
    indices: Vec<usize>,
    data: Vec<f64>,
}

/// The rows of one parallel task, back to back.
#[derive(Default)]
struct RowChunk {
    entries: Vec<(usize, f64)>,
    /// End of each row in `entries`.
    ends: Vec<usize>,
    /// The value each row's closure returned.
    values: Vec<f64>,
}

/// The raw CSR arrays of an assembled square matrix and one value per row (its right-hand side).
pub struct AssembledRows {
    /// Start of each row in `indices` and `data`, and their length last.
    pub indptr: Vec<usize>,
    /// Column of each entry, ascending within a row.
    pub indices: Vec<usize>,
    /// Value of each entry.
    pub data: Vec<f64>,
    /// The value each row's closure returned.
    pub values: Vec<f64>,
}

impl CsrAssembly {
    /// The m × m matrix whose row i is what `row(i, entries)` pushes onto `entries` (in any order;
    /// entries of one column are added up, [`merge_row_in_place`]), with the value it returns. A
    /// row with no entry becomes an identity row (an unknown pinned to a fixed value). `entries`
    /// already holds the chunk's earlier rows: the closure may only push.
    pub fn rows<F>(&mut self, m: usize, row: F) -> AssembledRows
    where
        F: Fn(usize, &mut Vec<(usize, f64)>) -> f64 + Sync,
    {
        let n_chunks = m.div_ceil(ASSEMBLY_CHUNK);
        if self.chunks.len() < n_chunks {
            self.chunks.resize_with(n_chunks, RowChunk::default);
        }
        self.chunks[..n_chunks]
            .par_iter_mut()
            .enumerate()
            .for_each(|(c, chunk)| {
                chunk.entries.clear();
                chunk.ends.clear();
                chunk.values.clear();
                for i in c * ASSEMBLY_CHUNK..((c + 1) * ASSEMBLY_CHUNK).min(m) {
                    let start = chunk.entries.len();
                    let value = row(i, &mut chunk.entries);
                    let kept = merge_row_in_place(&mut chunk.entries[start..]);
                    chunk.entries.truncate(start + kept);
                    if kept == 0 {
                        chunk.entries.push((i, 1.0));
                    }
                    chunk.ends.push(chunk.entries.len());
                    chunk.values.push(value);
                }
            });
        let chunks = &self.chunks[..n_chunks];
        let nnz: usize = chunks.iter().map(|c| c.entries.len()).sum();
        let mut indptr = std::mem::take(&mut self.indptr);
        let mut indices = std::mem::take(&mut self.indices);
        let mut data = std::mem::take(&mut self.data);
        indptr.clear();
        indices.clear();
        data.clear();
        indptr.reserve(m + 1);
        indices.reserve(nnz);
        data.reserve(nnz);
        let mut values = Vec::with_capacity(m);
        indptr.push(0);
        for chunk in chunks {
            let base = indices.len();
            indptr.extend(chunk.ends.iter().map(|e| base + e));
            indices.extend(chunk.entries.iter().map(|e| e.0));
            data.extend(chunk.entries.iter().map(|e| e.1));
            values.extend_from_slice(&chunk.values);
        }
        AssembledRows {
            indptr,
            indices,
            data,
            values,
        }
    }

    /// Keeps a matrix's arrays for the next assembly.
    pub fn recycle(&mut self, a: CsMat<f64>) {
        let (indptr, indices, data) = a.into_raw_storage();
        self.indptr = indptr;
        self.indices = indices;
        self.data = data;
    }
}

impl AssembledRows {
    /// The matrix and the rows' values.
    pub fn into_matrix(self) -> (CsMat<f64>, Vec<f64>) {
        let m = self.values.len();
        let a = CsMat::new((m, m), self.indptr, self.indices, self.data);
        (a, self.values)
    }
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
        let rows = CsrAssembly::default().rows(n, |i, row| {
            row.push((i, 2.0 * band as f64 + 0.5));
            for k in 1..=band {
                if i >= k {
                    row.push((i - k, -1.0));
                }
                if i + k < n {
                    row.push((i + k, -1.0));
                }
            }
            0.0
        });
        rows.into_matrix().0
    }

    #[test]
    fn every_solver_is_found_by_its_name_and_nothing_else() {
        for kind in SolverKind::ALL {
            assert_eq!(SolverKind::from_name(kind.name()), Some(kind));
        }
        // `auto` is not a fixed solver, and names are exact.
        for name in ["auto", "Cholesky", "pcg", ""] {
            assert_eq!(SolverKind::from_name(name), None, "{name}");
        }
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
        let rows = CsrAssembly::default().rows(points.len(), |i, row| {
            let mut diag = 0.5;
            for (j, q) in points.iter().enumerate() {
                let r = (q - points[i]).norm();
                if j != i && r < reach {
                    row.push((j, -1.0 / r));
                    diag += 1.0 / r;
                }
            }
            row.push((i, diag));
            0.0
        });
        let a = rows.into_matrix().0;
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
    fn auto_takes_jacobi_for_dominant_systems_cholesky_for_small_compact_ones_and_amg_otherwise() {
        // (unknowns, neighbours each side, expected solver): compact and small, compact and
        // large, small with 3-D-wide rows (60 non-zeros per row).
        // The last two: an implicit heat step's matrix whose mass term outweighs its
        // conduction (scaled Gershgorin radius 60/160.5 = 0.37) goes to Jacobi-PCG at any size.
        for (n, band, mass, expected) in [
            (2_000, 4, 0.0, "cholesky"),
            (AutoSolver::DIRECT_MAX + 1, 4, 0.0, "pcg-amg"),
            (2_000, 30, 0.0, "pcg-amg"),
            (2_000, 30, 100.0, "pcg-jacobi"),
            (AutoSolver::DIRECT_MAX + 1, 30, 100.0, "pcg-jacobi"),
        ] {
            let mut a = banded_laplacian(n, band);
            for i in 0..n {
                if let Some(d) = a.get_mut(i, i) {
                    *d += mass;
                }
            }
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
    fn gershgorin_radius_bounds_the_scaled_spectrum() {
        // Against the eigenvalues of the dense scaled matrix (nalgebra's symmetric eigensolver):
        // they lie in [1 − r, 1 + r], and the 2 × 2 [[4, 2c], [2c, 1]] (scaled [[1, c], [c, 1]],
        // eigenvalues 1 ± c) attains the bound.
        let dense_spectrum = |a: &CsMat<f64>| {
            let n = a.rows();
            let d: Vec<f64> = (0..n).map(|i| *a.get(i, i).expect("diagonal")).collect();
            let m = nalgebra::DMatrix::from_fn(n, n, |i, j| {
                a.get(i, j).copied().unwrap_or(0.0) / (d[i] * d[j]).sqrt()
            });
            let e = nalgebra::SymmetricEigen::new(m).eigenvalues;
            (e.min(), e.max())
        };
        let c = 0.3;
        let two = CsrAssembly::default()
            .rows(2, |i, row| {
                row.extend([(i, if i == 0 { 4.0 } else { 1.0 }), (1 - i, 2.0 * c)]);
                0.0
            })
            .into_matrix()
            .0;
        let r = scaled_gershgorin_radius(&two).expect("positive diagonal");
        let (lo, hi) = dense_spectrum(&two);
        assert!(
            (r - c).abs() < 1e-14
                && (lo - (1.0 - c)).abs() < 1e-12
                && (hi - (1.0 + c)).abs() < 1e-12
        );
        for (band, mass) in [(3, 0.0), (3, 2.0), (8, 0.5)] {
            let mut a = banded_laplacian(200, band);
            for i in 0..200 {
                *a.get_mut(i, i).expect("diagonal") += mass * (1.0 + (i % 5) as f64);
            }
            let r = scaled_gershgorin_radius(&a).expect("positive diagonal");
            let (lo, hi) = dense_spectrum(&a);
            assert!(
                lo >= 1.0 - r - 1e-12 && hi <= 1.0 + r + 1e-12,
                "band {band}: r {r}, spectrum [{lo}, {hi}]"
            );
        }
        let mut singular = banded_laplacian(10, 2);
        *singular.get_mut(3, 3).expect("diagonal") = 0.0;
        assert_eq!(scaled_gershgorin_radius(&singular), None);
    }

    #[test]
    fn rows_become_the_matrix_they_describe_and_storage_is_reused() {
        // Rows of three kinds: [2, -1] out of order, none (an identity row), and [-1, 3] with a
        // duplicate (i - 2) entry added up; 600 rows span three parallel chunks.
        let m = 600;
        let row = |i: usize, row: &mut Vec<(usize, f64)>| -> f64 {
            match i % 3 {
                0 => row.extend([(i + 1, -1.0), (i, 2.0)]),
                1 => {}
                _ => row.extend([(i, 3.0), (i - 2, -0.5), (i - 2, -0.5)]),
            }
            i as f64
        };
        let mut assembly = CsrAssembly::default();
        let mut first_indices = std::ptr::null();
        for round in 0..2 {
            let (a, values) = assembly.rows(m, row).into_matrix();
            let dense = a.to_dense();
            for i in 0..m {
                assert_eq!(values[i], i as f64, "value of row {i}");
                for j in 0..m {
                    let expected = match (i % 3, j as isize - i as isize) {
                        (0, 0) => 2.0,
                        (0, 1) => -1.0,
                        (1, 0) => 1.0,
                        (2, 0) => 3.0,
                        (2, -2) => -1.0,
                        _ => 0.0,
                    };
                    assert_eq!(dense[[i, j]], expected, "round {round}, entry ({i}, {j})");
                }
            }
            if round == 0 {
                first_indices = a.indices().as_ptr();
            } else {
                assert_eq!(a.indices().as_ptr(), first_indices, "storage not reused");
            }
            assembly.recycle(a);
        }
    }
}
