//! The named state and its flat layout (MODEL.md §1, §13).
//!
//! The solver sees a flat vector; the physics sees [`State`]. The layout is fixed by the
//! thermodynamic level and the valve dynamics: y = (x, v, p1, p2) on the isothermal and
//! polytropic levels, and y = (x, v, p1, p2, T1, T2) on the energy level; second-order valve
//! dynamics (`valve.dynamics = "second_order"`, [`crate::spool`]) append the spool position and
//! rate (s, ṡ), giving 6 or 8 states. [`Layout`] maps names to indices and gives the CSV
//! headers and units.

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
    /// Normalised spool position, s [–]: 0 centre, ±1 the ends of the stroke (second-order
    /// valve dynamics; 0 otherwise).
    pub spool: f64,
    /// Spool rate, ṡ = ds/dt [1/s] (second-order valve dynamics; 0 otherwise).
    pub spool_rate: f64,
}

/// Which states the solver integrates.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub enum Layout {
    /// (x, v, p1, p2).
    Mechanical,
    /// (x, v, p1, p2, T1, T2).
    WithTemperatures,
    /// (x, v, p1, p2, s, ṡ).
    MechanicalWithSpool,
    /// (x, v, p1, p2, T1, T2, s, ṡ).
    WithTemperaturesAndSpool,
}

impl Layout {
    /// Largest number of states of any layout.
    pub const MAX_LEN: usize = 8;

    /// Number of states.
    pub fn len(self) -> usize {
        match self {
            Layout::Mechanical => 4,
            Layout::WithTemperatures | Layout::MechanicalWithSpool => 6,
            Layout::WithTemperaturesAndSpool => 8,
        }
    }

    /// Whether T1, T2 are states (slots 4, 5).
    pub fn has_temperatures(self) -> bool {
        matches!(self, Layout::WithTemperatures | Layout::WithTemperaturesAndSpool)
    }

    /// Whether the spool position and rate are states (the last two slots).
    pub fn has_spool(self) -> bool {
        matches!(self, Layout::MechanicalWithSpool | Layout::WithTemperaturesAndSpool)
    }

    /// The layout of a thermodynamic level with (`temperatures`) or without chamber
    /// temperatures, with or without spool states.
    pub fn of(temperatures: bool, spool: bool) -> Layout {
        match (temperatures, spool) {
            (false, false) => Layout::Mechanical,
            (true, false) => Layout::WithTemperatures,
            (false, true) => Layout::MechanicalWithSpool,
            (true, true) => Layout::WithTemperaturesAndSpool,
        }
    }

    /// Reads a flat vector of this layout; `temperature` fills T1, T2 when the layout has
    /// none, and s, ṡ are 0 when it has no spool.
    #[inline]
    pub fn read(self, y: &[f64], temperature: f64) -> State {
        let (t1, t2) = if self.has_temperatures() { (y[4], y[5]) } else { (temperature, temperature) };
        let (spool, spool_rate) =
            if self.has_spool() { (y[y.len() - 2], y[y.len() - 1]) } else { (0.0, 0.0) };
        State { x: y[0], v: y[1], p1: y[2], p2: y[3], t1, t2, spool, spool_rate }
    }

    /// Writes the states of this layout into `y` (of length [`Layout::len`]).
    #[inline]
    pub fn write(self, s: &State, y: &mut [f64]) {
        y[..4].copy_from_slice(&[s.x, s.v, s.p1, s.p2]);
        if self.has_temperatures() {
            (y[4], y[5]) = (s.t1, s.t2);
        }
        if self.has_spool() {
            let n = y.len();
            (y[n - 2], y[n - 1]) = (s.spool, s.spool_rate);
        }
    }

    /// The flat vector of this layout (`N` = [`Layout::len`]).
    #[inline]
    pub fn vector<const N: usize>(self, s: &State) -> [f64; N] {
        let mut y = [0.0; N];
        self.write(s, &mut y);
        y
    }

