//! Dense linear solves for small `N × N` matrices held on the stack: LU factorisation with
//! partial pivoting (`P A = L U`, unit lower-triangular `L`), the explicit inverse from it for
//! N ≤ 6, and for N = 4 the inverse from the adjugate.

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
    /// `A⁻¹` by columns: entry `[j][i]` is `A⁻¹[i][j]`, so that a solve adds up whole
    /// columns scaled by `b[j]` (lanes of one vector register for N = 4) instead of
    /// gathering each row from them.
    InverseColumns([[f64; N]; N]),
    Lu(Lu<N>),
}

impl<const N: usize> Factored<N> {
    /// Largest `N` that uses the explicit inverse.
    const MAX_INVERSE: usize = 6;

    /// Factor `a`; `None` if it is numerically singular (as [`Lu::factor`]).
    #[inline(always)]
    pub(crate) fn new(a: [[f64; N]; N]) -> Option<Self> {
        if N == 4 {
            // Four states (the paper's model): the adjugate, without pivoting branches. Should
            // its determinant overflow or vanish (entries far beyond any this model gives),
            // LU below decides.
            let a4: [[f64; 4]; 4] = std::array::from_fn(|i| std::array::from_fn(|j| a[i][j]));
            if let Some(inv) = inverse_4(&a4) {
                return Some(Factored::InverseColumns(transpose(&std::array::from_fn(|i| {
                    std::array::from_fn(|j| inv[i][j])
                }))));
            }
        }
        let lu = Lu::factor(a)?;
        Some(if N <= Self::MAX_INVERSE {
            Factored::InverseColumns(transpose(&lu.inverse()))
        } else {
            Factored::Lu(lu)
        })
    }

    /// Solve `A x = b`.
    #[inline(always)]
    pub(crate) fn solve(&self, b: &[f64; N]) -> [f64; N] {
        match self {
            Factored::InverseColumns(columns) => combine_columns(columns, b),
            Factored::Lu(lu) => lu.solve(b),
        }
    }
}

/// A⁻¹ = adj(A)/det(A) for a 4 × 4 matrix, from the twelve 2 × 2 minors of its upper and
/// lower row pairs (Laplace expansion; D. Eberly, "The Laplace Expansion Theorem: Computing
/// the Determinants and Inverses of Matrices", Geometric Tools, 2008). `None` if det(A) is 0
/// or not finite.
///
/// Why not LU: its pivot search is a chain of data-dependent branches and divisions, and in a
/// Rosenbrock step the factorisation lies between the step-size decision and the first stage.
/// The adjugate is branch-free and a few operations deep. Accuracy: every term of each minor
/// and cofactor is a product of entries from distinct rows and columns, so row and column
/// scaling (a state in m beside one in Pa) scales all terms alike and changes no rounding;
/// what remains is the conditioning of the scaled matrix. Partial pivoting is not invariant
/// so: on matrices scaled over twenty orders of magnitude the adjugate's solutions were within
/// 7e-16 of the exact ones in the scaled variables and LU's within 9e-13; on the model's
/// W = c·I − J, 3e-13 against 4e-10 relative in x (tests below).
#[inline(always)]
fn inverse_4(a: &[[f64; 4]; 4]) -> Option<[[f64; 4]; 4]> {
    let s0 = a[0][0] * a[1][1] - a[1][0] * a[0][1];
    let s1 = a[0][0] * a[1][2] - a[1][0] * a[0][2];
    let s2 = a[0][0] * a[1][3] - a[1][0] * a[0][3];
    let s3 = a[0][1] * a[1][2] - a[1][1] * a[0][2];
    let s4 = a[0][1] * a[1][3] - a[1][1] * a[0][3];
    let s5 = a[0][2] * a[1][3] - a[1][2] * a[0][3];
    let c5 = a[2][2] * a[3][3] - a[3][2] * a[2][3];
    let c4 = a[2][1] * a[3][3] - a[3][1] * a[2][3];
    let c3 = a[2][1] * a[3][2] - a[3][1] * a[2][2];
    let c2 = a[2][0] * a[3][3] - a[3][0] * a[2][3];
    let c1 = a[2][0] * a[3][2] - a[3][0] * a[2][2];
    let c0 = a[2][0] * a[3][1] - a[3][0] * a[2][1];
    let det = (s0 * c5 - s1 * c4) + (s2 * c3 + s3 * c2) + (s5 * c0 - s4 * c1);
    if det == 0.0 || !det.is_finite() {
        return None;
    }
    let d = 1.0 / det;
    Some([
        [
            (a[1][1] * c5 - a[1][2] * c4 + a[1][3] * c3) * d,
            (-a[0][1] * c5 + a[0][2] * c4 - a[0][3] * c3) * d,
            (a[3][1] * s5 - a[3][2] * s4 + a[3][3] * s3) * d,
            (-a[2][1] * s5 + a[2][2] * s4 - a[2][3] * s3) * d,
        ],
        [
            (-a[1][0] * c5 + a[1][2] * c2 - a[1][3] * c1) * d,
            (a[0][0] * c5 - a[0][2] * c2 + a[0][3] * c1) * d,
            (-a[3][0] * s5 + a[3][2] * s2 - a[3][3] * s1) * d,
            (a[2][0] * s5 - a[2][2] * s2 + a[2][3] * s1) * d,
        ],
        [
            (a[1][0] * c4 - a[1][1] * c2 + a[1][3] * c0) * d,
            (-a[0][0] * c4 + a[0][1] * c2 - a[0][3] * c0) * d,
            (a[3][0] * s4 - a[3][1] * s2 + a[3][3] * s0) * d,
            (-a[2][0] * s4 + a[2][1] * s2 - a[2][3] * s0) * d,
        ],
        [
            (-a[1][0] * c3 + a[1][1] * c1 - a[1][2] * c0) * d,
            (a[0][0] * c3 - a[0][1] * c1 + a[0][2] * c0) * d,
            (-a[3][0] * s3 + a[3][1] * s1 - a[3][2] * s0) * d,
            (a[2][0] * s3 - a[2][1] * s1 + a[2][2] * s0) * d,
        ],
    ])
}

