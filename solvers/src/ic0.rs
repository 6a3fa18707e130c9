//! Incomplete Cholesky with zero fill, IC(0) (Meijerink & van der Vorst 1977): L has the pattern of
//! the lower triangle of A. When a pivot is not positive (possible for SPD matrices that are not
//! M-matrices) the factorisation restarts on A + α diag(A) with α doubling from 1e-3 (Manteuffel
//! 1980); the shift used is reported.

use crate::SolveError;
use sprs::CsMat;

/// An IC(0) factor in CSR (lower triangle, diagonal last in each row).
pub struct Ic0 {
    ptr: Vec<usize>,
    col: Vec<usize>,
    val: Vec<f64>,
    /// Diagonal shift α that made the factorisation succeed (0 when none was needed).
    pub shift: f64,
}

impl Ic0 {
    /// Factorises the lower triangle of the symmetric CSR matrix `a`.
    pub fn new(a: &CsMat<f64>) -> Result<Ic0, SolveError> {
        let n = a.rows();
        let ip = a.indptr();
        let ip = ip.raw_storage();
        let mut ptr = Vec::with_capacity(n + 1);
        let mut col = Vec::new();
        let mut orig = Vec::new();
        let mut diag = vec![0.0; n];
        ptr.push(0);
        for i in 0..n {
            let mut has_diag = false;
            for k in ip[i]..ip[i + 1] {
                let j = a.indices()[k];
                if j < i {
                    col.push(j);
                    orig.push(a.data()[k]);
                } else if j == i {
                    diag[i] += a.data()[k];
                    has_diag = true;
                }
            }
            if !has_diag || diag[i] <= 0.0 {
                return Err(SolveError::NotPositiveDefinite {
                    detail: format!("diagonal entry {i} is {} (must be > 0)", diag[i]),
                });
            }
            col.push(i);
            orig.push(diag[i]);
            ptr.push(col.len());
        }
        let mut shift = 0.0;
        loop {
            match factorise(&ptr, &col, &orig, &diag, shift) {
                Some(val) => {
                    return Ok(Ic0 {
                        ptr,
                        col,
                        val,
                        shift,
                    });
                }
                None if shift < 1.0 => shift = if shift == 0.0 { 1e-3 } else { 2.0 * shift },
                None => {
                    return Err(SolveError::NotPositiveDefinite {
                        detail: "IC(0) pivots stay non-positive even with a diagonal shift of 1"
                            .into(),
                    });
                }
            }
        }
    }

    /// Stored nonzeros of L.
    pub fn nnz(&self) -> usize {
        self.val.len()
    }

    /// z = (L Lᵀ)⁻¹ r: forward then backward substitution.
    pub fn apply(&self, r: &[f64], z: &mut [f64]) {
        let n = r.len();
        for i in 0..n {
            let (lo, hi) = (self.ptr[i], self.ptr[i + 1]);
            let mut s = r[i];
            for k in lo..hi - 1 {
                s -= self.val[k] * z[self.col[k]];
            }
            z[i] = s / self.val[hi - 1];
        }
        for i in (0..n).rev() {
            let (lo, hi) = (self.ptr[i], self.ptr[i + 1]);
            z[i] /= self.val[hi - 1];
            let zi = z[i];
            for k in lo..hi - 1 {
                z[self.col[k]] -= self.val[k] * zi;
            }
        }
    }
}

/// Row-wise IC(0) on the pattern; `None` when a pivot is not positive.
fn factorise(
    ptr: &[usize],
    col: &[usize],
    orig: &[f64],
    diag: &[f64],
    shift: f64,
) -> Option<Vec<f64>> {
    let n = ptr.len() - 1;
    let mut val = orig.to_vec();
    for i in 0..n {
        let (lo, hi) = (ptr[i], ptr[i + 1]);
        val[hi - 1] = diag[i] * (1.0 + shift);
        for kk in lo..hi - 1 {
            let k = col[kk];
            // L_ik = (A_ik − Σ_{j<k} L_ij L_kj) / L_kk over the common pattern of rows i and k.
            let (klo, khi) = (ptr[k], ptr[k + 1] - 1);
            let mut s = val[kk];
            let (mut p, mut q) = (lo, klo);
            while p < kk && q < khi {
                match col[p].cmp(&col[q]) {
                    std::cmp::Ordering::Less => p += 1,
                    std::cmp::Ordering::Greater => q += 1,
                    std::cmp::Ordering::Equal => {
                        s -= val[p] * val[q];
                        p += 1;
                        q += 1;
                    }
                }
            }
            val[kk] = s / val[khi];
        }
        let mut d = val[hi - 1];
        for kk in lo..hi - 1 {
            d -= val[kk] * val[kk];
        }
        if !(d > 0.0) {
            return None;
        }
        val[hi - 1] = d.sqrt();
    }
    Some(val)
}
