//! Benchmarks behind `isph bench`: each reports its baseline measured in the same run.

use crate::kernel::{Kernel, KernelKind};
use crate::neighbours::{Domain, NeighbourList};
use crate::particles::Vector;
use rayon::prelude::*;
use std::time::Instant;

/// One row of the neighbour-search benchmark.
#[derive(Debug, Clone)]
pub struct NeighbourRow {
    /// Dimension.
    pub dim: usize,
    /// Particles.
    pub n: usize,
    /// Mean neighbours per particle.
    pub mean_neighbours: f64,
    /// Cell-list build [s] (median of the repetitions).
    pub build_s: f64,
    /// One traversal (density summation Σ m W) [s].
    pub traverse_s: f64,
    /// Brute-force pair test at the same n [s], when measured.
    pub brute_s: Option<f64>,
}

/// A jittered lattice of about `n` particles at unit spacing in a cube/square; deterministic.
pub fn jittered_lattice<const D: usize>(n: usize, jitter: f64) -> (Vec<Vector<D>>, Domain<D>) {
    let side = (n as f64).powf(1.0 / D as f64).round().max(1.0) as usize;
    let total = side.pow(D as u32);
    let mut state = 0x2545_F491_4F6C_DD1Du64;
    let mut rand = move || {
        // xorshift64*: reproducible jitter without a dependency.
        state ^= state >> 12;
        state ^= state << 25;
        state ^= state >> 27;
        (state.wrapping_mul(0x2545_F491_4F6C_DD1D) >> 11) as f64 / (1u64 << 53) as f64
    };
    let mut x = Vec::with_capacity(total);
    for m in 0..total {
        let mut r = m;
        let mut p = Vector::<D>::zeros();
        for k in 0..D {
            p[k] = (r % side) as f64 + 0.5 + jitter * (rand() - 0.5);
            r /= side;
        }
        x.push(p);
    }
    let dom = Domain {
        min: Vector::<D>::zeros(),
        max: Vector::<D>::from_element(side as f64),
        periodic: [false; D],
    };
    (x, dom)
}

fn median(mut v: Vec<f64>) -> f64 {
    v.sort_by(f64::total_cmp);
    v[v.len() / 2]
}

/// Density summation over a neighbour list: the traversal every SPH step does at least once.
pub fn density_sum<const D: usize>(
    x: &[Vector<D>],
    nl: &NeighbourList,
    k: &Kernel<D>,
    dom: &Domain<D>,
) -> Vec<f64> {
    (0..x.len())
        .into_par_iter()
        .with_min_len(1024)
        .map(|a| {
            let mut s = k.w(0.0);
            for &b in nl.of(a) {
                s += k.w(dom.displacement(&x[a], &x[b as usize]).norm());
            }
            s
        })
        .collect()
}

/// Build + one traversal at each size in `sizes`, h = 1.3 dx (support 2.6 dx); brute force where
/// n ≤ `brute_max`.
pub fn neighbours<const D: usize>(sizes: &[usize], brute_max: usize) -> Vec<NeighbourRow> {
    let h = 1.3;
    let kernel = Kernel::<D>::new(KernelKind::WendlandC2, h);
    let mut rows = Vec::new();
    for &n in sizes {
        let (x, dom) = jittered_lattice::<D>(n, 0.2);
        let reps = if x.len() <= 100_000 { 7 } else { 3 };
        let mut builds = Vec::new();
        let mut travs = Vec::new();
        let mut entries = 0;
        for _ in 0..reps {
            let t0 = Instant::now();
            let nl = NeighbourList::build(&x, kernel.support(), &dom);
            builds.push(t0.elapsed().as_secs_f64());
            let t1 = Instant::now();
            let rho = density_sum(&x, &nl, &kernel, &dom);
            travs.push(t1.elapsed().as_secs_f64());
            std::hint::black_box(rho);
            entries = nl.entries();
        }
        let brute_s = (x.len() <= brute_max).then(|| {
            let t0 = Instant::now();
            let nl = NeighbourList::brute_force(&x, kernel.support(), &dom);
            let rho = density_sum(&x, &nl, &kernel, &dom);
            std::hint::black_box(rho);
            t0.elapsed().as_secs_f64()
        });
        rows.push(NeighbourRow {
            dim: D,
            n: x.len(),
            mean_neighbours: entries as f64 / x.len() as f64,
            build_s: median(builds),
            traverse_s: median(travs),
            brute_s,
        });
    }
    rows
}
