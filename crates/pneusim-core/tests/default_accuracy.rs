//! The default accuracy of MODEL.md §8 (every column within 1e-4 of its range of a
//! tight-tolerance solution) in the cases that need more than the error control: a column that
//! hardly varies (the run is repeated with tighter tolerances, `pneusim_core::run::Refinement`),
//! a piston whose smoothed Coulomb friction turns over at v = 0 (the step bound of the
//! engine's `max_step`), and a slow release from a stop (located from a retaken step, and the
//! run repeated where its timing decides the velocity).

use pneusim_core::params::{Command, Scenario, Trigger};
use pneusim_core::run::run;
use pneusim_core::valve::ValveCommand;

mod common;
use common::deviations;

/// A piston pushed into its left stop (u = −1) with chamber 2 at the supply pressure: p2 dips
/// by only 16 Pa below 6 bar (the leakage across the piston against the steep laminar branch
/// of the open supply path), a range the default tolerances (errors of order 1 Pa) cannot
/// resolve to 1e-4.
fn held_at_supply() -> Scenario {
    let mut s = Scenario::default();
    s.params.cylinder.stroke = 0.2;
    s.params.cylinder.bore = 0.016;
    s.params.cylinder.dead_volume_1 = 2e-5;
    s.params.valve.max_area = 2e-5;
    s.params.valve.discharge_coefficient = 0.6;
    s.params.valve.laminar_ratio = 0.9999;
    s.params.load.viscous_friction = 0.0;
    s.initial.p1 = 3e5;
    s.initial.p2 = 6e5;
    s.simulation.duration = 0.3;
    s.commands = vec![Command { trigger: Trigger::Time(0.0), action: ValveCommand::Spool(-1.0) }];
    s
}

#[test]
fn a_column_that_hardly_varies_is_resolved_to_1e_4_of_its_range() {
    let s = held_at_supply();
    let out = run(&s).unwrap();
    let refinement = out.refinement.clone().expect("the run is repeated with tighter tolerances");
    println!("{refinement:?}");
    assert_eq!(refinement.column, "p2");
    assert!(refinement.range > 10.0 && refinement.range < 30.0, "p2 range {} Pa", refinement.range);
    assert!(refinement.rtol < 1e-8 && refinement.rtol >= pneusim_core::run::TIGHTEST_RTOL);
    let mut fine = s.clone();
    fine.simulation.rtol = 1e-11;
    fine.simulation.atol = 1e-11;
    let fine = run(&fine).unwrap();
    assert!(fine.refinement.is_none(), "no refinement below the tightest tolerance");
    for (name, range, rel) in deviations(&out, &fine) {
        println!("{name}: range {range:e}, worst deviation {rel:.2e}");
        // At the scenario's own tolerances p2 deviated by 6 % of its range.
        assert!(rel <= 1e-4, "{name}: {rel:e} of its range {range:e}");
    }
}

/// A piston at rest in mid-stroke with a sharp friction law (F_C = 25 N turning over within
/// v_s = 0.1 mm/s) that the pressures set moving at once: p1 = 5 bar, p2 = 1 bar against
/// u = −1, which then drives it back; later the ports go to the supply and position commands
/// reopen the valve.
fn sharp_friction_from_rest() -> Scenario {
    let mut s = Scenario::default();
    s.params.sources.supply_pressure = 5e5;
    s.params.cylinder.stroke = 0.5;
    s.params.cylinder.bore = 0.02;
    s.params.valve.max_area = 5e-6;
    s.params.load.mass = 6.0;
    s.params.load.coulomb_friction = 25.0;
    s.params.load.coulomb_smoothing_velocity = 1e-4;
    s.params.load.force = -15.0;
    s.params.leakage.gap = 0.0;
    s.initial.position = 0.1123;
    s.initial.p1 = 5e5;
    s.initial.p2 = 1e5;
    s.simulation.duration = 1.0;
    let supply = Some(pneusim_core::valve::PortConnection::Supply);
    s.commands = vec![
        Command { trigger: Trigger::Time(0.0), action: ValveCommand::Spool(-1.0) },
        Command {
            trigger: Trigger::Time(0.2697),
            action: ValveCommand::Ports { port_1: supply, port_2: supply },
        },
        Command { trigger: Trigger::PositionAbove(0.1853), action: ValveCommand::Spool(0.6) },
        Command { trigger: Trigger::PositionAbove(0.3074), action: ValveCommand::Spool(0.0) },
    ];
    s
}

