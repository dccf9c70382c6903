//! Dense symmetric positive-definite solve for the ANFIS normal equations.
//!
//! nalgebra's Cholesky works column by column, which is fine for a few hundred unknowns but
//! slow for the 5103 of a 729-rule network. Above [`BLOCKED_FROM`] unknowns we factor in
//! blocks so that almost all arithmetic is the trailing update, done as a matrix–matrix product
//! (nalgebra hands dynamic GEMM to `matrixmultiply`).

use nalgebra::{DMatrix, DMatrixView, DVector, Dyn};

/// Size from which the blocked factorisation is used.
pub const BLOCKED_FROM: usize = 192;
const NB: usize = 32;

/// Column-chunk width of the lower-triangle-only products.
pub const CHUNK: usize = 256;

/// A matrix view with run-time strides in both directions (a transposed view is one).
pub type StridedView<'a> = DMatrixView<'a, f64, Dyn, Dyn>;

/// `c += a · aᵀ` on the lower triangle only (plus the upper parts of the diagonal chunks),
/// which halves the arithmetic of the full product. `a` is `n × k` with `c` `n × n`; the
/// strict upper triangle of `c` outside the diagonal chunks is left untouched.
pub fn syrk_lower(
    c: &mut DMatrix<f64>,
    alpha: f64,
    a: &StridedView<'_>,
    at: &StridedView<'_>,
    chunk: usize,
) {
    let n = c.nrows();
    let mut c0 = 0;
    while c0 < n {
        let w = chunk.min(n - c0);
        let rows = n - c0;
        c.view_mut((c0, c0), (rows, w))
            .gemm(alpha, &a.rows(c0, rows), &at.columns(c0, w), 1.0);
        c0 += w;
    }
}

/// Lower Cholesky factor `L` of `A = L Lᵀ`.
#[derive(Debug, Clone)]
pub struct Cholesky {
    l: DMatrix<f64>,
}

/// Factors a symmetric positive-definite matrix (only the lower triangle is read). Returns
/// `None` if a pivot is not positive.
pub fn cholesky(a: &DMatrix<f64>) -> Option<Cholesky> {
    // Wide panels make the rank-`nb` trailing updates compute-bound for the big systems;
    // narrow ones keep the unoptimised (debug) build quick for a few hundred unknowns.
    factor(
        a,
        BLOCKED_FROM,
        if a.nrows() > 2048 { 128 } else { NB },
        CHUNK,
    )
}

fn factor(a: &DMatrix<f64>, blocked_from: usize, nb: usize, chunk: usize) -> Option<Cholesky> {
    let n = a.nrows();
    assert_eq!(n, a.ncols(), "cholesky of a non-square matrix");
    if n < blocked_from {
        return nalgebra::Cholesky::new(a.clone()).map(|c| Cholesky { l: c.unpack() });
    }
    let mut m = a.clone();
    let mut k = 0;
    while k < n {
        let b = nb.min(n - k);
        let l11 = nalgebra::Cholesky::new(m.view((k, k), (b, b)).into_owned())?.unpack();
        m.view_mut((k, k), (b, b)).copy_from(&l11);
        let rest = n - k - b;
        if rest > 0 {
            // L21 = A21 · L11⁻ᵀ, i.e. L11 · L21ᵀ = A21ᵀ.
            let a21t = m.view((k + b, k), (rest, b)).transpose();
            let l21t = l11.solve_lower_triangular(&a21t)?;
            let l21 = l21t.transpose();
            m.view_mut((k + b, k), (rest, b)).copy_from(&l21);
            // A22 −= L21 · L21ᵀ, lower triangle only (only it is read later).
            let (l21v, l21tv) = (l21.view((0, 0), (rest, b)), l21t.view((0, 0), (b, rest)));
            let mut c0 = 0;
            while c0 < rest {
                let w = chunk.min(rest - c0);
                m.view_mut((k + b + c0, k + b + c0), (rest - c0, w)).gemm(
                    -1.0,
                    &l21v.rows(c0, rest - c0),
                    &l21tv.columns(c0, w),
                    1.0,
                );
                c0 += w;
            }
        }
        k += b;
    }
    m.fill_upper_triangle(0.0, 1);
    Some(Cholesky { l: m })
}

impl Cholesky {
    /// Solves `A x = b`.
    pub fn solve(&self, b: &DVector<f64>) -> DVector<f64> {
        let y = self
            .l
            .solve_lower_triangular(b)
            .expect("Cholesky factor has a positive diagonal");
        self.l
            .tr_solve_lower_triangular(&y)
            .expect("Cholesky factor has a positive diagonal")
    }

    /// The factor `L`.
    pub fn l(&self) -> &DMatrix<f64> {
        &self.l
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn lower_products_match_the_full_product() {
        let (n, k) = (70, 9);
        let data: Vec<f64> = (0..n * k).map(|i| ((i * 37) % 23) as f64 - 11.0).collect();
        let a = DMatrixView::from_slice_with_strides(&data, n, k, 1, n);
        let at = DMatrixView::from_slice_with_strides(&data, k, n, n, 1);
        let full = a * at;
        let mut lower = DMatrix::zeros(n, n);
        syrk_lower(&mut lower, 1.0, &a, &at, 16);
        for j in 0..n {
            for i in j..n {
                assert_eq!(lower[(i, j)], full[(i, j)]);
            }
        }
        assert_eq!(lower[(0, 40)], 0.0, "far upper triangle untouched");
    }

    #[test]
    fn blocked_factor_solves_like_the_reference() {
        // Small sizes keep the debug build quick; the block logic is the same at any size.
        let (n, from, nb) = (150, 64, 40);
        let g = DMatrix::from_fn(n, n, |i, j| ((i * 7 + j * 13) % 31) as f64 / 31.0 - 0.5);
        let a = &g * g.transpose() + DMatrix::identity(n, n) * 0.5;
        let b = DVector::from_fn(n, |i, _| (i as f64).sin());
        let x = factor(&a, from, nb, 24).unwrap().solve(&b);
        assert!((&a * &x - &b).norm() < 1e-8 * b.norm());
        let lref = nalgebra::Cholesky::new(a.clone()).unwrap().unpack();
        assert!((factor(&a, from, nb, 24).unwrap().l() - lref).norm() < 1e-8);
        let mut bad = a.clone();
        bad[(n - 1, n - 1)] = -1.0e6;
        assert!(factor(&bad, from, nb, 24).is_none());
    }
}
