//! Timing of whole runs without I/O, reported as a median (used by `pneusim bench` and
//! `cargo bench`). Speed is measured here, never asserted in tests.

use std::time::Instant;

use crate::error::Error;
use crate::params::Scenario;
use crate::run::run;

/// Timing of one scenario.
pub struct BenchResult {
    /// Median wall time of one run \[µs\].
    pub median_us: f64,
    /// Number of runs timed.
    pub runs: usize,
    /// Accepted solver steps of one run.
    pub steps: usize,
}

/// How long `pneusim bench` and `cargo bench` run untimed before the first timing \[s\]
/// ([`warm_up`]).
pub const WARM_UP_SECONDS: f64 = 1.0;

/// Runs `scenario` untimed for `seconds` (at least once): before the first timing of a
/// benchmark, so that the processor has reached the clock it keeps under load. On the 2-core
/// virtual machine of the README, a process that starts after the machine was idle runs its
/// first 50 ms to more than a second about 1.5× slower than it does afterwards.
pub fn warm_up(scenario: &Scenario, seconds: f64) -> Result<(), Error> {
    let start = Instant::now();
    loop {
        drop(std::hint::black_box(run(std::hint::black_box(scenario))?));
        if start.elapsed().as_secs_f64() >= seconds {
            return Ok(());
        }
    }
}

/// Runs `scenario` at least `min_runs` times and for at least `min_seconds`, after one
/// untimed warm-up run, and returns the median.
pub fn time_scenario(scenario: &Scenario, min_runs: usize, min_seconds: f64) -> Result<BenchResult, Error> {
    let warm = run(scenario)?;
    let mut times = Vec::new();
    let start = Instant::now();
    while times.len() < min_runs || start.elapsed().as_secs_f64() < min_seconds {
        let t0 = Instant::now();
        let out = std::hint::black_box(run(std::hint::black_box(scenario))?);
        times.push(t0.elapsed().as_secs_f64() * 1e6);
        drop(out);
    }
    times.sort_by(f64::total_cmp);
    let n = times.len();
    let median = if n % 2 == 1 { times[n / 2] } else { 0.5 * (times[n / 2 - 1] + times[n / 2]) };
    Ok(BenchResult { median_us: median, runs: n, steps: warm.statistics.steps })
}
