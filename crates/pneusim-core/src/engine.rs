//! The solver of one state layout behind an object-safe interface, so that
//! [`crate::simulation::Simulation`] drives a 4-state and a 6-state system alike; and the
//! right-hand side it integrates between two events ([`Phase`]).

use pneusim_ode::{OdeSystem, Options, Rodas4, Stats, Tolerances, locate_root};

use crate::error::Error;
use crate::model::{Actuator, Layout, Mode, State};
use crate::output::Segment;
use crate::valve::Openings;

/// Events are located in time to within this [s].
pub const EVENT_TIME_TOLERANCE: f64 = 1e-12;

/// The right-hand side for one mode and one valve opening: what the solver integrates
/// between two events.
pub(crate) struct Phase<'a> {
    pub actuator: &'a Actuator,
    pub openings: Openings,
    pub mode: Mode,
}

impl<const N: usize> OdeSystem<N> for Phase<'_> {
    #[inline]
    fn rhs(&self, _t: f64, y: &[f64; N]) -> [f64; N] {
        let s = State::from_slice(y, self.actuator.params.gas.temperature);
        self.actuator.derivatives(&s, &self.openings, self.mode).to_vector()
    }

    #[inline]
    fn jacobian(&self, t: f64, y: &[f64; N], f: &[f64; N]) -> [[f64; N]; N] {
        if N == 4 && self.actuator.has_analytic_jacobian() {
            let temperature = self.actuator.params.gas.temperature;
            let (s, fs) = (State::from_slice(y, temperature), State::from_slice(f, temperature));
            let j4 = self.actuator.jacobian(&s, &self.openings, self.mode, &fs);
            std::array::from_fn(|i| std::array::from_fn(|j| j4[i][j]))
        } else {
            let scales: [f64; N] = self.actuator.state_scales();
            pneusim_ode::finite_difference_jacobian_scaled(self, t, y, f, &scales.map(|s| 1e-6 * s))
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
    pub(crate) fn g(&self, x: f64) -> f64 {
        if self.above { x - self.threshold } else { self.threshold - x }
    }

    /// Whether the condition holds at position `x`.
    pub fn holds(&self, x: f64) -> bool {
        self.g(x) >= 0.0
    }
}

/// Events the driver watches.
#[derive(Debug, Clone, Copy, PartialEq, Eq)]
pub(crate) enum Event {
    LeftStop,
    RightStop,
    Release,
    Watch(usize),
}

/// What [`Engine::step`] found in the step it took.
pub(crate) struct StepOutcome {
    /// End of the step.
    pub t1: f64,
    /// The earliest event in (t0, t1], with its located time.
    pub event: Option<(f64, Event)>,
}

/// A solver of some state size, as the driver uses it.
pub(crate) trait Engine {
    fn t(&self) -> f64;
    fn state(&self, temperature: f64) -> State;
    fn interpolate(&self, t: f64, temperature: f64) -> State;
    fn restart(&mut self, t: f64, s: &State);
    fn stats(&self) -> Stats;
    /// Takes one accepted step (not past `t_end`) and locates the earliest event in it.
    fn step(&mut self, phase: &Phase, t_end: f64, watches: &[PositionWatch]) -> Result<StepOutcome, Error>;
    /// The last step's dense output over output instants `instants`.
    fn segment(&self, instants: std::ops::Range<usize>, interval: f64, pinned: Option<f64>) -> Segment;
}

/// A new engine for `layout`, at t = 0 in state `s`.
pub(crate) fn new_engine(
    layout: Layout,
    s: &State,
    actuator: &Actuator,
    rtol: f64,
    atol: f64,
    opts: Options,
) -> Box<dyn Engine> {
    fn make<const N: usize>(s: &State, a: &Actuator, rtol: f64, atol: f64, opts: Options) -> Box<dyn Engine> {
        let scales: [f64; N] = a.state_scales();
        Box::new(Rodas4::new(
            0.0,
            s.to_vector::<N>(),
            Tolerances { rtol, atol: scales.map(|x| x * atol) },
            opts,
        ))
    }
    match layout {
        Layout::Mechanical => make::<4>(s, actuator, rtol, atol, opts),
        Layout::WithTemperatures => make::<6>(s, actuator, rtol, atol, opts),
    }
}

impl<const N: usize> Engine for Rodas4<N>
where
    for<'a> Phase<'a>: OdeSystem<N>,
{
    fn t(&self) -> f64 {
        Rodas4::t(self)
    }

    fn state(&self, temperature: f64) -> State {
        State::from_slice(self.y(), temperature)
    }

    fn interpolate(&self, t: f64, temperature: f64) -> State {
        State::from_slice(&Rodas4::interpolate(self, t), temperature)
    }

    fn restart(&mut self, t: f64, s: &State) {
        Rodas4::restart(self, t, s.to_vector::<N>());
    }

    fn stats(&self) -> Stats {
        Rodas4::stats(self)
    }

    fn step(&mut self, phase: &Phase, t_end: f64, watches: &[PositionWatch]) -> Result<StepOutcome, Error> {
        let t0 = Rodas4::t(self);
        let y0 = *self.y();
        Rodas4::step(self, phase, t_end).map_err(|e| solver_error(e, t0))?;
        let t1 = Rodas4::t(self);
        let y1 = *self.y();
        let temperature = phase.actuator.params.gas.temperature;
        check_state(&State::from_slice(&y1, temperature), t1)?;
        let stroke = phase.actuator.params.cylinder.stroke;
        // At a stop: released when the margin becomes strictly positive.
        let mut first: Option<(f64, Event)> = None;
        if phase.mode != Mode::Free {
            let (a, mode) = (phase.actuator, phase.mode);
            let margin = |y: &[f64; N]| a.release_margin(&State::from_slice(y, temperature), mode);
            let (m0, m1) = (margin(&y0), margin(&y1));
            if m0 <= 0.0 && m1 > 0.0 {
                let g = |t| margin(&Rodas4::interpolate(self, t));
                first = Some((locate_root(g, t0, m0, t1, m1, EVENT_TIME_TOLERANCE), Event::Release));
            }
        }
        let mut consider = |g0: f64, g1: f64, ev: Event, g: &dyn Fn(&[f64; N]) -> f64, ties_win: bool| {
            if g0 < 0.0 && g1 >= 0.0 {
                let te =
                    locate_root(|t| g(&Rodas4::interpolate(self, t)), t0, g0, t1, g1, EVENT_TIME_TOLERANCE);
                if first.is_none_or(|(tf, _)| te < tf || (ties_win && te == tf)) {
                    first = Some((te, ev));
                }
            }
        };
        if phase.mode == Mode::Free {
            // Impact: x falls to 0, or rises to L.
            consider(-y0[0], -y1[0], Event::LeftStop, &|y| -y[0], false);
            consider(y0[0] - stroke, y1[0] - stroke, Event::RightStop, &|y| y[0] - stroke, false);
        }
        for (i, w) in watches.iter().enumerate() {
            consider(w.g(y0[0]), w.g(y1[0]), Event::Watch(i), &|y| w.g(y[0]), true);
        }
        Ok(StepOutcome { t1, event: first })
    }

    fn segment(&self, instants: std::ops::Range<usize>, interval: f64, pinned: Option<f64>) -> Segment {
        Segment::new(instants, interval, &self.dense_step(), pinned)
    }
}

/// Checks that a state is finite with positive pressures (and temperatures).
pub(crate) fn check_state(s: &State, t: f64) -> Result<(), Error> {
    let all = [s.x, s.v, s.p1, s.p2, s.t1, s.t2];
    if !all.iter().all(|v| v.is_finite()) {
        return Err(Error::NonPhysicalState { t, what: format!("non-finite state {s:?}") });
    }
    if s.p1 <= 0.0 || s.p2 <= 0.0 {
        return Err(Error::NonPhysicalState {
            t,
            what: format!("non-positive pressure p1 = {} Pa, p2 = {} Pa", s.p1, s.p2),
        });
    }
    if s.t1 <= 0.0 || s.t2 <= 0.0 {
        return Err(Error::NonPhysicalState {
            t,
            what: format!("non-positive temperature T1 = {} K, T2 = {} K", s.t1, s.t2),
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
        other => Error::NonPhysicalState { t, what: other.to_string() },
    }
}
