//! Constants of the orifice flow law derived from the gas properties (MODEL.md §2).

use crate::params::Gas;

/// C1, C2 and b of the orifice law, computed from γ and R (never hard-coded).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct FlowConstants {
    /// Choked flow constant, C1 = √( γ/R · (2/(γ+1))^((γ+1)/(γ−1)) ) [√(kg·K/J)].
    pub choked: f64,
    /// Subsonic flow constant, C2 = √( 2γ / (R(γ−1)) ) [√(kg·K/J)].
    pub subsonic: f64,
    /// Critical pressure ratio, b = (2/(γ+1))^(γ/(γ−1)) [–].
    pub critical_ratio: f64,
}

impl FlowConstants {
    /// Constants for a gas with ratio of specific heats γ and gas constant R.
    pub fn new(gas: &Gas) -> Self {
        let g = gas.heat_capacity_ratio;
        let r = gas.gas_constant;
        let base = 2.0 / (g + 1.0);
        FlowConstants {
            choked: (g / r * base.powf((g + 1.0) / (g - 1.0))).sqrt(),
            subsonic: (2.0 * g / (r * (g - 1.0))).sqrt(),
            critical_ratio: base.powf(g / (g - 1.0)),
        }
    }
}

#[cfg(test)]
mod tests {
    use super::*;

    fn air() -> Gas {
        Gas { gas_constant: 287.05, heat_capacity_ratio: 1.4, temperature: 293.15, viscosity: 1.81e-5 }
    }

    #[test]
    fn air_constants_match_hand_computed_digits() {
        // With R = 287.05 J/(kg·K), γ = 1.4 (computed independently, to 7 digits).
        // MODEL.md §12 quotes C1 = 0.040418…, C2 = 0.156174…, which are the values for
        // R = 287.0; see the next test.
        let c = FlowConstants::new(&air());
        assert!((c.choked - 0.0404149).abs() < 1e-7, "C1 = {}", c.choked);
        assert!((c.subsonic - 0.1561602).abs() < 1e-7, "C2 = {}", c.subsonic);
        assert!((c.critical_ratio - 0.5282818).abs() < 1e-7, "b = {}", c.critical_ratio);
    }

    #[test]
    fn model_md_digits_are_those_of_r_287() {
        let mut g = air();
        g.gas_constant = 287.0;
        let c = FlowConstants::new(&g);
        assert!((c.choked - 0.040418).abs() < 1e-6, "C1 = {}", c.choked);
        assert!((c.subsonic - 0.156174).abs() < 1e-6, "C2 = {}", c.subsonic);
        assert!((c.critical_ratio - 0.528282).abs() < 1e-6, "b = {}", c.critical_ratio);
    }

    #[test]
    fn constants_follow_gamma() {
        let mut g = air();
        g.heat_capacity_ratio = 5.0 / 3.0;
        let c = FlowConstants::new(&g);
        // b = (2/(γ+1))^(γ/(γ−1)) = 0.75^2.5 for a monatomic gas.
        assert!((c.critical_ratio - 0.75f64.powf(2.5)).abs() < 1e-12);
    }
}
