//! SPH discrete operators shared by the fluid and thermal modules, all over one neighbour list.
//!
//! Conventions: r_ab = x_a − x_b (minimum image), ∇_a W_ab = r_ab W'(r)/r, V_b = m_b/ρ_b.

use crate::kernel::Kernel;
use crate::neighbours::{Domain, NeighbourList};
use crate::particles::Vector;
use nalgebra::SMatrix;
use rayon::prelude::*;
use std::f64::consts::PI;

/// Everything an operator needs to visit the pairs of one step.
#[derive(Clone, Copy)]
pub struct Pairs<'a, const D: usize> {
    /// Positions.
    pub x: &'a [Vector<D>],
    /// Neighbour list of these positions.
    pub nl: &'a NeighbourList,
    /// Kernel.
    pub kernel: &'a Kernel<D>,
    /// Box (for minimum-image displacements).
    pub domain: &'a Domain<D>,
    /// The kernel terms of chosen rows of `nl` at `x`, evaluated once for the step
    /// ([`PairGeometry::rebuild`] from exactly these `x`, `nl`, `kernel` and `domain`); the visits
    /// of a row it holds read r_ab and r from it, every other visit evaluates its own.
    pub geometry: Option<&'a PairGeometry<D>>,
}

/// The kernel terms of one neighbour entry (a, b).
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct PairTerm<const D: usize> {
    /// r_ab = x_a − x_b (minimum image).
    pub r_ab: Vector<D>,
    /// |r_ab|.
    pub r: f64,
    /// W(r).
    pub w: f64,
    /// W'(r).
    pub dw_dr: f64,
    /// ∇_a W_ab.
    pub grad: Vector<D>,
}

impl<const D: usize> PairTerm<D> {
    /// The terms of displacement `r_ab` under `kernel`.
    #[inline]
    pub fn new(kernel: &Kernel<D>, r_ab: Vector<D>) -> Self {
        let r = r_ab.norm();
        let (w, dw_dr) = kernel.w_and_dw_dr(r);
        PairTerm {
            r_ab,
            r,
            w,
            dw_dr,
            grad: Kernel::grad_of(&r_ab, r, dw_dr),
        }
    }
}

/// The [`PairTerm`]s of the entries of chosen particles of a neighbour list, in the list's order:
/// one pass evaluates the kernel for a step and every operator of that step reads it, instead of
/// each of the fluid's dozen passes evaluating r, W and ∇W again. Only the rows the fluid visits
/// are held (the fluid particles and their neighbours): in a welding scene most particles are
/// grains and solids that the fluid never visits, and a row not held is evaluated where it is
/// visited, to the same values. The buffers are kept between steps.
#[derive(Clone, Debug, Default)]
pub struct PairGeometry<const D: usize> {
    terms: Vec<PairTerm<D>>,
    /// Per particle, where its terms start in `terms`, or [`PairGeometry::NOT_HELD`].
    start: Vec<usize>,
    /// The particles held, in index order, and where each one's terms start.
    rows: Vec<usize>,
    row_start: Vec<usize>,
}

impl<const D: usize> PairGeometry<D> {
    const NOT_HELD: usize = usize::MAX;

