//! A blocked dense Cholesky factorisation for the bundle's larger systems.
//!
//! nalgebra's `Cholesky` works a column at a time. For the correlated
//! model's 240-unknown point system that is most of the bundle's run time,
//! so this module factors in panels of [`BLOCK`] columns: each diagonal
//! block by nalgebra's `Cholesky`, the panel below it by a triangular solve,
//! and the trailing matrix by one matrix product (nalgebra hands products of
//! dynamic matrices to `matrixmultiply`, which is where the speed comes
//! from). Solves against many right-hand sides are blocked the same way.
//! The algorithm is the textbook right-looking one (Golub and Van Loan,
//! section 4.2.9); results agree with `nalgebra::Cholesky` to rounding.

use nalgebra::{Cholesky, Const, DMatrix, DVector};

/// Panel width: large enough that the trailing products dominate.
pub const BLOCK: usize = 48;

/// `A = L L^T` for a symmetric positive-definite `A`.
#[derive(Clone, Debug)]
pub struct BlockedCholesky {
    /// Lower triangle `L`; the strict upper triangle is zero.
    l: DMatrix<f64>,
}

impl BlockedCholesky {
    /// Factor `a` (only its lower triangle is read), or `None` when it is
    /// not positive definite.
    pub fn new(mut a: DMatrix<f64>) -> Option<Self> {
        let n = a.nrows();
        if a.ncols() != n {
            return None;
        }
        let mut k = 0;
        while k < n {
            let b = BLOCK.min(n - k);
            let mut diag = a.view((k, k), (b, b)).clone_owned();
            diag.fill_upper_triangle_with_lower_triangle();
            let l11 = diag.cholesky()?.unpack();
            a.view_mut((k, k), (b, b)).copy_from(&l11);
            let rest = n - k - b;
            if rest > 0 {
                // L21 = A21 L11^-T, i.e. L21^T = L11^-1 A21^T.
                let mut l21t = a.view((k + b, k), (rest, b)).transpose();
                if !l11.solve_lower_triangular_mut(&mut l21t) {
                    return None;
                }
                let l21 = l21t.transpose();
                a.view_mut((k + b, k), (rest, b)).copy_from(&l21);
                // Only the lower triangle of the trailing matrix is read
                // later: update it a panel of columns at a time, each panel
                // from its diagonal down (about half the work of the full
                // square product).
                let mut j = 0;
                while j < rest {
                    let w = BLOCK.min(rest - j);
                    let mut a22 = a.view_mut((k + b + j, k + b + j), (rest - j, w));
                    a22.gemm(-1.0, &l21.rows(j, rest - j), &l21t.columns(j, w), 1.0);
                    j += w;
                }
            }
            k += b;
        }
        a.fill_upper_triangle(0.0, 1);
        Some(BlockedCholesky { l: a })
    }

    /// The factor `L`.
    pub fn l(&self) -> &DMatrix<f64> {
        &self.l
    }

    /// `ln det A = 2 sum ln L_ii`.
    pub fn ln_det(&self) -> f64 {
        2.0 * self.l.diagonal().iter().map(|v| v.ln()).sum::<f64>()
    }

    /// `A^-1 b`.
    pub fn solve(&self, b: &DVector<f64>) -> Option<DVector<f64>> {
        let y = self.l.solve_lower_triangular(b)?;
        self.l.tr_solve_lower_triangular(&y)
    }

    /// `L^-1 B`, blocked: block row `k` of the result is
    /// `L_kk^-1 (B_k - sum_{j<k} L_kj X_j)`.
    pub fn forward(&self, b: &DMatrix<f64>) -> Option<DMatrix<f64>> {
        let n = self.l.nrows();
        let mut x = b.clone();
        let mut k = 0;
        while k < n {
            let h = BLOCK.min(n - k);
            // The solved rows and this block row, both views of `x` (no copies).
            let (done, mut xk) = x.rows_range_pair_mut(0..k, k..k + h);
            if k > 0 {
                xk.gemm(-1.0, &self.l.view((k, 0), (h, k)), &done, 1.0);
            }
            if !self
                .l
                .view((k, k), (h, h))
                .solve_lower_triangular_mut(&mut xk)
            {
                return None;
            }
            k += h;
        }
        Some(x)
    }