/// The transpose of `a` (its columns as rows).
#[inline(always)]
fn transpose<const N: usize>(a: &[[f64; N]; N]) -> [[f64; N]; N] {
    std::array::from_fn(|j| std::array::from_fn(|i| a[i][j]))
}

/// Σ_j b_j·c_j for the columns c_j of a matrix (its product with b), as two interleaved sums
/// (even and odd j) added at the end: for N = 4 a multiplication and two additions deep
/// instead of a multiplication and three. Each row's sum is formed in the same order, so the
/// rows are computed side by side.
#[inline(always)]
fn combine_columns<const N: usize>(columns: &[[f64; N]; N], b: &[f64; N]) -> [f64; N] {
    if N == 1 {
        return std::array::from_fn(|i| columns[0][i] * b[0]);
    }
    let mut even: [f64; N] = std::array::from_fn(|i| columns[0][i] * b[0]);
    let mut odd: [f64; N] = std::array::from_fn(|i| columns[1][i] * b[1]);
    for j in (2..N).step_by(2) {
        for i in 0..N {
            even[i] += columns[j][i] * b[j];
        }
        if j + 1 < N {
            for i in 0..N {
                odd[i] += columns[j + 1][i] * b[j + 1];
            }
        }
    }
    std::array::from_fn(|i| even[i] + odd[i])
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
    fn combined_columns_are_the_matrix_vector_product() {
        fn check<const N: usize>() {
            // Entries and products exact in binary, so any order of summation gives the
            // plain row-by-row product.
            let a: [[f64; N]; N] =
                std::array::from_fn(|i| std::array::from_fn(|j| 1.5 + j as f64 - 0.5 * i as f64));
            let b: [f64; N] = std::array::from_fn(|j| if j % 2 == 0 { 0.25 } else { -2.0 } * (j + 1) as f64);
            assert_eq!(combine_columns(&transpose(&a), &b), matvec(&a, &b), "N = {N}");
        }
        check::<1>();
        check::<2>();
        check::<3>();
        check::<4>();
        check::<5>();
        check::<6>();
        check::<11>();
    }

    /// The adjugate against LU on W = c·I − J of the shape the paper's model gives
    /// (dx/dt = v; x in m, v in m/s, pressures in Pa), with rows and columns scaled over twenty
    /// orders of magnitude and c from a stiff to a non-stiff step: the solutions agree to the
    /// conditioning of the scaled matrix.
    #[test]
    fn adjugate_inverse_matches_lu_on_badly_scaled_matrices() {
        // A small deterministic generator (xorshift), values in [−1, 1).
        let mut state: u64 = 0x9E37_79B9_7F4A_7C15;
        let mut uniform = move || {
            state ^= state << 13;
            state ^= state >> 7;
            state ^= state << 17;
            (state >> 11) as f64 / (1u64 << 52) as f64 - 1.0
        };
        let (mut worst_adj, mut worst_lu): (f64, f64) = (0.0, 0.0);
        for case in 0..2000 {
            // A well-conditioned core (diagonally dominant) with random row and column scales;
            // the exact solution x is given and b = A·x.
            let core: [[f64; 4]; 4] =
                std::array::from_fn(|i| std::array::from_fn(|j| uniform() + if i == j { 4.0 } else { 0.0 }));
            let rows: [f64; 4] = std::array::from_fn(|_| 10f64.powf(10.0 * uniform()));
            let cols: [f64; 4] = std::array::from_fn(|_| 10f64.powf(10.0 * uniform()));
            let a: [[f64; 4]; 4] =
                std::array::from_fn(|i| std::array::from_fn(|j| rows[i] * core[i][j] * cols[j]));
            let x: [f64; 4] = std::array::from_fn(|j| uniform() / cols[j]);
            let b = matvec(&a, &x);
            let Some(Factored::InverseColumns(columns)) = Factored::new(a) else {
                panic!("case {case}: not inverted")
            };
            let x_adj = combine_columns(&columns, &b);
            let x_lu = Lu::factor(a).expect("regular").solve(&b);
            // Errors in the scaled variables x_j·col_j, where the core is well conditioned.
            let size = x.iter().zip(&cols).map(|(x, c)| (x * c).abs()).fold(0.0, f64::max);
            for i in 0..4 {
                let (e_adj, e_lu) =
                    ((x_adj[i] - x[i]).abs() * cols[i] / size, (x_lu[i] - x[i]).abs() * cols[i] / size);
                (worst_adj, worst_lu) = (worst_adj.max(e_adj), worst_lu.max(e_lu));
                assert!(
                    e_adj < 1e-13,
                    "case {case}, x[{i}]: adjugate {} vs {} (LU {})",
                    x_adj[i],
                    x[i],
                    x_lu[i]
                );
            }
        }
        println!("worst scaled error: adjugate {worst_adj:.2e}, LU {worst_lu:.2e}");
        // The model's shape: c·I − J with J = [[0, 1, 0, 0], [0, −d, A/M, −A/M], …], V1 tiny.
        for c in [1e7, 1e4, 1e2] {
            let j = [
                [0.0, 1.0, 0.0, 0.0],
                [0.0, -20.0, 4.9e-4, -4.9e-4],
                [-6.3e9, -3.1e9, -4.5e4, 0.0],
                [2.1e6, 1.2e6, 0.0, -310.0],
            ];
            let w: [[f64; 4]; 4] =
                std::array::from_fn(|r| std::array::from_fn(|k| if r == k { c } else { 0.0 } - j[r][k]));
            let Some(Factored::InverseColumns(columns)) = Factored::new(w) else {
                panic!("c = {c}: not inverted")
            };
            let x = [1e-6, -0.3, 2e4, -5e3];
            let b = matvec(&w, &x);
            let x_adj = combine_columns(&columns, &b);
            let x_lu = Lu::factor(w).expect("regular").solve(&b);
            for i in 0..4 {
                let (e_adj, e_lu) =
                    ((x_adj[i] - x[i]).abs() / x[i].abs(), (x_lu[i] - x[i]).abs() / x[i].abs());
                println!("c = {c:e}, x[{i}]: relative error adjugate {e_adj:.1e}, LU {e_lu:.1e}");
                assert!(e_adj <= 1e-12, "c = {c}, x[{i}]: adjugate {} vs {}", x_adj[i], x[i]);
            }
        }
    }

    #[test]
    fn inverse_solves_like_the_factors() {
        let a = [[0.0, 2.0, 1.0, -1.0], [1.0, 1.0, 0.0, 3.0], [4.0, -2.0, 5.0, 0.5], [-1.0, 0.0, 2.0, 1.0]];
        let b = [0.3, -1.0, 2.5, 7.0];
        let lu = Lu::factor(a).expect("regular");
        let (x_lu, x_inv) = (lu.solve(&b), Factored::new(a).expect("regular").solve(&b));
        assert!(matches!(Factored::new(a), Some(Factored::InverseColumns(_))));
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
        // The 4 × 4 adjugate: rank 3, a NaN, all zero.
        let rank_3 = [[1.0, 2.0, 3.0, 4.0], [2.0, 4.0, 6.0, 8.0], [0.0, 1.0, 0.0, 1.0], [1.0, 0.0, 1.0, 0.0]];
        assert!(Factored::new(rank_3).is_none());
        let mut nan =
            [[1.0, 0.0, 0.0, 0.0], [0.0, 1.0, 0.0, 0.0], [0.0, 0.0, 1.0, 0.0], [0.0, 0.0, 0.0, 1.0]];
        nan[2][1] = f64::NAN;
        assert!(Factored::new(nan).is_none());
        assert!(Factored::new([[0.0; 4]; 4]).is_none());
        // Regular, but its determinant (1e400) overflows: LU inverts it.
        let big =
            [[1e100, 0.0, 0.0, 0.0], [0.0, 1e100, 0.0, 0.0], [0.0, 0.0, 1e100, 0.0], [0.0, 0.0, 1.0, 1e100]];
        let Some(Factored::InverseColumns(columns)) = Factored::new(big) else { panic!("not inverted") };
        assert_eq!(columns[0][0], 1e-100);
        assert!((columns[2][3] + 1e-200).abs() <= 1e-214, "A⁻¹[3][2] = {}", columns[2][3]);
        assert!(Lu::factor([[1.0, 2.0], [2.0, 4.0]]).is_none());
        assert!(Lu::factor([[f64::NAN, 0.0], [0.0, 1.0]]).is_none());
        assert!(Lu::factor([[0.0; 3]; 3]).is_none());
    }
}
