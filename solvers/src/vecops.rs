//! Vector kernels, parallel above [`PARALLEL_MIN`] entries. Reductions sum fixed-size chunks in
//! order, so the result is the same bit for bit whatever the number of threads, parallel or not.

use rayon::prelude::*;
use sprs::CsMat;

const CHUNK: usize = 8192;

/// Below this length the kernels run on the calling thread, with the same chunked reductions, so
/// small systems do not wake the thread pool several times per iteration.
pub const PARALLEL_MIN: usize = 20_000;

/// Stored nonzeros above which [`spmv`] runs rows in parallel even for fewer than
/// [`PARALLEL_MIN`] rows (a prolongator's transpose: few rows, long ones).
const PARALLEL_NNZ: usize = 100_000;

/// y = A x for CSR `a`, rows in parallel for large systems (each row summed in order, so the
/// result is the same either way).
pub fn spmv(a: &CsMat<f64>, x: &[f64], y: &mut [f64]) {
    let ip = a.indptr();
    let ip = ip.raw_storage();
    let (ind, val) = (a.indices(), a.data());
    let row = |i: usize| -> f64 {
        let mut s = 0.0;
        for k in ip[i]..ip[i + 1] {
            s += val[k] * x[ind[k]];
        }
        s
    };
    if y.len() < PARALLEL_MIN && a.nnz() < PARALLEL_NNZ {
        y.iter_mut().enumerate().for_each(|(i, yi)| *yi = row(i));
    } else {
        y.par_iter_mut()
            .enumerate()
            .with_min_len(2048)
            .for_each(|(i, yi)| *yi = row(i));
    }
}

/// a · b.
pub fn dot(a: &[f64], b: &[f64]) -> f64 {
    let chunk = |(x, y): (&[f64], &[f64])| -> f64 { x.iter().zip(y).map(|(p, q)| p * q).sum() };
    let parts: Vec<f64> = if a.len() < PARALLEL_MIN {
        a.chunks(CHUNK).zip(b.chunks(CHUNK)).map(chunk).collect()
    } else {
        a.par_chunks(CHUNK)
            .zip(b.par_chunks(CHUNK))
            .map(chunk)
            .collect()
    };
    parts.iter().sum()
}

/// ‖a‖₂.
pub fn norm(a: &[f64]) -> f64 {
    dot(a, a).sqrt()
}

/// y[i] = f(y[i], x[i]) for every i, in parallel for long vectors.
pub fn zip_apply(y: &mut [f64], x: &[f64], f: impl Fn(f64, f64) -> f64 + Sync) {
    if y.len() < PARALLEL_MIN {
        y.iter_mut().zip(x).for_each(|(yi, xi)| *yi = f(*yi, *xi));
    } else {
        y.par_iter_mut()
            .zip(x.par_iter())
            .with_min_len(4096)
            .for_each(|(yi, xi)| *yi = f(*yi, *xi));
    }
}

/// Sorts a row's entries by column and adds up entries of the same column (a pair and a mirror
/// ghost of the same particle, the contributions of one aggregate to a prolongator row).
/// In place: no second row is allocated.
pub fn merge_row(mut entries: Vec<(usize, f64)>) -> Vec<(usize, f64)> {
    let kept = merge_row_in_place(&mut entries);
    entries.truncate(kept);
    entries
}

/// [`merge_row`] on a slice: the merged row is the first `k` entries, `k` returned (what the
/// matrix assemblies call on every row, every step).
pub fn merge_row_in_place(entries: &mut [(usize, f64)]) -> usize {
    entries.sort_unstable_by_key(|e| e.0);
    let mut kept = 0;
    for k in 0..entries.len() {
        let (j, v) = entries[k];
        if kept > 0 && entries[kept - 1].0 == j {
            entries[kept - 1].1 += v;
        } else {
            entries[kept] = (j, v);
            kept += 1;
        }
    }
    kept
}
