//! The [`OdeSystem`] trait and finite-difference derivatives.

/// Default per-component floor `scale_j` of the finite-difference increment
/// `δ_j = √ε · max(|y_j|, scale_j)` used by [`finite_difference_jacobian`]
/// (the same floor `1e-5` as `rodas.f`).
pub const DEFAULT_FD_SCALE: f64 = 1e-5;

/// A system of `N` first-order ODEs `dy/dt = f(t, y)`.
///
/// Only [`rhs`](OdeSystem::rhs) is required. The integrator calls the methods
/// through a generic parameter (static dispatch), so small implementations
/// are inlined into the stage loop.
pub trait OdeSystem<const N: usize> {
    /// Right-hand side `f(t, y)` of `dy/dt = f(t, y)`.
    ///
    /// May return non-finite values (NaN, ±∞) for states outside its domain;
    /// the integrator then rejects the step and retries with a smaller one.
    fn rhs(&self, t: f64, y: &[f64; N]) -> [f64; N];

    /// Jacobian `J[i][j] = ∂f_i/∂y_j` at `(t, y)`, where `f = f(t, y)` is
    /// passed in for reuse.
    ///
    /// Default: forward differences, [`finite_difference_jacobian`]
    /// (`N` extra `rhs` calls). Override with an analytic Jacobian, or with
    /// [`finite_difference_jacobian_scaled`] using state scales that suit the
    /// system's units.
    #[inline]
    fn jacobian(&self, t: f64, y: &[f64; N], f: &[f64; N]) -> [[f64; N]; N] {
        finite_difference_jacobian(self, t, y, f)
    }

    /// `f(t, y)` and the Jacobian together, as the integrator needs them at the start of a
    /// step. Default: [`rhs`](OdeSystem::rhs), then [`jacobian`](OdeSystem::jacobian). Override
    /// when both come cheaper from one pass (an analytic Jacobian that evaluates the same
    /// terms as `f`).
    #[inline]
    fn rhs_and_jacobian(&self, t: f64, y: &[f64; N]) -> ([f64; N], [[f64; N]; N]) {
        let f = self.rhs(t, y);
        let j = self.jacobian(t, y, &f);
        (f, j)
    }

    /// Explicit time derivative `∂f/∂t` at `(t, y)` (with `f = f(t, y)`), or
    /// `None` for an **autonomous** system (`∂f/∂t = 0`), which is the
    /// default and costs nothing.
    ///
    /// A non-autonomous system must return it for the method to keep order 4
    /// (the Rosenbrock stages contain the term `h·d_i·∂f/∂t`); an analytic
    /// value or `Some(finite_difference_time_derivative(self, t, y, f))`.
    #[inline]
    fn time_derivative(&self, t: f64, y: &[f64; N], f: &[f64; N]) -> Option<[f64; N]> {
        let _ = (t, y, f);
        None
    }

    /// The longest step the system allows from `(t, y)` (with `f = f(t, y)`), on top of the
    /// error control: for a right-hand side that changes sharply over a small, known range
    /// of a state, where the embedded error estimate of a step that jumps across it is not
    /// to be trusted. `f64::INFINITY` (the default): no bound.
    #[inline]
    fn max_step(&self, t: f64, y: &[f64; N], f: &[f64; N]) -> f64 {
        let _ = (t, y, f);
        f64::INFINITY
    }

    /// Whether a step from `(t, y)` may be explicit ([`Options::nonstiff_steps`](crate::Options)):
    /// `false` keeps it on the Rosenbrock method, for a range of the state where the
    /// right-hand side turns sharply and an explicit method's error estimate is the less
    /// reliable one. `true` (the default). Asked before f(t, y) is evaluated, so that a
    /// refusal costs no evaluation.
    #[inline]
    fn explicit_allowed(&self, t: f64, y: &[f64; N]) -> bool {
        let _ = (t, y);
        true
    }
}

/// Forward-difference Jacobian `J[i][j] ≈ (f_i(t, y + δ_j e_j) − f_i(t, y)) / δ_j`
/// with `δ_j = √ε · max(|y_j|, DEFAULT_FD_SCALE)`; `f` must be `f(t, y)`.
///
/// Costs `N` calls of `rhs`.
#[inline]
pub fn finite_difference_jacobian<S, const N: usize>(
    sys: &S,
    t: f64,
    y: &[f64; N],
    f: &[f64; N],
) -> [[f64; N]; N]
where
    S: OdeSystem<N> + ?Sized,
{
    finite_difference_jacobian_scaled(sys, t, y, f, &[DEFAULT_FD_SCALE; N])
}

/// Forward-difference Jacobian with increments `δ_j = √ε · max(|y_j|, scale_j)`,
/// where `scale_j > 0` is a typical magnitude of component `j` (choose it so
/// that a relative perturbation of `√ε` of `scale_j` is meaningful when
/// `y_j ≈ 0`). The increment is rounded so that `y_j + δ_j` is exact.
///
/// Costs `N` calls of `rhs`.
#[inline]
pub fn finite_difference_jacobian_scaled<S, const N: usize>(
    sys: &S,
    t: f64,
    y: &[f64; N],
    f: &[f64; N],
    scale: &[f64; N],
) -> [[f64; N]; N]
where
    S: OdeSystem<N> + ?Sized,
{
    finite_difference_jacobian_from(sys, t, y, f, scale, 0)
}

