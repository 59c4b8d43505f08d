//! Solves `M x = b` with a Cholesky factor `M = L L^T` by forward and back substitution over the
//! fixed-size factor: at the joint space's 7 and 8 coordinates nalgebra's generic column sweeps
//! cost more than the 2 N^2 flops themselves, and the contact steps solve once per 25 us step.

use nalgebra::{Cholesky, Const, SVector};

/// `x = M^-1 b` for `chol` the factor of `M` (`L y = b`, then `L^T x = y`).
pub fn cholesky_solve<const N: usize>(
    chol: &Cholesky<f64, Const<N>>,
    b: &SVector<f64, N>,
) -> SVector<f64, N> {
    let l = chol.l_dirty(); // the lower triangle is L; the upper is not read
    let mut x = *b;
    for i in 0..N {
        let mut s = x[i];
        for k in 0..i {
            s -= l[(i, k)] * x[k];
        }
        x[i] = s / l[(i, i)];
    }
    for i in (0..N).rev() {
        let mut s = x[i];
        for k in i + 1..N {
            s -= l[(k, i)] * x[k];
        }
        x[i] = s / l[(i, i)];
    }
    x
}

#[cfg(test)]
mod tests {
    use nalgebra::{SMatrix, SVector};

    use super::*;

    /// Equal to nalgebra's solve (to rounding) on well and badly conditioned SPD matrices.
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
            let chol = m.cholesky().unwrap();
            let (x, want) = (cholesky_solve(&chol, &b), chol.solve(&b));
            let err = (x - want).norm() / want.norm();
            assert!(err < 1e-10, "scale {scale}: relative error {err:e}");
            assert!((m * x - b).norm() < 1e-9 * b.norm().max(1.0) * m.norm());
        }
    }
}
