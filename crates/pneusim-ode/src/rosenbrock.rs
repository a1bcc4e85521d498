//! Adaptive Rosenbrock integrators: RODAS4 and Rodas5P, optionally switching to the explicit
//! DOPRI5 where the problem is not stiff at the step size ([`dopri5`]).
//!
//! # Stage equations
//!
//! With `W = I/(hγ) − J`, `J = ∂f/∂y(t₀, y₀)`, `f_t = ∂f/∂t(t₀, y₀)` (zero for
//! autonomous systems) and `C_ij` scaled by `1/h`, each step of an `s`-stage method
//! solves (Hairer & Wanner II, §IV.7, eq. (7.4') in the form of `rodas.f`):
//!
//! ```text
//! W k_i = f(t₀ + c_i h, y₀ + Σ_{j<i} a_ij k_j) + Σ_{j<i} (C_ij / h) k_j + h d_i f_t,   i = 1..s
//! ```
//!
//! Both methods are stiffly accurate: the last two stages are evaluated at `t₀ + h`,
//! each on the previous stage's result, so `ŷ₁ = y₀ + Σ a_{s−1,j} k_j + k_{s−1}` is the
//! embedded solution and `y₁ = ŷ₁ + k_s` the solution; `k_s = y₁ − ŷ₁` is the local error
//! estimate. Dense output (continuous extension):
//!
//! ```text
//! y(t₀ + θh) = (1 − θ) y₀ + θ [ y₁ + (1 − θ) (q₁ + θ q₂ + θ² q₃) ],   q_r = Σ_j h_{r+1,j} k_j
//! ```
//!
//! | [`Method`] | order | embedded | stages (new `f` per step) | dense output | `γ` |
//! |---|---|---|---|---|---|
//! | [`Method::Rodas4`] | 4 | 3 | 6 (5) | order 3, `q₃ = 0` | 1/4 |
//! | [`Method::Rodas5P`] | 5 | 4 | 8 (7) | order 4 | 0.2119… |
//!
//! Coefficients:
//! * RODAS4: Hairer & Wanner II, Table 7.2 / `rodas.f` (`METH = 1`), transcribed from
//!   OrdinaryDiffEq.jl's `Rodas4Tableau` (`src/tableaus/rosenbrock_tableaus.jl`,
//!   SciML/OrdinaryDiffEq.jl), which copies `rodas.f`.
//! * Rodas5P: G. Steinebach, "Construction of Rosenbrock–Wanner method Rodas5P and
//!   numerical benchmarks within the Julia Differential Equations package", *BIT Numer.
//!   Math.* 63 (2023) 27; transcribed from `Rodas5PTableau` in the same OrdinaryDiffEq.jl
//!   file, in the same W-transformed form.
//!
//! A wrong digit shows up as a loss of order in the tests (`tests/accuracy.rs` measures the
//! global, local, embedded and dense-output orders of both).
//!
//! # Step-size control
//!
//! `err = sqrt(mean_i (k_s,i / (atol_i + rtol·max(|y₀_i|, |y₁_i|)))²)`; a step
//! is accepted if `err ≤ 1`. With `q` = embedded order + 1 (4 for RODAS4, 5 for Rodas5P),
//! new step `h_new = h / fac` with
//! `fac = clamp(err^{1/q} / safety, 1/fac_max, 1/fac_min)`, combined (on
//! accepted steps) with Gustafsson's predictive controller as in
//! `rodas.f`: `fac_gus = (h_acc/h)·(err²/err_acc)^{1/q}/safety`, `fac =
//! max(fac, fac_gus)`. After a rejection the next accepted step may not grow.
//! The proposal is formed as the ratio `h_new/h = 1/fac` from `err^{−1/q}` (for q = 5 by
//! `fifth_root.rs`, in place of the C library's `pow`), by multiplications: it ends the
//! chain of dependent operations from one step to the next, which the run's time follows
//! cycle for cycle.
//! A rejected first step (of the run, or after an automatic starting-step
//! estimate) whose error is beyond the controller's largest cut shrinks by 10,
//! as in `rodas.f`; one with a moderate error takes the controller's cut, as any
//! other step. With [`Options::first_step_stiffness`] an automatic first step is
//! also held to `h·ρ` at most that, ρ the Gershgorin bound of the scaled Jacobian.
//! Steps whose stages produce non-finite
//! numbers are rejected and shrunk by 4; a singular `W` shrinks by 2.
//!
//! With [`Options::nonstiff_steps`], steps where `h·ρ(J)` is small are taken by DOPRI5
//! instead ([`dopri5`]: when and how it switches, its error test and dense output).

#![allow(clippy::needless_range_loop)] // index loops over stage vectors read best

use crate::fifth_root::inverse_fifth_root;
use crate::linalg::Factored;
use crate::{OdeError, OdeSystem};

pub mod dopri5;

/// RODAS4 coefficients (`rodas.f`, `METH = 1`; see module docs for the source).
mod tab {
    pub const GAMMA: f64 = 0.25;
    pub const C2: f64 = 0.386;
    pub const C3: f64 = 0.21;
    pub const C4: f64 = 0.63;
    pub const D1: f64 = 0.25;
    pub const D2: f64 = -0.1043;
    pub const D3: f64 = 0.1035;
    pub const D4: f64 = -0.03620000000000023;
    pub const A21: f64 = 1.544;
    pub const A31: f64 = 0.9466785280815826;
    pub const A32: f64 = 0.2557011698983284;
    pub const A41: f64 = 3.314825187068521;
    pub const A42: f64 = 2.896124015972201;
    pub const A43: f64 = 0.9986419139977817;
    pub const A51: f64 = 1.221224509226641;
    pub const A52: f64 = 6.019134481288629;
    pub const A53: f64 = 12.53708332932087;
    pub const A54: f64 = -0.687886036105895;
    pub const C21: f64 = -5.6688;
    pub const C31: f64 = -2.430093356833875;
    pub const C32: f64 = -0.2063599157091915;
    pub const C41: f64 = -0.1073529058151375;
    pub const C42: f64 = -9.594562251023355;
    pub const C43: f64 = -20.47028614809616;
    pub const C51: f64 = 7.496443313967647;
    pub const C52: f64 = -10.24680431464352;
    pub const C53: f64 = -33.99990352819905;
    pub const C54: f64 = 11.7089089320616;
    pub const C61: f64 = 8.083246795921522;
    pub const C62: f64 = -7.981132988064893;
    pub const C63: f64 = -31.52159432874371;
    pub const C64: f64 = 16.31930543123136;
    pub const C65: f64 = -6.058818238834054;
    pub const H21: f64 = 10.12623508344586;
    pub const H22: f64 = -7.487995877610167;
    pub const H23: f64 = -34.80091861555747;
    pub const H24: f64 = -7.992771707568823;
    pub const H25: f64 = 1.025137723295662;
    pub const H31: f64 = -0.6762803392801253;
    pub const H32: f64 = 6.087714651680015;
    pub const H33: f64 = 16.43084320892478;
    pub const H34: f64 = 24.76722511418386;
    pub const H35: f64 = -6.594389125716872;
}
use tab::*;

