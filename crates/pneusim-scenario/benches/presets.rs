//! `cargo bench`: the six presets of the paper at default accuracy, at least 20 runs and
//! 0.5 s each after a second of untimed runs, median wall time per run (the same measurement
//! as `pneusim bench`).

fn main() {
    // A second of untimed runs first, as `pneusim bench` does (pneusim_core::bench::warm_up).
    let (name, text) = pneusim_scenario::presets()[0];
    let first = pneusim_scenario::parse_scenario(text, name).expect("presets are valid");
    pneusim_core::bench::warm_up(&first, 1.0).expect("the presets run");
    for (name, text) in pneusim_scenario::presets() {
        let scenario = pneusim_scenario::parse_scenario(text, name).expect("presets are valid");
        match pneusim_core::bench::time_scenario(&scenario, 20, 0.5) {
            Ok(r) => {
                println!("{name:<24} {:>10.1} us/run   ({} runs, {} steps/run)", r.median_us, r.runs, r.steps)
            }
            Err(e) => println!("{name:<24} failed: {e}"),
        }
    }
}