/// [`finite_difference_jacobian_scaled`] for the columns `first..N` only; the columns before
/// `first` are zero. For a system in which those states are held (their derivatives are
/// zero whatever the state), so that a linearly implicit step never moves them and their
/// columns multiply zero increments: `N − first` calls of `rhs`.
#[inline]
pub fn finite_difference_jacobian_from<S, const N: usize>(
    sys: &S,
    t: f64,
    y: &[f64; N],
    f: &[f64; N],
    scale: &[f64; N],
    first: usize,
) -> [[f64; N]; N]
where
    S: OdeSystem<N> + ?Sized,
{
    let sqrt_eps = f64::EPSILON.sqrt();
    let mut jac = [[0.0; N]; N];
    let mut yp = *y;
    for j in first..N {
        let yj = y[j];
        yp[j] = yj + sqrt_eps * yj.abs().max(scale[j]);
        let delta = yp[j] - yj;
        let fp = sys.rhs(t, &yp);
        let inv = 1.0 / delta;
        for (row, (fpi, fi)) in jac.iter_mut().zip(fp.iter().zip(f.iter())) {
            row[j] = (fpi - fi) * inv;
        }
        yp[j] = yj;
    }
    jac
}

/// Forward-difference time derivative `∂f/∂t ≈ (f(t + δ, y) − f(t, y)) / δ`
/// with `δ = √(ε · max(1e-5, |t|))` (the increment of `rodas.f`); `f` must be
/// `f(t, y)`. Costs one call of `rhs`.
#[inline]
pub fn finite_difference_time_derivative<S, const N: usize>(
    sys: &S,
    t: f64,
    y: &[f64; N],
    f: &[f64; N],
) -> [f64; N]
where
    S: OdeSystem<N> + ?Sized,
{
    let tp = t + (f64::EPSILON * t.abs().max(1e-5)).sqrt();
    let delta = tp - t;
    let fp = sys.rhs(tp, y);
    let mut out = [0.0; N];
    for i in 0..N {
        out[i] = (fp[i] - f[i]) / delta;
    }
    out
}

#[cfg(test)]
mod tests {
    use super::*;

    struct Nl;
    impl OdeSystem<2> for Nl {
        fn rhs(&self, t: f64, y: &[f64; 2]) -> [f64; 2] {
            [y[0] * y[1] + t.sin(), y[0].exp() - 3.0 * y[1] * y[1] * t]
        }
    }

    #[test]
    fn fd_jacobian_and_time_derivative_match_analytic() {
        let (t, y) = (0.7, [0.3, -1.2]);
        let f = Nl.rhs(t, &y);
        let j = Nl.jacobian(t, &y, &f);
        let exact = [[y[1], y[0]], [y[0].exp(), -6.0 * y[1] * t]];
        for i in 0..2 {
            for k in 0..2 {
                let e = (j[i][k] - exact[i][k]).abs();
                println!("J[{i}][{k}] = {} exact {} err {e:e}", j[i][k], exact[i][k]);
                assert!(e < 1e-6 * (1.0 + exact[i][k].abs()));
            }
        }
        let dt = finite_difference_time_derivative(&Nl, t, &y, &f);
        let exact_dt = [t.cos(), -3.0 * y[1] * y[1]];
        for i in 0..2 {
            let e = (dt[i] - exact_dt[i]).abs();
            println!("df/dt[{i}] = {} exact {} err {e:e}", dt[i], exact_dt[i]);
            assert!(e < 1e-6 * (1.0 + exact_dt[i].abs()));
        }
        assert_eq!(Nl.time_derivative(t, &y, &f), None);
    }

    /// Counts its right-hand sides.
    struct Counted(std::cell::Cell<usize>);
    impl OdeSystem<3> for Counted {
        fn rhs(&self, _t: f64, y: &[f64; 3]) -> [f64; 3] {
            self.0.set(self.0.get() + 1);
            [0.0, y[0] * y[2], y[1] - y[2] * y[2]]
        }
    }

    #[test]
    fn fd_jacobian_from_a_column_differences_only_the_rest() {
        let (t, y) = (0.0, [0.4, -1.5, 2.0]);
        let sys = Counted(std::cell::Cell::new(0));
        let f = sys.rhs(t, &y);
        let scale = [1.0; 3];
        sys.0.set(0);
        let full = finite_difference_jacobian_scaled(&sys, t, &y, &f, &scale);
        assert_eq!(sys.0.get(), 3);
        sys.0.set(0);
        let part = finite_difference_jacobian_from(&sys, t, &y, &f, &scale, 1);
        assert_eq!(sys.0.get(), 2, "one right-hand side fewer");
        for i in 0..3 {
            assert_eq!(part[i][0], 0.0, "column 0 is zero");
            assert_eq!(part[i][1..], full[i][1..], "row {i}");
        }
    }
}