/// Rodas5P coefficients (Steinebach 2023), in the same W-transformed form as [`tab`].
mod tab5 {
    pub const GAMMA: f64 = 0.21193756319429014;
    pub const C: [f64; 5] =
        [0.0, 0.6358126895828704, 0.4095798393397535, 0.9769306725060716, 0.4288403609558664];
    pub const D: [f64; 5] = [
        0.21193756319429014,
        -0.42387512638858027,
        -0.3384627126235924,
        1.8046452872882734,
        2.325825639765069,
    ];
    pub const A: [[f64; 5]; 6] = [
        [0.0; 5],
        [3.0, 0.0, 0.0, 0.0, 0.0],
        [2.849394379747939, 0.45842242204463923, 0.0, 0.0, 0.0],
        [-6.954028509809101, 2.489845061869568, -10.358996098473584, 0.0, 0.0],
        [2.8029986275628964, 0.5072464736228206, -0.3988312541770524, -0.04721187230404641, 0.0],
        [
            -7.502846399306121,
            2.561846144803919,
            -11.627539656261098,
            -0.18268767659942256,
            0.030198172008377946,
        ],
    ];
    pub const CC: [[f64; 7]; 8] = [
        [0.0; 7],
        [-14.155112264123755, 0.0, 0.0, 0.0, 0.0, 0.0, 0.0],
        [-17.97296035885952, -2.859693295451294, 0.0, 0.0, 0.0, 0.0, 0.0],
        [147.12150275711716, -1.41221402718213, 71.68940251302358, 0.0, 0.0, 0.0, 0.0],
        [165.43517024871676, -0.4592823456491126, 42.90938336958603, -5.961986721573306, 0.0, 0.0, 0.0],
        [
            24.854864614690072,
            -3.0009227002832186,
            47.4931110020768,
            5.5814197821558125,
            -0.6610691825249471,
            0.0,
            0.0,
        ],
        [
            30.91273214028599,
            -3.1208243349937974,
            77.79954646070892,
            34.28646028294783,
            -19.097331116725623,
            -28.087943162872662,
            0.0,
        ],
        [
            37.80277123390563,
            -3.2571969029072276,
            112.26918849496327,
            66.9347231244047,
            -40.06618937091002,
            -54.66780262877968,
            -9.48861652309627,
        ],
    ];
    pub const H: [[f64; 8]; 3] = [
        [
            25.948786856663858,
            -2.5579724845846235,
            10.433815404888879,
            -2.3679251022685204,
            0.524948541321073,
            1.1241088310450404,
            0.4272876194431874,
            -0.17202221070155493,
        ],
        [
            -9.91568850695171,
            -0.9689944594115154,
            3.0438037242978453,
            -24.495224566215796,
            20.176138334709044,
            15.98066361424651,
            -6.789040303419874,
            -6.710236069923372,
        ],
        [
            11.419903575922262,
            2.8879645146136994,
            72.92137995996029,
            80.12511834622643,
            -52.072871366152654,
            -59.78993625266729,
            -0.15582684282751913,
            4.883087185713722,
        ],
    ];
}

/// `(1e-2)^{−1/4}`: the floor `err_acc ≥ 1e-2` of the Gustafsson controller (as `rodas.f`),
/// stored as the inverse fourth root the controller keeps (`1/1e-2.sqrt().sqrt()`, bit for bit).
const INV_ERR_ACC_MIN_Q: f64 = 3.162277660168379;

/// `(1e-2)^{−1/5}` = 10^0.4 (correctly rounded), the same floor for the methods with q = 5
/// (Rodas5P, DOPRI5).
const INV_ERR_ACC_MIN_Q5: f64 = 2.51188643150958;

/// DOPRI5 attempts per step before the Rosenbrock method takes over ([`dopri5`]).
const EXPLICIT_ATTEMPTS: usize = 2;

/// Absolute cap on the step size (keeps `t + h` finite when `h_max = ∞`).
const H_ABS_MAX: f64 = 1e300;

/// Error tolerances: component `i` is weighted by `atol[i] + rtol·|y_i|`.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Tolerances<const N: usize> {
    /// Relative tolerance (≥ 0), common to all components.
    pub rtol: f64,
    /// Absolute tolerance per component (≥ 0; `atol[i] > 0` or `rtol > 0`).
    pub atol: [f64; N],
}

impl<const N: usize> Tolerances<N> {
    /// Tolerances with a per-component absolute part.
    pub fn new(rtol: f64, atol: [f64; N]) -> Self {
        Tolerances { rtol, atol }
    }

    /// Tolerances with the same absolute tolerance for every component.
    pub fn uniform(rtol: f64, atol: f64) -> Self {
        Tolerances { rtol, atol: [atol; N] }
    }

    /// The error scale of component `i` at magnitude `magnitude` = |y_i|: `atol[i] + rtol·|y_i|`,
    /// by which every error norm and weight of the integrators divides.
    #[inline(always)]
    pub(crate) fn scale(&self, i: usize, magnitude: f64) -> f64 {
        self.atol[i] + self.rtol * magnitude
    }
}

/// Integrator options. `Options::default()` gives the values listed per field.
#[derive(Clone, Copy, Debug, PartialEq)]
pub struct Options {
    /// First step size; `None` (default) selects it automatically with
    /// Hairer's starting-step algorithm (HNW I, §II.4).
    pub h_init: Option<f64>,
    /// Largest step size allowed (default `f64::INFINITY`).
    pub h_max: f64,
    /// Absolute floor of the minimum step size; the effective minimum is
    /// `max(h_min, 1e-14·|t|)` (default `1e-15`). A shortened last step that
    /// lands on `t_end` is exempt.
    pub h_min: f64,
    /// Budget of step attempts (accepted + rejected) over the solver's
    /// lifetime (default 10 000 000); exceeding it gives
    /// [`OdeError::TooManySteps`].
    pub max_steps: usize,
    /// Consecutive rejections allowed within one [`Rosenbrock::step`] call before
    /// giving up (default 50).
    pub max_consecutive_rejects: usize,
    /// Safety factor of the step-size controller (default 0.9).
    pub safety: f64,
    /// Smallest ratio `h_new / h` after a step (default 0.2).
    pub fac_min: f64,
    /// Largest ratio `h_new / h` after a step (default 6.0, as `rodas.f`).
    pub fac_max: f64,
    /// Use Gustafsson's predictive controller on accepted steps (default
    /// `true`, as `rodas.f`); otherwise the plain controller.
    pub gustafsson: bool,
    /// The Rosenbrock scheme (default [`Method::Rodas5P`]).
    pub method: Method,
    /// Take explicit Dormand–Prince 5(4) steps where the problem is not stiff at the step
    /// size, switching back and forth automatically (see [`dopri5`]; default
    /// `false`).
    pub nonstiff_steps: bool,
    /// An automatically selected first step (`h_init = None`, and after a restart that
    /// estimates its step) is also held to `h·ρ ≤` this, ρ the Gershgorin bound of the
    /// Jacobian in the error's units (the largest row sum of `|D⁻¹ J D|`, `D_i = atol_i +
    /// rtol·|y_i|`). Default `f64::INFINITY`: the starting-step algorithm alone.
    ///
    /// That algorithm sizes the step from f and its change along an explicit Euler step, the
    /// smooth part of the solution. A fast component relaxing at the start (a stiff transient)
    /// is what the first Rosenbrock step's error estimate sees, and while h·|λ| is a few units
    /// or more that error falls only about as h², not as h^q: the controller's cuts, sized for
    /// h^q, then take several rejected attempts to get below it.
    pub first_step_stiffness: f64,
}

