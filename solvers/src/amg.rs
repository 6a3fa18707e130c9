//! Smoothed-aggregation algebraic multigrid (Vaněk, Mandel & Brezina 1996) as a preconditioner of
//! conjugate gradients: one symmetric V-cycle per application.
//!
//! Set-up, level by level until at most [`COARSEST`] unknowns remain:
//! 1. strength of connection: j is a strong neighbour of i when |a_ij| ≥ θ √(m_i m_j), m_i the
//!    largest off-diagonal magnitude of row i — Vaněk et al.'s (1996, eq. 3.2) symmetric test,
//!    measured against the strongest neighbour instead of the diagonal, so that θ does not
//!    depend on how many neighbours a row has (an SPH Laplacian has 20–80); θ = [`Amg::strength`];
//! 2. aggregates: every root whose strong neighbourhood is still free becomes an aggregate with its
//!    neighbourhood; the remaining nodes join a neighbouring aggregate of that first pass; what is
//!    left forms aggregates of its free neighbourhoods (their §3, steps 1–3). Nodes with no strong
//!    neighbour (identity rows of pinned unknowns) belong to no aggregate: the smoother solves them;
//! 3. tentative prolongator T: the constant vector, normalised, on each aggregate (the null space
//!    of the Laplacian without its boundary rows);
//! 4. smoothed prolongator P = (I − ω D_F⁻¹A_F) T with ω = 4/(3 ρ(D_F⁻¹A_F)) (their eq. 4.4), ρ
//!    estimated by power iteration, on the filtered matrix A_F: the strong entries of A, the weak
//!    ones added to the diagonal so that row sums (and the constant null space) are kept (their
//!    §4); P then has the sparse pattern of the strong graph, not the wide one of A;
//! 5. Galerkin coarse operator A_c = Pᵀ A P.
//!
//! The coarsest system is factorised once by the sparse [`Cholesky`] (also when a level cannot
//! be coarsened further, whatever its size). The cycle smooths with damped Jacobi
//! (ω = 4/(3 ρ_G), ρ_G Gershgorin's bound on ρ(D⁻¹A)), the same sweeps before and after the coarse correction, so the
//! preconditioner is symmetric positive definite as CG needs. Every step is deterministic
//! (row-parallel products, chunked reductions), so results do not depend on the thread count.

use crate::vecops::{dot, spmv, zip_apply};
use crate::{Cholesky, LinearSolver, SolveError};
use rayon::prelude::*;
use sprs::CsMat;

/// Stop coarsening at or below this many unknowns.
pub const COARSEST: usize = 300;

/// Most levels (the finest included).
const MAX_LEVELS: usize = 12;

/// Power iterations of the spectral-radius estimate of D⁻¹A.
const POWER_ITERATIONS: usize = 15;

/// One level of the hierarchy.
struct Level {
    /// The operator on this level.
    a: CsMat<f64>,
    /// 1/a_ii.
    inv_diag: Vec<f64>,
    /// Jacobi damping 4/(3 ρ_G), ρ_G Gershgorin's bound on ρ(D⁻¹A).
    omega: f64,
    /// Prolongator to this level from the next coarser one, and its transpose.
    p: CsMat<f64>,
    pt: CsMat<f64>,
    /// Work vectors: residual and prolongated correction (this level's size), restricted
    /// residual and coarse correction (the next level's size), kept between V-cycles.
    r: Vec<f64>,
    e: Vec<f64>,
    rc: Vec<f64>,
    ec: Vec<f64>,
}

/// A smoothed-aggregation hierarchy of a symmetric positive-definite CSR matrix.
pub struct Amg {
    levels: Vec<Level>,
    /// The coarsest operator and its factorisation (kept by the solver between V-cycles).
    coarse_a: CsMat<f64>,
    coarse: Cholesky,
    /// Strength threshold θ used.
    pub strength: f64,
    /// Jacobi sweeps before and after each coarse correction.
    pub sweeps: usize,
}

