//! [`SpdFactor`]: the Cholesky factor `M = L L^T` of a small symmetric positive-definite matrix
//! (the joint space's 7 and 8 coordinates), solved by forward and back substitution with the
//! reciprocals of `L`'s diagonal kept: the contact steps solve once per 25 us step, and there
//! nalgebra's generic column sweeps and a chain of divisions cost more than the 2 N^2 flops.

use nalgebra::{SMatrix, SVector};

/// The Cholesky factor of an SPD `N x N` matrix, ready for solves.
#[derive(Clone, Copy, Debug)]
pub struct SpdFactor<const N: usize> {
    /// `L` (lower triangle; the upper is not read).
    l: SMatrix<f64, N, N>,
    /// `1 / L_ii`.
    inv_diag: SVector<f64, N>,
}

impl<const N: usize> SpdFactor<N> {
    /// The factor of `m`; `None` if `m` is not positive definite.
    pub fn new(m: SMatrix<f64, N, N>) -> Option<Self> {
        let l = m.cholesky()?.unpack_dirty();
        let inv_diag = SVector::<f64, N>::from_fn(|i, _| 1.0 / l[(i, i)]);
        Some(Self { l, inv_diag })
    }

    /// `x = M^-1 b` (`L y = b`, then `L^T x = y`).
    pub fn solve(&self, b: &SVector<f64, N>) -> SVector<f64, N> {
        let l = &self.l;
        let mut x = *b;
        for i in 0..N {
            let mut s = x[i];
            for k in 0..i {
                s -= l[(i, k)] * x[k];
            }
            x[i] = s * self.inv_diag[i];
        }
        for i in (0..N).rev() {
            let mut s = x[i];
            for k in i + 1..N {
                s -= l[(k, i)] * x[k];
            }
            x[i] = s * self.inv_diag[i];
        }
        x
    }
}

#[cfg(test)]
mod tests {
    use nalgebra::{SMatrix, SVector};

    use super::*;

    /// Equal to nalgebra's solve (to rounding) on well and badly conditioned SPD matrices, and
    /// `None` for an indefinite one.
    #[test]
    fn the_substitutions_equal_nalgebras_solve() {
        let mut seed = 7u64;
        let mut next = || {
            seed = seed
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (seed >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        };
        for scale in [1.0, 1e-3, 1e3] {
            let a = SMatrix::<f64, 8, 8>::from_fn(|_, _| next());
            let m = a * a.transpose() * scale + SMatrix::<f64, 8, 8>::identity() * 1e-4;
            let b = SVector::<f64, 8>::from_fn(|_, _| next());
            let want = m.cholesky().unwrap().solve(&b);
            let x = SpdFactor::new(m).unwrap().solve(&b);
            let err = (x - want).norm() / want.norm();
            assert!(err < 1e-10, "scale {scale}: relative error {err:e}");
        }
        let mut indefinite = SMatrix::<f64, 7, 7>::identity();
        indefinite[(3, 3)] = -1.0;
        assert!(SpdFactor::new(indefinite).is_none());
    }
}
