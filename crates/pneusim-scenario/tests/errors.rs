//! Every bad-input class of MODEL.md §11 gives an error that names the key, the value, what is
//! allowed and the line.

use pneusim_core::params::{Method, Scenario, Trigger};
use pneusim_core::valve::{PortConnection, ValveCommand};
use pneusim_scenario::units::ValueError;
use pneusim_scenario::{Diagnostic, Problem, ScenarioError, parse_scenario};

mod common;
use common::errors;

/// The only diagnostic of a file that must fail with exactly one problem.
fn error(text: &str) -> Diagnostic {
    let e = errors(text);
    assert_eq!(e.len(), 1, "expected one error for\n{text}\ngot {e:#?}");
    e.into_iter().next().unwrap()
}

/// Asserts the diagnostic is about `key` on `line` and its message contains every `parts`.
#[track_caller]
fn check(d: &Diagnostic, key: &str, line: Option<usize>, parts: &[&str]) {
    assert_eq!(d.key(), Some(key), "{d}");
    assert_eq!(d.line, line, "{d}");
    let msg = d.to_string();
    for p in parts {
        assert!(msg.contains(p), "message {msg:?} lacks {p:?}");
    }
}

#[test]
fn empty_file_is_the_default_scenario() {
    let s = parse_scenario("", "empty").unwrap();
    assert_eq!(s, Scenario { name: "empty".into(), ..Scenario::default() });
    assert!(s.commands.is_empty());
    let s = parse_scenario("# only a comment\n\n[cylinder]\n", "x").unwrap();
    assert_eq!(s.params, Scenario::default().params);
}

#[test]
fn full_file_sets_every_kind_of_key() {
    let text = r#"
name = "custom"
description = "everything"
[gas]
gas_constant = "287 J/(kg*K)"
temperature = "20 °C"
viscosity = "1.8e-5 Pa*s"
heat_capacity_ratio = 1.4
[supply]
pressure = "5 bar(g)"
[exhaust]
pressure = "101.325 kPa"
[valve]
max_area = "8 mm^2"
[cylinder]
bore = "32 mm"
stroke = 0.5
dead_volume_1 = "2 cm3"
[load]
mass = "500 g"
viscous_friction = "20 Ns/m"
force = "-0.1 kN"
coulomb_smoothing_velocity = "2 mm/s"
[initial]
position = "10 cm"
p1 = "0 bar(g)"
[simulation]
duration = "200 ms"
output_interval = "1 ms"
method = "rodas5p"
[[command]]
t = 0
u = "50 %"
[[command]]
when_position_below = "5 mm"
port_2 = "exhaust"
"#;
    let s = parse_scenario(text, "x").unwrap();
    assert_eq!(s.name, "custom");
    assert_eq!(s.description, "everything");
    assert_eq!(s.params.gas.gas_constant, 287.0);
    assert!((s.params.gas.temperature - 293.15).abs() < 1e-12);
    assert!((s.params.sources.supply_pressure - (5e5 + 101_325.0)).abs() < 1e-6, "gauge + exhaust");
    assert!((s.initial.p1 - 101_325.0).abs() < 1e-6);
    assert!((s.params.valve.max_area - 8e-6).abs() < 1e-18);
    assert_eq!(s.params.cylinder.bore, 0.032);
    assert_eq!(s.params.cylinder.stroke, 0.5);
    assert!((s.params.cylinder.dead_volume_1 - 2e-6).abs() < 1e-18);
    assert_eq!(s.params.load.mass, 0.5);
    assert_eq!(s.params.load.force, -100.0);
    assert!((s.initial.position - 0.1).abs() < 1e-15);
    assert_eq!(s.simulation.duration, 0.2);
    assert_eq!(s.simulation.method, Method::Rodas5P);
    assert_eq!(s.commands.len(), 2);
    assert_eq!(s.commands[0].action, ValveCommand::Spool(0.5));
    assert_eq!(s.commands[1].trigger, Trigger::PositionBelow(0.005));
    assert_eq!(
        s.commands[1].action,
        ValveCommand::Ports { port_1: None, port_2: Some(PortConnection::Exhaust) }
    );
}