impl Amg {
    /// Builds the hierarchy of `a` with strength threshold `strength` and `sweeps` (≥ 1) Jacobi
    /// sweeps.
    pub fn new(a: &CsMat<f64>, strength: f64, sweeps: usize) -> Result<Amg, SolveError> {
        if !a.is_csr() || a.rows() != a.cols() {
            return Err(SolveError::Shape(format!(
                "AMG needs a square CSR matrix (got {} × {})",
                a.rows(),
                a.cols()
            )));
        }
        if sweeps == 0 || !(0.0..1.0).contains(&strength) {
            return Err(SolveError::Shape(format!(
                "AMG needs at least one smoothing sweep and a strength threshold in [0, 1) (got {sweeps}, {strength})"
            )));
        }
        let mut levels = Vec::new();
        let mut current = a.clone();
        loop {
            let n = current.rows();
            let inv_diag = inverse_diagonal(&current)?;
            // The smoother's damping from Gershgorin's bound on ρ(D⁻¹A): one pass, and never
            // above 4/(3ρ), so Jacobi cannot amplify the highest modes.
            let omega = 4.0 / (3.0 * gershgorin(&current, &inv_diag));
            if n <= COARSEST || levels.len() + 1 >= MAX_LEVELS {
                return Amg::finish(levels, current, strength, sweeps);
            }
            let strong = strong_graph(&current, strength);
            let (aggregate, count) = aggregates(&current, &strong);
            if count == 0 || count >= n {
                // Nothing left to coarsen (no strong connections): solve this level directly.
                return Amg::finish(levels, current, strength, sweeps);
            }
            let smoothing = filtered(&current, &strong);
            let smoothing_inv_diag = inverse_diagonal(&smoothing)?;
            let smoothing_omega = 4.0 / (3.0 * spectral_radius(&smoothing, &smoothing_inv_diag));
            let p = smoothed_prolongator(
                &smoothing,
                &smoothing_inv_diag,
                smoothing_omega,
                &aggregate,
                count,
            );
            let pt: CsMat<f64> = p.transpose_view().to_csr();
            let coarse = product(&pt, &product(&current, &p));
            levels.push(Level {
                r: vec![0.0; n],
                e: vec![0.0; n],
                rc: vec![0.0; count],
                ec: vec![0.0; count],
                a: current,
                inv_diag,
                omega,
                p,
                pt,
            });
            current = coarse;
        }
    }

    /// The hierarchy with `coarsest` factorised at its bottom.
    fn finish(
        levels: Vec<Level>,
        coarsest: CsMat<f64>,
        strength: f64,
        sweeps: usize,
    ) -> Result<Amg, SolveError> {
        let mut coarse = Cholesky::new();
        let mut x = vec![0.0; coarsest.rows()];
        coarse.solve(&coarsest, &vec![0.0; coarsest.rows()], &mut x)?;
        Ok(Amg {
            levels,
            coarse_a: coarsest,
            coarse,
            strength,
            sweeps,
        })
    }

    /// Unknowns on each level, finest first (the coarsest included).
    pub fn level_sizes(&self) -> Vec<usize> {
        let mut s: Vec<usize> = self.levels.iter().map(|l| l.a.rows()).collect();
        s.push(self.coarse_a.rows());
        s
    }

    /// Stored nonzeros over all levels divided by those of the finest (operator complexity).
    pub fn operator_complexity(&self) -> f64 {
        let fine = self.levels.first().map_or(1, |l| l.a.nnz()).max(1);
        let total: usize =
            self.levels.iter().map(|l| l.a.nnz()).sum::<usize>() + self.coarse_a.nnz();
        total as f64 / fine as f64
    }

    /// z = M⁻¹ r: one V-cycle from z = 0.
    pub fn apply(&mut self, r: &[f64], z: &mut [f64]) -> Result<(), SolveError> {
        let n = self
            .levels
            .first()
            .map_or(self.coarse_a.rows(), |l| l.a.rows());
        if r.len() != n || z.len() != n {
            return Err(SolveError::Shape(format!(
                "AMG of {n} unknowns applied to vectors of {} and {}",
                r.len(),
                z.len()
            )));
        }
        self.cycle(0, r, z)
    }