#[test]
fn a_sharp_friction_turning_over_is_resolved() {
    // Without the step bound the first step jumped from v = 0 to 17·v_s on an error estimate
    // of 0.6: v was then 2e-4 m/s off for the rest of the run, x 1.2e-4 of its range and p1
    // 2.6e-4.
    let s = sharp_friction_from_rest();
    let out = run(&s).unwrap();
    let mut fine = s.clone();
    fine.simulation.rtol = 1e-10;
    fine.simulation.atol = 1e-10;
    let fine = run(&fine).unwrap();
    for (name, range, rel) in deviations(&out, &fine) {
        println!("{name}: range {range:e}, worst deviation {rel:.2e}");
        assert!(rel <= 1e-4, "{name}: {rel:e} of its range {range:e}");
    }
}

/// Fig. 4's start in mid-stroke on the energy level: T1 varies by only 13.8 K, so its bound
/// (0.6 mK at the default tolerances) times 3 is a little over 1e-4 of that range, but the
/// error measured is 1.6e-5 of it. Between 2 and 3 bounds a column is not repeated
/// (`TRIGGER_ERROR_PER_BOUND`): this run is done once and is within 1e-4 everywhere.
#[test]
fn a_column_just_inside_its_target_is_not_run_twice() {
    let mut s = Scenario::default();
    s.params.thermodynamics.model = pneusim_core::params::ThermodynamicModel::Energy;
    s.initial.position = 0.2;
    s.initial.p1 = 6e5;
    s.initial.p2 = 6e5;
    s.commands = vec![Command { trigger: Trigger::Time(0.0), action: ValveCommand::Spool(1.0) }];
    let out = run(&s).unwrap();
    assert!(out.refinement.is_none(), "repeated: {:?}", out.refinement);
    let fine = run(&common::tight(s.clone())).unwrap();
    for (name, range, rel) in deviations(&out, &fine) {
        println!("{name}: range {range:e}, worst deviation {rel:.2e}");
        assert!(rel <= 1e-4, "{name}: {rel:e} of its range {range:e}");
    }
}

/// A piston at its left stop with both chambers at the supply pressure and a 1 % opening
/// (u = 0.01) against a load of 10 N: chamber 2 empties so slowly that the margin
/// A·(p1 − p2) − F − F_C rises at only 27 N/s when the piston is released at t = 0.47 s.
/// An error of 0.1 Pa in p1 − p2 then moves the release by 2 µs, and dv/dt jumps to
/// F_C/M = 2.5 m/s² there, while v ranges over only 2 mm/s.
fn creeping_release() -> Scenario {
    let mut s = Scenario::default();
    s.params.cylinder.stroke = 0.2;
    s.params.load.coulomb_friction = 5.0;
    s.params.load.force = 10.0;
    s.initial.position = 0.0;
    s.initial.p1 = 6e5;
    s.initial.p2 = 6e5;
    s.simulation.duration = 0.5;
    s.commands = vec![Command { trigger: Trigger::Time(0.0), action: ValveCommand::Spool(0.01) }];
    s
}

#[test]
fn a_release_whose_timing_decides_the_velocity_is_resolved() {
    // Repeated only for x's small range (57 µm), and with the release located on the dense
    // output, v was 1.5e-4 of its range off just after the release.
    let s = creeping_release();
    let out = run(&s).unwrap();
    let fine = run(&common::tight(s.clone())).unwrap();
    for (name, range, rel) in deviations(&out, &fine) {
        println!("{name}: range {range:e}, worst deviation {rel:.2e}");
        assert!(rel <= 5e-5, "{name}: {rel:e} of its range {range:e}");
    }
    let refinement = out.refinement.clone().expect("the run is repeated with tighter tolerances");
    println!("{refinement:?}");
    let pneusim_core::run::RefinementCause::Release(timing) = refinement.cause else {
        panic!("repeated for {:?}", refinement.cause);
    };
    assert_eq!(refinement.column, "v");
    assert!((timing.t - 0.4687).abs() < 1e-3, "released at {} s", timing.t);
}

/// The release time of `s` (one command at t = 0) through the stepping API, which runs at the
/// tolerances it is given.
fn release_time(s: &Scenario) -> f64 {
    let mut sim = common::sim(s);
    sim.command(&s.commands[0].action).unwrap();
    sim.advance_to(s.simulation.duration).unwrap();
    sim.release_timing().expect("released").t
}

#[test]
fn a_release_is_located_from_a_step_that_ends_there() {
    // At the stop, p1 sits in quasi-equilibrium with the supply through a small dead volume:
    // inside the solver's long steps its dense output is off by several pascals, and the
    // release located on it was 1.3 µs late; the step taken again to end at the located time
    // has its end as accurate as any step's (0.2 µs).
    let s = creeping_release();
    let t_default = release_time(&s);
    let t_tight = release_time(&common::tight(s.clone()));
    println!("release at {t_default} s, tight tolerances {t_tight} s: {:.2e} s apart", t_default - t_tight);
    assert!((t_default - t_tight).abs() < 5e-7, "{t_default} vs {t_tight}");
}
