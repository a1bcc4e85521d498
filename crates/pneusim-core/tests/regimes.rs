//! Branch switches of the flow law as events (pneusim_core::regime): each path stays on one
//! branch within a step, the crossings are located, and the result is the model's.

mod common;

use common::{BAR, sim, tight};
use pneusim_core::model::FlowLaw;
use pneusim_core::params::{Initial, Scenario};
use pneusim_core::regime::Regime;
use pneusim_core::run::run;
use pneusim_core::valve::ValveCommand;

/// Chamber 1 filling from 1 bar with the piston held at the left stop by a large load, no
/// leakage, chamber 2 at the exhaust pressure: the supply path goes choked → subsonic →
/// laminar, the exhaust path stays laminar at zero flow.
fn held_fill() -> Scenario {
    let mut s = Scenario::default();
    s.params.load.force = 500.0;
    s.params.leakage.gap = 0.0;
    s.initial = Initial { p1: BAR, p2: BAR, ..s.initial };
    s.simulation.duration = 0.02;
    s
}

#[test]
fn a_fill_switches_choked_subsonic_laminar() {
    let s = held_fill();
    let mut sim = sim(&s);
    sim.command(&ValveCommand::Spool(1.0)).unwrap();
    sim.advance_to(0.02).unwrap();
    let stats = sim.statistics();
    println!("{stats:?}, p1 = {} Pa", sim.state().p1);
    assert_eq!(stats.regime_switches, 2, "choked → subsonic → laminar on the supply path");
    assert!(sim.state().p1 > 0.999 * 6.0 * BAR, "p1 ends on the laminar branch");
}

#[test]
fn a_closed_valve_switches_nothing() {
    let mut s = held_fill();
    s.initial.p1 = 3.0 * BAR;
    let mut sim = sim(&s);
    sim.advance_to(0.02).unwrap();
    assert_eq!(sim.statistics().regime_switches, 0);
}

#[test]
fn the_crossings_are_where_the_ratio_crosses() {
    // Stepping with tight tolerances: at each switch the state is on the boundary of the
    // branches, r = b and r = r_lam, to the event tolerance.
    let s = tight(held_fill());
    let a = pneusim_core::model::Actuator::new(&s.params);
    let FlowLaw::Orifice { law, .. } = a.flow else { panic!("orifice law") };
    let ps = s.params.sources.supply_pressure;
    let mut sim = sim(&s);
    sim.command(&ValveCommand::Spool(1.0)).unwrap();
    let mut seen = Vec::new();
    let mut last = 0;
    while sim.time() < 0.02 {
        // Short advances so that the state after each switch can be read.
        sim.advance_to((sim.time() + 1e-5).min(0.02)).unwrap();
        let n = sim.statistics().regime_switches;
        if n != last {
            seen.push((sim.time(), sim.state().p1 / ps));
            last = n;
        }
    }
    println!("switches (t, p1/ps): {seen:?}");
    assert_eq!(seen.len(), 2);
    // The ratio moves by at most dp1/dt·10 µs past the boundary before it is read.
    let (b, r_lam) = (law.constants.critical_ratio, law.laminar_ratio);
    assert!(seen[0].1 > b && seen[0].1 < b + 0.05, "first switch at r = {} (b = {b})", seen[0].1);
    assert!(seen[1].1 > r_lam && seen[1].1 < 1.0, "second switch at r = {} (r_lam = {r_lam})", seen[1].1);
}

#[test]
fn frozen_branches_give_the_law_on_their_own_range() {
    let s = Scenario::default();
    let a = pneusim_core::model::Actuator::new(&s.params);
    let bounds = a.flow_boundaries();
    for p_down in [1.0e5, 3.2e5, 4.5e5, 5.9965e5, 6.0e5, 6.003e5, 8.0e5, 2.0e6] {
        let p_up = 6.0e5;
        let regime = Regime::of(p_up, p_down, bounds);
        let q = a.flow.mass_flow(p_up, p_down, 0.7, 293.15);
        assert_eq!(a.flow.mass_flow_in(regime, p_up, p_down, 0.7, 293.15), q, "{p_down} Pa");
    }
    // Beyond r_lam the subsonic formula continues with its own (steep) slope, the laminar
    // line with its constant one: they agree at r_lam only.
    let (p_up, r_lam) = (6.0e5, bounds.laminar);
    let q = |regime, r: f64| a.flow.mass_flow_in(regime, p_up, r * p_up, 1.0, 293.15);
    let at = (q(Regime::ForwardSubsonic, r_lam), q(Regime::Laminar, r_lam));
    assert!((at.0 - at.1).abs() < 1e-9 * at.0, "continuous at r_lam: {at:?}");
    let beyond = (q(Regime::ForwardSubsonic, 0.9995), q(Regime::Laminar, 0.9995));
    assert!(beyond.0 > beyond.1 * 1.05, "different continuations: {beyond:?}");
}

#[test]
fn crossing_the_laminar_kink_stays_accurate() {
    // Fig. 4 crosses r_lam on the supply path at t ≈ 12.5 ms while the piston accelerates.
    // Integrated through the kink, the default accuracy gave 6 Pa (8e-5 of p1's range) there;
    // with the kink as an event the deviation from a tight solution stays near the
    // tolerance.
    let mut s = Scenario::default();
    s.initial = Initial { position: 0.2, p1: 6.0 * BAR, p2: 6.0 * BAR, ..s.initial };
    s.simulation.duration = 0.05;
    s.commands = vec![pneusim_core::params::Command {
        trigger: pneusim_core::params::Trigger::Time(0.0),
        action: ValveCommand::Spool(1.0),
    }];
    let (ours, reference) = (run(&s).unwrap(), run(&tight(s.clone())).unwrap());
    let (a, b) = (ours.trace.column("p1").unwrap(), reference.trace.column("p1").unwrap());
    let worst = a.iter().zip(b).map(|(x, y)| (x - y).abs()).fold(0.0, f64::max);
    println!("worst |Δp1| = {worst:.3} Pa, {} regime switches", ours.statistics.regime_switches);
    assert!(ours.statistics.regime_switches >= 1);
    assert!(worst < 2.5, "worst |Δp1| = {worst} Pa");
}