    fn cycle(&mut self, k: usize, b: &[f64], x: &mut [f64]) -> Result<(), SolveError> {
        if k == self.levels.len() {
            // The factor of `finish` is reused: the matrix is the same every time.
            self.coarse.solve(&self.coarse_a, b, x)?;
            return Ok(());
        }
        let sweeps = self.sweeps;
        {
            let level = &mut self.levels[k];
            // The first sweep from x = 0 is x = ω D⁻¹ b (no product needed).
            let (omega, inv) = (level.omega, &level.inv_diag);
            x.iter_mut()
                .enumerate()
                .for_each(|(i, xi)| *xi = omega * inv[i] * b[i]);
            for _ in 1..sweeps {
                jacobi(level, b, x);
            }
            // Restricted residual.
            spmv(&level.a, x, &mut level.r);
            zip_apply(&mut level.r, b, |ri, bi| bi - ri);
        }
        // The coarse vectors leave the level while the next one runs (it borrows `self`).
        let mut rc = std::mem::take(&mut self.levels[k].rc);
        let mut ec = std::mem::take(&mut self.levels[k].ec);
        spmv(&self.levels[k].pt, &self.levels[k].r, &mut rc);
        let coarse = self.cycle(k + 1, &rc, &mut ec);
        let level = &mut self.levels[k];
        spmv(&level.p, &ec, &mut level.e);
        level.rc = rc;
        level.ec = ec;
        coarse?;
        zip_apply(x, &level.e, |xi, ei| xi + ei);
        for _ in 0..sweeps {
            jacobi(level, b, x);
        }
        Ok(())
    }
}

/// One damped Jacobi sweep x ← x + ω D⁻¹ (b − A x).
fn jacobi(level: &mut Level, b: &[f64], x: &mut [f64]) {
    spmv(&level.a, x, &mut level.r);
    let omega = level.omega;
    let inv = &level.inv_diag;
    let r = &level.r;
    let update = |(i, xi): (usize, &mut f64)| *xi += omega * inv[i] * (b[i] - r[i]);
    if x.len() < crate::vecops::PARALLEL_MIN {
        x.iter_mut().enumerate().for_each(update);
    } else {
        x.par_iter_mut()
            .enumerate()
            .with_min_len(4096)
            .for_each(update);
    }
}

/// 1/a_ii, an error if a diagonal entry is not positive.
fn inverse_diagonal(a: &CsMat<f64>) -> Result<Vec<f64>, SolveError> {
    let diag: Vec<f64> = (0..a.rows())
        .into_par_iter()
        .with_min_len(1024)
        .map(|i| row_of(a, i).get(i).copied().unwrap_or(0.0))
        .collect();
    // The first offending entry, whatever the thread count.
    if let Some((i, d)) = diag.iter().enumerate().find(|(_, d)| !(**d > 0.0)) {
        return Err(SolveError::NotPositiveDefinite {
            detail: format!("AMG: diagonal entry {i} is {d} (must be > 0)"),
        });
    }
    Ok(diag.iter().map(|d| 1.0 / d).collect())
}

/// Row `i` of the CSR matrix `a` (i < rows).
fn row_of(a: &CsMat<f64>, i: usize) -> sprs::CsVecView<'_, f64> {
    a.outer_view(i).expect("row index within the matrix")
}

/// The CSR matrix with `cols` columns whose rows (sorted by column) are `rows`.
fn csr_from_rows(cols: usize, rows: Vec<Vec<(usize, f64)>>) -> CsMat<f64> {
    let n = rows.len();
    let mut indptr = Vec::with_capacity(n + 1);
    indptr.push(0);
    for r in &rows {
        indptr.push(indptr.last().copied().unwrap_or(0) + r.len());
    }
    let mut indices = Vec::with_capacity(indptr[n]);
    let mut data = Vec::with_capacity(indptr[n]);
    for r in rows {
        for (j, v) in r {
            indices.push(j);
            data.push(v);
        }
    }
    CsMat::new((n, cols), indptr, indices, data)
}

/// The CSR matrix of `rows` × `cols` whose rows (sorted by column) `row` computes, in parallel.
fn csr_by_rows(
    rows: usize,
    cols: usize,
    row: impl Fn(usize) -> Vec<(usize, f64)> + Sync + Send,
) -> CsMat<f64> {
    let built: Vec<Vec<(usize, f64)>> = (0..rows)
        .into_par_iter()
        .with_min_len(256)
        .map(row)
        .collect();
    csr_from_rows(cols, built)
}

