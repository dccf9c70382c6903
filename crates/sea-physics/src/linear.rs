//! Small dense linear algebra for exact integration of linear time-invariant pieces of a
//! model: the matrix exponential and integrals of quadratic forms along `z' = M z`.
//!
//! These run once per parameter set and communication step (their results are cached by
//! the caller), so they favour clarity over speed: row-major `Vec`s of any size.

/// A square matrix, row-major.
#[derive(Debug, Clone, PartialEq)]
pub(crate) struct Matrix {
    n: usize,
    data: Vec<f64>,
}

impl Matrix {
    pub(crate) fn zeros(n: usize) -> Self {
        Self {
            n,
            data: vec![0.0; n * n],
        }
    }

    pub(crate) fn identity(n: usize) -> Self {
        let mut m = Self::zeros(n);
        for i in 0..n {
            m[(i, i)] = 1.0;
        }
        m
    }

    pub(crate) fn size(&self) -> usize {
        self.n
    }

    fn mul(&self, other: &Matrix) -> Matrix {
        let n = self.n;
        let mut r = Matrix::zeros(n);
        for i in 0..n {
            for k in 0..n {
                let a = self[(i, k)];
                if a == 0.0 {
                    continue;
                }
                for j in 0..n {
                    r.data[i * n + j] += a * other.data[k * n + j];
                }
            }
        }
        r
    }

    pub(crate) fn scaled(&self, s: f64) -> Matrix {
        Matrix {
            n: self.n,
            data: self.data.iter().map(|v| v * s).collect(),
        }
    }

    /// Maximum absolute row sum (the ∞-norm).
    fn norm_inf(&self) -> f64 {
        (0..self.n)
            .map(|i| {
                self.data[i * self.n..(i + 1) * self.n]
                    .iter()
                    .map(|v| v.abs())
                    .sum()
            })
            .fold(0.0, f64::max)
    }

    /// exp(self · h): scaling and squaring with a Taylor series truncated at 20 terms once
    /// ‖A h‖/2^s ≤ 0.5, where the truncation error (0.5^21/21! ≈ 1e-26) is far below
    /// rounding.
    pub(crate) fn expm(&self, h: f64) -> Matrix {
        let a = self.scaled(h);
        let norm = a.norm_inf();
        let mut s = 0u32;
        if norm.is_finite() && norm > 0.5 {
            s = (norm / 0.5).log2().ceil().max(0.0) as u32;
        }
        let m = a.scaled(0.5f64.powi(s as i32));
        let mut result = Matrix::identity(self.n);
        let mut term = Matrix::identity(self.n);
        for k in 1..=20 {
            term = term.mul(&m).scaled(1.0 / f64::from(k));
            for (r, t) in result.data.iter_mut().zip(&term.data) {
                *r += t;
            }
        }
        for _ in 0..s {
            result = result.mul(&result);
        }
        result
    }

    /// `∫₀ʰ exp(Mᵀt) · Q · exp(M t) dt` for `M = self`, so that `∫₀ʰ z(t)ᵀ Q z(t) dt =
    /// z₀ᵀ W z₀` along `z' = M z`.
    ///
    /// Van Loan (1978) on a base interval `h/2^k` short enough (‖M‖·h/2^k ≤ 1) that the
    /// growing block `exp(−Mᵀt)` stays well conditioned: `W` is the upper-right block of
    /// `exp([[−Mᵀ, Q], [0, M]]·t)` premultiplied by `exp(M t)ᵀ`; then doubled `k` times with
    /// `W(2t) = W(t) + exp(M t)ᵀ W(t) exp(M t)`.
    pub(crate) fn quadratic_integral(&self, q: &Matrix, h: f64) -> Matrix {
        let n = self.n;
        assert_eq!(q.n, n);
        let reach = self.norm_inf() * h;
        let doublings = if reach.is_finite() && reach > 1.0 {
            reach.log2().ceil() as u32
        } else {
            0
        };
        let base = h * 0.5f64.powi(doublings as i32);
        let mut big = Matrix::zeros(2 * n);
        for i in 0..n {
            for j in 0..n {
                big[(i, j)] = -self[(j, i)];
                big[(i, n + j)] = q[(i, j)];
                big[(n + i, n + j)] = self[(i, j)];
            }
        }
        let e = big.expm(base);
        let mut phi = Matrix::zeros(n);
        let mut w = Matrix::zeros(n);
        for i in 0..n {
            for j in 0..n {
                phi[(i, j)] = e[(n + i, n + j)];
                // (F22ᵀ F12)_ij = Σ_k F22[k][i] · F12[k][j]
                w[(i, j)] = (0..n).map(|k| e[(n + k, n + i)] * e[(k, n + j)]).sum();
            }
        }
        for _ in 0..doublings {
            let moved = phi.transpose().mul(&w).mul(&phi);
            for (a, b) in w.data.iter_mut().zip(&moved.data) {
                *a += b;
            }
            phi = phi.mul(&phi);
        }
        // Symmetrise away the rounding.
        for i in 0..n {
            for j in 0..i {
                let v = 0.5 * (w[(i, j)] + w[(j, i)]);
                w[(i, j)] = v;
                w[(j, i)] = v;
            }
        }
        w
    }

