//! Cell-linked-list neighbour search, parallel with rayon.
//!
//! Built once per step and shared by every physics module. The list holds, for each particle, all
//! other particles closer than the search radius (strictly), in a CSR layout; a [`VerletList`]
//! derives it from candidates with a skin. Periodic axes are
//! handled by minimum-image distances: [`Domain::displacement`] gives the vector every module must use.

use crate::particles::Vector;
use rayon::prelude::*;

/// The simulation box and which of its axes are periodic.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Domain<const D: usize> {
    /// Lower corner [m].
    pub min: Vector<D>,
    /// Upper corner [m].
    pub max: Vector<D>,
    /// Periodic flag per axis.
    pub periodic: [bool; D],
}

impl<const D: usize> Domain<D> {
    /// Box lengths.
    pub fn lengths(&self) -> Vector<D> {
        self.max - self.min
    }

    /// `x_a − x_b`, taken as the nearest periodic image on periodic axes.
    #[inline]
    pub fn displacement(&self, xa: &Vector<D>, xb: &Vector<D>) -> Vector<D> {
        let mut d = xa - xb;
        for k in 0..D {
            if self.periodic[k] {
                let l = self.max[k] - self.min[k];
                d[k] -= l * (d[k] / l).round();
            }
        }
        d
    }

    /// Maps a position back into the box along periodic axes (identity on the others).
    #[inline]
    pub fn wrap(&self, x: &mut Vector<D>) {
        for k in 0..D {
            if self.periodic[k] {
                let l = self.max[k] - self.min[k];
                let mut y = x[k] - self.min[k];
                y -= l * (y / l).floor();
                if y >= l {
                    y -= l;
                }
                x[k] = self.min[k] + y;
            }
        }
    }

    /// True if `x` lies inside the box (periodic axes always count as inside).
    pub fn contains(&self, x: &Vector<D>) -> bool {
        (0..D).all(|k| self.periodic[k] || (x[k] >= self.min[k] && x[k] <= self.max[k]))
    }
}

/// Neighbours of every particle in compressed-row form.
#[derive(Debug, Clone, Default)]
pub struct NeighbourList {
    offsets: Vec<usize>,
    indices: Vec<u32>,
    radius: f64,
}

impl NeighbourList {
    /// Neighbours of particle `a` (excluding `a` itself).
    #[inline]
    pub fn of(&self, a: usize) -> &[u32] {
        &self.indices[self.offsets[a]..self.offsets[a + 1]]
    }

    /// The entries of particle `a` in the list's flat order (what [`NeighbourList::of`] slices).
    #[inline]
    pub fn range(&self, a: usize) -> std::ops::Range<usize> {
        self.offsets[a]..self.offsets[a + 1]
    }

    /// The particle whose neighbours entry `e` belongs to.
    pub fn owner(&self, e: usize) -> usize {
        self.offsets.partition_point(|&o| o <= e).saturating_sub(1)
    }

    /// Every entry's neighbour, in the list's flat order.
    pub fn indices(&self) -> &[u32] {
        &self.indices
    }

    /// Number of particles the list was built for.
    pub fn particles(&self) -> usize {
        self.offsets.len().saturating_sub(1)
    }

    /// Total number of directed neighbour entries (each pair counted twice).
    pub fn entries(&self) -> usize {
        self.indices.len()
    }

    /// Search radius the list was built with.
    pub fn radius(&self) -> f64 {
        self.radius
    }

    /// Builds the list for positions `x`: every pair with |x_a − x_b| < `radius` (minimum image on
    /// periodic axes). Periodic axes must be at least three radii long (the scene validation checks).
    /// Each particle's neighbours are in the order of the cells they are in, a function of the
    /// positions and the radius alone.
    pub fn build<const D: usize>(x: &[Vector<D>], radius: f64, domain: &Domain<D>) -> Self {
        Self::build_rows(x, radius, domain, false)
    }

