//! The paper's presets (MODEL.md §10) parse to the expected scenarios.

use pneusim_core::params::{Scenario, Trigger};
use pneusim_core::valve::{PortConnection, ValveCommand};
use pneusim_scenario::{parse_scenario, preset, presets};

const BAR: f64 = 1e5;

fn close(a: f64, b: f64) -> bool {
    (a - b).abs() <= 1e-12 * b.abs().max(1.0)
}

#[test]
fn there_are_six_presets_and_each_parses_under_its_own_name() {
    let names: Vec<&str> = presets().iter().map(|(n, _)| *n).collect();
    assert_eq!(
        names,
        [
            "fig3_end_to_end",
            "fig4_start_0p2",
            "fig5_start_0p1",
            "fig6_mid_1bar",
            "fig7_mid_6bar",
            "fig8_stop_mid"
        ]
    );
    for (name, text) in presets() {
        let s = parse_scenario(text, "not-the-name").unwrap_or_else(|e| panic!("{name}:\n{e}"));
        assert_eq!(s.name, name, "the file's own name");
        assert!(!s.description.is_empty(), "{name} has a description");
        assert!(s.description.contains("Fig."), "{name}: {}", s.description);
        assert_eq!(preset(name).as_ref(), Some(&s));
    }
    assert_eq!(preset("fig9"), None);
}

#[test]
fn presets_match_model_table() {
    // (name, x0 [m], p1 [Pa], p2 [Pa], duration [s])
    let table = [
        ("fig3_end_to_end", 0.0, 1.0 * BAR, 6.0 * BAR, 0.5),
        ("fig4_start_0p2", 0.2, 6.0 * BAR, 6.0 * BAR, 0.5),
        ("fig5_start_0p1", 0.1, 6.0 * BAR, 6.0 * BAR, 0.5),
        ("fig6_mid_1bar", 0.15, 1.0 * BAR, 1.0 * BAR, 0.5),
        ("fig7_mid_6bar", 0.15, 6.0 * BAR, 6.0 * BAR, 0.5),
        ("fig8_stop_mid", 0.0, 1.0 * BAR, 6.0 * BAR, 1.0),
    ];
    let defaults = Scenario::default();
    for (name, x0, p1, p2, duration) in table {
        let s = preset(name).unwrap();
        assert!(close(s.initial.position, x0), "{name}: x0 = {} m, expected {x0}", s.initial.position);
        assert!(close(s.initial.p1, p1), "{name}: p1 = {} Pa, expected {p1}", s.initial.p1);
        assert!(close(s.initial.p2, p2), "{name}: p2 = {} Pa, expected {p2}", s.initial.p2);
        assert!(close(s.simulation.duration, duration), "{name}: duration = {}", s.simulation.duration);
        assert_eq!(s.initial.velocity, 0.0);
        // Everything else is the §9 default.
        assert_eq!(s.params, defaults.params, "{name}");
        assert_eq!(s.simulation.output_interval, defaults.simulation.output_interval);
        // First command: u = +1 at t = 0.
        assert_eq!(s.commands[0].trigger, Trigger::Time(0.0), "{name}");
        assert_eq!(s.commands[0].action, ValveCommand::Spool(1.0), "{name}");
        assert_eq!(s.commands.len(), if name == "fig8_stop_mid" { 2 } else { 1 }, "{name}");
        assert!(s.validate().is_ok());
    }
}

#[test]
fn fig8_stops_by_connecting_both_ports_to_supply_at_50_mm() {
    let s = preset("fig8_stop_mid").unwrap();
    assert_eq!(s.simulation.duration, 1.0);
    assert_eq!(s.commands[1].trigger, Trigger::PositionAbove(0.05));
    assert_eq!(
        s.commands[1].action,
        ValveCommand::Ports { port_1: Some(PortConnection::Supply), port_2: Some(PortConnection::Supply) }
    );
}

#[test]
fn preset_files_on_disk_are_the_embedded_ones() {
    for (name, text) in presets() {
        let path = format!("{}/../../scenarios/paper/{name}.toml", env!("CARGO_MANIFEST_DIR"));
        assert_eq!(std::fs::read_to_string(&path).unwrap(), text, "{path}");
    }
}

#[test]
fn the_presets_need_no_refinement_of_their_tolerances() {
    // Their columns vary by far more than the tolerances resolve, so each runs once
    // (pneusim_core::run::Refinement), and `pneusim bench` times one run of each.
    for (name, text) in presets() {
        let out = pneusim_core::run::run(&parse_scenario(text, name).unwrap()).unwrap();
        assert!(out.refinement.is_none(), "{name}: {:?}", out.refinement);
    }
}

#[test]
fn the_presets_that_start_in_a_pressure_transient_take_their_first_millisecond_without_a_rejection() {
    // fig4–fig7 open the valve onto chambers far from the pressures it drives them to: the
    // starting-step algorithm alone proposed 1.5–1.8 ms, and the first attempts of up to 1 ms
    // were rejected three times; held to h·ρ ≤ 2.5 (pneusim_core::simulation) the first
    // step is accepted, and so are those after it up to 1 ms.
    for name in ["fig4_start_0p2", "fig5_start_0p1", "fig6_mid_1bar", "fig7_mid_6bar"] {
        let s = preset(name).unwrap();
        let mut sim =
            pneusim_core::simulation::Simulation::new(&s.params, &s.initial, &s.simulation).unwrap();
        for c in s.commands.iter().filter(|c| c.trigger == Trigger::Time(0.0)) {
            sim.command(&c.action).unwrap();
        }
        sim.advance_to(1e-3).unwrap();
        let stats = sim.statistics();
        assert!(stats.steps >= 2, "{name}: {stats:?}");
        assert_eq!(stats.rejected, 0, "{name}: {stats:?}");
    }
}