/// C = A B for CSR `a` and `b`, rows in parallel, each row accumulated in a dense scratch row of
/// the thread (Gustavson 1978); entries in column order, each summed in the order of A's row, so
/// the product does not depend on the thread count.
fn product(a: &CsMat<f64>, b: &CsMat<f64>) -> CsMat<f64> {
    let cols = b.cols();
    let built: Vec<Vec<(usize, f64)>> = (0..a.rows())
        .into_par_iter()
        .with_min_len(256)
        .map_init(
            || (vec![0.0; cols], vec![false; cols], Vec::new()),
            |(acc, seen, touched), i| {
                for (k, &a_ik) in row_of(a, i).iter() {
                    for (j, &b_kj) in row_of(b, k).iter() {
                        if !seen[j] {
                            seen[j] = true;
                            touched.push(j);
                        }
                        acc[j] += a_ik * b_kj;
                    }
                }
                touched.sort_unstable();
                let out: Vec<(usize, f64)> = touched.iter().map(|&j| (j, acc[j])).collect();
                for &j in touched.iter() {
                    acc[j] = 0.0;
                    seen[j] = false;
                }
                touched.clear();
                out
            },
        )
        .collect();
    csr_from_rows(cols, built)
}

/// Gershgorin's bound max_i Σ_j |a_ij| / a_ii on ρ(D⁻¹A).
fn gershgorin(a: &CsMat<f64>, inv_diag: &[f64]) -> f64 {
    (0..a.rows())
        .into_par_iter()
        .with_min_len(1024)
        .map(|i| row_of(a, i).data().iter().map(|v| v.abs()).sum::<f64>() * inv_diag[i])
        .reduce(|| f64::MIN_POSITIVE, f64::max)
}

/// ρ(D⁻¹A) by power iteration from a fixed start vector, no more than the Gershgorin bound.
fn spectral_radius(a: &CsMat<f64>, inv_diag: &[f64]) -> f64 {
    let n = a.rows();
    let gershgorin = gershgorin(a, inv_diag);
    // A fixed start vector with varied (positive) components.
    let mut v: Vec<f64> = (0..n)
        .map(|i| 1.0 + ((i * 7919) % 13) as f64 / 13.0)
        .collect();
    let mut w = vec![0.0; n];
    let mut estimate = 0.0;
    for _ in 0..POWER_ITERATIONS {
        let norm_v = dot(&v, &v).sqrt();
        if norm_v == 0.0 {
            break;
        }
        v.iter_mut().for_each(|x| *x /= norm_v);
        spmv(a, &v, &mut w);
        zip_apply(&mut w, inv_diag, |wi, di| wi * di);
        estimate = dot(&v, &w).abs().max(dot(&w, &w).sqrt());
        std::mem::swap(&mut v, &mut w);
    }
    // The power iteration approaches ρ from below; a small margin keeps ω on the safe side.
    (1.05 * estimate).min(gershgorin).max(f64::MIN_POSITIVE)
}

/// The strong neighbours of each row (module doc, step 1).
fn strong_graph(a: &CsMat<f64>, theta: f64) -> Vec<Vec<usize>> {
    let n = a.rows();
    let largest: Vec<f64> = (0..n)
        .into_par_iter()
        .with_min_len(1024)
        .map(|i| {
            let row = row_of(a, i);
            row.iter()
                .filter(|&(j, _)| j != i)
                .map(|(_, v)| v.abs())
                .fold(0.0, f64::max)
        })
        .collect();
    (0..n)
        .into_par_iter()
        .with_min_len(1024)
        .map(|i| {
            let row = row_of(a, i);
            row.iter()
                .filter(|&(j, &v)| {
                    j != i && v != 0.0 && v.abs() >= theta * (largest[i] * largest[j]).sqrt()
                })
                .map(|(j, _)| j)
                .collect()
        })
        .collect()
}