    /// The same list with each particle's neighbours in increasing index order, whatever the
    /// cells (the order of [`NeighbourList::brute_force`], entry by entry); the sort adds about
    /// half the cost of a build.
    pub fn build_in_index_order<const D: usize>(
        x: &[Vector<D>],
        radius: f64,
        domain: &Domain<D>,
    ) -> Self {
        Self::build_rows(x, radius, domain, true)
    }

    fn build_rows<const D: usize>(
        x: &[Vector<D>],
        radius: f64,
        domain: &Domain<D>,
        index_order: bool,
    ) -> Self {
        let grid = CellGrid::new(x, radius, domain);
        let r2 = radius * radius;
        let stencil = grid.stencil();
        Self::from_rows(x.len(), radius, |a, row| {
            let before = row.len();
            let mut cells = [0usize; 27];
            let count = grid.neighbour_cells(grid.coords[a], &stencil, &mut cells);
            let xa = x[a];
            for &cell in &cells[..count] {
                let range = grid.starts[cell]..grid.starts[cell + 1];
                let ids = &grid.sorted[range.clone()];
                let xs = &grid.sorted_x[range];
                for (&b, xb) in ids.iter().zip(xs) {
                    if domain.displacement(&xa, xb).norm_squared() < r2 && b as usize != a {
                        row.push(b);
                    }
                }
            }
            if index_order {
                // The stable sort merges the cells' runs, each already in index order.
                row[before..].sort();
            }
        })
    }

    /// The entries of this list closer than `radius` at positions `x`, in this list's order: the
    /// exact list of `x` when this one holds every pair that can be that close (a Verlet list,
    /// [`VerletList`]).
    pub fn within<const D: usize>(&self, x: &[Vector<D>], radius: f64, domain: &Domain<D>) -> Self {
        let r2 = radius * radius;
        Self::from_rows(self.particles(), radius, |a, row| {
            let xa = x[a];
            row.extend(
                self.of(a)
                    .iter()
                    .filter(|&&b| domain.displacement(&xa, &x[b as usize]).norm_squared() < r2),
            );
        })
    }

    /// The same list by testing every pair: O(N²), for tests and benchmark baselines.
    pub fn brute_force<const D: usize>(x: &[Vector<D>], radius: f64, domain: &Domain<D>) -> Self {
        let r2 = radius * radius;
        Self::from_rows(x.len(), radius, |a, row| {
            row.extend(
                (0..x.len())
                    .filter(|&b| b != a && domain.displacement(&x[a], &x[b]).norm_squared() < r2)
                    .map(|b| b as u32),
            );
        })
    }

    /// The list of `n` particles whose neighbours `row(a, out)` appends to `out` (after the rows
    /// before it, which it must leave alone), rows built in parallel chunks and gathered into one
    /// CSR.
    fn from_rows(n: usize, radius: f64, row: impl Fn(usize, &mut Vec<u32>) + Sync) -> Self {
        const CHUNK: usize = 1024;
        let parts: Vec<(Vec<usize>, Vec<u32>)> = (0..n.div_ceil(CHUNK))
            .into_par_iter()
            .map(|c| {
                let lo = c * CHUNK;
                let hi = (lo + CHUNK).min(n);
                let mut counts = Vec::with_capacity(hi - lo);
                let mut idx = Vec::with_capacity((hi - lo) * 24);
                for a in lo..hi {
                    let before = idx.len();
                    row(a, &mut idx);
                    counts.push(idx.len() - before);
                }
                (counts, idx)
            })
            .collect();
        let mut offsets = Vec::with_capacity(n + 1);
        offsets.push(0usize);
        for (counts, _) in &parts {
            for &k in counts {
                let last = *offsets.last().unwrap_or(&0);
                offsets.push(last + k);
            }
        }
        let mut indices = vec![0u32; *offsets.last().unwrap_or(&0)];
        let mut rest: &mut [u32] = &mut indices;
        let mut slices = Vec::with_capacity(parts.len());
        for (_, idx) in &parts {
            let (head, tail) = rest.split_at_mut(idx.len());
            slices.push(head);
            rest = tail;
        }
        slices
            .into_par_iter()
            .zip(parts.par_iter())
            .for_each(|(dst, (_, src))| dst.copy_from_slice(src));
        NeighbourList {
            offsets,
            indices,
            radius,
        }
    }
}

