//! Parallel vector kernels. Reductions sum fixed-size chunks in order, so the result is the same
//! bit for bit whatever the number of threads.

use rayon::prelude::*;
use sprs::CsMat;

const CHUNK: usize = 8192;

/// y = A x for CSR `a`, rows in parallel.
pub fn spmv(a: &CsMat<f64>, x: &[f64], y: &mut [f64]) {
    let ip = a.indptr();
    let ip = ip.raw_storage();
    let (ind, val) = (a.indices(), a.data());
    y.par_iter_mut()
        .enumerate()
        .with_min_len(2048)
        .for_each(|(i, yi)| {
            let mut s = 0.0;
            for k in ip[i]..ip[i + 1] {
                s += val[k] * x[ind[k]];
            }
            *yi = s;
        });
}

/// a · b.
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    let parts: Vec<f64> = a
        .par_chunks(CHUNK)
        .zip(b.par_chunks(CHUNK))
        .map(|(x, y)| x.iter().zip(y).map(|(p, q)| p * q).sum())
        .collect();
    parts.iter().sum()
}

/// ‖a‖₂.
pub fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}