/// The Rosenbrock scheme of a [`Rosenbrock`] integrator (see the [module docs](self)).
#[derive(Clone, Copy, Debug, PartialEq, Eq, Default)]
pub enum Method {
    /// Rodas5P (Steinebach 2023): order 5, embedded order 4, 8 stages, dense output of
    /// order 4. Fewer steps than RODAS4 at tight tolerances, and an interpolant accurate
    /// enough inside long stiff steps.
    #[default]
    Rodas5P,
    /// RODAS4 (Hairer & Wanner 1996): order 4, embedded order 3, 6 stages, dense output of
    /// order 3.
    Rodas4,
}

impl Default for Options {
    fn default() -> Self {
        Options {
            h_init: None,
            h_max: f64::INFINITY,
            h_min: 1e-15,
            max_steps: 10_000_000,
            max_consecutive_rejects: 50,
            safety: 0.9,
            fac_min: 0.2,
            fac_max: 6.0,
            gustafsson: true,
            method: Method::Rodas5P,
            nonstiff_steps: false,
            first_step_stiffness: f64::INFINITY,
        }
    }
}

/// Work counters since [`Rosenbrock::new`].
#[derive(Clone, Copy, Debug, Default, PartialEq, Eq)]
pub struct Stats {
    /// Accepted steps.
    pub accepted: usize,
    /// Rejected step attempts (error too large, non-finite values or singular
    /// `W`).
    pub rejected: usize,
    /// Calls of [`OdeSystem::rhs`] made by the integrator itself (stages,
    /// starting-step estimate). Calls made *inside* [`OdeSystem::jacobian`] or
    /// [`OdeSystem::time_derivative`] are not visible to it: add
    /// `N · jacobian_evals` for the default finite-difference Jacobian.
    pub rhs_evals: usize,
    /// Calls of [`OdeSystem::jacobian`] (one per Rosenbrock step; rejected
    /// attempts reuse it).
    pub jacobian_evals: usize,
    /// Factorisations of `W = I/(hγ) − J` (one per attempt; an explicit inverse for N ≤ 6, from the adjugate for N = 4).
    pub lu_decompositions: usize,
    /// Accepted steps taken by DOPRI5 ([`Options::nonstiff_steps`]; included in `accepted`).
    pub explicit_steps: usize,
}

/// Result of one successful attempt.
struct Trial<const N: usize> {
    y_new: [f64; N],
    err: f64,
    q1: [f64; N],
    q2: [f64; N],
    q3: [f64; N],
}

/// The size of an attempt ([`Rosenbrock::attempt_size`]).
struct AttemptSize {
    /// The size to attempt: `proposed`, or the rest of the way to `t_end`.
    h: f64,
    /// The proposal after the bounds (kept as the guess after a shortened last step).
    proposed: f64,
    /// The attempt ends on `t_end`.
    last: bool,
    /// `proposed` is below the minimum step size (or NaN).
    too_small: bool,
}

/// Why an attempt could not produce a result.
enum Failure {
    NonFinite,
    Singular,
}

/// Adaptive Rosenbrock integrator (RODAS4 or Rodas5P, [`Options::method`]) for `N` states; see the
/// [module docs](self).
///
/// State: the last accepted step `[t_prev, t]` with its dense output, and the
/// proposed size of the next step.
#[derive(Clone, Debug)]
pub struct Rosenbrock<const N: usize> {
    t: f64,
    t_prev: f64,
    y: [f64; N],
    y_prev: [f64; N],
    q1: [f64; N],
    q2: [f64; N],
    q3: [f64; N],
    tol: Tolerances<N>,
    opts: Options,
    config_error: Option<&'static str>,
    h_next: Option<f64>,
    h_last: f64,
    // Upper bound of the next starting-step estimate (∞ but after `restart_estimating`).
    h_estimate_max: f64,
    // Gustafsson controller memory: last accepted step and max(its error, 1e-2)^{−1/q}.
    h_acc: f64,
    inv_err_acc_q: f64,
    accepted_since_restart: usize,
    last_rejected: bool,
    // The next step is a DOPRI5 attempt (Options::nonstiff_steps), with f(t, y) kept from the
    // last one's final stage when it is known.
    explicit_next: bool,
    fsal: Option<[f64; N]>,
    // The last accepted step was a DOPRI5 step (for `undo_step`'s count).
    last_explicit: bool,
    stats: Stats,
}

/// [`INV_ERR_ACC_MIN_Q`] or [`INV_ERR_ACC_MIN_Q5`]: the inverse error root of 1e-2 for
/// `method`.
#[inline]
fn error_floor_inverse_root(method: Method) -> f64 {
    match method {
        Method::Rodas4 => INV_ERR_ACC_MIN_Q,
        Method::Rodas5P => INV_ERR_ACC_MIN_Q5,
    }
}

#[inline(always)]
fn all_finite<const N: usize>(v: &[f64; N]) -> bool {
    v.iter().all(|x| x.is_finite())
}

/// Consistency check of the configuration; `Some(reason)` if invalid.
fn validate<const N: usize>(tol: &Tolerances<N>, opts: &Options, t0: f64) -> Option<&'static str> {
    if !(tol.rtol >= 0.0 && tol.rtol.is_finite()) {
        Some("rtol must be finite and >= 0")
    } else if !tol.atol.iter().all(|&a| a >= 0.0 && a.is_finite()) {
        Some("atol must be finite and >= 0")
    } else if tol.rtol == 0.0 && tol.atol.contains(&0.0) {
        Some("a component has atol = 0 and rtol = 0")
    } else if !opts.h_init.is_none_or(|h| h > 0.0 && h.is_finite()) {
        Some("h_init must be finite and > 0")
    } else if opts.h_max.is_nan()
        || opts.h_min.is_nan()
        || opts.h_max <= 0.0
        || opts.h_min < 0.0
        || opts.h_min > opts.h_max
    {
        Some("need 0 <= h_min <= h_max, h_max > 0")
    } else if !(opts.safety > 0.0 && opts.safety <= 1.0) {
        Some("safety must be in (0, 1]")
    } else if !(opts.fac_min > 0.0 && opts.fac_min < 1.0 && opts.fac_max > 1.0) {
        Some("need 0 < fac_min < 1 < fac_max")
    } else if opts.first_step_stiffness.is_nan() || opts.first_step_stiffness <= 0.0 {
        Some("first_step_stiffness must be > 0")
    } else if !t0.is_finite() {
        Some("t0 must be finite")
    } else {
        None
    }
}

impl<const N: usize> Rosenbrock<N> {
    /// New integrator at `(t0, y0)`. Invalid tolerances or options are
    /// reported as [`OdeError::InvalidConfig`] by the first step.
    pub fn new(t0: f64, y0: [f64; N], tol: Tolerances<N>, opts: Options) -> Self {
        let config_error = validate(&tol, &opts, t0);
        Rosenbrock {
            t: t0,
            t_prev: t0,
            y: y0,
            y_prev: y0,
            q1: [0.0; N],
            q2: [0.0; N],
            q3: [0.0; N],
            tol,
            opts,
            config_error,
            h_next: opts.h_init.map(|h| h.min(opts.h_max)),
            h_last: 0.0,
            h_estimate_max: f64::INFINITY,
            h_acc: 0.0,
            inv_err_acc_q: error_floor_inverse_root(opts.method),
            accepted_since_restart: 0,
            last_rejected: false,
            explicit_next: false,
            fsal: None,
            last_explicit: false,
            stats: Stats::default(),
        }
    }

    /// End of the last accepted step (the current time).
    #[inline]
    pub fn t(&self) -> f64 {
        self.t
    }

