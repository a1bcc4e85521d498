//! The simulation driver and stepping API: integrates the actuator with the RODAS4 solver of
//! `pneusim-ode`, locates end-stop and release events on the dense output, applies their reset
//! maps and restarts the solver (MODEL.md §6).
//!
//! Events are root functions g(t, y) watched over every accepted step; a sign change is
//! located on the step's dense output to within [`EVENT_TIME_TOLERANCE`], the step is cut at
//! the root and the solver restarts from the reset state:
//!
//! | mode            | event            | g                 | reset                                 |
//! |-----------------|------------------|-------------------|---------------------------------------|
//! | free            | left stop impact | x (falls to 0)    | x = 0, v = 0 → at left stop           |
//! | free            | right stop impact| L − x (falls to 0)| x = L, v = 0 → at right stop          |
//! | at left stop    | release          | F_net − F_C (> 0) | free                                  |
//! | at right stop   | release          | −F_C − F_net (> 0)| free                                  |
//!
//! Entering a stop while F_net already points away by more than F_C leaves the piston free.

use pneusim_ode::{DenseStep, OdeSystem, Options, Rodas4, Tolerances, locate_root};

use crate::error::Error;
use crate::model::{Actuator, Mode, State};
use crate::params::{ActuatorParams, Initial, SimulationSettings};
use crate::valve::{Openings, ValveCommand};

/// Events are located in time to within this [s].
pub const EVENT_TIME_TOLERANCE: f64 = 1e-12;

/// The right-hand side for one mode and one valve opening: what the solver integrates
/// between two events.
struct Phase<'a> {
    actuator: &'a Actuator,
    openings: Openings,
    mode: Mode,
}

impl OdeSystem<4> for Phase<'_> {
    #[inline]
    fn rhs(&self, _t: f64, y: &[f64; 4]) -> [f64; 4] {
        self.actuator.derivatives(&State::from_array(y), &self.openings, self.mode).to_array()
    }

    #[inline]
    fn jacobian(&self, t: f64, y: &[f64; 4], f: &[f64; 4]) -> [[f64; 4]; 4] {
        if self.actuator.has_analytic_jacobian() {
            self.actuator.jacobian(&State::from_array(y), &self.openings, self.mode, &State::from_array(f))
        } else {
            pneusim_ode::finite_difference_jacobian_scaled(
                self,
                t,
                y,
                f,
                &self.actuator.state_scales().map(|s| 1e-6 * s),
            )
        }
    }
}

/// A position trigger watched while integrating: fires the first time x ≥ `threshold`
/// (`above`) or x ≤ `threshold`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct PositionWatch {
    pub threshold: f64,
    pub above: bool,
}

impl PositionWatch {
    /// Root function: positive once the condition holds.
    #[inline]
    fn g(&self, x: f64) -> f64 {
        if self.above { x - self.threshold } else { self.threshold - x }
    }

    /// Whether the condition holds at position `x`.
    pub fn holds(&self, x: f64) -> bool {
        self.g(x) >= 0.0
    }
}

/// Why [`Simulation::integrate`] returned.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Stop {
    /// The target time was reached.
    Reached,
    /// Position watch number `index` fired at the current time.
    Watch { index: usize },
}

/// Counters of the integration so far.
#[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
pub struct Statistics {
    /// Accepted steps.
    pub steps: usize,
    /// Rejected steps.
    pub rejected: usize,
    /// Right-hand side evaluations.
    pub rhs_evaluations: usize,
    /// End-stop impacts and releases.
    pub mode_changes: usize,
}

/// A running simulation of one actuator: the stepping API.
///
/// ```
/// use pneusim_core::params::Scenario;
/// use pneusim_core::simulation::Simulation;
/// use pneusim_core::valve::ValveCommand;
///
/// let s = Scenario::default();
/// let mut sim = Simulation::new(&s.params, &s.initial, &s.simulation).unwrap();
/// sim.command(&ValveCommand::Spool(1.0)).unwrap();
/// sim.advance_to(0.2).unwrap();
/// assert!(sim.state().x > 0.0);
/// ```
pub struct Simulation {
    actuator: Actuator,
    solver: Rodas4<4>,
    openings: Openings,
    mode: Mode,
    mode_changes: usize,
}

