//! Runs a whole [`Scenario`]: fires its commands at their triggers (MODEL.md §7) and samples
//! the output on the grid t_k = k·Δ (MODEL.md §8).

use crate::error::Error;
use crate::model::State;
use crate::params::{Command, Scenario, Trigger};
use crate::simulation::{OutputGrid, PositionWatch, Simulation, Statistics, Stop};
use crate::trace::{Column, Trace};

/// Result of a run.
#[derive(Debug, Clone, PartialEq)]
pub struct RunOutput {
    /// The sampled columns t, x, v, p1, p2, force.
    pub trace: Trace,
    /// Solver counters.
    pub statistics: Statistics,
    /// For each command (file order), the time it fired, if it did.
    pub fired_at: Vec<Option<f64>>,
}

/// Validates and runs `scenario`.
pub fn run(scenario: &Scenario) -> Result<RunOutput, Error> {
    scenario.validate()?;
    let sim_settings = &scenario.simulation;
    let mut sim = Simulation::new(&scenario.params, &scenario.initial, sim_settings)?;
    let mut grid = OutputGrid::new(sim_settings.duration, sim_settings.output_interval);
    let t_final = grid.end();
    let area = sim.actuator().area;
    // Samples are collected as states and turned into columns once at the end: one push per
    // sample keeps the output cheap next to the integration.
    let mut samples: Vec<State> = Vec::with_capacity(grid.last + 1);
    let commands = &scenario.commands;
    let mut fired_at: Vec<Option<f64>> = vec![None; commands.len()];

    fire_due(&mut sim, commands, &mut fired_at, None)?;
    let mut watched = Vec::with_capacity(commands.len());
    let mut watches = Vec::with_capacity(commands.len());
    loop {
        watched.clear();
        watches.clear();
        let mut t_next = t_final;
        for (i, c) in commands.iter().enumerate() {
            if fired_at[i].is_some() {
                continue;
            }
            match c.trigger {
                Trigger::Time(t) => t_next = t_next.min(t),
                Trigger::PositionAbove(x) => {
                    watched.push(i);
                    watches.push(PositionWatch { threshold: x, above: true });
                }
                Trigger::PositionBelow(x) => {
                    watched.push(i);
                    watches.push(PositionWatch { threshold: x, above: false });
                }
            }
        }
        let stop = sim.integrate(t_next, &watches, &mut grid, |_, s| samples.push(*s))?;
        let watch = match stop {
            Stop::Watch { index } => Some(watched[index]),
            Stop::Reached => None,
        };
        fire_due(&mut sim, commands, &mut fired_at, watch)?;
        if stop == Stop::Reached && sim.time() >= t_final {
            break;
        }
    }
    debug_assert_eq!(samples.len(), grid.last + 1);
    let trace = base_trace(&samples, &grid, area);
    Ok(RunOutput { trace, statistics: sim.statistics(), fired_at })
}

/// The columns t, x, v, p1, p2, force of `samples` taken at the instants of `grid`.
fn base_trace(samples: &[State], grid: &OutputGrid, area: f64) -> Trace {
    let column = |i: usize, values: Vec<f64>| {
        let (name, unit) = Trace::BASE_COLUMNS[i];
        Column { name, unit, values }
    };
    Trace {
        columns: vec![
            column(0, (0..samples.len()).map(|k| grid.time(k)).collect()),
            column(1, samples.iter().map(|s| s.x).collect()),
            column(2, samples.iter().map(|s| s.v).collect()),
            column(3, samples.iter().map(|s| s.p1).collect()),
            column(4, samples.iter().map(|s| s.p2).collect()),
            column(5, samples.iter().map(|s| (s.p1 - s.p2) * area).collect()),
        ],
    }
}

/// Applies, in file order, every command not yet fired whose trigger holds now; `watch` is a
/// position command whose crossing the driver has just located.
fn fire_due(
    sim: &mut Simulation,
    commands: &[Command],
    fired_at: &mut [Option<f64>],
    watch: Option<usize>,
) -> Result<(), Error> {
    let t = sim.time();
    let x = sim.state().x;
    for (i, c) in commands.iter().enumerate() {
        if fired_at[i].is_some() {
            continue;
        }
        let due = watch == Some(i)
            || match c.trigger {
                Trigger::Time(tc) => tc <= t,
                Trigger::PositionAbove(xc) => x >= xc,
                Trigger::PositionBelow(xc) => x <= xc,
            };
        if due {
            sim.command(&c.action)?;
            fired_at[i] = Some(t);
        }
    }
    Ok(())
}