/// A Verlet list (Verlet 1967, the neighbour list with a skin): the pairs closer than the radius
/// plus a skin at the positions of its last build, from which each step's exact list is filtered
/// ([`NeighbourList::within`]) while no particle has moved more than half the skin since: a pair
/// now closer than r was then closer than r + 2 · skin/2. The candidates are kept in index order,
/// so the filtered list is the same entry by entry whenever they were built and whatever the
/// skin; a zero skin builds the list anew at every step in cell order, which sums each particle's
/// pairs in another order (results differ at round-off).
#[derive(Debug, Clone, Default)]
pub struct VerletList<const D: usize> {
    candidates: NeighbourList,
    built_from: Vec<Vector<D>>,
    radius: f64,
    skin: f64,
    rebuilds: u64,
}

impl<const D: usize> VerletList<D> {
    /// The exact list of positions `x` within `radius`, from candidates within
    /// `radius · (1 + skin_fraction)` rebuilt when a particle has moved beyond half the skin, when
    /// the particle count, the radius or the skin changed, or at the first call. A zero skin builds
    /// the exact list directly.
    pub fn exact(
        &mut self,
        x: &[Vector<D>],
        radius: f64,
        skin_fraction: f64,
        domain: &Domain<D>,
    ) -> NeighbourList {
        let skin = radius * skin_fraction.max(0.0);
        if skin == 0.0 {
            self.rebuilds += 1;
            return NeighbourList::build(x, radius, domain);
        }
        let stale = self.radius != radius
            || self.skin != skin
            || self.built_from.len() != x.len()
            || self.candidates.particles() != x.len()
            // A hair inside half the skin, so that round-off in the displacements cannot lose a
            // pair at the bound; a NaN position rebuilds too.
            || !(self.largest_move(x, domain) < 0.5 * skin * (1.0 - 1e-9));
        if stale {
            self.candidates = NeighbourList::build_in_index_order(x, radius + skin, domain);
            self.built_from.clear();
            self.built_from.extend_from_slice(x);
            self.radius = radius;
            self.skin = skin;
            self.rebuilds += 1;
        }
        self.candidates.within(x, radius, domain)
    }

    /// How often the candidates (or, with no skin, the exact list) have been built.
    pub fn rebuilds(&self) -> u64 {
        self.rebuilds
    }

    /// The largest distance a particle has moved since the candidates were built (minimum image;
    /// NaN if a position is NaN).
    fn largest_move(&self, x: &[Vector<D>], domain: &Domain<D>) -> f64 {
        x.par_iter()
            .zip(self.built_from.par_iter())
            .with_min_len(4096)
            .map(|(now, then)| domain.displacement(now, then).norm_squared())
            // A maximum that keeps a NaN (f64::max would drop it).
            .reduce(|| 0.0, |m, d| if m >= d || m.is_nan() { m } else { d })
            .sqrt()
    }
}

/// Uniform grid of cells at least one radius wide, particles sorted by cell (counting sort).
struct CellGrid<const D: usize> {
    dims: [usize; D],
    periodic: [bool; D],
    /// Cell coordinates per particle.
    coords: Vec<[usize; D]>,
    /// Start of each cell's run in `sorted`.
    starts: Vec<usize>,
    sorted: Vec<u32>,
    /// Positions in cell order, so that the candidate loop reads memory contiguously.
    sorted_x: Vec<Vector<D>>,
}

