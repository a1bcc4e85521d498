//! Scenarios shared by the integration tests.

use pneusim_core::params::{Initial, Scenario};

pub const BAR: f64 = 1e5;

/// Tight tolerances, so that invariants can be checked to 1e-6 or better.
pub fn tight(mut s: Scenario) -> Scenario {
    s.simulation.rtol = 1e-9;
    s.simulation.atol = 1e-9;
    s
}

/// Closed valve, no leakage, no friction, the piston moving at 0.8 m/s from mid-stroke with
/// 3 bar in both chambers: the test bed of the closed-chamber invariants.
pub fn closed_moving_piston() -> Scenario {
    let mut s = tight(Scenario::default());
    s.params.leakage.gap = 0.0;
    s.params.load.coulomb_friction = 0.0;
    s.params.load.viscous_friction = 0.0;
    s.initial = Initial { position: 0.15, velocity: 0.8, p1: 3.0 * BAR, p2: 3.0 * BAR, ..s.initial };
    s
}