    /// Never empty; for clippy's `len_without_is_empty`.
    pub fn is_empty(self) -> bool {
        false
    }

    /// CSV names and SI units of the states, in solver order.
    pub fn columns(self) -> &'static [(&'static str, &'static str)] {
        const ALL: [(&str, &str); 8] = [
            ("x", "m"),
            ("v", "m/s"),
            ("p1", "Pa"),
            ("p2", "Pa"),
            ("T1", "K"),
            ("T2", "K"),
            ("spool", "–"),
            ("spool_rate", "1/s"),
        ];
        const SPOOL: [(&str, &str); 6] =
            [("x", "m"), ("v", "m/s"), ("p1", "Pa"), ("p2", "Pa"), ("spool", "–"), ("spool_rate", "1/s")];
        match self {
            Layout::MechanicalWithSpool => &SPOOL,
            _ => &ALL[..self.len()],
        }
    }
}

impl State {
    /// Reads a flat vector of 4 or 6 states of a layout without spool ([`Layout::Mechanical`]
    /// or [`Layout::WithTemperatures`]); `temperature` fills T1, T2 when absent. For any
    /// layout use [`Layout::read`].
    #[inline]
    pub fn from_slice(y: &[f64], temperature: f64) -> State {
        let (t1, t2) = if y.len() >= 6 { (y[4], y[5]) } else { (temperature, temperature) };
        State { x: y[0], v: y[1], p1: y[2], p2: y[3], t1, t2, spool: 0.0, spool_rate: 0.0 }
    }

    /// Writes the first `y.len()` (4 or 6) states of a layout without spool into `y` (for any
    /// layout use [`Layout::write`]).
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
    /// Stuck by static friction in mid-stroke (friction_model = stribeck, model-reference.md §15.3):
    /// x fixed, v = 0, dx/dt = dv/dt = 0 while |F_net| ≤ F_S.
    Stuck,
}

#[cfg(test)]
mod tests {
    use super::*;

    #[test]
    fn round_trip_through_both_layouts() {
        let s =
            State { x: 0.1, v: -0.2, p1: 3e5, p2: 4e5, t1: 300.0, t2: 280.0, spool: 0.0, spool_rate: 0.0 };
        let y4: [f64; 4] = s.to_vector();
        assert_eq!(State::from_slice(&y4, 293.15), State { t1: 293.15, t2: 293.15, ..s });
        let y6: [f64; 6] = s.to_vector();
        assert_eq!(State::from_slice(&y6, 293.15), s);
        assert_eq!(Layout::WithTemperatures.columns().len(), 6);
        assert_eq!(Layout::Mechanical.columns()[3], ("p2", "Pa"));
    }

    #[test]
    fn spool_layouts_put_the_spool_last() {
        let s =
            State { x: 0.1, v: -0.2, p1: 3e5, p2: 4e5, t1: 300.0, t2: 280.0, spool: 0.5, spool_rate: -7.0 };
        let y6: [f64; 6] = Layout::MechanicalWithSpool.vector(&s);
        assert_eq!(y6, [0.1, -0.2, 3e5, 4e5, 0.5, -7.0]);
        assert_eq!(Layout::MechanicalWithSpool.read(&y6, 293.15), State { t1: 293.15, t2: 293.15, ..s });
        let y8: [f64; 8] = Layout::WithTemperaturesAndSpool.vector(&s);
        assert_eq!(Layout::WithTemperaturesAndSpool.read(&y8, 0.0), s);
        let y6t: [f64; 6] = Layout::WithTemperatures.vector(&s);
        assert_eq!(Layout::WithTemperatures.read(&y6t, 0.0), State { spool: 0.0, spool_rate: 0.0, ..s });
        for layout in [Layout::MechanicalWithSpool, Layout::WithTemperaturesAndSpool] {
            let cols = layout.columns();
            assert_eq!(cols.len(), layout.len());
            assert_eq!(&cols[cols.len() - 2..], [("spool", "–"), ("spool_rate", "1/s")]);
        }
    }
}