impl Simulation {
    /// A simulation at t = 0 in `initial`, valve closed, with the solver settings of
    /// `settings` (duration and output interval are not used here).
    pub fn new(
        params: &ActuatorParams,
        initial: &Initial,
        settings: &SimulationSettings,
    ) -> Result<Self, Error> {
        let actuator = Actuator::new(params);
        let state = State { x: initial.position, v: initial.velocity, p1: initial.p1, p2: initial.p2 };
        let scales = actuator.state_scales();
        let tol = Tolerances { rtol: settings.rtol, atol: scales.map(|s| s * settings.atol) };
        let opts = Options { h_max: settings.duration.max(1e-6), ..Options::default() };
        check_state(&state, 0.0)?;
        let (state, mode) = actuator.initial_state(&state);
        let solver = Rodas4::new(0.0, state.to_array(), tol, opts);
        Ok(Simulation { actuator, solver, openings: Openings::CLOSED, mode, mode_changes: 0 })
    }

    /// Current time [s].
    pub fn time(&self) -> f64 {
        self.solver.t()
    }

    /// Current state.
    pub fn state(&self) -> State {
        State::from_array(self.solver.y())
    }

    /// Current end-stop mode.
    pub fn mode(&self) -> Mode {
        self.mode
    }

    /// Current valve openings.
    pub fn openings(&self) -> Openings {
        self.openings
    }

    /// The actuator's equations.
    pub fn actuator(&self) -> &Actuator {
        &self.actuator
    }

    /// Replaces the state at the current time; the end-stop mode is decided afresh with the
    /// rules for t = 0.
    pub fn set_state(&mut self, state: State) -> Result<(), Error> {
        check_state(&state, self.time())?;
        let (state, mode) = self.actuator.initial_state(&state);
        self.mode = mode;
        self.solver.restart(self.time(), state.to_array());
        Ok(())
    }

    /// Applies a valve command now.
    pub fn command(&mut self, command: &ValveCommand) -> Result<(), Error> {
        if let ValveCommand::Spool(u) = *command
            && !command.is_valid()
        {
            return Err(Error::InvalidParameters(vec![crate::error::InvalidParameter {
                key: "u".into(),
                value: u.to_string(),
                allowed: ValveCommand::SPOOL_ALLOWED.into(),
            }]));
        }
        let next = self.openings.after(command);
        if next != self.openings {
            self.openings = next;
            let (t, y) = (self.time(), *self.solver.y());
            self.solver.restart(t, y);
        }
        Ok(())
    }

    /// Integrates to time `t` with the current valve command.
    pub fn advance_to(&mut self, t: f64) -> Result<(), Error> {
        let mut none = OutputGrid::NONE;
        self.integrate(t, &[], &mut none, |_| {}).map(|_| ())
    }

    /// Applies spool command `u` and integrates to time `t`.
    pub fn advance_with(&mut self, t: f64, u: f64) -> Result<(), Error> {
        self.command(&ValveCommand::Spool(u))?;
        self.advance_to(t)
    }

    /// Counters so far.
    pub fn statistics(&self) -> Statistics {
        let s = self.solver.stats();
        Statistics {
            steps: s.accepted,
            rejected: s.rejected,
            rhs_evaluations: s.rhs_evals,
            mode_changes: self.mode_changes,
        }
    }

