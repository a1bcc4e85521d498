//! pneusim core: physics and simulation driver (no I/O).
pub mod error;
pub mod gas;
pub mod model;
pub mod orifice;
pub mod parameters;
pub mod params;
pub mod run;
pub mod simulation;
pub mod trace;
pub mod valve;
