//! Runs a whole [`Scenario`]: fires its commands at their triggers (MODEL.md §7) and samples
//! the output on the grid t_k = k·Δ (MODEL.md §8).

use crate::error::Error;
use crate::model::Layout;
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
    let areas = (sim.actuator().area_1, sim.actuator().area_2);
    // x, v, p1, p2 are appended segment by segment; t and force are derived at the end.
    let n = grid.last + 1;
    let layout = sim.actuator().layout();
    let mut states: Vec<Vec<f64>> = (0..layout.len()).map(|_| Vec::with_capacity(n)).collect();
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
        let stop = sim.integrate(t_next, &watches, &mut grid, |segment| segment.append_to(&mut states))?;
        let watch = match stop {
            Stop::Watch { index } => Some(watched[index]),
            Stop::Reached => None,
        };
        fire_due(&mut sim, commands, &mut fired_at, watch)?;
        if stop == Stop::Reached && sim.time() >= t_final {
            break;
        }
    }
    debug_assert_eq!(states[0].len(), n, "every output instant sampled");
    let trace = trace_of(states, layout, &grid, areas);
    Ok(RunOutput { trace, statistics: sim.statistics(), fired_at })
}

/// The trace t, x, v, p1, p2, force (then T1, T2 on the energy level) from the sampled
/// states on `grid`; force = p1·A1 − p2·A2 with `areas` = (A1, A2) (model-reference.md §17.1).
fn trace_of(states: Vec<Vec<f64>>, layout: Layout, grid: &OutputGrid, areas: (f64, f64)) -> Trace {
    let t = grid.times(states[0].len());
    let force = crate::output::force_column(&states[2], &states[3], areas);
    let mut states = states.into_iter();
    let mechanical: Vec<Vec<f64>> = states.by_ref().take(4).collect();
    let layout_columns = layout.columns();
    let names = Trace::BASE_COLUMNS.iter().chain(&layout_columns[4..]);
    let columns = std::iter::once(t)
        .chain(mechanical)
        .chain(std::iter::once(force))
        .chain(states)
        .zip(names)
        .map(|(values, &(name, unit))| Column { name, unit, values })
        .collect();
    Trace { columns }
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
