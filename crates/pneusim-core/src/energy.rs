//! The analytic Jacobian of the energy level (MODEL.md §13) on its six states
//! y = (x, v, p1, p2, T1, T2), with the orifice law, no tubes, ideal valve.
//!
//! The equations are those of [`Actuator::derivatives`] (see `energy_balances` in
//! `model.rs`): with the signed flows ṁ_k into chamber i and their upstream temperatures
//! T_up,k,
//!
//! ```text
//! H = Σ ṁ_k·T_up,k,  ṁ = Σ ṁ_k,  Q = h_w·A_w(x)·(T_w − T),  V = V(x),  V̇ = ±A·v
//! ṗ = (γ·R·H + (γ − 1)·Q − γ·p·V̇)/V
//! Ṫ = T·E/p,  E = ṗ + (p·V̇ − ṁ·R·T)/V
//! ```
//!
//! Each valve flow is q = Cq·a/√T_up·φ(p_up, p_down), so ∂q/∂T_up = −q/(2·T_up) where T_up is
//! a chamber's temperature; the leakage is G = k·(p1² − p2²)·T/T_g with T_g the temperature of
//! the chamber it leaves. The partial derivatives follow by the chain rule:
//!
//! ```text
//! ∂ṗ/∂z = (γ·R·∂H/∂z + (γ − 1)·∂Q/∂z − γ·V̇·∂p/∂z)/V            z ∈ {p1, p2, T1, T2}
//! ∂ṗ/∂x = −ṗ·V'/V + (γ − 1)·h_w·(T_w − T)·A_w'/V,   ∂ṗ/∂v = −γ·p·(∂V̇/∂v)/V
//! ∂E/∂z = ∂ṗ/∂z + (V̇·∂p/∂z − R·(T·∂ṁ/∂z + ṁ·∂T/∂z))/V
//! ∂E/∂x = ∂ṗ/∂x − (p·V̇ − ṁ·R·T)·V'/V²,   ∂E/∂v = ∂ṗ/∂v + p·(∂V̇/∂v)/V
//! ∂Ṫ/∂· = (∂T/∂··E + T·∂E/∂·)/p − T·E·(∂p/∂·)/p²
//! ```
//!
//! The upstream temperature and the leakage's T_g switch where a flow changes direction; the
//! Jacobian there is that of the side the state is on (the flow, and so the jump, is zero).
//! At a stop (v = 0, x and v held) the x and v columns are left zero, as on the other levels:
//! the solver never uses them. A property test checks the whole matrix against central
//! differences of the general equations.

use crate::model::{Actuator, FlowLaw, Mode};
use crate::params::ThermodynamicModel;
use crate::regime::Regimes;
use crate::state::Layout;
use crate::valve::Openings;

/// A flow term into one chamber: its value, its upstream temperature, and their partial
/// derivatives with respect to (p1, p2, T1, T2).
#[derive(Clone, Copy)]
struct Term {
    m: f64,
    t_up: f64,
    dm: [f64; 4],
    dt_up: [f64; 4],
}

/// Index of T1 and T2 among (p1, p2, T1, T2).
const T_INDEX: [usize; 2] = [2, 3];

impl Actuator {
    /// Whether [`Actuator::energy_jacobian`] applies: the energy level with the orifice law on
    /// the six basic states.
    pub fn has_energy_jacobian(&self) -> bool {
        self.params.thermodynamics.model == ThermodynamicModel::Energy
            && matches!(self.flow, FlowLaw::Orifice { .. })
            && self.layout() == Layout { temperatures: true, ..Layout::MECHANICAL }
    }

