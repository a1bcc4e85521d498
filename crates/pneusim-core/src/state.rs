//! The named state and its flat layout (MODEL.md §1, §13).
//!
//! The solver sees a flat vector; the physics sees [`State`]. The layout is fixed by the
//! thermodynamic level: y = (x, v, p1, p2) on the isothermal and polytropic levels, and
//! y = (x, v, p1, p2, T1, T2) on the energy level. [`Layout`] maps names to indices and gives
//! the CSV headers and units.

/// Named state. On levels without chamber temperatures, `t1` and `t2` hold the gas
/// temperature T.
#[derive(Debug, Clone, Copy, PartialEq, Default)]
pub struct State {
    /// Piston position, x [m]; 0 at the left stop, L at the right.
    pub x: f64,
    /// Piston velocity, v = dx/dt [m/s].
    pub v: f64,
    /// Pressure in chamber 1 (pushes toward +x), p1 [Pa, absolute].
    pub p1: f64,
    /// Pressure in chamber 2, p2 [Pa, absolute].
    pub p2: f64,
    /// Temperature of the air in chamber 1, T1 [K].
    pub t1: f64,
    /// Temperature of the air in chamber 2, T2 [K].
    pub t2: f64,
}

/// Which states the solver integrates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// (x, v, p1, p2).
    Mechanical,
    /// (x, v, p1, p2, T1, T2).
    WithTemperatures,
}

impl Layout {
    /// Largest number of states of any layout.
    pub const MAX_LEN: usize = 6;

    /// Number of states.
    pub fn len(self) -> usize {
        match self {
            Layout::Mechanical => 4,
            Layout::WithTemperatures => 6,
        }
    }

    /// Never empty; for clippy's `len_without_is_empty`.
    pub fn is_empty(self) -> bool {
        false
    }

    /// CSV names and SI units of the states, in solver order.
    pub fn columns(self) -> &'static [(&'static str, &'static str)] {
        const ALL: [(&str, &str); 6] =
            [("x", "m"), ("v", "m/s"), ("p1", "Pa"), ("p2", "Pa"), ("T1", "K"), ("T2", "K")];
        &ALL[..self.len()]
    }
}

impl State {
    /// Reads a flat vector of 4 or 6 states; `temperature` fills T1, T2 when absent.
    #[inline]
    pub fn from_slice(y: &[f64], temperature: f64) -> State {
        let (t1, t2) = if y.len() >= 6 { (y[4], y[5]) } else { (temperature, temperature) };
        State { x: y[0], v: y[1], p1: y[2], p2: y[3], t1, t2 }
    }

    /// Writes the first `y.len()` (4 or 6) states into `y`.
    #[inline]
    pub fn write(&self, y: &mut [f64]) {
        let all = [self.x, self.v, self.p1, self.p2, self.t1, self.t2];
        let n = y.len();
        y.copy_from_slice(&all[..n]);
    }

    /// The flat vector of `N` (4 or 6) states.
    #[inline]
    pub fn to_vector<const N: usize>(&self) -> [f64; N] {
        let mut y = [0.0; N];
        self.write(&mut y);
        y
    }
}

/// Mode of the end-stop machine (MODEL.md §6).
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Mode {
    /// The piston moves freely: dx/dt = v, M·dv/dt = F_c − F_f(v) − F_load.
    Free,
    /// Resting at x = 0: dx/dt = dv/dt = 0.
    AtLeftStop,
    /// Resting at x = L: dx/dt = dv/dt = 0.
    AtRightStop,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_through_both_layouts() {
        let s = State { x: 0.1, v: -0.2, p1: 3e5, p2: 4e5, t1: 300.0, t2: 280.0 };
        let y4: [f64; 4] = s.to_vector();
        assert_eq!(State::from_slice(&y4, 293.15), State { t1: 293.15, t2: 293.15, ..s });
        let y6: [f64; 6] = s.to_vector();
        assert_eq!(State::from_slice(&y6, 293.15), s);
        assert_eq!(Layout::WithTemperatures.columns().len(), 6);
        assert_eq!(Layout::Mechanical.columns()[3], ("p2", "Pa"));
    }
}
