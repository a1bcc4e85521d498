//! Scenarios and checks shared by the integration tests (each test file uses some of them).
#![allow(dead_code)]

use pneusim_core::params::{Initial, Scenario};
use pneusim_core::run::RunOutput;
use pneusim_core::simulation::Simulation;

pub const BAR: f64 = 1e5;

/// Tight tolerances, so that invariants can be checked to 1e-6 or better.
pub fn tight(mut s: Scenario) -> Scenario {
    s.simulation.rtol = 1e-9;
    s.simulation.atol = 1e-9;
    s
}

/// Tight tolerances, no leakage, no Coulomb or viscous friction: the conservative system the
/// analytic checks start from.
pub fn lossless(s: Scenario) -> Scenario {
    let mut s = tight(s);
    s.params.leakage.gap = 0.0;
    s.params.load.coulomb_friction = 0.0;
    s.params.load.viscous_friction = 0.0;
    s
}

/// Closed valve, no leakage, no friction, the piston moving at 0.8 m/s from mid-stroke with
/// 3 bar in both chambers: the test bed of the closed-chamber invariants.
pub fn closed_moving_piston() -> Scenario {
    let mut s = lossless(Scenario::default());
    s.initial = Initial { position: 0.15, velocity: 0.8, p1: 3.0 * BAR, p2: 3.0 * BAR, ..s.initial };
    s
}

/// A simulation of a valid scenario at t = 0.
pub fn sim(s: &Scenario) -> Simulation {
    Simulation::new(&s.params, &s.initial, &s.simulation).expect("valid scenario")
}

/// Asserts `measured` is within relative tolerance `rel` of `expected`, printing both.
pub fn assert_close(what: &str, measured: f64, expected: f64, rel: f64) {
    let err = (measured - expected).abs() / expected.abs().max(1e-300);
    println!("{what}: measured {measured:.9e}, expected {expected:.9e}, relative error {err:.2e}");
    assert!(
        err <= rel,
        "{what}: measured {measured:e}, expected {expected:e}, relative error {err:e} > {rel:e}"
    );
}

/// For each column of `want`: its name, its range, and the largest deviation of `got` from it
/// relative to that range (absolute for a column that does not vary) — MODEL.md §8's measure.
pub fn deviations(got: &RunOutput, want: &RunOutput) -> Vec<(&'static str, f64, f64)> {
    assert_eq!(got.trace.len(), want.trace.len(), "sample counts");
    want.trace
        .columns
        .iter()
        .map(|c| {
            let ours = got.trace.column(c.name).unwrap();
            let (lo, hi) =
                c.values.iter().fold((f64::INFINITY, f64::NEG_INFINITY), |(a, b), &v| (a.min(v), b.max(v)));
            let range = hi - lo;
            let worst = ours.iter().zip(&c.values).map(|(a, b)| (a - b).abs()).fold(0.0, f64::max);
            (c.name, range, if range > 0.0 { worst / range } else { worst })
        })
        .collect()
}
