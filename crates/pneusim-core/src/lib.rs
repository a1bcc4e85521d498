//! pneusim core: physics and simulation driver (no I/O).
pub mod error;
pub mod gas;
pub mod parameters;
pub mod params;
pub mod valve;
pub mod trace;
pub mod model;
pub mod orifice;
