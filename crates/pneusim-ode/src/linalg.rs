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

    /// The inverse `A⁻¹`, column by column from the `N` unit vectors (independent solves
    /// that run side by side).
    #[inline(always)]
    pub(crate) fn inverse(&self) -> [[f64; N]; N] {
        let mut inv = [[0.0; N]; N];
        for j in 0..N {
            let mut e = [0.0; N];
            e[j] = 1.0;
            let col = self.solve(&e);
            for i in 0..N {
                inv[i][j] = col[i];
            }
        }
        inv
    }
}

/// Solves `A x = b` for one matrix and many right-hand sides. For small `N` it holds `A⁻¹`,
/// so that each solve is a matrix–vector product whose `N` dot products run side by side,
/// instead of forward and back substitution, whose steps wait on each other: in a Rosenbrock
/// step the solves lie on the critical path between one stage's right-hand side and the next.
#[derive(Clone, Copy, Debug)]
pub(crate) enum Factored<const N: usize> {
    Inverse([[f64; N]; N]),
    Lu(Lu<N>),
}

impl<const N: usize> Factored<N> {
    /// Largest `N` that uses the explicit inverse.
    const MAX_INVERSE: usize = 6;

    /// Factor `a`; `None` if it is numerically singular (as [`Lu::factor`]).
    #[inline(always)]
    pub(crate) fn new(a: [[f64; N]; N]) -> Option<Self> {
        let lu = Lu::factor(a)?;
        Some(if N <= Self::MAX_INVERSE { Factored::Inverse(lu.inverse()) } else { Factored::Lu(lu) })
    }

    /// Solve `A x = b`.
    #[inline(always)]
    pub(crate) fn solve(&self, b: &[f64; N]) -> [f64; N] {
        match self {
            Factored::Inverse(inv) => std::array::from_fn(|i| dot(&inv[i], b)),
            Factored::Lu(lu) => lu.solve(b),
        }
    }
}

/// Σ a_j·b_j as two interleaved sums (even and odd j) added at the end: for N = 4 a
/// multiplication and two additions deep instead of a multiplication and three (or four).
#[inline(always)]
fn dot<const N: usize>(a: &[f64; N], b: &[f64; N]) -> f64 {
    if N == 1 {
        return a[0] * b[0];
    }
    let (mut even, mut odd) = (a[0] * b[0], a[1] * b[1]);
    for j in (2..N).step_by(2) {
        even += a[j] * b[j];
        if j + 1 < N {
            odd += a[j + 1] * b[j + 1];
        }
    }
    even + odd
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
    fn dot_sums_every_product() {
        fn check<const N: usize>() {
            let a: [f64; N] = std::array::from_fn(|j| 1.5 + j as f64);
            let b: [f64; N] = std::array::from_fn(|j| if j % 2 == 0 { 0.25 } else { -2.0 } * (j + 1) as f64);
            let want: f64 = a.iter().zip(&b).map(|(x, y)| x * y).sum();
            assert_eq!(dot(&a, &b), want, "N = {N}");
        }
        check::<1>();
        check::<2>();
        check::<3>();
        check::<4>();
        check::<5>();
        check::<6>();
        check::<11>();
    }

    #[test]
    fn inverse_solves_like_the_factors() {
        let a = [[0.0, 2.0, 1.0, -1.0], [1.0, 1.0, 0.0, 3.0], [4.0, -2.0, 5.0, 0.5], [-1.0, 0.0, 2.0, 1.0]];
        let b = [0.3, -1.0, 2.5, 7.0];
        let lu = Lu::factor(a).expect("regular");
        let (x_lu, x_inv) = (lu.solve(&b), Factored::new(a).expect("regular").solve(&b));
        assert!(matches!(Factored::new(a), Some(Factored::Inverse(_))));
        for i in 0..4 {
            println!("x[{i}]: LU {} inverse {}", x_lu[i], x_inv[i]);
            assert!((x_lu[i] - x_inv[i]).abs() < 1e-14 * x_lu[i].abs().max(1.0));
        }
        // A·A⁻¹ = I.
        let inv = lu.inverse();
        for i in 0..4 {
            for j in 0..4 {
                let p: f64 = (0..4).map(|k| a[i][k] * inv[k][j]).sum();
                let want = if i == j { 1.0 } else { 0.0 };
                assert!((p - want).abs() < 1e-14, "(A·A⁻¹)[{i}][{j}] = {p}");
            }
        }
    }

    #[test]
    fn large_systems_keep_the_factors() {
        let mut a = [[0.0; 8]; 8];
        for (i, row) in a.iter_mut().enumerate() {
            row[i] = 2.0 + i as f64;
            row[(i + 1) % 8] = -1.0;
        }
        let b = [1.0; 8];
        let f = Factored::new(a).expect("regular");
        assert!(matches!(f, Factored::Lu(_)));
        let x = f.solve(&b);
        let r = matvec(&a, &x);
        for i in 0..8 {
            assert!((r[i] - b[i]).abs() < 1e-13, "residual {i}: {}", r[i] - b[i]);
        }
    }

    #[test]
    fn detects_singular_and_nan() {
        assert!(Factored::new([[1.0, 2.0], [2.0, 4.0]]).is_none());
        assert!(Lu::factor([[1.0, 2.0], [2.0, 4.0]]).is_none());
        assert!(Lu::factor([[f64::NAN, 0.0], [0.0, 1.0]]).is_none());
        assert!(Lu::factor([[0.0; 3]; 3]).is_none());
    }
}