#[test]
fn gauge_pressure_uses_exhaust_given_later_in_file() {
    let s = parse_scenario("[initial]\np2 = \"2 barg\"\n[exhaust]\npressure = \"0.9 bar\"\n", "x").unwrap();
    assert!((s.initial.p2 - 2.9e5).abs() < 1e-6, "{}", s.initial.p2);
    let d = error("[exhaust]\npressure = \"0 bar(g)\"\n");
    check(&d, "exhaust.pressure", Some(2), &["\"0 bar(g)\"", "absolute"]);
}

#[test]
fn unknown_key_suggests_the_close_one() {
    let d = error("[cylinder]\nbor = \"25 mm\"\n");
    check(
        &d,
        "cylinder.bor",
        Some(2),
        &["unknown key `cylinder.bor`", "did you mean `cylinder.bore`?", "`stroke`"],
    );
    assert!(matches!(&d.problem, Problem::UnknownKey { suggestion: Some(s), .. } if s == "cylinder.bore"));
    let d = error("[cylinder]\ndead_volume1 = \"5 cm3\"\n");
    check(&d, "cylinder.dead_volume1", Some(2), &["did you mean `cylinder.dead_volume_1`?"]);
    // A key of another section.
    let d = error("\n[cylinder]\nmass = \"2 kg\"\n");
    check(&d, "cylinder.mass", Some(3), &["did you mean `load.mass`?"]);
    // Nothing close: no suggestion.
    let d = error("[cylinder]\nzzzzzz = 1\n");
    assert!(matches!(&d.problem, Problem::UnknownKey { suggestion: None, .. }), "{d}");
    assert!(!d.to_string().contains("did you mean"));
    // In a command.
    let d = error("[[command]]\nt = 0\nuu = 1\n");
    check(&d, "command[1].uu", Some(3), &["did you mean `command[1].u`?"]);
    // A misspelt trigger is reported once (not also as "no trigger").
    let d = error("[[command]]\ntime = 0\nu = 1\n");
    check(&d, "command[1].time", Some(2), &["did you mean `command[1].t`?"]);
    // An unknown key that is no misspelt trigger leaves "no trigger" standing.
    let e = errors("[[command]]\nzzz = 0\nu = 1\n");
    assert_eq!(e.len(), 2, "{e:#?}");
    check(&e[0], "command[1]", Some(1), &["no trigger"]);
    check(&e[1], "command[1].zzz", Some(2), &["unknown key"]);
}

#[test]
fn unknown_section_suggests_the_close_one() {
    let d = error("[cylnder]\nbore = 0.025\n");
    check(
        &d,
        "cylnder",
        Some(1),
        &["unknown section or top-level key `cylnder`", "did you mean `cylinder`?"],
    );
    let d = error("[[commands]]\nt = 0\nu = 1\n");
    check(&d, "commands", Some(1), &["did you mean `command`?"]);
    let d = error("bore = 0.025\n");
    check(&d, "bore", Some(1), &["did you mean `cylinder.bore`?"]);
    let d = error("[foo]\n");
    assert!(matches!(&d.problem, Problem::UnknownSection { suggestion: None, .. }), "{d}");
}

#[test]
fn wrong_unit_names_key_value_and_allowed_units() {
    let d = error("name = \"x\"\n\n[cylinder]\nstroke = \"0.3 m\"\nbore = \"6 bar\"\n");
    assert_eq!(
        d.to_string(),
        "line 5: cylinder.bore = \"6 bar\": wrong unit `bar` (a pressure); expected a length in m, cm, mm, µm"
    );
    assert_eq!(d.column, Some(8));
    assert!(matches!(d.problem, Problem::BadValue { error: ValueError::WrongUnit { .. }, .. }));
    let d = error("[simulation]\nduration = \"5 mm\"\n");
    check(&d, "simulation.duration", Some(2), &["\"5 mm\"", "a time in s, ms, µs"]);
}

#[test]
fn unknown_unit_is_an_error() {
    let d = error("[load]\nmass = \"2 lb\"\n");
    check(&d, "load.mass", Some(2), &["\"2 lb\"", "unknown unit `lb`", "a mass in kg, g"]);
}

#[test]
fn malformed_number_and_missing_unit() {
    let d = error("[load]\nmass = \"two kg\"\n");
    check(&d, "load.mass", Some(2), &["\"two kg\"", "malformed number"]);
    let d = error("[load]\nmass = \"2\"\n");
    check(&d, "load.mass", Some(2), &["missing unit", "kg"]);
}

