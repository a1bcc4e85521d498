//! Test support for the analytic Jacobians (the one pass and the energy level): a scenario
//! with every term of the equations on, and a check against central differences.

use crate::params::{Scenario, ThermodynamicModel};

/// The default scenario on `level` with every term on: a spring, an incline, a rod on side 2,
/// leakage (the default gap).
pub(crate) fn every_term(level: ThermodynamicModel) -> Scenario {
    let mut s = Scenario::default();
    s.params.load.spring_stiffness = 800.0;
    s.params.load.spring_position = 0.1;
    s.params.load.inclination = 0.3;
    s.params.cylinder.rod_diameter = 8e-3;
    s.params.cylinder.rod_side = crate::params::RodSide::Two;
    s.params.thermodynamics.model = level;
    s.validate().expect("valid");
    s
}

/// Checks `jacobian` against central differences of `f` at `y`, for the columns `first..N`,
/// with steps of 1e-6 of each state's scale and in units of the scales
/// (∂f_r/∂y_c · scale_c/scale_r): each entry within 1e-5 of its size plus the largest scaled
/// derivative. `f` is evaluated on the same flow branches, so the caller keeps `y` away from
/// kinks. `Err` names the first entry off.
pub(crate) fn matches_central_differences<const N: usize>(
    jacobian: &[[f64; N]; N],
    f: impl Fn(&[f64; N]) -> [f64; N],
    y: &[f64; N],
    scales: &[f64; N],
    first: usize,
) -> Result<(), String> {
    let f0 = f(y);
    let f_scale = f0.iter().zip(scales).map(|(f, s)| (f / s).abs()).fold(1.0, f64::max);
    for c in first..N {
        let d = 1e-6 * scales[c];
        let shifted = |sign: f64| {
            let mut z = *y;
            z[c] += sign * d;
            f(&z)
        };
        let (up, down) = (shifted(1.0), shifted(-1.0));
        for r in 0..N {
            let fd = (up[r] - down[r]) / (2.0 * d) * scales[c] / scales[r];
            let an = jacobian[r][c] * scales[c] / scales[r];
            if (an - fd).abs() > 1e-5 * (fd.abs() + f_scale) {
                return Err(format!("J[{r}][{c}]: analytic {an}, central difference {fd} (scaled)"));
            }
        }
    }
    Ok(())
}
