//! Dense LU factorisation with partial pivoting for small `N × N` matrices
//! held on the stack (`P A = L U`, unit lower-triangular `L`).

#![allow(clippy::needless_range_loop)] // index loops read best for dense LU

/// LU factors of a row-permuted matrix: `P A = L U`.
#[derive(Clone, Copy, Debug)]
pub(crate) struct Lu<const N: usize> {
    /// Strictly lower part: multipliers of `L`; upper part incl. diagonal: `U`.
    lu: [[f64; N]; N],
    /// `1 / U[k][k]`.
    inv_diag: [f64; N],
    /// Row `i` of `P A` is row `perm[i]` of `A`.
    perm: [usize; N],
}

impl<const N: usize> Lu<N> {
    /// Factor `a`; `None` if a pivot is zero or non-finite (numerically
    /// singular or NaN-contaminated matrix).
    #[inline(always)]
    pub(crate) fn factor(mut a: [[f64; N]; N]) -> Option<Self> {
        let mut perm = [0usize; N];
        for (i, p) in perm.iter_mut().enumerate() {
            *p = i;
        }
        let mut inv_diag = [0.0; N];
        for k in 0..N {
            let mut p = k;
            let mut maxv = a[k][k].abs();
            for i in k + 1..N {
                let v = a[i][k].abs();
                if v > maxv {
                    maxv = v;
                    p = i;
                }
            }
            if maxv == 0.0 || !maxv.is_finite() {
                return None;
            }
            if p != k {
                a.swap(p, k);
                perm.swap(p, k);
            }
            let inv = 1.0 / a[k][k];
            inv_diag[k] = inv;
            for i in k + 1..N {
                let l = a[i][k] * inv;
                a[i][k] = l;
                if l != 0.0 {
                    for j in k + 1..N {
                        a[i][j] -= l * a[k][j];
                    }
                }
            }
        }
        Some(Lu { lu: a, inv_diag, perm })
    }

    /// Solve `A x = b`.
    #[inline(always)]
    pub(crate) fn solve(&self, b: &[f64; N]) -> [f64; N] {
        let mut x = [0.0; N];
        for i in 0..N {
            let mut s = b[self.perm[i]];
            for j in 0..i {
                s -= self.lu[i][j] * x[j];
            }
            x[i] = s;
        }
        for i in (0..N).rev() {
            let mut s = x[i];
            for j in i + 1..N {
                s -= self.lu[i][j] * x[j];
            }
            x[i] = s * self.inv_diag[i];
        }
        x
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn matvec<const N: usize>(a: &[[f64; N]; N], x: &[f64; N]) -> [f64; N] {
        let mut out = [0.0; N];
        for i in 0..N {
            for j in 0..N {
                out[i] += a[i][j] * x[j];
            }
        }
        out
    }

    #[test]
    fn solves_matrix_that_needs_pivoting() {
        // a[0][0] = 0 forces a row swap.
        let a = [[0.0, 2.0, 1.0, -1.0], [1.0, 1.0, 0.0, 3.0], [4.0, -2.0, 5.0, 0.5], [-1.0, 0.0, 2.0, 1.0]];
        let x_true = [1.0, -2.0, 0.5, 3.0];
        let b = matvec(&a, &x_true);
        let x = Lu::factor(a).expect("regular").solve(&b);
        for i in 0..4 {
            println!("x[{i}] = {} expected {}", x[i], x_true[i]);
            assert!((x[i] - x_true[i]).abs() < 1e-13);
        }
    }

    #[test]
    fn solves_ill_scaled_stiff_like_matrix() {
        // Typical W = I/(hγ) − J with widely different scales.
        let a = [[1e8 + 3.0, -2e7, 0.0], [1e-3, 4.0, 1e4], [0.0, -5.0, 1e2]];
        let x_true = [1e-3, 2.0, -7.0];
        let b = matvec(&a, &x_true);
        let x = Lu::factor(a).expect("regular").solve(&b);
        let r = matvec(&a, &x);
        for i in 0..3 {
            println!("residual[{i}] = {:e}", r[i] - b[i]);
            assert!((r[i] - b[i]).abs() <= 1e-14 * b[i].abs().max(1.0) * 1e3);
        }
    }

    #[test]
    fn detects_singular_and_nan() {
        assert!(Lu::factor([[1.0, 2.0], [2.0, 4.0]]).is_none());
        assert!(Lu::factor([[f64::NAN, 0.0], [0.0, 1.0]]).is_none());
        assert!(Lu::factor([[0.0; 3]; 3]).is_none());
    }
}
