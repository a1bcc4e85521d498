//! `cargo bench`: the six presets of the paper at default accuracy, at least 20 runs and
//! 0.5 s each after a second of untimed runs, median wall time per run (the same measurement
//! as `pneusim bench`).

fn main() {
    let presets: Vec<_> = pneusim_scenario::presets()
        .into_iter()
        .map(|(name, text)| (name, pneusim_scenario::parse_scenario(text, name).expect("presets are valid")))
        .collect();
    // Untimed runs first, as `pneusim bench` does (pneusim_core::bench::warm_up).
    pneusim_core::bench::warm_up(&presets[0].1, pneusim_core::bench::WARM_UP_SECONDS)
        .expect("the presets run");
    for (name, scenario) in &presets {
        match pneusim_core::bench::time_scenario(scenario, 20, 0.5) {
            Ok(r) => {
                println!("{name:<24} {:>10.1} us/run   ({} runs, {} steps/run)", r.median_us, r.runs, r.steps)
            }
            Err(e) => println!("{name:<24} failed: {e}"),
        }
    }
}