    /// ∂f/∂y of the energy level at y = (x, v, p1, p2, T1, T2) in `mode`, with the valve paths
    /// on the branches `regimes` and, for the Stribeck law, sliding direction `direction`
    /// (module docs). Only where [`Actuator::has_energy_jacobian`] holds; NaN otherwise.
    pub fn energy_jacobian(
        &self,
        y: &[f64; 6],
        o: &Openings,
        regimes: &Regimes,
        mode: Mode,
        direction: f64,
    ) -> [[f64; 6]; 6] {
        let FlowLaw::Orifice { law, max_area } = self.flow else {
            return [[f64::NAN; 6]; 6];
        };
        if !self.has_energy_jacobian() {
            return [[f64::NAN; 6]; 6];
        }
        let [x, v, p1, p2, t1, t2] = *y;
        let free = mode == Mode::Free;
        let gas = &self.params.gas;
        let (gamma, r, t) = (gas.heat_capacity_ratio, gas.gas_constant, gas.temperature);
        let (ps, pa) = (self.params.sources.supply_pressure, self.params.sources.exhaust_pressure);
        let mut j = [[0.0; 6]; 6];
        if free {
            let load = &self.params.load;
            j[0][1] = 1.0;
            j[1][0] = -crate::load::stiffness(load) / load.mass;
            j[1][1] = -self.friction_slope(v, direction) / load.mass;
            j[1][2] = self.area_1 / load.mass;
            j[1][3] = -self.area_2 / load.mass;
        }
        // Valve path k from node u to node d, as the chamber's flow term: `sign` +1 for a
        // supply path (into the chamber, whose pressure is p_down), −1 for an exhaust path
        // (out of it, p_up); `chamber` 0 or 1; `into` whether the path leads into the chamber.
        let path = |k: usize, pu: f64, pd: f64, open: f64, sign: f64, chamber: usize, into: bool| -> Term {
            // Upstream temperature of the actual direction: the chamber's when it flows out.
            let chamber_t = [t1, t2][chamber];
            let out_of_chamber = if into { pu < pd } else { pu >= pd };
            let t_up = if out_of_chamber { chamber_t } else { t };
            let (q, dq_up, dq_down) =
                law.mass_flow_with_partials_in(regimes[k], pu, pd, open * max_area, t_up);
            let mut dm = [0.0; 4];
            // The chamber's pressure is p_down of a supply path and p_up of an exhaust path.
            dm[chamber] = sign * if into { dq_down } else { dq_up };
            let mut dt_up = [0.0; 4];
            if out_of_chamber {
                dm[T_INDEX[chamber]] = -sign * q / (2.0 * t_up);
                dt_up[T_INDEX[chamber]] = 1.0;
            }
            Term { m: sign * q, t_up, dm, dt_up }
        };
        let s1 = path(0, ps, p1, o.supply_1, 1.0, 0, true);
        let e1 = path(1, p1, pa, o.exhaust_1, -1.0, 0, false);
        let s2 = path(2, ps, p2, o.supply_2, 1.0, 1, true);
        let e2 = path(3, p2, pa, o.exhaust_2, -1.0, 1, false);
        // Leakage G = k·(p1² − p2²)·T/T_g, T_g of the chamber it leaves (1 when p1 ≥ p2).
        let from_1 = p1 >= p2;
        let tg = if from_1 { t1 } else { t2 };
        let kg = self.leakage_coefficient * t / tg;
        let g = kg * (p1 * p1 - p2 * p2);
        let mut dg = [2.0 * kg * p1, -2.0 * kg * p2, 0.0, 0.0];
        let mut dtg = [0.0; 4];
        let tg_index = if from_1 { 2 } else { 3 };
        dg[tg_index] = -g / tg;
        dtg[tg_index] = 1.0;
        let leak_1 = Term { m: -g, t_up: tg, dm: dg.map(|d| -d), dt_up: dtg };
        let leak_2 = Term { m: g, t_up: tg, dm: dg, dt_up: dtg };

        let cyl = &self.params.cylinder;
        let th = &self.params.thermodynamics;
        // dA_w,1/dx = π·D = −dA_w,2/dx (Actuator::wall_areas).
        let perimeter = std::f64::consts::PI * cyl.bore;
        let (v1, v2) = self.volumes(x);
        let (wall_1, wall_2) = self.wall_areas(x);
        let velocity = if free { v } else { 0.0 };
        // (terms, p, T, V, V', V̇, ∂V̇/∂v, A_w, A_w') per chamber.
        let chambers = [
            (
                [s1, e1, leak_1],
                p1,
                t1,
                v1,
                self.area_1,
                self.area_1 * velocity,
                self.area_1,
                wall_1,
                perimeter,
            ),
            (
                [s2, e2, leak_2],
                p2,
                t2,
                v2,
                -self.area_2,
                -self.area_2 * velocity,
                -self.area_2,
                wall_2,
                -perimeter,
            ),
        ];
        for (i, (terms, p, temp, vol, dvol_dx, dvol, dvol_dv, wall, dwall_dx)) in
            chambers.into_iter().enumerate()
        {
            let h: f64 = terms.iter().map(|k| k.m * k.t_up).sum();
            let m_net: f64 = terms.iter().map(|k| k.m).sum();
            let heat = th.heat_transfer_coefficient * wall * (th.wall_temperature - temp);
            let dp = (gamma * r * h + (gamma - 1.0) * heat - gamma * p * dvol) / vol;
            let e = dp + (p * dvol - m_net * r * temp) / vol;
            let (row_p, row_t) = (2 + i, 4 + i);
            // Columns p1, p2, T1, T2 (z = 0 … 3 ↔ y index 2 … 5).
            for z in 0..4 {
                let dh: f64 = terms.iter().map(|k| k.dm[z] * k.t_up + k.m * k.dt_up[z]).sum();
                let dm_net: f64 = terms.iter().map(|k| k.dm[z]).sum();
                let dp_own = if z == i { 1.0 } else { 0.0 };
                let dt_own = if z == T_INDEX[i] { 1.0 } else { 0.0 };
                let dheat = -th.heat_transfer_coefficient * wall * dt_own;
                let ddp = (gamma * r * dh + (gamma - 1.0) * dheat - gamma * dvol * dp_own) / vol;
                let de = ddp + (dvol * dp_own - r * (temp * dm_net + m_net * dt_own)) / vol;
                j[row_p][2 + z] = ddp;
                j[row_t][2 + z] = (dt_own * e + temp * de) / p - temp * e * dp_own / (p * p);
            }
            if free {
                let dheat_dx = th.heat_transfer_coefficient * dwall_dx * (th.wall_temperature - temp);
                let ddp_dx = -dp * dvol_dx / vol + (gamma - 1.0) * dheat_dx / vol;
                let de_dx = ddp_dx - (p * dvol - m_net * r * temp) * dvol_dx / (vol * vol);
                let ddp_dv = -gamma * p * dvol_dv / vol;
                let de_dv = ddp_dv + p * dvol_dv / vol;
                j[row_p][0] = ddp_dx;
                j[row_p][1] = ddp_dv;
                j[row_t][0] = temp * de_dx / p;
                j[row_t][1] = temp * de_dv / p;
            }
        }
        j
    }
}