    /// Evaluates the terms of the entries of `nl` at positions `x` of every particle for which
    /// `held` is true.
    pub fn rebuild(
        &mut self,
        x: &[Vector<D>],
        nl: &NeighbourList,
        kernel: &Kernel<D>,
        domain: &Domain<D>,
        held: &[bool],
    ) {
        const CHUNK: usize = 4096;
        let n = nl.particles();
        self.start.clear();
        self.start.resize(n, Self::NOT_HELD);
        self.rows.clear();
        self.row_start.clear();
        let mut next = 0;
        for (a, start) in self.start.iter_mut().enumerate() {
            if held[a] {
                *start = next;
                self.rows.push(a);
                self.row_start.push(next);
                next += nl.of(a).len();
            }
        }
        self.row_start.push(next);
        let zero = PairTerm::new(kernel, Vector::<D>::zeros());
        self.terms.resize(next, zero);
        let (rows, row_start) = (&self.rows, &self.row_start);
        self.terms
            .par_chunks_mut(CHUNK)
            .enumerate()
            .for_each(|(c, chunk)| {
                let first = c * CHUNK;
                let mut k = row_start.partition_point(|&o| o <= first) - 1;
                for (i, term) in chunk.iter_mut().enumerate() {
                    let e = first + i;
                    while row_start[k + 1] <= e {
                        k += 1;
                    }
                    let a = rows[k];
                    let b = nl.of(a)[e - row_start[k]] as usize;
                    *term = PairTerm::new(kernel, domain.displacement(&x[a], &x[b]));
                }
            });
    }

    /// The terms of particle `a`'s entries in `nl` (the list it was built from), if held.
    #[inline]
    fn of(&self, nl: &NeighbourList, a: usize) -> Option<&[PairTerm<D>]> {
        debug_assert_eq!(
            self.start.len(),
            nl.particles(),
            "pair cache of another list"
        );
        let start = *self.start.get(a)?;
        (start != Self::NOT_HELD).then(|| &self.terms[start..start + nl.of(a).len()])
    }

    /// Number of entries held.
    pub fn len(&self) -> usize {
        self.terms.len()
    }

    /// True when no entry is held.
    pub fn is_empty(&self) -> bool {
        self.terms.is_empty()
    }
}

impl<const D: usize> Pairs<'_, D> {
    /// Calls `f(b, r_ab, r)` for every neighbour b of a.
    #[inline]
    pub fn for_each(&self, a: usize, mut f: impl FnMut(usize, Vector<D>, f64)) {
        match self.geometry.and_then(|g| g.of(self.nl, a)) {
            Some(terms) => {
                for (&b, t) in self.nl.of(a).iter().zip(terms) {
                    f(b as usize, t.r_ab, t.r);
                }
            }
            None => {
                for &b in self.nl.of(a) {
                    let b = b as usize;
                    let r_ab = self.domain.displacement(&self.x[a], &self.x[b]);
                    f(b, r_ab, r_ab.norm());
                }
            }
        }
    }

    /// Calls `f(b, term)` for every neighbour b of a with the pair's kernel terms: the step's
    /// [`PairGeometry`] when it holds a's row, else evaluated here (the reference the cache is
    /// tested against).
    #[inline]
    pub fn for_each_term(&self, a: usize, mut f: impl FnMut(usize, &PairTerm<D>)) {
        match self.geometry.and_then(|g| g.of(self.nl, a)) {
            Some(terms) => {
                for (&b, t) in self.nl.of(a).iter().zip(terms) {
                    f(b as usize, t);
                }
            }
            None => {
                for &b in self.nl.of(a) {
                    let b = b as usize;
                    let r_ab = self.domain.displacement(&self.x[a], &self.x[b]);
                    f(b, &PairTerm::new(self.kernel, r_ab));
                }
            }
        }
    }

    /// Σ_b m_b W_ab including a itself (Monaghan 1992, eq. 2.7), for every particle.
    pub fn density_sum(&self, mass: &[f64]) -> Vec<f64> {
        (0..self.x.len())
            .into_par_iter()
            .with_min_len(512)
            .map(|a| {
                let mut s = mass[a] * self.kernel.w(0.0);
                self.for_each_term(a, |b, t| s += mass[b] * t.w);
                s
            })
            .collect()
    }
}

/// Kernel sum Σ_b W(|x_b|) dx^D over an ideal square/cubic lattice of spacing `dx` around a site
/// (including the site itself): the value of Σ_b V_b W_ab for an interior particle of the initial
/// lattice. Summation densities are divided by it so that the initial lattice has ρ = ρ0 exactly.
pub fn lattice_kernel_sum<const D: usize>(kernel: &Kernel<D>, dx: f64) -> f64 {
    lattice_sum::<D>(kernel, dx, |k, r| k.w(r)) * dx.powi(D as i32)
}

