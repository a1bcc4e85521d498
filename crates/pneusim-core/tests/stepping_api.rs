//! Bad calls of the stepping API: each one fails with an error that names what is wrong, and
//! leaves the simulation as it was, ready for the next good call.

use pneusim_core::error::Error;
use pneusim_core::model::State;
use pneusim_core::params::{Scenario, ThermodynamicModel};

mod common;
use common::sim;

/// The key of an [`Error::InvalidParameters`] with one entry.
fn key(e: &Error) -> &str {
    match e {
        Error::InvalidParameters(v) if v.len() == 1 => &v[0].key,
        other => panic!("expected one invalid parameter, got {other:?}"),
    }
}

#[test]
fn set_state_rejects_what_no_state_can_be_and_keeps_the_old_one() {
    let s = Scenario::default();
    let mut sim = sim(&s);
    sim.advance_with(0.01, 1.0).unwrap();
    let before = sim.state();
    let stroke = s.params.cylinder.stroke;
    let bad = [
        ("x = −1 mm", State { x: -1e-3, ..before }, "x"),
        ("x = L + 1 mm", State { x: stroke + 1e-3, ..before }, "x"),
        ("x = NaN", State { x: f64::NAN, ..before }, "x"),
        ("v = ∞", State { v: f64::INFINITY, ..before }, "v"),
        ("p1 = 0", State { p1: 0.0, ..before }, "p1"),
        ("p2 < 0", State { p2: -1e5, ..before }, "p2"),
        ("p2 = NaN", State { p2: f64::NAN, ..before }, "p2"),
    ];
    for (what, state, named) in bad {
        let e = sim.set_state(state).expect_err(what);
        println!("{what}: {e}");
        assert_eq!(key(&e), named, "{what}");
        assert_eq!(sim.state(), before, "{what}: the state changed");
    }
    // Fields of groups the scenario does not have are ignored (no tubes, no temperatures).
    sim.set_state(State { tube_p1: 0.0, t1: f64::NAN, ..before }).unwrap();
    // The ends of the stroke are allowed, and the simulation goes on.
    sim.set_state(State { x: stroke, v: 0.0, ..before }).unwrap();
    sim.set_state(State { x: 0.0, v: 0.0, ..before }).unwrap();
    sim.advance_to(0.02).unwrap();
    assert!((sim.time() - 0.02).abs() < 1e-15);
}

#[test]
fn set_state_checks_the_groups_the_scenario_has() {
    let mut tubes = Scenario::default();
    tubes.params.tube.length = 1.0;
    let mut energy = Scenario::default();
    energy.params.thermodynamics.model = ThermodynamicModel::Energy;
    for (s, group) in [(tubes, "tube_p1"), (energy, "t1")] {
        let mut sim = sim(&s);
        let before = sim.state();
        let state = match group {
            "tube_p1" => State { tube_p1: 0.0, ..before },
            _ => State { t1: -5.0, ..before },
        };
        let e = sim.set_state(state).expect_err(group);
        println!("{group}: {e}");
        assert_eq!(key(&e), group);
        assert_eq!(sim.state(), before);
    }
}

#[test]
fn advance_rejects_times_it_cannot_reach() {
    let mut sim = sim(&Scenario::default());
    sim.advance_with(0.01, 1.0).unwrap();
    let before = (sim.time(), sim.state());
    for t in [f64::NAN, f64::INFINITY, f64::NEG_INFINITY] {
        let e = sim.advance_to(t).expect_err("a non-finite time");
        println!("t = {t}: {e}");
        assert_eq!(key(&e), "t");
    }
    let e = sim.advance_to(0.005).expect_err("back in time");
    assert!(matches!(e, Error::TimeNotIncreasing { .. }), "{e:?}");
    for u in [f64::NAN, 1.5, -2.0] {
        let e = sim.advance_with(0.02, u).expect_err("u outside [−1, 1]");
        assert_eq!(key(&e), "u");
    }
    assert_eq!((sim.time(), sim.state()), before, "a failed call changed the simulation");
    sim.advance_with(0.02, -1.0).unwrap();
    assert!((sim.time() - 0.02).abs() < 1e-15);
}