    /// Integrates up to `t_end`, or until one of `watches` fires. `sample` is called with a
    /// [`Segment`] of the solver's dense output for every run of grid instants t_k that the
    /// integration passes.
    ///
    /// A watch fires when its condition becomes true; one that already holds at the current
    /// time does not fire (the caller checks those itself).
    pub fn integrate<F: FnMut(&Segment)>(
        &mut self,
        t_end: f64,
        watches: &[PositionWatch],
        grid: &mut OutputGrid,
        mut sample: F,
    ) -> Result<Stop, Error> {
        let t_now = self.time();
        if t_end.is_nan() || t_end < t_now {
            return Err(Error::TimeNotIncreasing { now: t_now, target: t_end });
        }
        let stroke = self.actuator.params.cylinder.stroke;
        while self.time() < t_end {
            let phase = Phase { actuator: &self.actuator, openings: self.openings, mode: self.mode };
            let t0 = self.solver.t();
            let y0 = *self.solver.y();
            self.solver.step(&phase, t_end).map_err(|e| solver_error(e, t0))?;
            let t1 = self.solver.t();
            let y1 = *self.solver.y();
            check_state(&State::from_array(&y1), t1)?;

            // Find the earliest event in (t0, t1].
            let mut first: Option<(f64, Event)> = None;
            let mut consider = |g0: f64, g1: f64, ev: Event, g: &dyn Fn(&[f64; 4]) -> f64| {
                if g0 < 0.0 && g1 >= 0.0 {
                    let te =
                        locate_root(|t| g(&self.solver.interpolate(t)), t0, g0, t1, g1, EVENT_TIME_TOLERANCE);
                    if first.is_none_or(|(tf, _)| te < tf) {
                        first = Some((te, ev));
                    }
                }
            };
            match self.mode {
                Mode::Free => {
                    // Impact: x falls to 0, or to L.
                    consider(-y0[0], -y1[0], Event::LeftStop, &|y| -y[0]);
                    consider(y0[0] - stroke, y1[0] - stroke, Event::RightStop, &|y| y[0] - stroke);
                }
                mode => {
                    let a = &self.actuator;
                    let m0 = a.release_margin(&State::from_array(&y0), mode);
                    let m1 = a.release_margin(&State::from_array(&y1), mode);
                    // Released when the margin becomes strictly positive.
                    if m0 <= 0.0 && m1 > 0.0 {
                        let te = locate_root(
                            |t| a.release_margin(&State::from_array(&self.solver.interpolate(t)), mode),
                            t0,
                            m0,
                            t1,
                            m1,
                            EVENT_TIME_TOLERANCE,
                        );
                        first = Some((te, Event::Release));
                    }
                }
            }
            for (i, w) in watches.iter().enumerate() {
                let (g0, g1) = (w.g(y0[0]), w.g(y1[0]));
                if g0 < 0.0 && g1 >= 0.0 {
                    let te = locate_root(
                        |t| w.g(self.solver.interpolate(t)[0]),
                        t0,
                        g0,
                        t1,
                        g1,
                        EVENT_TIME_TOLERANCE,
                    );
                    if first.is_none_or(|(tf, _)| te <= tf) {
                        first = Some((te, Event::Watch(i)));
                    }
                }
            }

            let Some((te, event)) = first else {
                grid.sample(&self.solver, self.mode, stroke, t1, &mut sample);
                continue;
            };
            grid.sample(&self.solver, self.mode, stroke, te, &mut sample);
            let ye = State::from_array(&self.solver.interpolate(te));
            match event {
                Event::Watch(index) => {
                    self.solver.restart(te, ye.to_array());
                    return Ok(Stop::Watch { index });
                }
                Event::LeftStop | Event::RightStop => {
                    let mode = if event == Event::LeftStop { Mode::AtLeftStop } else { Mode::AtRightStop };
                    let pinned = pin_to_stop(ye, mode, stroke);
                    self.mode_changes += 1;
                    self.mode = if self.actuator.releases(&pinned, mode) { Mode::Free } else { mode };
                    self.solver.restart(te, pinned.to_array());
                }
                Event::Release => {
                    self.mode_changes += 1;
                    self.mode = Mode::Free;
                    self.solver.restart(te, ye.to_array());
                }
            }
        }
        Ok(Stop::Reached)
    }
}

/// Events the driver watches.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
enum Event {
    LeftStop,
    RightStop,
    Release,
    Watch(usize),
}

/// The state with x and v set to the stop's values when `mode` rests at a stop.
fn pin_to_stop(s: State, mode: Mode, stroke: f64) -> State {
    match mode {
        Mode::Free => s,
        Mode::AtLeftStop => State { x: 0.0, v: 0.0, ..s },
        Mode::AtRightStop => State { x: stroke, v: 0.0, ..s },
    }
}

fn check_state(s: &State, t: f64) -> Result<(), Error> {
    let ok = s.x.is_finite() && s.v.is_finite() && s.p1.is_finite() && s.p2.is_finite();
    if !ok {
        return Err(Error::NonPhysicalState { t, what: format!("non-finite state {s:?}") });
    }
    if s.p1 <= 0.0 || s.p2 <= 0.0 {
        return Err(Error::NonPhysicalState {
            t,
            what: format!("non-positive pressure p1 = {} Pa, p2 = {} Pa", s.p1, s.p2),
        });
    }
    Ok(())
}

fn solver_error(e: pneusim_ode::OdeError, t: f64) -> Error {
    use pneusim_ode::OdeError as E;
    match e {
        E::StepSizeTooSmall { t, h } => Error::StepSizeTooSmall { t, step: h },
        E::TooManySteps { t, max } => Error::TooManySteps { t, max_steps: max },
        E::NonFinite { t } => {
            Error::NonPhysicalState { t, what: "the equations gave a non-finite value".into() }
        }
        #[allow(unreachable_patterns)]
        other => Error::NonPhysicalState { t, what: other.to_string() },
    }
}

