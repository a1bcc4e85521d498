//! ISO 6358 flow through a valve path (MODEL.md §14; ISO 6358-1:2013, ISO 8778 reference
//! atmosphere).
//!
//! With s ∈ [0, 1] the opening fraction of the path, C its sonic conductance when fully
//! open, r = p_low/p_high and T_up the upstream temperature, the flow from high to low
//! pressure is
//!
//! ```text
//! ṁ = s·C·ρ0·p_high·√(T0/T_up)·φ(r)
//! φ(r) = 1                                   r ≤ b          (choked)
//!      = (1 − ((r − b)/(1 − b))²)^m          b < r ≤ r_lam  (subsonic)
//!      = φ(r_lam)·(1 − r)/(1 − r_lam)        r_lam < r ≤ 1  (laminar)
//! ```
//!
//! ρ0 = 1.185 kg/m³ and T0 = 293.15 K. As for the orifice law, the laminar branch removes the
//! infinite slope of the subsonic branch at r → 1 (ISO 6358-3 uses the same device).

use crate::regime::{Boundaries, Regime};

/// Density of the ISO 8778 reference atmosphere, ρ0 [kg/m³].
pub const REFERENCE_DENSITY: f64 = 1.185;
/// Temperature of the ISO 8778 reference atmosphere, T0 \[K\].
pub const REFERENCE_TEMPERATURE: f64 = 293.15;
/// Absolute pressure of the ISO 8778 reference atmosphere, p0 \[Pa\].
pub const REFERENCE_PRESSURE: f64 = 100e3;

/// The ISO 6358 law of one valve path type.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Iso6358Law {
    /// Sonic conductance of a fully open path, C [m³/(s·Pa)].
    pub sonic_conductance: f64,
    /// Critical pressure ratio, b [–], in [0, 1).
    pub critical_ratio: f64,
    /// Subsonic index, m [–].
    pub subsonic_index: f64,
    /// Start of the laminar branch, r_lam ∈ (b, 1).
    pub laminar_ratio: f64,
    /// φ(r_lam)/(1 − r_lam).
    laminar_slope: f64,
}

impl Iso6358Law {
    /// The law for conductance C, critical ratio b, subsonic index m and laminar ratio r_lam.
    pub fn new(sonic_conductance: f64, critical_ratio: f64, subsonic_index: f64, laminar_ratio: f64) -> Self {
        let mut law = Iso6358Law {
            sonic_conductance,
            critical_ratio,
            subsonic_index,
            laminar_ratio,
            laminar_slope: 0.0,
        };
        law.laminar_slope = law.subsonic(laminar_ratio) / (1.0 - laminar_ratio);
        law
    }

    fn subsonic(&self, r: f64) -> f64 {
        let z = (r - self.critical_ratio) / (1.0 - self.critical_ratio);
        (1.0 - z * z).max(0.0).powf(self.subsonic_index)
    }

    /// φ(r) for r = p_low/p_high ∈ [0, 1].
    #[inline]
    pub fn flow_function(&self, r: f64) -> f64 {
        if r <= self.critical_ratio {
            1.0
        } else if r <= self.laminar_ratio {
            self.subsonic(r)
        } else {
            self.laminar_slope * (1.0 - r)
        }
    }

    /// The ratios b and r_lam where the law changes branch.
    #[inline]
    pub fn boundaries(&self) -> Boundaries {
        Boundaries { critical: self.critical_ratio, laminar: self.laminar_ratio }
    }

    /// Signed mass flow from node u to node d [kg/s] with opening fraction `opening`,
    /// pressures `p_up`, `p_down` \[Pa\] and the upstream temperature of the actual flow
    /// direction `temperature` \[K\].
    #[inline]
    pub fn mass_flow(&self, p_up: f64, p_down: f64, opening: f64, temperature: f64) -> f64 {
        self.mass_flow_in(Regime::of(p_up, p_down, self.boundaries()), p_up, p_down, opening, temperature)
    }

    /// [`Iso6358Law::mass_flow`] on the branch `regime`, continued analytically beyond it
    /// ([`crate::regime`]).
    #[inline]
    pub fn mass_flow_in(
        &self,
        regime: Regime,
        p_up: f64,
        p_down: f64,
        opening: f64,
        temperature: f64,
    ) -> f64 {
        if opening == 0.0 {
            return 0.0;
        }
        let c = opening
            * self.sonic_conductance
            * REFERENCE_DENSITY
            * (REFERENCE_TEMPERATURE / temperature).sqrt();
        match regime {
            Regime::ForwardChoked => c * p_up,
            Regime::ForwardSubsonic => c * p_up * self.subsonic(p_down / p_up),
            Regime::Laminar => c * self.laminar_slope * (p_up - p_down),
            Regime::ReverseSubsonic => -c * p_down * self.subsonic(p_up / p_down),
            Regime::ReverseChoked => -c * p_down,
        }
    }
}