#[test]
fn non_positive_values_are_out_of_range() {
    let cases = [
        ("[load]\nmass = 0\n", "load.mass", "0"),
        ("[load]\nmass = \"-2 kg\"\n", "load.mass", "\"-2 kg\""),
        ("[cylinder]\nbore = \"0 mm\"\n", "cylinder.bore", "\"0 mm\""),
        ("[cylinder]\nstroke = -0.3\n", "cylinder.stroke", "-0.3"),
        ("[simulation]\nduration = \"0 s\"\n", "simulation.duration", "\"0 s\""),
        ("[supply]\npressure = \"-1 bar\"\n", "supply.pressure", "\"-1 bar\""),
        ("[exhaust]\npressure = 0\n", "exhaust.pressure", "0"),
        ("[initial]\np1 = \"0 Pa\"\n", "initial.p1", "\"0 Pa\""),
        ("[gas]\ntemperature = \"-300 °C\"\n", "gas.temperature", "\"-300 °C\""),
        ("[gas]\ntemperature = 0\n", "gas.temperature", "0"),
    ];
    for (text, key, value) in cases {
        let d = error(text);
        check(&d, key, Some(2), &[&format!("{key} = {value}: out of range; expected"), "> 0"]);
    }
}

#[test]
fn a_bad_value_does_not_make_its_partners_look_wrong() {
    // A negative stroke is one error, not also "initial.position outside [0, -0.3]".
    let d = error("[cylinder]\nstroke = -0.3\n");
    check(&d, "cylinder.stroke", Some(2), &["> 0"]);
    let d = error("[simulation]\nduration = \"5 bar\"\noutput_interval = \"1 s\"\n");
    check(&d, "simulation.duration", Some(2), &["wrong unit"]);
}

#[test]
fn initial_position_outside_stroke() {
    let d = error("[cylinder]\nstroke = \"200 mm\"\n[initial]\nposition = \"0.25 m\"\n");
    check(&d, "initial.position", Some(4), &["\"0.25 m\"", "[0, 0.2]"]);
    let d = error("[initial]\nposition = \"-1 mm\"\n");
    check(&d, "initial.position", Some(2), &["\"-1 mm\"", "≥ 0"]);
    assert!(parse_scenario("[initial]\nposition = \"300 mm\"\n", "x").is_ok(), "x0 = L is allowed");
}

#[test]
fn spool_command_outside_unit_interval() {
    let d = error("[[command]]\nt = 0\nu = 1\n\n[[command]]\nt = 0.1\nu = 1.5\n");
    check(&d, "command[2].u", Some(7), &["command[2].u = 1.5", "[-1, 1]"]);
    let d = error("[[command]]\nt = 0\nu = \"-150 %\"\n");
    check(&d, "command[1].u", Some(3), &["\"-150 %\""]);
    // The file's command number is kept when an earlier command had errors.
    let e = errors("[[command]]\nt = 0\n[[command]]\nt = 0\nu = 2\n");
    assert_eq!(e.len(), 2, "{e:#?}");
    check(&e[0], "command[1]", Some(1), &["no action"]);
    check(&e[1], "command[2].u", Some(5), &["u = 2"]);
}

#[test]
fn negative_trigger_time() {
    let d = error("[[command]]\nt = \"-1 ms\"\nu = 1\n");
    check(&d, "command[1].t", Some(2), &["\"-1 ms\"", "≥ 0"]);
}

#[test]
fn command_needs_exactly_one_trigger() {
    let d = error("[[command]]\nu = 1\n");
    check(&d, "command[1]", Some(1), &["no trigger", "`t`, `when_position_above`, `when_position_below`"]);
    let d = error("[[command]]\nt = 0\nwhen_position_above = \"5 mm\"\nu = 1\n");
    check(&d, "command[1]", Some(1), &["2 triggers", "when_position_above", "exactly one"]);
    assert!(matches!(&d.problem, Problem::MultipleTriggers { triggers, .. } if triggers.len() == 2));
}

#[test]
fn command_needs_u_or_ports_not_both() {
    let d = error("[[command]]\nt = 0\nu = 1\nport_1 = \"supply\"\n");
    check(&d, "command[1]", Some(1), &["both `u` and `port_1`"]);
    let d = error("[[command]]\nt = 0\n");
    check(&d, "command[1]", Some(1), &["no action"]);
}