/// The output instants t_k = k·Δ for k = `next` … `last` not yet sampled.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct OutputGrid {
    /// Spacing Δ [s].
    pub interval: f64,
    /// Index of the next instant to sample.
    pub next: usize,
    /// Index of the last instant.
    pub last: usize,
}

impl OutputGrid {
    /// A grid with no instants.
    pub const NONE: OutputGrid = OutputGrid { interval: 1.0, next: 1, last: 0 };

    /// The grid k·Δ, k = 0 … round(duration/Δ) (MODEL.md §8).
    pub fn new(duration: f64, interval: f64) -> OutputGrid {
        OutputGrid { interval, next: 0, last: (duration / interval).round() as usize }
    }

    /// The time of instant `k`.
    #[inline]
    pub fn time(&self, k: usize) -> f64 {
        k as f64 * self.interval
    }

    /// The time of the last instant, round(duration/Δ)·Δ.
    pub fn end(&self) -> f64 {
        self.time(self.last)
    }

    /// Hands `sample` the unsampled instants up to and including `t1` with the dense output
    /// of the solver's last step.
    #[inline]
    fn sample<F: FnMut(&Segment)>(
        &mut self,
        solver: &Rodas4<4>,
        mode: Mode,
        stroke: f64,
        t1: f64,
        sample: &mut F,
    ) {
        let start = self.next;
        // The first instant after t1: floor(t1/Δ) + 1, corrected for rounding of k·Δ.
        let mut end = ((t1 / self.interval).floor() as usize).saturating_add(1).min(self.last + 1).max(start);
        while end > start && self.time(end - 1) > t1 {
            end -= 1;
        }
        while end <= self.last && self.time(end) <= t1 {
            end += 1;
        }
        self.next = end;
        if self.next > start {
            let pinned = match mode {
                Mode::Free => None,
                Mode::AtLeftStop => Some(0.0),
                Mode::AtRightStop => Some(stroke),
            };
            sample(&Segment {
                instants: start..self.next,
                interval: self.interval,
                dense: solver.dense_step(),
                pinned,
            });
        }
    }
}

/// A run of output instants t_k = k·Δ, k ∈ `instants`, inside one solver step, with that
/// step's dense output.
#[derive(Debug, Clone)]
pub struct Segment {
    /// Indices k of the instants.
    pub instants: std::ops::Range<usize>,
    /// Δ [s].
    pub interval: f64,
    /// The step's interpolant.
    pub dense: DenseStep<4>,
    /// At a stop: the position x it pins (v is then 0).
    pub pinned: Option<f64>,
}

impl Segment {
    /// The state at instant k.
    pub fn state(&self, k: usize) -> State {
        let mut s = State::from_array(&self.dense.eval(self.theta(k)));
        if let Some(x) = self.pinned {
            (s.x, s.v) = (x, 0.0);
        }
        s
    }

    #[inline]
    fn theta(&self, k: usize) -> f64 {
        let d = &self.dense;
        if d.h > 0.0 { (k as f64 * self.interval - d.t_prev) / d.h } else { 0.0 }
    }

    /// Appends x, v, p1, p2 at the segment's instants to `columns[0..4]` (which must hold
    /// exactly the instants before this segment), one state component at a time so that
    /// each loop is a plain polynomial evaluation.
    pub fn append_to(&self, columns: &mut [Vec<f64>; 4]) {
        let d = &self.dense;
        let n = self.instants.len();
        // θ_j = (t_{k0+j} − t_prev)/h = a + j·b
        let (a, b) = if d.h > 0.0 {
            ((self.instants.start as f64 * self.interval - d.t_prev) / d.h, self.interval / d.h)
        } else {
            (0.0, 0.0)
        };
        for (i, column) in columns.iter_mut().enumerate() {
            debug_assert_eq!(column.len(), self.instants.start);
            match (i, self.pinned) {
                (0, Some(x)) => column.extend(std::iter::repeat_n(x, n)),
                (1, Some(_)) => column.extend(std::iter::repeat_n(0.0, n)),
                _ => {
                    let (y0, y1, q1, q2) = (d.y_prev[i], d.y[i], d.q1[i], d.q2[i]);
                    column.extend((0..n).map(|j| {
                        let th = a + j as f64 * b;
                        let th1 = 1.0 - th;
                        th1 * y0 + th * (y1 + th1 * (q1 + th * q2))
                    }));
                }
            }
        }
    }
}