/// Sonic conductance C [m³/(s·Pa)] of a valve whose catalogue gives the standard nominal flow
/// `nominal_flow` [m³/s, ANR: at ρ0, T0] at 6 bar gauge supply and a 1 bar pressure drop,
/// for critical ratio b and subsonic index m (the usual Festo and SMC datasheet figure, often
/// in l/min: divide by 60 000 for m³/s).
///
/// The nominal point has p_high = p0 + 6 bar, p_low = p0 + 5 bar (p0 = 1 bar), so
/// Q_N = C·p_high·φ(p_low/p_high) and C = Q_N / (p_high·φ).
pub fn sonic_conductance_from_nominal_flow(
    nominal_flow: f64,
    critical_ratio: f64,
    subsonic_index: f64,
) -> f64 {
    let p_high = REFERENCE_PRESSURE + 6e5;
    let p_low = REFERENCE_PRESSURE + 5e5;
    let law = Iso6358Law::new(1.0, critical_ratio, subsonic_index, 0.9999);
    nominal_flow / (p_high * law.flow_function(p_low / p_high))
}

#[cfg(test)]
mod tests {
    use super::*;

    fn law() -> Iso6358Law {
        Iso6358Law::new(1.38e-8, 0.3, 0.5, 0.999)
    }

    #[test]
    fn continuous_at_b_and_r_lam() {
        let l = law();
        for r in [l.critical_ratio, l.laminar_ratio] {
            let (a, b) = (l.flow_function(r - 1e-12), l.flow_function(r + 1e-12));
            assert!((a - b).abs() < 1e-5, "φ jumps at {r}: {a} vs {b}");
        }
        assert_eq!(l.flow_function(1.0), 0.0);
        assert_eq!(l.flow_function(0.1), 1.0);
    }

    #[test]
    fn subsonic_known_value() {
        // r = 0.65, b = 0.3, m = 0.5: φ = √(1 − (0.35/0.7)²) = √0.75
        assert!((law().flow_function(0.65) - 0.75f64.sqrt()).abs() < 1e-15);
    }

    #[test]
    fn choked_flow_known_value() {
        // ṁ = C·ρ0·p·√(T0/T) = 1.38e-8 · 1.185 · 6e5 at T = T0
        let q = law().mass_flow(6e5, 1e5, 1.0, 293.15);
        assert!((q - 1.38e-8 * 1.185 * 6e5).abs() < 1e-15, "q = {q}");
        assert_eq!(law().mass_flow(6e5, 1e5, 0.0, 293.15), 0.0);
        let q_half = law().mass_flow(6e5, 1e5, 0.5, 4.0 * 293.15);
        assert!((q_half - 0.25 * q).abs() < 1e-15, "s = 0.5 and T = 4·T0 give a quarter");
    }

    #[test]
    fn antisymmetric_and_zero_at_equal_pressure() {
        let l = law();
        assert_eq!(l.mass_flow(3e5, 3e5, 1.0, 293.15), 0.0);
        let (a, b) = (l.mass_flow(5e5, 2e5, 0.7, 293.15), l.mass_flow(2e5, 5e5, 0.7, 293.15));
        assert!((a + b).abs() < 1e-18);
    }

    #[test]
    fn nominal_flow_conversion_round_trips() {
        // A valve of 350 l/min ANR nominal flow with b = 0.3, m = 0.5.
        let qn = 350.0 / 60_000.0;
        let c = sonic_conductance_from_nominal_flow(qn, 0.3, 0.5);
        let back = c * (REFERENCE_PRESSURE + 6e5) * law().flow_function(6.0 / 7.0);
        assert!((back - qn).abs() < 1e-12 * qn, "{back} vs {qn}");
        // φ(6/7) = √(1 − ((6/7 − 0.3)/0.7)²) = 0.60540…, so C = 1.3765 dm³/(s·bar): the
        // default of valve.sonic_conductance (1.38) is this 350 l/min class of valve.
        assert!((c / 1e-8 - 1.3765).abs() < 1e-4, "C = {} dm³/(s·bar)", c / 1e-8);
    }
}