    /// Start of the last accepted step (equal to [`t`](Self::t) after
    /// [`new`](Self::new) or [`restart`](Self::restart)).
    #[inline]
    pub fn t_prev(&self) -> f64 {
        self.t_prev
    }

    /// Current state `y(t)`.
    #[inline]
    pub fn y(&self) -> &[f64; N] {
        &self.y
    }

    /// State at [`t_prev`](Self::t_prev).
    #[inline]
    pub fn y_prev(&self) -> &[f64; N] {
        &self.y_prev
    }

    /// Size of the last accepted step, `t − t_prev` as used in the stages
    /// (0 before the first step and after a restart).
    #[inline]
    pub fn h_last(&self) -> f64 {
        self.h_last
    }

    /// Proposed size of the next step (`None` = automatic selection pending).
    #[inline]
    pub fn h_next(&self) -> Option<f64> {
        self.h_next
    }

    /// Work counters.
    #[inline]
    pub fn stats(&self) -> Stats {
        self.stats
    }

    /// The tolerances in use.
    #[inline]
    pub fn tolerances(&self) -> &Tolerances<N> {
        &self.tol
    }

    /// Change the tolerances for the following steps (validated like in
    /// [`new`](Self::new)).
    pub fn set_tolerances(&mut self, tol: Tolerances<N>) {
        self.tol = tol;
        self.config_error = validate(&tol, &self.opts, self.t);
    }

    /// The dense-output polynomial of the last accepted step, for callers that evaluate it
    /// at many points (output grids): [`DenseStep::eval`] takes θ = (t − t_prev)/h and
    /// skips the division and end-point checks of [`interpolate`](Self::interpolate).
    #[inline]
    pub fn dense_step(&self) -> DenseStep<N> {
        DenseStep {
            t_prev: self.t_prev,
            h: self.t - self.t_prev,
            y_prev: self.y_prev,
            y: self.y,
            q1: self.q1,
            q2: self.q2,
            q3: self.q3,
        }
    }

    /// Dense output `y(t)` for `t ∈ [t_prev, t]` of the last accepted step
    /// (continuous extension, see the module docs). Exact (bitwise)
    /// at both ends; outside the interval it extrapolates the polynomial.
    /// After [`new`](Self::new)/[`restart`](Self::restart) (empty step) it
    /// returns the current state.
    #[inline]
    pub fn interpolate(&self, t: f64) -> [f64; N] {
        let dt = self.t - self.t_prev;
        if t == self.t || dt == 0.0 {
            return self.y;
        }
        if t == self.t_prev {
            return self.y_prev;
        }
        continuous_extension(&self.y_prev, &self.y, &self.q1, &self.q2, &self.q3, (t - self.t_prev) / dt)
    }

    /// Takes back the last accepted step: the state returns to the step's start, the dense
    /// history is dropped, and the next step is proposed at the size of the step taken back
    /// (so that [`step`](Self::step) to an earlier `t_end` lands on it). It counts as a
    /// rejected step. Nothing happens if there is no step to take back (after
    /// [`new`](Self::new), a restart or an undo).
    pub fn undo_step(&mut self) {
        if self.t_prev == self.t {
            return;
        }
        self.t = self.t_prev;
        self.y = self.y_prev;
        self.q1 = [0.0; N];
        self.q2 = [0.0; N];
        self.q3 = [0.0; N];
        self.h_next = Some(self.h_last);
        self.h_last = 0.0;
        self.stats.accepted -= 1;
        self.stats.rejected += 1;
        self.accepted_since_restart = self.accepted_since_restart.saturating_sub(1);
        if self.last_explicit {
            self.stats.explicit_steps -= 1;
        }
        self.last_explicit = false;
        self.explicit_next = false;
        self.fsal = None;
    }

    /// Restart at `(t, y)` after a discontinuity (e.g. an event reset): the
    /// dense history is dropped (`t_prev = t`), controller memory is reset,
    /// and the last proposed step size is kept as the next guess (clamped to
    /// `h_max`). Use [`restart_with_step`](Self::restart_with_step) to choose.
    pub fn restart(&mut self, t: f64, y: [f64; N]) {
        let h = self.h_next;
        self.restart_with_step(t, y, h);
    }

    /// Restart at `(t, y)` like [`restart`](Self::restart), with next step
    /// size `h` (`None` = select automatically, as at the start).
    pub fn restart_with_step(&mut self, t: f64, y: [f64; N], h: Option<f64>) {
        self.restart_state(t, y, h);
        self.h_estimate_max = f64::INFINITY;
    }

    /// Restart at `(t, y)` like [`restart`](Self::restart), with the next step size estimated
    /// afresh from the derivatives there (as at the start), but no larger than the last
    /// proposal: after a discontinuity the estimate sees the new dynamics, the proposal the
    /// resolution the solution needed just before.
    pub fn restart_estimating(&mut self, t: f64, y: [f64; N]) {
        // Two restarts before a step (an event, then a command it fires) keep the first one's
        // bound.
        let bound = self.h_next.unwrap_or(self.h_estimate_max);
        self.restart_state(t, y, None);
        self.h_estimate_max = bound;
    }

    /// The common part of the restarts: state, dense history, controller memory, next step.
    fn restart_state(&mut self, t: f64, y: [f64; N], h: Option<f64>) {
        self.t = t;
        self.t_prev = t;
        self.y = y;
        self.y_prev = y;
        self.q1 = [0.0; N];
        self.q2 = [0.0; N];
        self.q3 = [0.0; N];
        self.h_last = 0.0;
        self.h_next = h.filter(|h| *h > 0.0 && h.is_finite()).map(|h| h.min(self.opts.h_max));
        self.h_acc = 0.0;
        self.inv_err_acc_q = error_floor_inverse_root(self.opts.method);
        self.accepted_since_restart = 0;
        self.last_rejected = false;
        self.explicit_next = false;
        self.fsal = None;
        if !t.is_finite() {
            self.config_error = Some("restart time must be finite");
        }
    }

    /// Minimum step size at time `t`.
    #[inline]
    fn h_min_at(&self, t: f64) -> f64 {
        self.opts.h_min.max(1e-14 * t.abs())
    }

    /// Weighted RMS norm with weights `atol_i + rtol·|y_i|`.
    #[inline]
    fn wrms(&self, v: &[f64; N], y: &[f64; N]) -> f64 {
        let mut s = 0.0;
        for i in 0..N {
            let r = v[i] / self.tol.scale(i, y[i].abs());
            s += r * r;
        }
        (s / N as f64).sqrt()
    }

    /// Starting step (Hairer, Nørsett & Wanner I, §II.4, routine HINIT).
    fn initial_step<S: OdeSystem<N>>(&mut self, sys: &S, f0: &[f64; N], t_end: f64) -> f64 {
        let (t, y) = (self.t, self.y);
        let d0 = self.wrms(&y, &y);
        let d1 = self.wrms(f0, &y);
        let mut h0 = if d0 < 1e-5 || d1 < 1e-5 { 1e-6 } else { 0.01 * d0 / d1 };
        h0 = h0.min(self.opts.h_max).min(t_end - t);
        let mut y1 = [0.0; N];
        for i in 0..N {
            y1[i] = y[i] + h0 * f0[i];
        }
        let f1 = sys.rhs(t + h0, &y1);
        self.stats.rhs_evals += 1;
        let mut df = [0.0; N];
        for i in 0..N {
            df[i] = f1[i] - f0[i];
        }
        let d2 = self.wrms(&df, &y) / h0;
        let h = if !d2.is_finite() {
            h0
        } else {
            let dmax = d1.max(d2);
            let h1 = if dmax <= 1e-15 { (h0 * 1e-3).max(1e-6) } else { (0.01 / dmax).powf(0.25) };
            (100.0 * h0).min(h1)
        };
        h.min(self.opts.h_max).max(self.h_min_at(t))
    }