/// −Σ_b V_b r W'(r) over the ideal lattice: the interior value of ∇·r = −Σ_b V_b r_ab·∇_a W_ab
/// (Lee et al. 2008), D times the lattice factor of the SPH gradient.
pub fn lattice_position_divergence<const D: usize>(kernel: &Kernel<D>, dx: f64) -> f64 {
    -lattice_sum::<D>(kernel, dx, |k, r| r * k.dw_dr(r)) * dx.powi(D as i32)
}

/// Σ_b |∇_a W_ab|² over the ideal lattice (the site itself excluded, where ∇W = 0).
pub fn lattice_gradient_square_sum<const D: usize>(kernel: &Kernel<D>, dx: f64) -> f64 {
    lattice_sum::<D>(kernel, dx, |k, r| k.dw_dr(r).powi(2))
}

/// The largest eigenvalue of D⁻¹J on the ideal lattice, with J the Jacobian of the predicted
/// density with respect to the pressure when the pressure force has the symmetric form, and D its
/// diagonal. A pressure wave e^{ik·x} changes the predicted density by Δt² m²/ρ0² |g(k)|² per unit
/// pressure, with g(k) = Σ_b sin(k·r_b) ∇W(r_b), and the diagonal is Δt² m²/ρ0² Σ_b |∇W(r_b)|²
/// (Ihmsen et al. 2014, eq. 9 for a_ii), so the bound is max_k |g(k)|² / Σ_b |∇W(r_b)|² over the
/// Brillouin zone. A relaxed Jacobi iteration on that system converges only if ω times this bound
/// is below 2 (Saad 2003, §4.2.1): about 2.6 in 2-D and 4.2 in 3-D for the Wendland C2 kernel at
/// h = 1.3 Δx, 2.8 for the cubic spline at h = Δx in 3-D.
pub fn lattice_jacobi_bound<const D: usize>(kernel: &Kernel<D>, dx: f64) -> f64 {
    let sites: Vec<(Vector<D>, Vector<D>)> = lattice_offsets(kernel, dx)
        .filter_map(|r| {
            let len = r.norm();
            (len > 0.0 && len < kernel.support()).then(|| (r, r * (kernel.dw_dr(len) / len)))
        })
        .collect();
    let diagonal: f64 = sites.iter().map(|(_, g)| g.norm_squared()).sum();
    let ratio = |k: &Vector<D>| {
        let mut g = Vector::<D>::zeros();
        for (r, grad) in &sites {
            g += grad * k.dot(r).sin();
        }
        g.norm_squared() / diagonal
    };
    // |g(k)|² is even in each component of k (the lattice's reflections), so k ∈ [0, π/Δx]^D:
    // a grid search, then three rounds of a finer grid around the best point.
    let (mut best_k, mut best) = (Vector::<D>::zeros(), 0.0);
    let (mut centre, mut step, mut points) = (Vector::<D>::zeros(), PI / dx / 32.0, 33usize);
    for round in 0..4 {
        let first = if round == 0 { 0.0 } else { -4.0 };
        for m in 0..points.pow(D as u32) {
            let digits = grid_digits::<D>(m, points);
            let k = centre + Vector::<D>::from_fn(|d, _| (first + digits[d] as f64) * step);
            let value = ratio(&k);
            if value > best {
                (best, best_k) = (value, k);
            }
        }
        (centre, step, points) = (best_k, step / 4.0, 9);
    }
    best
}

fn lattice_sum<const D: usize>(
    kernel: &Kernel<D>,
    dx: f64,
    f: impl Fn(&Kernel<D>, f64) -> f64,
) -> f64 {
    lattice_offsets(kernel, dx)
        .map(|r| f(kernel, r.iter().fold(0.0, |d2, c| d2 + c * c).sqrt()))
        .fold(0.0, |s, v| s + v)
}

