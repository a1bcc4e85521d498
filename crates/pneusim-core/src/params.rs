//! Parameter structs of the actuator and of a scenario, all in SI units with absolute pressures.
//!
//! Defaults are those of MODEL.md §9. The single table of parameter metadata (key, unit,
//! default, allowed range, description) is [`crate::parameters::PARAMETERS`]; the defaults
//! below are written once, there, and read back by [`Scenario::default`].

use crate::valve::ValveCommand;

/// Properties of the working gas (air by default).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Gas {
    /// Specific gas constant, R [J/(kg·K)].
    pub gas_constant: f64,
    /// Ratio of specific heats, γ [–].
    pub heat_capacity_ratio: f64,
    /// Gas temperature of supply, atmosphere and (isothermal level) chambers, T [K].
    pub temperature: f64,
    /// Dynamic viscosity, μ [Pa·s].
    pub viscosity: f64,
}

/// The pressure sources the valve connects to.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Sources {
    /// Supply pressure, ps [Pa, absolute].
    pub supply_pressure: f64,
    /// Exhaust (atmospheric) pressure, pa [Pa, absolute].
    pub exhaust_pressure: f64,
}

/// Ideal proportional 5/3 valve (MODEL.md §3, §14).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ValveParams {
    /// Flow law of the four paths.
    pub flow_model: FlowModel,
    /// Geometric area of one fully open path, a_max [m²].
    pub max_area: f64,
    /// Discharge coefficient, Cq [–].
    pub discharge_coefficient: f64,
    /// Pressure ratio above which the orifice law is linearised (laminar branch), r_lam [–].
    pub laminar_ratio: f64,
    /// ISO 6358 sonic conductance of one fully open path, C [m³/(s·Pa)].
    pub sonic_conductance: f64,
    /// ISO 6358 critical pressure ratio, b [–].
    pub critical_pressure_ratio: f64,
    /// ISO 6358 subsonic index, m [–].
    pub subsonic_index: f64,
}

/// Symmetric rodless double-acting cylinder.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Cylinder {
    /// Piston diameter, D [m].
    pub bore: f64,
    /// Stroke, L [m].
    pub stroke: f64,
    /// Dead volume of chamber 1, V01 [m³].
    pub dead_volume_1: f64,
    /// Dead volume of chamber 2, V02 [m³].
    pub dead_volume_2: f64,
}

impl Cylinder {
    /// Piston area, A = π·D²/4 [m²].
    pub fn area(&self) -> f64 {
        std::f64::consts::PI * self.bore * self.bore / 4.0
    }
}

/// Moving mass, friction and external force (MODEL.md §6).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Load {
    /// Moving mass, M [kg].
    pub mass: f64,
    /// Viscous friction coefficient, c_v [N·s/m].
    pub viscous_friction: f64,
    /// Coulomb friction force, F_C [N]; also the break-away force at an end stop.
    pub coulomb_friction: f64,
    /// Velocity scale of the tanh-smoothed Coulomb friction, v_s [m/s].
    pub coulomb_smoothing_velocity: f64,
    /// Constant external force, F_load [N], positive when it opposes +x motion.
    pub force: f64,
}

/// Laminar leakage across the piston (MODEL.md §5).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Leakage {
    /// Radial gap height, h [m]; 0 switches leakage off.
    pub gap: f64,
    /// Axial seal length, l_s [m].
    pub seal_length: f64,
}

/// Physical parameters of the whole actuator.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct ActuatorParams {
    pub gas: Gas,
    pub sources: Sources,
    pub valve: ValveParams,
    pub cylinder: Cylinder,
    pub load: Load,
    pub leakage: Leakage,
    pub thermodynamics: Thermodynamics,
}

/// Initial state of a scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Initial {
    /// Piston position, x(0) [m], in [0, L].
    pub position: f64,
    /// Piston velocity, v(0) [m/s].
    pub velocity: f64,
    /// Pressure in chamber 1, p1(0) [Pa, absolute].
    pub p1: f64,
    /// Pressure in chamber 2, p2(0) [Pa, absolute].
    pub p2: f64,
    /// Air temperature in chamber 1, T1(0) [K] (energy level).
    pub t1: f64,
    /// Air temperature in chamber 2, T2(0) [K] (energy level).
    pub t2: f64,
}

/// Defines a fieldless enum whose variants have scenario-file names, for the choice keys of
/// [`crate::parameters::CHOICES`].
macro_rules! choice_enum {
    ($(#[$meta:meta])* $name:ident { $($(#[$vmeta:meta])* $variant:ident = $text:literal,)+ }) => {
        $(#[$meta])*
        #[derive(Debug, Clone, Copy, PartialEq, Eq, Default)]
        pub enum $name {
            #[default]
            $($(#[$vmeta])* $variant,)+
        }

        impl $name {
            /// Every variant, with its scenario-file name.
            pub const ALL: &'static [($name, &'static str)] = &[$(($name::$variant, $text)),+];
            /// The scenario-file names, in variant order.
            pub const NAMES: &'static [&'static str] = &[$($text),+];

            /// The name used in scenario files.
            pub fn name(self) -> &'static str {
                Self::NAMES[self.index()]
            }

            /// Position in [`Self::ALL`].
            pub fn index(self) -> usize {
                Self::ALL.iter().position(|(v, _)| *v == self).unwrap_or(0)
            }

            /// The variant at position `i` of [`Self::ALL`] (the default if out of range).
            pub fn from_index(i: usize) -> Self {
                Self::ALL.get(i).map(|(v, _)| *v).unwrap_or_default()
            }
        }
    };
}

