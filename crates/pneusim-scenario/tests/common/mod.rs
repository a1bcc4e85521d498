//! Helpers shared by the scenario-file tests.

use pneusim_scenario::{Diagnostic, parse_scenario};

/// The diagnostics of a file that must fail.
pub fn errors(text: &str) -> Vec<Diagnostic> {
    match parse_scenario(text, "test") {
        Ok(s) => panic!("expected an error for\n{text}\ngot {s:?}"),
        Err(e) => {
            println!("{e}");
            e.diagnostics().to_vec()
        }
    }
}