impl<const D: usize> CellGrid<D> {
    fn new(x: &[Vector<D>], radius: f64, domain: &Domain<D>) -> Self {
        let len = domain.lengths();
        let mut dims = [1usize; D];
        let mut size = [0.0; D];
        for k in 0..D {
            // At least one radius per cell; capped so that a huge box with a tiny radius cannot
            // allocate more cells than a few per particle.
            let cap = (4 * x.len().max(1)) as f64;
            dims[k] = ((len[k] / radius).floor().max(1.0)).min(cap.powf(1.0 / D as f64).max(1.0))
                as usize;
            if domain.periodic[k] && dims[k] < 3 {
                dims[k] = 1;
            }
            size[k] = len[k] / dims[k] as f64;
        }
        let coords: Vec<[usize; D]> = x
            .par_iter()
            .map(|p| {
                let mut c = [0usize; D];
                for k in 0..D {
                    let mut y = p[k] - domain.min[k];
                    if domain.periodic[k] {
                        y -= len[k] * (y / len[k]).floor();
                    }
                    // Clamp: particles outside a closed box go to the edge cells, which keeps every
                    // pair within one cell of each other (clamping never increases a gap).
                    let ci = (y / size[k]).floor();
                    c[k] = if ci.is_nan() || ci < 0.0 {
                        0
                    } else {
                        (ci as usize).min(dims[k] - 1)
                    };
                }
                c
            })
            .collect();
        let ncells: usize = dims.iter().product();
        let linear = |c: &[usize; D]| -> usize {
            let mut l = 0;
            for k in (0..D).rev() {
                l = l * dims[k] + c[k];
            }
            l
        };
        let mut starts = vec![0usize; ncells + 1];
        for c in &coords {
            starts[linear(c) + 1] += 1;
        }
        for i in 0..ncells {
            starts[i + 1] += starts[i];
        }
        let mut fill = starts.clone();
        let mut sorted = vec![0u32; x.len()];
        for (i, c) in coords.iter().enumerate() {
            let l = linear(c);
            sorted[fill[l]] = i as u32;
            fill[l] += 1;
        }
        let sorted_x = sorted.par_iter().map(|&i| x[i as usize]).collect();
        CellGrid {
            dims,
            periodic: domain.periodic,
            coords,
            starts,
            sorted,
            sorted_x,
        }
    }

    /// Offsets −1, 0, +1 on every axis.
    fn stencil(&self) -> Vec<[isize; D]> {
        let mut out = Vec::with_capacity(3usize.pow(D as u32));
        for m in 0..3usize.pow(D as u32) {
            let mut o = [0isize; D];
            let mut r = m;
            for ok in o.iter_mut() {
                *ok = (r % 3) as isize - 1;
                r /= 3;
            }
            out.push(o);
        }
        out
    }

    /// Distinct linear indices of the cells around `c` (wrapped on periodic axes) into `out`, in
    /// increasing order; returns how many (at most 3^D ≤ 27).
    fn neighbour_cells(
        &self,
        c: [usize; D],
        stencil: &[[isize; D]],
        out: &mut [usize; 27],
    ) -> usize {
        let mut count = 0;
        'next: for o in stencil {
            let mut l = 0usize;
            for k in (0..D).rev() {
                let n = self.dims[k] as isize;
                let mut ck = c[k] as isize + o[k];
                if self.periodic[k] {
                    ck = ck.rem_euclid(n);
                } else if ck < 0 || ck >= n {
                    continue 'next;
                }
                l = l * self.dims[k] + ck as usize;
            }
            out[count] = l;
            count += 1;
        }
        let cells = &mut out[..count];
        cells.sort_unstable();
        let mut distinct = 0;
        for i in 0..count {
            if i == 0 || cells[i] != cells[distinct - 1] {
                cells[distinct] = cells[i];
                distinct += 1;
            }
        }
        distinct
    }
}