    /// One Rosenbrock attempt of size `h` from `(t, y)` with the configured method.
    #[inline]
    fn attempt<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        h: f64,
        jac: &[[f64; N]; N],
        f0: &[f64; N],
        ft: Option<&[f64; N]>,
    ) -> Result<Trial<N>, Failure> {
        match self.opts.method {
            Method::Rodas4 => self.attempt_rodas4(sys, h, jac, f0, ft),
            Method::Rodas5P => self.attempt_rodas5p(sys, h, jac, f0, ft),
        }
    }

    /// `W = I/(hγ) − J`, factored.
    #[inline]
    fn factor_w(&mut self, h: f64, gamma: f64, jac: &[[f64; N]; N]) -> Result<Factored<N>, Failure> {
        let fac = 1.0 / (h * gamma);
        let mut w = [[0.0; N]; N];
        for i in 0..N {
            for j in 0..N {
                w[i][j] = -jac[i][j];
            }
            w[i][i] += fac;
        }
        self.stats.lu_decompositions += 1;
        Factored::new(w).ok_or(Failure::Singular)
    }

    /// One Rodas5P attempt of size `h` from `(t, y)`: stages 1–5 at `t + c_i h`, stages 6–8
    /// at `t + h` with `y` advanced by the previous stage (stiffly accurate), `k₈` the error.
    #[inline(never)]
    fn attempt_rodas5p<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        h: f64,
        jac: &[[f64; N]; N],
        f0: &[f64; N],
        ft: Option<&[f64; N]>,
    ) -> Result<Trial<N>, Failure> {
        let lu = self.factor_w(h, tab5::GAMMA, jac)?;
        let mut st =
            Rodas5PStages { sys, t: self.t, h, ih: 1.0 / h, y: self.y, ft, lu, u: self.y, k: [[0.0; N]; 8] };
        let mut b = *f0;
        st.add_time_derivative::<0>(&mut b);
        st.k[0] = st.lu.solve(&b);
        st.stage::<1>();
        st.stage::<2>();
        st.stage::<3>();
        st.stage::<4>();
        st.stage::<5>();
        st.stage::<6>();
        st.stage::<7>();
        self.stats.rhs_evals += 7;
        let (y, u, k) = (&self.y, &st.u, &st.k);
        let mut y_new = [0.0; N];
        let mut sq = 0.0;
        for i in 0..N {
            y_new[i] = u[i] + k[7][i];
            let sk = self.tol.scale(i, y[i].abs().max(y_new[i].abs()));
            let r = k[7][i] / sk;
            sq += r * r;
        }
        let err = (sq / N as f64).sqrt();
        if !err.is_finite() || !all_finite(&y_new) {
            return Err(Failure::NonFinite);
        }
        let mut q = [[0.0; N]; 3];
        for r in 0..3 {
            for i in 0..N {
                let mut acc = 0.0;
                for j in 0..8 {
                    acc += tab5::H[r][j] * k[j][i];
                }
                q[r][i] = acc;
            }
        }
        Ok(Trial { y_new, err, q1: q[0], q2: q[1], q3: q[2] })
    }

    /// One RODAS4 attempt of size `h` from `(t, y)`.
    #[inline(never)]
    fn attempt_rodas4<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
        h: f64,
        jac: &[[f64; N]; N],
        f0: &[f64; N],
        ft: Option<&[f64; N]>,
    ) -> Result<Trial<N>, Failure> {
        let lu = self.factor_w(h, GAMMA, jac)?;
        let t = self.t;
        let y = &self.y;
        let ih = 1.0 / h;
        let mut b = *f0;
        let mut u = [0.0; N];

        // Stage 1.
        if let Some(ft) = ft {
            for i in 0..N {
                b[i] += h * D1 * ft[i];
            }
        }
        let k1 = lu.solve(&b);

        // Stage 2.
        for i in 0..N {
            u[i] = y[i] + A21 * k1[i];
        }
        let du = sys.rhs(t + C2 * h, &u);
        for i in 0..N {
            b[i] = du[i] + (C21 * ih) * k1[i];
        }
        if let Some(ft) = ft {
            for i in 0..N {
                b[i] += h * D2 * ft[i];
            }
        }
        let k2 = lu.solve(&b);

        // Stage 3.
        for i in 0..N {
            u[i] = y[i] + A31 * k1[i] + A32 * k2[i];
        }
        let du = sys.rhs(t + C3 * h, &u);
        for i in 0..N {
            b[i] = du[i] + ih * (C31 * k1[i] + C32 * k2[i]);
        }
        if let Some(ft) = ft {
            for i in 0..N {
                b[i] += h * D3 * ft[i];
            }
        }
        let k3 = lu.solve(&b);

        // Stage 4.
        for i in 0..N {
            u[i] = y[i] + A41 * k1[i] + A42 * k2[i] + A43 * k3[i];
        }
        let du = sys.rhs(t + C4 * h, &u);
        for i in 0..N {
            b[i] = du[i] + ih * (C41 * k1[i] + C42 * k2[i] + C43 * k3[i]);
        }
        if let Some(ft) = ft {
            for i in 0..N {
                b[i] += h * D4 * ft[i];
            }
        }
        let k4 = lu.solve(&b);

        // Stage 5 (at t + h; d5 = 0).
        for i in 0..N {
            u[i] = y[i] + A51 * k1[i] + A52 * k2[i] + A53 * k3[i] + A54 * k4[i];
        }
        let du = sys.rhs(t + h, &u);
        for i in 0..N {
            b[i] = du[i] + ih * (C51 * k1[i] + C52 * k2[i] + C53 * k3[i] + C54 * k4[i]);
        }
        let k5 = lu.solve(&b);

        // Stage 6: embedded solution u = ŷ₁ (order 3).
        for i in 0..N {
            u[i] += k5[i];
        }
        let du = sys.rhs(t + h, &u);
        for i in 0..N {
            b[i] = du[i] + ih * (C61 * k1[i] + C62 * k2[i] + C63 * k3[i] + C64 * k4[i] + C65 * k5[i]);
        }
        let k6 = lu.solve(&b);
        self.stats.rhs_evals += 5;

        let mut y_new = [0.0; N];
        let mut s = 0.0;
        for i in 0..N {
            y_new[i] = u[i] + k6[i];
            let sk = self.tol.scale(i, y[i].abs().max(y_new[i].abs()));
            let r = k6[i] / sk;
            s += r * r;
        }
        let err = (s / N as f64).sqrt();
        if !err.is_finite() || !all_finite(&y_new) {
            return Err(Failure::NonFinite);
        }
        let mut q1 = [0.0; N];
        let mut q2 = [0.0; N];
        for i in 0..N {
            q1[i] = H21 * k1[i] + H22 * k2[i] + H23 * k3[i] + H24 * k4[i] + H25 * k5[i];
            q2[i] = H31 * k1[i] + H32 * k2[i] + H33 * k3[i] + H34 * k4[i] + H35 * k5[i];
        }
        Ok(Trial { y_new, err, q1, q2, q3: [0.0; N] })
    }

    /// Record an accepted trial of size `h` ending at `t_new`.
    #[inline]
    fn accept(&mut self, trial: Trial<N>, h: f64, t_new: f64) {
        self.t_prev = self.t;
        self.y_prev = self.y;
        self.t = t_new;
        self.y = trial.y_new;
        self.q1 = trial.q1;
        self.q2 = trial.q2;
        self.q3 = trial.q3;
        self.h_last = h;
        self.stats.accepted += 1;
        self.accepted_since_restart += 1;
        self.last_explicit = false;
    }

    /// `f(t, y)`, `J` and `∂f/∂t` at the current state.
    #[inline]
    #[allow(clippy::type_complexity)]
    fn derivatives<S: OdeSystem<N>>(
        &mut self,
        sys: &S,
    ) -> Result<([f64; N], [[f64; N]; N], Option<[f64; N]>), OdeError> {
        let t = self.t;
        let (f0, jac) = sys.rhs_and_jacobian(t, &self.y);
        self.stats.rhs_evals += 1;
        if !all_finite(&f0) {
            return Err(OdeError::NonFinite { t });
        }
        self.stats.jacobian_evals += 1;
        let ft = sys.time_derivative(t, &self.y, &f0);
        if !jac.iter().all(all_finite) || !ft.as_ref().is_none_or(all_finite) {
            return Err(OdeError::NonFinite { t });
        }
        Ok((f0, jac, ft))
    }

    /// Take **one accepted step** (retrying rejected attempts internally),
    /// never past `t_end`: a step that would reach beyond `t_end` (or within
    /// 1 % of a step of it) is shortened/stretched to land exactly on
    /// `t_end`, and then [`t`](Self::t) `== t_end` bitwise.
    ///
    /// Requires `t_end > t()` (`t_end = +∞` is allowed). On error the state is
    /// unchanged (the failed attempts are only counted in the stats).
    pub fn step<S: OdeSystem<N>>(&mut self, sys: &S, t_end: f64) -> Result<(), OdeError> {
        if let Some(msg) = self.config_error {
            return Err(OdeError::InvalidConfig(msg));
        }
        let t = self.t;
        if t_end.is_nan() || t_end <= t {
            return Err(OdeError::InvalidEndTime { t, t_end });
        }
        if self.explicit_next && self.step_explicit(sys, t_end)? {
            return Ok(());
        }
        let (f0, jac, ft) = self.derivatives(sys)?;
        // A first step: of the run, or after an automatic starting-step estimate.
        let first = self.stats.accepted == 0 || self.h_next.is_none();
        let mut h = match self.h_next {
            Some(h) => h,
            None => {
                let h = self.initial_step(sys, &f0, t_end).min(self.h_estimate_max);
                if self.opts.first_step_stiffness.is_finite() {
                    h.min(self.opts.first_step_stiffness / self.scaled_spectral_bound(&jac))
                } else {
                    h
                }
            }
        };
        let h_sys = sys.max_step(t, &self.y, &f0);
        let mut consecutive = 0usize;
        let mut last_nonfinite = false;
        // The size and error of the last attempt that failed the error test.
        let mut failed: Option<(f64, f64)> = None;
        loop {
            let size = self.attempt_size(h, h_sys, t_end)?;
            if size.too_small {
                return Err(if last_nonfinite {
                    OdeError::NonFinite { t }
                } else {
                    OdeError::StepSizeTooSmall { t, h: size.proposed }
                });
            }
            let (h_proposed, last) = (size.proposed, size.last);
            h = size.h;
            let h_tried = h;
            match self.attempt(sys, h, &jac, &f0, ft.as_ref()) {
                Ok(trial) if trial.err <= 1.0 => {
                    let err = trial.err;
                    let t_new = if last { t_end } else { t + h };
                    self.accept(trial, h, t_new);
                    let mut h_new = self.propose_after_accept(h, err);
                    if last && h_proposed > h {
                        // Shortened only to hit t_end: keep the unshortened guess.
                        h_new = h_new.max(h_proposed);
                    }
                    self.h_next = Some(h_new.min(self.opts.h_max));
                    if self.opts.nonstiff_steps
                        && h_new * self.scaled_spectral_bound(&jac) <= dopri5::TO_EXPLICIT
                    {
                        self.explicit_next = true;
                        // Gustafsson's memory is of this method's errors: it starts anew on return.
                        self.accepted_since_restart = 0;
                    }
                    return Ok(());
                }
                Ok(trial) => {
                    last_nonfinite = false;
                    h = self.size_after_rejection(h, trial.err, first);
                    if let Some((h_failed, err_failed)) = failed
                        && trial.err / err_failed > h_tried / h_failed
                    {
                        // The error fell by less than the step since the last failure: it
                        // does not shrink as h^q (a stiff component at a kink of a C¹ law
                        // stays in the tolerance band until h nears its time constant), and
                        // the controller's cuts would be small. So h takes the largest cut.
                        h = h.min(self.opts.fac_min * h_tried);
                    }
                    failed = Some((h_tried, trial.err));
                }
                Err(Failure::NonFinite) => {
                    last_nonfinite = true;
                    h *= 0.25;
                }
                Err(Failure::Singular) => {
                    last_nonfinite = false;
                    h *= 0.5;
                }
            }
            self.stats.rejected += 1;
            self.last_rejected = true;
            consecutive += 1;
            if consecutive >= self.opts.max_consecutive_rejects {
                return Err(if last_nonfinite {
                    OdeError::NonFinite { t }
                } else {
                    OdeError::TooManyRejections { t, h, count: consecutive }
                });
            }
        }
    }

    /// The size of the next attempt from the proposal `h`, with the system's bound `h_sys`:
    /// the attempt budget checked, `h` clamped, and stretched or shortened to land on `t_end`
    /// when within 1 % of a step of it.
    #[inline]
    fn attempt_size(&self, h: f64, h_sys: f64, t_end: f64) -> Result<AttemptSize, OdeError> {
        let t = self.t;
        if self.stats.accepted + self.stats.rejected >= self.opts.max_steps {
            return Err(OdeError::TooManySteps { t, max: self.opts.max_steps });
        }
        // H_ABS_MAX keeps t + h finite even with h_max = t_end = ∞.
        let proposed = h.min(self.opts.h_max).min(h_sys).min(H_ABS_MAX);
        let last = t + 1.01 * proposed >= t_end;
        let too_small = !last && (proposed.is_nan() || proposed < self.h_min_at(t));
        Ok(AttemptSize { h: if last { t_end - t } else { proposed }, proposed, last, too_small })
    }

    /// A step by DOPRI5 ([`dopri5`]): `Ok(true)` if one was accepted; `Ok(false)` if the
    /// step is to be taken by the Rosenbrock method instead (the problem looked stiff on a
    /// rejected attempt, two attempts in a row were rejected, or one gave non-finite values),
    /// with the next size proposed from the last attempt's error.
    fn step_explicit<S: OdeSystem<N>>(&mut self, sys: &S, t_end: f64) -> Result<bool, OdeError> {
        self.explicit_next = false;
        let t = self.t;
        let Some(mut h) = self.h_next else { return Ok(false) };
        if !sys.explicit_allowed(t, &self.y) {
            self.fsal = None;
            return Ok(false);
        }
        let f0 = match self.fsal.take() {
            Some(f) => f,
            None => {
                self.stats.rhs_evals += 1;
                let f = sys.rhs(t, &self.y);
                if !all_finite(&f) {
                    return Err(OdeError::NonFinite { t });
                }
                f
            }
        };
        let h_sys = sys.max_step(t, &self.y, &f0);
        for _ in 0..EXPLICIT_ATTEMPTS {
            let size = self.attempt_size(h, h_sys, t_end)?;
            if size.too_small {
                break;
            }
            let (h_proposed, last) = (size.proposed, size.last);
            h = size.h;
            let Ok(x) = self.attempt_dopri5(sys, h, &f0) else {
                self.stats.rejected += 1;
                self.last_rejected = true;
                self.h_next = Some(0.25 * h);
                return Ok(false);
            };
            let err = x.trial.err;
            if err <= 1.0 {
                let t_new = if last { t_end } else { t + h };
                self.accept(x.trial, h, t_new);
                self.stats.explicit_steps += 1;
                self.last_explicit = true;
                let mut h_new =
                    self.propose_from_inverse_root(h, err, inverse_fifth_root(err), INV_ERR_ACC_MIN_Q5);
                if last && h_proposed > h {
                    h_new = h_new.max(h_proposed);
                }
                self.h_next = Some(h_new.min(self.opts.h_max));
                self.fsal = Some(x.f_new);
                self.explicit_next = x.stiffness <= dopri5::TO_IMPLICIT;
                if !self.explicit_next {
                    self.accepted_since_restart = 0;
                }
                return Ok(true);
            }
            self.stats.rejected += 1;
            self.last_rejected = true;
            h *= self.step_ratio(inverse_fifth_root(err));
            self.h_next = Some(h);
            if x.stiffness > dopri5::TO_IMPLICIT {
                break;
            }
        }
        self.accepted_since_restart = 0;
        Ok(false)
    }

    /// The size of the attempt after a rejected one of size `h` with error `err` > 1: the
    /// controller's cut `h/fac`; on a `first` step whose error is beyond the largest cut
    /// (`fac` clamped at `1/fac_min`), a tenth of `h`, as `rodas.f` shrinks every rejected
    /// first step. An error of a few times the tolerance says as much about the size that
    /// fits on a first step as on any other; the fixed tenth wasted a step or two on the
    /// way back up after most restarts at an event (a first attempt 1.5–30 times over).
    fn size_after_rejection(&self, h: f64, err: f64, first: bool) -> f64 {
        let ratio = self.step_ratio(self.inverse_error_root(err));
        if first && ratio <= self.opts.fac_min { 0.1 * h } else { h * ratio }
    }

    /// `h_new / h = 1/fac` of the basic controller, `clamp(safety·err^{−1/q}, fac_min,
    /// fac_max)`, from `inv_q` = `err^{−1/q}`: multiplications only, for this is the end of
    /// the chain from one step to the next.
    #[inline]
    fn step_ratio(&self, inv_q: f64) -> f64 {
        (self.opts.safety * inv_q).clamp(self.opts.fac_min, self.opts.fac_max)
    }

    /// `err^{−1/q}` with `q` the order of the error estimate plus one (4 for RODAS4, 5 for
    /// Rodas5P; ∞ at err = 0).
    #[inline]
    fn inverse_error_root(&self, err: f64) -> f64 {
        match self.opts.method {
            Method::Rodas4 => 1.0 / err.sqrt().sqrt(),
            Method::Rodas5P => inverse_fifth_root(err),
        }
    }

    /// New step size after an accepted step of size `h` with error `err`.
    #[inline]
    fn propose_after_accept(&mut self, h: f64, err: f64) -> f64 {
        let floor = error_floor_inverse_root(self.opts.method);
        self.propose_from_inverse_root(h, err, self.inverse_error_root(err), floor)
    }

    /// [`propose_after_accept`](Self::propose_after_accept) for an error `err` whose inverse
    /// root `err^{−1/q}` is `inv_q`, with `floor_q` = `(1e-2)^{−1/q}`: the controller of every
    /// method, of its own order.
    #[inline]
    fn propose_from_inverse_root(&mut self, h: f64, err: f64, inv_q: f64, floor_q: f64) -> f64 {
        // One root per step; (err²/err_acc)^{−1/q} = inv_q²/err_acc^{−1/q}, with err_acc^{−1/q}
        // kept from the previous step. Everything but the factor inv_q² is known before the
        // error is, so the proposal is a few multiplications after the root.
        let mut ratio = self.step_ratio(inv_q);
        if self.opts.gustafsson {
            if self.accepted_since_restart > 1 {
                let ratio_gus = (h / self.h_acc) * self.opts.safety / self.inv_err_acc_q * (inv_q * inv_q);
                ratio = ratio.min(ratio_gus.clamp(self.opts.fac_min, self.opts.fac_max));
            }
            self.h_acc = h;
            self.inv_err_acc_q = if err >= 1e-2 { inv_q } else { floor_q };
        }
        let mut h_new = h * ratio;
        if self.last_rejected {
            h_new = h_new.min(h);
            self.last_rejected = false;
        }
        h_new
    }

    /// Take exactly one step of the **given size** `h` from the current state
    /// and accept it regardless of the error estimate (for fixed-step use and
    /// convergence studies). Returns the weighted RMS norm of the embedded
    /// error estimate `k_s = y₁ − ŷ₁` (see the module docs); with `rtol = 0`,
    /// `atol = 1` that is the plain RMS of `k_s`. The adaptive controller's
    /// proposal for the next [`step`](Self::step) is left unchanged.
    pub fn step_fixed<S: OdeSystem<N>>(&mut self, sys: &S, h: f64) -> Result<f64, OdeError> {
        if let Some(msg) = self.config_error {
            return Err(OdeError::InvalidConfig(msg));
        }
        if !(h > 0.0 && h.is_finite()) {
            return Err(OdeError::InvalidStepSize { h });
        }
        let t = self.t;
        let (f0, jac, ft) = self.derivatives(sys)?;
        match self.attempt(sys, h, &jac, &f0, ft.as_ref()) {
            Ok(trial) => {
                let err = trial.err;
                self.accept(trial, h, t + h);
                Ok(err)
            }
            Err(Failure::NonFinite) => Err(OdeError::NonFinite { t }),
            Err(Failure::Singular) => Err(OdeError::SingularMatrix { t, h }),
        }
    }
}