choice_enum! {
    /// Integration method.
    Method {
        /// Rosenbrock method RODAS4 (Hairer & Wanner), L-stable, for the stiff phases.
        Rodas4 = "rodas4",
    }
}

choice_enum! {
    /// Thermodynamic level of the chambers (MODEL.md §4, §13).
    ThermodynamicModel {
        /// Chamber temperature fixed at T (the paper's model).
        Isothermal = "isothermal",
        /// Polytropic exponents for inflow, outflow and volume change (Richer & Hurmuzlu 2000).
        Polytropic = "polytropic",
        /// Energy balance per chamber: temperatures as states, wall heat transfer.
        Energy = "energy",
    }
}

choice_enum! {
    /// Flow law of the valve paths (MODEL.md §2, §14).
    FlowModel {
        /// Orifice law with discharge coefficient and geometric area (the paper's eq. 2–3).
        Orifice = "orifice",
        /// ISO 6358 sonic conductance C, critical pressure ratio b and subsonic index m.
        Iso6358 = "iso6358",
    }
}

/// Thermodynamic level and its coefficients (MODEL.md §13).
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Thermodynamics {
    pub model: ThermodynamicModel,
    /// Polytropic exponent of inflow, α_in [–].
    pub alpha_in: f64,
    /// Polytropic exponent of outflow, α_out [–].
    pub alpha_out: f64,
    /// Polytropic exponent of volume change, α_v [–].
    pub alpha_volume: f64,
    /// Wall heat transfer coefficient, h_w [W/(m²·K)] (energy level).
    pub heat_transfer_coefficient: f64,
    /// Wall temperature, T_w [K] (energy level).
    pub wall_temperature: f64,
}

/// Run settings of a scenario.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct SimulationSettings {
    /// Simulated time span [s].
    pub duration: f64,
    /// Output sample spacing, Δ [s].
    pub output_interval: f64,
    /// Relative tolerance of the local error test [–].
    pub rtol: f64,
    /// Absolute tolerance of the local error test, relative to each state's scale
    /// (stroke for x, 1 m/s for v, supply pressure for p) [–].
    pub atol: f64,
    /// Integration method.
    pub method: Method,
}

/// What makes a command fire (MODEL.md §7).
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Trigger {
    /// At time t [s].
    Time(f64),
    /// The first time x ≥ X [m].
    PositionAbove(f64),
    /// The first time x ≤ X [m].
    PositionBelow(f64),
}

/// One valve command of a scenario: when, and what.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Command {
    pub trigger: Trigger,
    pub action: ValveCommand,
}

/// A complete scenario: parameters, initial state, commands and run settings.
#[derive(Debug, Clone, PartialEq)]
pub struct Scenario {
    /// Short name (file stem by default).
    pub name: String,
    /// Free text.
    pub description: String,
    pub params: ActuatorParams,
    pub initial: Initial,
    pub simulation: SimulationSettings,
    /// Commands in file order.
    pub commands: Vec<Command>,
}

impl Default for Scenario {
    /// MODEL.md §9 defaults, no commands (the valve stays closed).
    fn default() -> Self {
        let mut s = Scenario {
            name: String::new(),
            description: String::new(),
            params: ActuatorParams {
                gas: Gas { gas_constant: 0.0, heat_capacity_ratio: 0.0, temperature: 0.0, viscosity: 0.0 },
                sources: Sources { supply_pressure: 0.0, exhaust_pressure: 0.0 },
                valve: ValveParams {
                    flow_model: FlowModel::default(),
                    max_area: 0.0,
                    discharge_coefficient: 0.0,
                    laminar_ratio: 0.0,
                    sonic_conductance: 0.0,
                    critical_pressure_ratio: 0.0,
                    subsonic_index: 0.0,
                },
                cylinder: Cylinder { bore: 0.0, stroke: 0.0, dead_volume_1: 0.0, dead_volume_2: 0.0 },
                load: Load {
                    mass: 0.0,
                    viscous_friction: 0.0,
                    coulomb_friction: 0.0,
                    coulomb_smoothing_velocity: 0.0,
                    force: 0.0,
                },
                leakage: Leakage { gap: 0.0, seal_length: 0.0 },
                thermodynamics: Thermodynamics {
                    model: ThermodynamicModel::default(),
                    alpha_in: 0.0,
                    alpha_out: 0.0,
                    alpha_volume: 0.0,
                    heat_transfer_coefficient: 0.0,
                    wall_temperature: 0.0,
                },
            },
            initial: Initial { position: 0.0, velocity: 0.0, p1: 0.0, p2: 0.0, t1: 0.0, t2: 0.0 },
            simulation: SimulationSettings {
                duration: 0.0,
                output_interval: 0.0,
                rtol: 0.0,
                atol: 0.0,
                method: Method::default(),
            },
            commands: Vec::new(),
        };
        for p in crate::parameters::PARAMETERS {
            (p.set)(&mut s, p.default);
        }
        s
    }
}

impl Default for ActuatorParams {
    fn default() -> Self {
        Scenario::default().params
    }
}
