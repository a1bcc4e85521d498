//! Test problems with known solutions, shared by the integration tests.
#![allow(dead_code)]

use pneusim_ode::OdeSystem;

/// y' = −y + sin t, y(0) = 1 (non-autonomous, analytic ∂f/∂y and ∂f/∂t).
pub struct ForcedDecay;
impl ForcedDecay {
    pub fn exact(t: f64) -> f64 {
        0.5 * (t.sin() - t.cos()) + 1.5 * (-t).exp()
    }
}
impl OdeSystem<1> for ForcedDecay {
    fn rhs(&self, t: f64, y: &[f64; 1]) -> [f64; 1] {
        [-y[0] + t.sin()]
    }
    fn jacobian(&self, _t: f64, _y: &[f64; 1], _f: &[f64; 1]) -> [[f64; 1]; 1] {
        [[-1.0]]
    }
    fn time_derivative(&self, t: f64, _y: &[f64; 1], _f: &[f64; 1]) -> Option<[f64; 1]> {
        Some([t.cos()])
    }
}

/// Nonlinear, non-autonomous: y' = −(y − sin t)² + cos t, exact y = 1/(1+t) + sin t.
pub struct NonlinearForced;
impl NonlinearForced {
    pub fn exact(t: f64) -> f64 {
        1.0 / (1.0 + t) + t.sin()
    }
}
impl OdeSystem<1> for NonlinearForced {
    fn rhs(&self, t: f64, y: &[f64; 1]) -> [f64; 1] {
        let d = y[0] - t.sin();
        [-d * d + t.cos()]
    }
    fn jacobian(&self, t: f64, y: &[f64; 1], _f: &[f64; 1]) -> [[f64; 1]; 1] {
        [[-2.0 * (y[0] - t.sin())]]
    }
    fn time_derivative(&self, t: f64, y: &[f64; 1], _f: &[f64; 1]) -> Option<[f64; 1]> {
        Some([2.0 * (y[0] - t.sin()) * t.cos() - t.sin()])
    }
}

/// Kepler problem on the circular orbit: y = (q1, q2, p1, p2), y(0) = (1, 0, 0, 1),
/// exact (cos t, sin t, −sin t, cos t). Nonlinear, autonomous, default FD Jacobian.
pub struct Kepler;
impl Kepler {
    pub fn exact(t: f64) -> [f64; 4] {
        [t.cos(), t.sin(), -t.sin(), t.cos()]
    }
}
impl OdeSystem<4> for Kepler {
    fn rhs(&self, _t: f64, y: &[f64; 4]) -> [f64; 4] {
        let r2 = y[0] * y[0] + y[1] * y[1];
        let r3 = r2 * r2.sqrt();
        [y[2], y[3], -y[0] / r3, -y[1] / r3]
    }
}

/// Robertson chemical kinetics (stiff).
pub struct Robertson;
impl OdeSystem<3> for Robertson {
    fn rhs(&self, _t: f64, y: &[f64; 3]) -> [f64; 3] {
        let r1 = 0.04 * y[0];
        let r2 = 1e4 * y[1] * y[2];
        let r3 = 3e7 * y[1] * y[1];
        [-r1 + r2, r1 - r2 - r3, r3]
    }
    fn jacobian(&self, _t: f64, y: &[f64; 3], _f: &[f64; 3]) -> [[f64; 3]; 3] {
        [
            [-0.04, 1e4 * y[2], 1e4 * y[1]],
            [0.04, -1e4 * y[2] - 6e7 * y[1], -1e4 * y[1]],
            [0.0, 6e7 * y[1], 0.0],
        ]
    }
}

/// Van der Pol in Hairer's scaled form: y1' = y2, y2' = ((1 − y1²) y2 − y1)/ε.
pub struct VanDerPol {
    pub eps: f64,
}
impl OdeSystem<2> for VanDerPol {
    fn rhs(&self, _t: f64, y: &[f64; 2]) -> [f64; 2] {
        [y[1], ((1.0 - y[0] * y[0]) * y[1] - y[0]) / self.eps]
    }
    fn jacobian(&self, _t: f64, y: &[f64; 2], _f: &[f64; 2]) -> [[f64; 2]; 2] {
        [[0.0, 1.0], [(-2.0 * y[0] * y[1] - 1.0) / self.eps, (1.0 - y[0] * y[0]) / self.eps]]
    }
}

/// y' = −λ (y − cos t), y(0) = 1.
pub struct StiffLinear {
    pub lambda: f64,
    /// Use the finite-difference ∂f/∂t instead of the analytic one.
    pub fd_time: bool,
}
impl StiffLinear {
    pub fn exact(&self, t: f64) -> f64 {
        let l = self.lambda;
        let l2 = l * l;
        (l2 * t.cos() + l * t.sin()) / (l2 + 1.0) + (-l * t).exp() / (l2 + 1.0)
    }
}
impl OdeSystem<1> for StiffLinear {
    fn rhs(&self, t: f64, y: &[f64; 1]) -> [f64; 1] {
        [-self.lambda * (y[0] - t.cos())]
    }
    fn jacobian(&self, _t: f64, _y: &[f64; 1], _f: &[f64; 1]) -> [[f64; 1]; 1] {
        [[-self.lambda]]
    }
    fn time_derivative(&self, t: f64, y: &[f64; 1], f: &[f64; 1]) -> Option<[f64; 1]> {
        if self.fd_time {
            Some(pneusim_ode::finite_difference_time_derivative(self, t, y, f))
        } else {
            Some([-self.lambda * t.sin()])
        }
    }
}

pub fn max_abs_diff<const N: usize>(a: &[f64; N], b: &[f64; N]) -> f64 {
    a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max)
}

/// Observed orders log2(e_k / e_{k+1}) for errors at halved step sizes.
pub fn observed_orders(errs: &[f64]) -> Vec<f64> {
    errs.windows(2).map(|w| (w[0] / w[1]).log2()).collect()
}

/// Format a list of numbers in exponent notation.
pub fn fe(v: &[f64]) -> String {
    let parts: Vec<String> = v.iter().map(|x| format!("{x:.3e}")).collect();
    format!("[{}]", parts.join(", "))
}

/// [`Kepler`] with its analytic Jacobian.
pub struct KeplerAnalytic;
impl OdeSystem<4> for KeplerAnalytic {
    fn rhs(&self, t: f64, y: &[f64; 4]) -> [f64; 4] {
        Kepler.rhs(t, y)
    }
    fn jacobian(&self, _t: f64, y: &[f64; 4], _f: &[f64; 4]) -> [[f64; 4]; 4] {
        let (x, z) = (y[0], y[1]);
        let r2 = x * x + z * z;
        let r3 = r2 * r2.sqrt();
        let r5 = r3 * r2;
        [
            [0.0, 0.0, 1.0, 0.0],
            [0.0, 0.0, 0.0, 1.0],
            [-1.0 / r3 + 3.0 * x * x / r5, 3.0 * x * z / r5, 0.0, 0.0],
            [3.0 * x * z / r5, -1.0 / r3 + 3.0 * z * z / r5, 0.0, 0.0],
        ]
    }
}