/// The offsets x_b − x_a of the ideal lattice's sites in the cube of half-width support + Δx
/// around a site, the site itself included.
fn lattice_offsets<const D: usize>(kernel: &Kernel<D>, dx: f64) -> impl Iterator<Item = Vector<D>> {
    let n = (kernel.support() / dx).ceil() as usize + 1;
    let side = 2 * n + 1;
    (0..side.pow(D as u32)).map(move |m| {
        let digits = grid_digits::<D>(m, side);
        Vector::<D>::from_fn(|d, _| (digits[d] as f64 - n as f64) * dx)
    })
}

/// The D digits of `m` in base `base`, least significant first: point m of a base^D grid.
fn grid_digits<const D: usize>(m: usize, base: usize) -> [usize; D] {
    let mut rest = m;
    std::array::from_fn(|_| {
        let digit = rest % base;
        rest /= base;
        digit
    })
}

/// Σ_b V_b r² (−F_ab) / D over the ideal lattice, with F_ab the Brookshaw factor
/// r W'/(r² + η²): the factor by which the Brookshaw Laplacian of |x|² misses its exact value 2D.
pub fn lattice_laplacian_moment<const D: usize>(kernel: &Kernel<D>, dx: f64) -> f64 {
    -lattice_sum::<D>(kernel, dx, |k, r| r * r * k.laplacian_factor(r)) * dx.powi(D as i32)
        / D as f64
}

/// The moment L_a = Σ_b V_b (x_b − x_a) ⊗ ∇_a W_ab over the neighbours b for which `volume(b)` gives
/// a volume (Bonet & Lok 1999, eq. 46); I for a lattice interior, and its inverse transpose
/// corrects the kernel gradient ([`gradient_correction`]).
pub fn gradient_moment<const D: usize>(
    pairs: &Pairs<D>,
    a: usize,
    volume: impl Fn(usize) -> Option<f64>,
) -> SMatrix<f64, D, D> {
    let mut l = SMatrix::<f64, D, D>::zeros();
    pairs.for_each_term(a, |b, t| {
        if let Some(v) = volume(b) {
            l += (-t.r_ab) * t.grad.transpose() * v;
        }
    });
    l
}

/// Kernel-gradient correction (Bonet & Lok 1999, eq. 46): per particle the matrix C_a = L_a⁻ᵀ with
/// L_a = Σ_b V_b (x_b − x_a) ⊗ ∇_a W_ab over the neighbours for which `include(b)` holds. The
/// corrected gradient ∇̃_a W_ab = C_a ∇_a W_ab makes Σ_b V_b (φ_b − φ_a) ∇̃_a W_ab exact for linear φ,
/// also where the support is cut by a free surface. Where L_a is close to singular (fewer than a
/// handful of neighbours, or all on one side) C_a falls back to I / `fallback`. Only the particles
/// for which `wanted(a)` holds are corrected; the others get I / `fallback` without a visit.
pub fn gradient_correction<const D: usize>(
    pairs: &Pairs<D>,
    volume: &[f64],
    wanted: impl Fn(usize) -> bool + Sync,
    include: impl Fn(usize) -> bool + Sync,
    fallback: f64,
) -> Vec<SMatrix<f64, D, D>> {
    (0..pairs.x.len())
        .into_par_iter()
        .with_min_len(512)
        .map(|a| {
            if !wanted(a) {
                return SMatrix::<f64, D, D>::identity() / fallback;
            }
            let l = gradient_moment(pairs, a, |b| include(b).then(|| volume[b]));
            // Accept the inverse when no entry exceeds 2.5× the lattice value 1/fallback (a half
            // support, as at a flat free surface, needs about 2×); a larger one
            // means L is near singular and the inverse would amplify noise.
            match l.transpose().try_inverse() {
                Some(inv) if inv.amax() < 2.5 / fallback => inv,
                _ => SMatrix::<f64, D, D>::identity() / fallback,
            }
        })
        .collect()
}