/// The filtered matrix A_F of the module doc (step 4): strong entries of `a`, weak ones lumped
/// onto the diagonal.
fn filtered(a: &CsMat<f64>, strong: &[Vec<usize>]) -> CsMat<f64> {
    csr_by_rows(a.rows(), a.cols(), |i| {
        let (mut diag, mut own) = (0.0, 0.0);
        let mut entries: Vec<(usize, f64)> = Vec::with_capacity(strong[i].len() + 1);
        let mut is_strong = strong[i].iter().peekable();
        for (j, &v) in row_of(a, i).iter() {
            while is_strong.peek().is_some_and(|&&s| s < j) {
                is_strong.next();
            }
            if j == i {
                diag += v;
                own += v;
            } else if is_strong.peek() == Some(&&j) {
                entries.push((j, v));
            } else {
                diag += v;
            }
        }
        // Lumping negative weak entries can leave no positive diagonal (a row with positive
        // off-diagonals): keep A's then.
        entries.push((i, if diag > 0.0 { diag } else { own }));
        entries.sort_unstable_by_key(|e| e.0);
        entries
    })
}

/// The aggregate of each node (usize::MAX for nodes with no strong neighbour) and the count.
fn aggregates(a: &CsMat<f64>, strong: &[Vec<usize>]) -> (Vec<usize>, usize) {
    let n = a.rows();
    const FREE: usize = usize::MAX;
    let mut aggregate = vec![FREE; n];
    let mut count = 0;
    // Pass 1: roots whose whole strong neighbourhood is free.
    for i in 0..n {
        if aggregate[i] != FREE || strong[i].is_empty() {
            continue;
        }
        if strong[i].iter().all(|&j| aggregate[j] == FREE) {
            aggregate[i] = count;
            for &j in &strong[i] {
                aggregate[j] = count;
            }
            count += 1;
        }
    }
    // Pass 2: free nodes join the first-pass aggregate they are most strongly connected to.
    let first_pass = aggregate.clone();
    for i in 0..n {
        if aggregate[i] != FREE || strong[i].is_empty() {
            continue;
        }
        let row = row_of(a, i);
        let best = strong[i]
            .iter()
            .filter(|&&j| first_pass[j] != FREE)
            .max_by(|&&j, &&k| {
                let vj = row.get(j).copied().unwrap_or(0.0).abs();
                let vk = row.get(k).copied().unwrap_or(0.0).abs();
                vj.total_cmp(&vk).then(k.cmp(&j))
            });
        if let Some(&j) = best {
            aggregate[i] = first_pass[j];
        }
    }
    // Pass 3: what is left forms aggregates of its free strong neighbourhoods.
    for i in 0..n {
        if aggregate[i] != FREE || strong[i].is_empty() {
            continue;
        }
        aggregate[i] = count;
        for &j in &strong[i] {
            if aggregate[j] == FREE {
                aggregate[j] = count;
            }
        }
        count += 1;
    }
    (aggregate, count)
}

/// P = (I − ω D⁻¹A) T with T the normalised constant on each aggregate (`a` the filtered matrix).
fn smoothed_prolongator(
    a: &CsMat<f64>,
    inv_diag: &[f64],
    omega: f64,
    aggregate: &[usize],
    count: usize,
) -> CsMat<f64> {
    let n = a.rows();
    let mut size = vec![0usize; count];
    for &g in aggregate.iter().filter(|&&g| g != usize::MAX) {
        size[g] += 1;
    }
    let t_value: Vec<f64> = size.iter().map(|&s| 1.0 / (s as f64).sqrt()).collect();
    // Row i of P: T_i − ω/a_ii Σ_j a_ij T_j, T_j nonzero only in column aggregate[j].
    csr_by_rows(n, count, |i| {
        let mut entries: Vec<(usize, f64)> = Vec::new();
        if aggregate[i] != usize::MAX {
            entries.push((aggregate[i], t_value[aggregate[i]]));
        }
        for (j, &v) in row_of(a, i).iter() {
            let g = aggregate[j];
            if g != usize::MAX {
                entries.push((g, -omega * inv_diag[i] * v * t_value[g]));
            }
        }
        crate::merge_row(entries)
    })
}