#[cfg(test)]
mod tests {
    use proptest::prelude::*;

    use crate::model::{Actuator, Mode, State};
    use crate::params::{Scenario, ThermodynamicModel};
    use crate::valve::{Openings, ValveCommand};

    fn actuator() -> Actuator {
        // Every term on, and heat transfer to a warmer wall.
        let mut s = crate::jacobian_check::every_term(ThermodynamicModel::Energy);
        s.params.thermodynamics.heat_transfer_coefficient = 40.0;
        s.params.thermodynamics.wall_temperature = 310.0;
        s.validate().expect("valid");
        Actuator::new(&s.params)
    }

    proptest! {
        /// The analytic Jacobian is the derivative of the general equations: central
        /// differences on the same branches, in units of the states' scales, away from the
        /// points where a flow changes direction (there the upstream temperature switches).
        #[test]
        fn energy_jacobian_is_the_derivative_of_the_equations(
            x in 0.0..0.3f64, v in -3.0..3.0f64, p1 in 0.8e5..7e5f64, p2 in 0.8e5..7e5f64,
            t1 in 230.0..380.0f64, t2 in 230.0..380.0f64, u in -1.0..1.0f64, free in proptest::bool::ANY,
        ) {
            let (ps, pa) = (6e5, 1e5);
            prop_assume!([p1 - p2, p1 - ps, p1 - pa, p2 - ps, p2 - pa].iter().all(|d| d.abs() > 100.0));
            let a = actuator();
            prop_assert!(a.has_energy_jacobian());
            let o = Openings::CLOSED.after(&ValveCommand::Spool(u));
            let mode = if free { Mode::Free } else { Mode::AtLeftStop };
            let st = State { x, v, p1, p2, t1, t2, tube_p1: p1, tube_p2: p2, ..State::default() };
            let regimes = a.regimes(&st);
            let general = |s: &State| {
                let d = a.derivatives_in(s, &o, &regimes, mode);
                [d.x, d.v, d.p1, d.p2, d.t1, d.t2]
            };
            let y = [x, v, p1, p2, t1, t2];
            let j = a.energy_jacobian(&y, &o, &regimes, mode, v.signum());
            let f = |y: &[f64; 6]| {
                let [x, v, p1, p2, t1, t2] = *y;
                general(&State { x, v, p1, p2, t1, t2, tube_p1: p1, tube_p2: p2, ..st })
            };
            let scales = [0.3, 1.0, 6e5, 6e5, 293.15, 293.15];
            let checked =
                crate::jacobian_check::matches_central_differences(&j, f, &y, &scales, if free { 0 } else { 2 });
            prop_assert!(checked.is_ok(), "{}", checked.unwrap_err());
        }
    }

    #[test]
    fn only_on_the_energy_level_with_the_orifice_law() {
        assert!(actuator().has_energy_jacobian());
        let mut s = Scenario::default();
        assert!(!Actuator::new(&s.params).has_energy_jacobian(), "isothermal");
        s.params.thermodynamics.model = ThermodynamicModel::Energy;
        s.params.valve.flow_model = crate::params::FlowModel::Iso6358;
        assert!(!Actuator::new(&s.params).has_energy_jacobian(), "ISO 6358");
        let a = Actuator::new(&s.params);
        let j = a.energy_jacobian(
            &[0.1, 0.0, 2e5, 2e5, 293.0, 293.0],
            &Openings::CLOSED,
            &a.regimes(&State::default()),
            Mode::Free,
            1.0,
        );
        assert!(j[0][0].is_nan());
    }
}