/// The working set of one Rodas5P attempt: the step's data, the stage argument `u` and the
/// stage vectors `k`.
struct Rodas5PStages<'a, const N: usize, S> {
    sys: &'a S,
    t: f64,
    h: f64,
    ih: f64,
    y: [f64; N],
    ft: Option<&'a [f64; N]>,
    lu: Factored<N>,
    u: [f64; N],
    k: [[f64; N]; 8],
}

impl<const N: usize, S: OdeSystem<N>> Rodas5PStages<'_, N, S> {
    /// `b += h·d_J·f_t` for the stages J < 5 that have a time-derivative term.
    #[inline(always)]
    fn add_time_derivative<const J: usize>(&self, b: &mut [f64; N]) {
        if let Some(ft) = self.ft.filter(|_| J < 5) {
            for i in 0..N {
                b[i] += self.h * tab5::D[J] * ft[i];
            }
        }
    }

    /// Stage J (0-based, J ≥ 1): its argument, `f` there, the `C` combination, the solve.
    /// Written per stage (a const J) so that every loop unrolls with constant coefficients.
    #[inline(always)]
    fn stage<const J: usize>(&mut self) {
        use tab5::{A, C, CC};
        if J <= 5 {
            for i in 0..N {
                let mut acc = self.y[i];
                for j in 0..J {
                    acc += A[J][j] * self.k[j][i];
                }
                self.u[i] = acc;
            }
        } else {
            for i in 0..N {
                self.u[i] += self.k[J - 1][i];
            }
        }
        let tj = if J < 5 { self.t + C[J] * self.h } else { self.t + self.h };
        let mut b = self.sys.rhs(tj, &self.u);
        for i in 0..N {
            let mut acc = 0.0;
            for j in 0..J {
                acc += CC[J][j] * self.k[j][i];
            }
            b[i] += self.ih * acc;
        }
        self.add_time_derivative::<J>(&mut b);
        self.k[J] = self.lu.solve(&b);
    }
}