#[test]
fn port_value_must_be_in_the_list() {
    let d = error("[[command]]\nt = 0\nport_1 = \"supply\"\nport_2 = \"vent\"\n");
    check(&d, "command[1].port_2", Some(4), &["\"vent\"", "\"supply\", \"exhaust\", \"closed\""]);
    let d = error("[[command]]\nt = 0\nport_1 = 1\n");
    check(&d, "command[1].port_1", Some(3), &["expected a string", "found an integer"]);
}

#[test]
fn method_must_be_known() {
    let d = error("[simulation]\nmethod = \"euler\"\n");
    check(&d, "simulation.method", Some(2), &["\"euler\"", "\"rodas4\"", "\"rodas5p\""]);
}

#[test]
fn output_interval_longer_than_duration() {
    let d = error("[simulation]\nduration = \"10 ms\"\noutput_interval = \"20 ms\"\n");
    check(&d, "simulation.output_interval", Some(3), &["\"20 ms\"", "at most simulation.duration"]);
    // The default interval against a short duration: named, no line, marked as default.
    let d = error("[simulation]\nduration = \"50 us\"\n");
    check(&d, "simulation.output_interval", None, &["(default)", "0.0001 s"]);
    assert!(!d.to_string().starts_with("line"));
}

#[test]
fn nan_and_inf_are_rejected() {
    for lit in ["nan", "inf", "-inf", "+nan", "1e999"] {
        let d = error(&format!("[load]\nmass = {lit}\n"));
        check(&d, "load.mass", Some(2), &[&format!("load.mass = {lit}"), "not a finite number"]);
    }
    let d = error("[[command]]\nt = 0\nu = nan\n");
    check(&d, "command[1].u", Some(3), &["not a finite number"]);
    let d = error("[[command]]\nwhen_position_above = inf\nu = 1\n");
    check(&d, "command[1].when_position_above", Some(2), &["not a finite number"]);
}

#[test]
fn wrong_types_are_rejected() {
    let d = error("[load]\nmass = true\n");
    check(&d, "load.mass", Some(2), &["load.mass = true", "found a boolean"]);
    let d = error("[load]\nmass = [2]\n");
    check(&d, "load.mass", Some(2), &["found an array"]);
    let d = error("name = 3\n");
    check(&d, "name", Some(1), &["expected a string", "found an integer"]);
    let d = error("cylinder = 3\n");
    check(&d, "cylinder", Some(1), &["expected a table `[cylinder]`"]);
    let d = error("command = 3\n");
    check(&d, "command", Some(1), &["array of tables"]);
    let d = error("command = [3]\n");
    check(&d, "command[1]", Some(1), &["expected a table"]);
}

#[test]
fn inline_command_array_is_accepted() {
    let s = parse_scenario(
        "command = [{ t = 0, u = 1 }, { when_position_above = 0.1, port_2 = \"supply\" }]\n",
        "x",
    )
    .unwrap();
    assert_eq!(s.commands.len(), 2);
}

#[test]
fn syntax_error_has_line_and_column() {
    let e = parse_scenario("[cylinder]\nbore = = 3\n", "x").unwrap_err();
    assert!(matches!(e, ScenarioError::Syntax(_)), "{e:?}");
    let d = &e.diagnostics()[0];
    assert_eq!(d.line, Some(2), "{d}");
    assert!(d.column.is_some());
    assert!(d.to_string().starts_with("line 2: TOML syntax error:"), "{d}");
    let e = parse_scenario("[cylinder]\nbore = 1\nbore = 2\n", "x").unwrap_err();
    assert_eq!(e.diagnostics()[0].line, Some(3), "{e}");
}

#[test]
fn all_errors_of_a_file_are_collected_in_file_order() {
    let text = "\
[load]
mass = \"-1 kg\"
massive = 2
[cylinder]
bore = \"6 bar\"
stroke = \"1 lb\"
[[command]]
u = 1
[[command]]
t = 0
port_1 = \"open\"
";
    let e = errors(text);
    let got: Vec<(Option<usize>, Option<&str>)> = e.iter().map(|d| (d.line, d.key())).collect();
    assert_eq!(
        got,
        [
            (Some(2), Some("load.mass")),
            (Some(3), Some("load.massive")),
            (Some(5), Some("cylinder.bore")),
            (Some(6), Some("cylinder.stroke")),
            (Some(7), Some("command[1]")),
            (Some(11), Some("command[2].port_1")),
        ]
    );
    let all = parse_scenario(text, "x").unwrap_err().to_string();
    assert_eq!(all.lines().count(), 6, "{all}");
}