    /// `A^-1 = L^-T L^-1`, using that `L^-1` is lower triangular: block
    /// row `k` of `L^-1` (rows `k..k+h`) is zero right of column `k+h`, so
    /// its forward solve and its share `(L^-1)_k^T (L^-1)_k` of the product
    /// touch only the leading `k+h` columns (about a third of the work of
    /// a full solve and product).
    pub fn inverse(&self) -> Option<DMatrix<f64>> {
        let n = self.l.nrows();
        let mut li = DMatrix::<f64>::zeros(n, n);
        let mut k = 0;
        while k < n {
            let h = BLOCK.min(n - k);
            let w = k + h;
            // Rows k..w of L^-1, columns 0..w: L_kk X_k = I_k - L_k,0..k X_0..k.
            let (done, mut xk) = li.rows_range_pair_mut(0..k, k..w);
            let mut xk = xk.columns_mut(0, w);
            for i in 0..h {
                xk[(i, k + i)] = 1.0;
            }
            if k > 0 {
                xk.gemm(-1.0, &self.l.view((k, 0), (h, k)), &done.columns(0, w), 1.0);
            }
            if !self
                .l
                .view((k, k), (h, h))
                .solve_lower_triangular_mut(&mut xk)
            {
                return None;
            }
            k = w;
        }
        let mut out = DMatrix::zeros(n, n);
        let mut k = 0;
        while k < n {
            let w = (k + BLOCK).min(n);
            let rows = li.view((k, 0), (w - k, w));
            let mut o = out.view_mut((0, 0), (w, w));
            o.gemm(1.0, &rows.transpose(), &rows, 1.0);
            k = w;
        }
        Some(out)
    }
}

/// `ln det A = 2 sum ln L_ii` of a fixed-size factor (a point's 3 x 3, a
/// camera's 10 x 10 block).
pub fn ln_det_of<const N: usize>(chol: &Cholesky<f64, Const<N>>) -> f64 {
    2.0 * chol
        .l_dirty()
        .diagonal()
        .iter()
        .map(|v| v.ln())
        .sum::<f64>()
}

#[cfg(test)]
mod tests {
    use super::*;
    use approx::assert_relative_eq;
    use proptest::prelude::*;

    fn spd(n: usize, seed: u64) -> DMatrix<f64> {
        let mut s = seed;
        let a = DMatrix::from_fn(n, n, |_, _| {
            s = s
                .wrapping_mul(6364136223846793005)
                .wrapping_add(1442695040888963407);
            (s >> 11) as f64 / (1u64 << 53) as f64 - 0.5
        });
        &a * a.transpose() + DMatrix::identity(n, n) * 0.1
    }

    proptest! {
        #[test]
        fn agrees_with_nalgebra(n in 1usize..130, seed in 0u64..1000) {
            let a = spd(n, seed);
            let ours = BlockedCholesky::new(a.clone()).unwrap();
            let theirs = a.clone().cholesky().unwrap();
            assert_relative_eq!(ours.l(), &theirs.l(), epsilon = 1e-9, max_relative = 1e-9);
            let b = DVector::from_fn(n, |i, _| i as f64 - 3.0);
            assert_relative_eq!(ours.solve(&b).unwrap(), theirs.solve(&b), epsilon = 1e-8, max_relative = 1e-8);
            assert_relative_eq!(ours.inverse().unwrap(), theirs.inverse(), epsilon = 1e-8, max_relative = 1e-8);
            assert_relative_eq!(ours.ln_det(), theirs.determinant().ln(), epsilon = 1e-8, max_relative = 1e-10);
        }
    }

    #[test]
    fn refuses_an_indefinite_matrix() {
        let mut a = spd(100, 3);
        a[(70, 70)] = -1.0;
        assert!(BlockedCholesky::new(a).is_none());
        assert!(BlockedCholesky::new(DMatrix::zeros(2, 3)).is_none());
    }
}