/// The continuous extension of one step (order 3 for RODAS4, 4 for Rodas5P),
/// `y(θ) = (1−θ)·y₀ + θ·[y₁ + (1−θ)·(q₁ + θ·q₂ + θ²·q₃)]`, θ = (t − t_prev)/h ∈ [0, 1].
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct DenseStep<const N: usize> {
    /// Start of the step.
    pub t_prev: f64,
    /// Length of the step (0 right after a restart: the polynomial is then constant).
    pub h: f64,
    /// State at the start.
    pub y_prev: [f64; N],
    /// State at the end.
    pub y: [f64; N],
    /// First correction coefficient of the interpolant.
    pub q1: [f64; N],
    /// Second correction coefficient of the interpolant.
    pub q2: [f64; N],
    /// Third correction coefficient of the interpolant (zero for RODAS4).
    pub q3: [f64; N],
}

impl<const N: usize> DenseStep<N> {
    /// The interpolant at θ ∈ [0, 1] (exact at θ = 1 up to rounding; use
    /// [`Rosenbrock::interpolate`] where bitwise end values matter).
    #[inline]
    pub fn eval(&self, theta: f64) -> [f64; N] {
        continuous_extension(&self.y_prev, &self.y, &self.q1, &self.q2, &self.q3, theta)
    }