    fn transpose(&self) -> Matrix {
        let mut t = Matrix::zeros(self.n);
        for i in 0..self.n {
            for j in 0..self.n {
                t[(j, i)] = self[(i, j)];
            }
        }
        t
    }
}

impl std::ops::Index<(usize, usize)> for Matrix {
    type Output = f64;
    fn index(&self, (i, j): (usize, usize)) -> &f64 {
        &self.data[i * self.n + j]
    }
}

impl std::ops::IndexMut<(usize, usize)> for Matrix {
    fn index_mut(&mut self, (i, j): (usize, usize)) -> &mut f64 {
        &mut self.data[i * self.n + j]
    }
}

/// A symmetric 4×4 quadratic form packed for evaluation: `zᵀ W z` as ten products
/// (upper triangle, off-diagonal terms doubled).
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub(crate) struct QuadraticForm4([f64; 10]);

impl QuadraticForm4 {
    pub(crate) fn from_matrix(w: &Matrix) -> Self {
        assert_eq!(w.size(), 4);
        let mut p = [0.0; 10];
        let mut k = 0;
        for i in 0..4 {
            for j in i..4 {
                p[k] = if i == j { w[(i, j)] } else { 2.0 * w[(i, j)] };
                k += 1;
            }
        }
        Self(p)
    }

    /// `zᵀ W z` from the products `monomials(z)`.
    #[inline]
    pub(crate) fn eval(&self, m: &[f64; 10]) -> f64 {
        self.0.iter().zip(m).map(|(a, b)| a * b).sum()
    }
}

/// The ten products `z_i z_j` (i ≤ j) that [`QuadraticForm4::eval`] weighs.
#[inline]
pub(crate) fn monomials(z: &[f64; 4]) -> [f64; 10] {
    [
        z[0] * z[0],
        z[0] * z[1],
        z[0] * z[2],
        z[0] * z[3],
        z[1] * z[1],
        z[1] * z[2],
        z[1] * z[3],
        z[2] * z[2],
        z[2] * z[3],
        z[3] * z[3],
    ]
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn expm_of_a_rotation_and_a_jordan_block() {
        // [[0, 1], [−1, 0]]·t → rotation by t.
        let mut a = Matrix::zeros(2);
        a[(0, 1)] = 1.0;
        a[(1, 0)] = -1.0;
        let e = a.expm(2.5);
        assert!((e[(0, 0)] - 2.5f64.cos()).abs() < 1e-14);
        assert!((e[(0, 1)] - 2.5f64.sin()).abs() < 1e-14);
        // Stiff Jordan block [[λ, 1], [0, λ]]: exp = e^{λt}·[[1, t], [0, 1]].
        let mut j = Matrix::zeros(2);
        j[(0, 0)] = -2000.0;
        j[(1, 1)] = -2000.0;
        j[(0, 1)] = 1.0;
        let t = 1e-3;
        let e = j.expm(t);
        let d = (-2.0f64).exp();
        assert!((e[(0, 0)] - d).abs() < 1e-14 * d.max(1e-300) * 10.0);
        assert!((e[(0, 1)] - t * d).abs() < 1e-15);
    }

    #[test]
    fn quadratic_integral_of_a_decay_is_analytic() {
        // z' = −a z: ∫ z² dt = z0² (1 − e^{−2ah})/(2a).
        let mut m = Matrix::zeros(1);
        m[(0, 0)] = -300.0;
        let mut q = Matrix::zeros(1);
        q[(0, 0)] = 1.0;
        let h = 2e-3;
        let w = m.quadratic_integral(&q, h);
        let exact = (1.0 - (-600.0 * h).exp()) / 600.0;
        assert!(
            (w[(0, 0)] - exact).abs() < 1e-15,
            "{} vs {exact}",
            w[(0, 0)]
        );
    }
}