    /// Component `i` of the interpolant at θ.
    #[inline]
    pub fn eval_component(&self, i: usize, theta: f64) -> f64 {
        interpolant(self.y_prev[i], self.y[i], self.q1[i], self.q2[i], self.q3[i], theta)
    }
}

/// `(1−θ)·y₀ + θ·[y₁ + (1−θ)·(q₁ + θ·(q₂ + θ·q₃))]`, evaluated as
/// `y₀ + θ·[(y₁ − y₀) + (1−θ)·(q₁ + θ·(q₂ + θ·q₃))]`: near θ = 0 the rounding of `(1−θ)·y₀`
/// would move a value of y₀'s size by an ulp either way, and an event function that is 0 at
/// the step's start (a piston leaving a stop) would read that as a crossing.
#[inline]
fn continuous_extension<const N: usize>(
    y0: &[f64; N],
    y1: &[f64; N],
    q1: &[f64; N],
    q2: &[f64; N],
    q3: &[f64; N],
    theta: f64,
) -> [f64; N] {
    std::array::from_fn(|i| interpolant(y0[i], y1[i], q1[i], q2[i], q3[i], theta))
}

/// One component of [`continuous_extension`].
#[inline(always)]
fn interpolant(y0: f64, y1: f64, q1: f64, q2: f64, q3: f64, theta: f64) -> f64 {
    y0 + theta * ((y1 - y0) + (1.0 - theta) * (q1 + theta * (q2 + theta * q3)))
}

#[cfg(test)]
mod tests {
    use super::*;

    /// The step-size proposal is rodas.f's: plain `err^{-1/q}` controller combined with
    /// Gustafsson's predictive one, `fac_gus = (h_acc/h)·(err²/max(err_acc, 1e-2))^{1/q}/safety`,
    /// both clamped to `[1/fac_max, 1/fac_min]`, no growth right after a rejection; q = 4 for
    /// RODAS4, 5 for Rodas5P.
    #[test]
    fn controller_matches_rodas_formula() {
        for (method, q) in [(Method::Rodas4, 4.0), (Method::Rodas5P, 5.0)] {
            let o = Options { method, ..Options::default() };
            let reference = |h: f64, err: f64, h_acc: f64, err_acc: f64| {
                let clamp = |f: f64| f.clamp(1.0 / o.fac_max, 1.0 / o.fac_min);
                let fac = clamp(err.powf(1.0 / q) / o.safety);
                let gus = clamp((h_acc / h) * (err * err / err_acc.max(1e-2)).powf(1.0 / q) / o.safety);
                h / fac.max(gus)
            };
            let mut s = Rosenbrock::new(0.0, [1.0], Tolerances::uniform(1e-6, 1e-6), o);
            assert!((s.inv_err_acc_q - 1e-2f64.powf(-1.0 / q)).abs() < 1e-14, "{method:?}: floor");
            s.accepted_since_restart = 1;
            // First accepted step: plain controller only.
            let h1 = s.propose_after_accept(1e-3, 0.3);
            assert!((h1 - 1e-3 / (0.3f64.powf(1.0 / q) / 0.9)).abs() < 1e-15);
            // Then the predictive controller, for errors above and below the 1e-2 floor.
            let mut h_acc = 1e-3;
            let mut err_acc = 0.3;
            for (h, err) in [(2e-3, 0.8), (1e-3, 1e-5), (4e-3, 0.5), (3e-3, 0.99), (1e-4, 0.0)] {
                s.accepted_since_restart = 2;
                let got = s.propose_after_accept(h, err);
                let want = reference(h, err, h_acc, err_acc);
                println!("{method:?} h {h:e} err {err:e}: proposed {got:e}, formula {want:e}");
                assert!((got - want).abs() <= 1e-14 * want, "{got:e} vs {want:e}");
                (h_acc, err_acc) = (h, err);
            }
            // Growth is capped at fac_max, and right after a rejection at 1.
            s.accepted_since_restart = 1;
            assert_eq!(s.propose_after_accept(1e-3, 0.0), 1e-3 * o.fac_max);
            s.last_rejected = true;
            assert_eq!(s.propose_after_accept(1e-3, 0.0), 1e-3);
            assert!(!s.last_rejected);
        }
    }

    /// After a rejection: the controller's cut `h/clamp(err^{1/q}/safety)`, also on a first
    /// step; a tenth of `h` only on a first step whose cut is clamped at `1/fac_min`.
    #[test]
    fn a_rejected_first_step_takes_the_controller_cut_unless_the_error_is_beyond_it() {
        for (method, q) in [(Method::Rodas4, 4.0), (Method::Rodas5P, 5.0)] {
            let o = Options { method, ..Options::default() };
            let s = Rosenbrock::new(0.0, [1.0], Tolerances::uniform(1e-6, 1e-6), o);
            let cut =
                |err: f64| 1e-3 / (err.powf(1.0 / q) / o.safety).clamp(1.0 / o.fac_max, 1.0 / o.fac_min);
            // The error at which the cut reaches its limit 1/fac_min.
            let limit = (o.safety / o.fac_min).powf(q);
            for err in [1.5, 30.0, 0.9 * limit] {
                for first in [false, true] {
                    let got = s.size_after_rejection(1e-3, err, first);
                    assert!((got - cut(err)).abs() <= 1e-15 * cut(err), "{method:?} err {err}: {got:e}");
                }
            }
            for err in [1.01 * limit, 2e4] {
                assert_eq!(
                    s.size_after_rejection(1e-3, err, false),
                    1e-3 * o.fac_min,
                    "{method:?} err {err}"
                );
                assert_eq!(s.size_after_rejection(1e-3, err, true), 1e-4, "{method:?} err {err}");
            }
        }
    }
}
