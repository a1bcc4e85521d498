//! Unit strings of scenario files: `"6 bar"`, `"25 mm"`, `"20 °C"` → SI `f64`.
//!
//! A value in a scenario file is either a TOML number, taken as SI (Pa, m, m², m³, kg, s, N,
//! N·s/m, K, m/s, J/(kg·K), Pa·s, N/m, rad), or a string `"<number> <unit>"` (the space is optional).
//! Each [`Quantity`] accepts the units listed by [`units_for`]; a unit of another quantity, an
//! unknown unit, a malformed or non-finite number are errors ([`ValueError`]).
//!
//! **Pressures are absolute.** A gauge pressure must say so with a `(g)` suffix
//! (`"5 bar(g)"`, `"500 kPa(g)"`, `"72 psi(g)"`) or as `barg` / `psig`; it means the exhaust
//! pressure plus the value. Because the exhaust pressure may be given anywhere in the file,
//! [`parse_value`] returns such a value as [`Measure::Gauge`] and the scenario reader adds the
//! exhaust pressure once the whole file is read.
//!
//! **Dimensionless** values are a number, a string holding a number (`"0.7"`), or a percentage
//! (`"70 %"` = 0.7).
//!
//! Angles are in `rad` or `deg` (also `°`), e.g. `inclination = "30 deg"`.
//!
//! Temperatures in `°C` (also `degC`) are converted by adding 273.15; there is no bare `C`
//! (it would read as coulomb).

use pneusim_core::parameters::Quantity;
use thiserror::Error;
use toml::de::DeValue;

/// One accepted unit: its spellings and the affine map to SI, `si = value·factor + offset`.
#[derive(Debug, Clone, Copy, PartialEq)]
pub struct Unit {
    /// Accepted spellings; the first is the canonical one.
    pub names: &'static [&'static str],
    /// SI value of one unit.
    pub factor: f64,
    /// Added after scaling (only °C → K uses it).
    pub offset: f64,
    /// Whether [`pretty`] may choose this unit to display a value.
    pub display: bool,
}

const fn u(names: &'static [&'static str], factor: f64, display: bool) -> Unit {
    Unit { names, factor, offset: 0.0, display }
}

const PRESSURE: &[Unit] = &[
    u(&["bar"], 1e5, true),
    u(&["kPa"], 1e3, true),
    u(&["MPa"], 1e6, true),
    u(&["Pa"], 1.0, true),
    u(&["psi"], 6894.757293168361, false),
];
const LENGTH: &[Unit] = &[
    u(&["m"], 1.0, true),
    u(&["cm"], 1e-2, false),
    u(&["mm"], 1e-3, true),
    u(&["µm", "um", "μm"], 1e-6, true),
];
const AREA: &[Unit] = &[
    u(&["m²", "m^2", "m2"], 1.0, true),
    u(&["cm²", "cm^2", "cm2"], 1e-4, false),
    u(&["mm²", "mm^2", "mm2"], 1e-6, true),
];
const VOLUME: &[Unit] = &[
    u(&["m³", "m^3", "m3"], 1.0, true),
    u(&["l", "L", "dm³", "dm^3", "dm3"], 1e-3, true),
    u(&["cm³", "cm^3", "cm3", "ml", "mL"], 1e-6, true),
    u(&["mm³", "mm^3", "mm3"], 1e-9, true),
];
const MASS: &[Unit] = &[u(&["kg"], 1.0, true), u(&["g"], 1e-3, true)];
const TIME: &[Unit] = &[u(&["s"], 1.0, true), u(&["ms"], 1e-3, true), u(&["µs", "us", "μs"], 1e-6, true)];
const FORCE: &[Unit] = &[u(&["N"], 1.0, true), u(&["kN"], 1e3, true)];
const VELOCITY: &[Unit] = &[u(&["m/s"], 1.0, true), u(&["mm/s"], 1e-3, true)];
const DAMPING: &[Unit] = &[
    u(&["N·s/m", "N*s/m", "Ns/m", "N s/m", "N⋅s/m"], 1.0, true),
    u(&["N·s/mm", "N*s/mm", "Ns/mm"], 1e3, false),
];
const TEMPERATURE: &[Unit] = &[
    u(&["K"], 1.0, true),
    Unit { names: &["°C", "degC", "℃"], factor: 1.0, offset: 273.15, display: false },
];
const GAS_CONSTANT: &[Unit] = &[u(&["J/(kg·K)", "J/(kg*K)", "J/kg/K", "J/(kg K)", "J/(kg⋅K)"], 1.0, true)];
const VISCOSITY: &[Unit] = &[
    u(&["Pa·s", "Pa*s", "Pas", "Pa s", "Pa⋅s"], 1.0, true),
    u(&["mPa·s", "mPa*s", "mPas", "mPa s"], 1e-3, false),
    u(&["µPa·s", "uPa·s", "µPa*s", "uPa*s", "μPa·s"], 1e-6, true),
];
const SONIC_CONDUCTANCE: &[Unit] = &[
    u(&["m³/(s·Pa)", "m^3/(s*Pa)", "m3/(s*Pa)", "m³/(s*Pa)"], 1.0, false),
    u(&["dm³/(s·bar)", "dm^3/(s*bar)", "dm3/(s*bar)", "l/(s*bar)", "l/(s·bar)", "dm³/(s*bar)"], 1e-8, true),
];
const HEAT_TRANSFER: &[Unit] = &[u(&["W/(m²·K)", "W/(m^2*K)", "W/(m2*K)", "W/m^2/K", "W/(m²*K)"], 1.0, true)];
const STIFFNESS: &[Unit] = &[u(&["N/m"], 1.0, true), u(&["N/mm"], 1e3, true), u(&["kN/m"], 1e3, false)];
const ANGLE: &[Unit] = &[u(&["deg", "°"], std::f64::consts::PI / 180.0, true), u(&["rad"], 1.0, true)];
/// Volume flows at the ISO 8778 reference atmosphere ("ANR": 100 kPa, 20 °C, 65 % relative
/// humidity, ρ0 = 1.185 kg/m³), the reference of ISO 6358 and of catalogue nominal flows. There
/// is deliberately no `Nl/min`: "normal litres" often mean DIN 1343 conditions (0 °C,
/// 101.325 kPa, ρ = 1.293 kg/m³), 9 % more air per litre than ANR.
const VOLUME_FLOW: &[Unit] = &[
    u(&["l/min", "L/min", "dm³/min", "dm^3/min"], 1e-3 / 60.0, true),
    u(&["l/s", "L/s", "dm³/s", "dm^3/s"], 1e-3, false),
    u(&["m³/s", "m^3/s", "m3/s"], 1.0, false),
];
/// Frequencies; `rad/s` is an angular frequency ω, converted to f = ω/2π.
const FREQUENCY: &[Unit] = &[
    u(&["Hz"], 1.0, true),
    u(&["kHz"], 1e3, false),
    u(&["rad/s"], 1.0 / (2.0 * std::f64::consts::PI), false),
];
const VOLTAGE: &[Unit] = &[u(&["V"], 1.0, true), u(&["mV"], 1e-3, false)];
const DIMENSIONLESS: &[Unit] = &[u(&["%"], 1e-2, false)];

/// Every quantity, for looking up which quantity a misplaced unit belongs to.
const ALL_QUANTITIES: [Quantity; 20] = Quantity::ALL;

/// The units a scenario file may use for `q`, canonical spelling first in each entry.
pub fn units_for(q: Quantity) -> &'static [Unit] {
    match q {
        Quantity::Pressure => PRESSURE,
        Quantity::Length => LENGTH,
        Quantity::Area => AREA,
        Quantity::Volume => VOLUME,
        Quantity::Mass => MASS,
        Quantity::Time => TIME,
        Quantity::Force => FORCE,
        Quantity::Velocity => VELOCITY,
        Quantity::Damping => DAMPING,
        Quantity::Temperature => TEMPERATURE,
        Quantity::GasConstant => GAS_CONSTANT,
        Quantity::HeatTransferCoefficient => HEAT_TRANSFER,
        Quantity::Viscosity => VISCOSITY,
        Quantity::SonicConductance => SONIC_CONDUCTANCE,
        Quantity::Stiffness => STIFFNESS,
        Quantity::Angle => ANGLE,
        Quantity::VolumeFlow => VOLUME_FLOW,
        Quantity::Frequency => FREQUENCY,
        Quantity::Voltage => VOLTAGE,
        Quantity::Dimensionless => DIMENSIONLESS,
    }
}

/// A noun phrase for `q`, e.g. "a length".
pub fn quantity_name(q: Quantity) -> &'static str {
    match q {
        Quantity::Pressure => "a pressure",
        Quantity::Length => "a length",
        Quantity::Area => "an area",
        Quantity::Volume => "a volume",
        Quantity::Mass => "a mass",
        Quantity::Time => "a time",
        Quantity::Force => "a force",
        Quantity::Velocity => "a velocity",
        Quantity::Damping => "a viscous friction coefficient",
        Quantity::Temperature => "a temperature",
        Quantity::GasConstant => "a specific gas constant",
        Quantity::HeatTransferCoefficient => "a heat transfer coefficient",
        Quantity::Viscosity => "a dynamic viscosity",
        Quantity::SonicConductance => "a sonic conductance",
        Quantity::Stiffness => "a spring stiffness",
        Quantity::Angle => "an angle",
        Quantity::VolumeFlow => "a volume flow (ANR)",
        Quantity::Frequency => "a frequency",
        Quantity::Voltage => "a voltage",
        Quantity::Dimensionless => "a dimensionless number",
    }
}

/// The canonical unit names of `q`, e.g. "m, cm, mm, µm" (plus the gauge forms for pressures).
pub fn canonical_units(q: Quantity) -> String {
    let mut list: Vec<&str> = units_for(q).iter().map(|u| u.names[0]).collect();
    if q == Quantity::Pressure {
        list.push("bar(g)");
    }
    list.join(", ")
}

/// Every accepted spelling for `q`, e.g. "m, cm, mm, µm, um, μm".
pub fn all_spellings(q: Quantity) -> Vec<&'static str> {
    let mut list: Vec<&str> = units_for(q).iter().flat_map(|u| u.names.iter().copied()).collect();
    if q == Quantity::Pressure {
        list.extend(["bar(g)", "barg", "kPa(g)", "MPa(g)", "Pa(g)", "psi(g)", "psig"]);
    }
    list
}

/// What the file says a value is, in SI units.
#[derive(Debug, Clone, Copy, PartialEq)]
pub enum Measure {
    /// An SI value (absolute, for pressures).
    Absolute(f64),
    /// A gauge pressure \[Pa\]: the absolute pressure is the exhaust pressure plus this.
    Gauge(f64),
}

impl Measure {
    /// The absolute SI value, given the exhaust pressure \[Pa\] that gauge pressures refer to.
    pub fn resolve(self, exhaust_pressure: f64) -> f64 {
        match self {
            Measure::Absolute(v) => v,
            Measure::Gauge(v) => exhaust_pressure + v,
        }
    }
}

/// Why a value could not be read as a quantity. The key, the value as written and the line are
/// added by the scenario reader.
#[derive(Debug, Clone, PartialEq, Error)]
pub enum ValueError {
    /// Not a number or a string (a boolean, array, table or date).
    #[error("expected a number or a string with a unit, found {found}")]
    WrongType {
        /// TOML type found, e.g. "boolean".
        found: &'static str,
    },
    /// NaN or ±infinity (TOML's `nan`, `inf`, or an overflowing literal such as `1e999`).
    #[error("not a finite number")]
    NotFinite,
    /// The string does not start with a number.
    #[error("malformed number; write \"<number> <unit>\", e.g. \"{example}\"")]
    MalformedNumber {
        /// An example of a well-formed value of this quantity.
        example: String,
    },
    /// A string with a number but no unit, for a quantity that has units.
    #[error("missing unit; write a plain number for SI ({si}) or add a unit: {units}")]
    MissingUnit {
        /// SI unit of the quantity.
        si: &'static str,
        /// Accepted units.
        units: String,
    },
    /// A unit of another quantity, e.g. a pressure unit for a length.
    #[error("wrong unit `{unit}` ({unit_is}); expected {expected} in {units}")]
    WrongUnit {
        /// The unit as written.
        unit: String,
        /// What that unit measures, e.g. "a pressure".
        unit_is: &'static str,
        /// What was expected, e.g. "a length".
        expected: &'static str,
        /// Accepted units.
        units: String,
    },
    /// A unit no quantity knows.
    #[error("unknown unit `{unit}`; expected {expected} in {units}")]
    UnknownUnit {
        /// The unit as written.
        unit: String,
        /// What was expected, e.g. "a length".
        expected: &'static str,
        /// Accepted units.
        units: String,
    },
}

/// Reads a TOML value as quantity `q` (a number in SI, or a string `"<number> <unit>"`).
pub fn parse_value(value: &DeValue<'_>, q: Quantity) -> Result<Measure, ValueError> {
    match value {
        DeValue::Integer(i) => {
            let v = i64::from_str_radix(i.as_str(), i.radix())
                .map(|v| v as f64)
                .or_else(|_| i.as_str().parse::<f64>())
                .map_err(|_| ValueError::NotFinite)?;
            Ok(Measure::Absolute(v))
        }
        DeValue::Float(f) => {
            let v: f64 = f.as_str().parse().map_err(|_| ValueError::NotFinite)?;
            if v.is_finite() { Ok(Measure::Absolute(v)) } else { Err(ValueError::NotFinite) }
        }
        DeValue::String(s) => parse_str(s, q),
        other => Err(ValueError::WrongType { found: toml_type(other) }),
    }
}

/// The TOML type name of a value, e.g. "boolean".
pub fn toml_type(value: &DeValue<'_>) -> &'static str {
    match value {
        DeValue::String(_) => "a string",
        DeValue::Integer(_) => "an integer",
        DeValue::Float(_) => "a float",
        DeValue::Boolean(_) => "a boolean",
        DeValue::Datetime(_) => "a date-time",
        DeValue::Array(_) => "an array",
        DeValue::Table(_) => "a table",
    }
}

/// Reads a string `"<number> <unit>"` (or `"<number>"` for dimensionless quantities) as `q`.
pub fn parse_str(text: &str, q: Quantity) -> Result<Measure, ValueError> {
    let text = text.trim();
    let split = number_prefix_len(text);
    let malformed = || ValueError::MalformedNumber { example: example(q) };
    if split == 0 {
        return Err(malformed());
    }
    let number: f64 = text[..split].parse().map_err(|_| malformed())?;
    if !number.is_finite() {
        return Err(ValueError::NotFinite);
    }
    let unit = text[split..].trim();
    if unit.starts_with(|c: char| c.is_ascii_digit() || c == '.' || c == ',') {
        return Err(malformed());
    }
    if unit.is_empty() {
        return if q == Quantity::Dimensionless {
            Ok(Measure::Absolute(number))
        } else {
            Err(ValueError::MissingUnit { si: q.si_unit(), units: canonical_units(q) })
        };
    }
    if q == Quantity::Pressure {
        let gauge_base = unit.strip_suffix("(g)").map(str::trim_end).or(match unit {
            "barg" => Some("bar"),
            "psig" => Some("psi"),
            _ => None,
        });
        if let Some(base) = gauge_base
            && let Some(u) = find_unit(PRESSURE, base)
        {
            return Ok(Measure::Gauge(number * u.factor));
        }
    }
    if let Some(u) = find_unit(units_for(q), unit) {
        let v = number * u.factor + u.offset;
        return if v.is_finite() { Ok(Measure::Absolute(v)) } else { Err(ValueError::NotFinite) };
    }
    let expected = quantity_name(q);
    let units = canonical_units(q);
    match ALL_QUANTITIES.iter().find(|&&other| find_unit(units_for(other), unit).is_some()) {
        Some(&other) => Err(ValueError::WrongUnit {
            unit: unit.to_string(),
            unit_is: quantity_name(other),
            expected,
            units,
        }),
        None => Err(ValueError::UnknownUnit { unit: unit.to_string(), expected, units }),
    }
}

fn find_unit(list: &'static [Unit], name: &str) -> Option<&'static Unit> {
    list.iter().find(|u| u.names.contains(&name))
}

/// Length of the leading decimal number of `s`: `[+-]digits[.digits][(e|E)[+-]digits]`, at least
/// one digit in the mantissa. 0 if `s` does not start with one (so "nan", "inf" give 0).
fn number_prefix_len(s: &str) -> usize {
    let b = s.as_bytes();
    let mut i = 0;
    if i < b.len() && (b[i] == b'+' || b[i] == b'-') {
        i += 1;
    }
    let digits = |i: &mut usize| {
        let start = *i;
        while *i < b.len() && b[*i].is_ascii_digit() {
            *i += 1;
        }
        *i - start
    };
    let mut mantissa = digits(&mut i);
    if i < b.len() && b[i] == b'.' {
        i += 1;
        mantissa += digits(&mut i);
    }
    if mantissa == 0 {
        return 0;
    }
    if i < b.len() && (b[i] == b'e' || b[i] == b'E') {
        let mut j = i + 1;
        if j < b.len() && (b[j] == b'+' || b[j] == b'-') {
            j += 1;
        }
        if digits(&mut j) > 0 {
            i = j;
        }
    }
    i
}

/// A well-formed example value of `q`, for error messages.
fn example(q: Quantity) -> String {
    match q {
        Quantity::Dimensionless => "0.5".to_string(),
        _ => format!("2.5 {}", units_for(q)[0].names[0]),
    }
}

/// Formats a number compactly: at most 12 significant digits, no float noise
/// (0.025/1e-3 → "25"), plain notation for 1e-3 ≤ |x| < 1e7, else scientific ("1.81e-5").
pub fn format_number(x: f64) -> String {
    if x == 0.0 || !x.is_finite() {
        return if x == 0.0 { "0".to_string() } else { x.to_string() };
    }
    let rounded: f64 = format!("{x:.11e}").parse().unwrap_or(x);
    if (1e-3..1e7).contains(&rounded.abs()) { rounded.to_string() } else { format!("{rounded:e}") }
}

/// A value of quantity `q` (SI) in a readable unit, e.g. 6e5 Pa → "6 bar", 0.025 m → "25 mm",
/// 1e-4 s → "0.1 ms". Picks the first display unit giving a magnitude in [0.1, 1000), else SI.
/// The result parses back with [`parse_str`].
pub fn pretty(value: f64, q: Quantity) -> String {
    let si = || {
        if q == Quantity::Dimensionless {
            format_number(value)
        } else {
            format!("{} {}", format_number(value), q.si_unit())
        }
    };
    if value == 0.0 || q == Quantity::Dimensionless || !value.is_finite() {
        return si();
    }
    for unit in units_for(q).iter().filter(|u| u.display && u.offset == 0.0) {
        let v = value / unit.factor;
        if (0.1..1000.0).contains(&v.abs()) {
            return format!("{} {}", format_number(v), unit.names[0]);
        }
    }
    si()
}

#[cfg(test)]
mod tests {
    use super::*;

    fn si(text: &str, q: Quantity) -> f64 {
        match parse_str(text, q) {
            Ok(Measure::Absolute(v)) => v,
            other => panic!("{text:?} as {q:?}: {other:?}"),
        }
    }

    fn close(a: f64, b: f64) -> bool {
        (a - b).abs() <= 1e-12 * b.abs().max(1e-300)
    }

    #[test]
    fn every_unit_spelling_converts() {
        let cases: &[(Quantity, &[(&str, f64)])] = &[
            (
                Quantity::Pressure,
                &[("Pa", 1.0), ("kPa", 1e3), ("MPa", 1e6), ("bar", 1e5), ("psi", 6894.757293168361)],
            ),
            (
                Quantity::Length,
                &[("m", 1.0), ("cm", 1e-2), ("mm", 1e-3), ("µm", 1e-6), ("um", 1e-6), ("μm", 1e-6)],
            ),
            (
                Quantity::Area,
                &[
                    ("m²", 1.0),
                    ("m^2", 1.0),
                    ("m2", 1.0),
                    ("cm²", 1e-4),
                    ("cm^2", 1e-4),
                    ("cm2", 1e-4),
                    ("mm²", 1e-6),
                    ("mm^2", 1e-6),
                    ("mm2", 1e-6),
                ],
            ),
            (
                Quantity::Volume,
                &[
                    ("m³", 1.0),
                    ("m^3", 1.0),
                    ("m3", 1.0),
                    ("l", 1e-3),
                    ("L", 1e-3),
                    ("dm³", 1e-3),
                    ("dm^3", 1e-3),
                    ("dm3", 1e-3),
                    ("cm³", 1e-6),
                    ("cm^3", 1e-6),
                    ("cm3", 1e-6),
                    ("ml", 1e-6),
                    ("mL", 1e-6),
                    ("mm³", 1e-9),
                    ("mm3", 1e-9),
                ],
            ),
            (Quantity::Mass, &[("kg", 1.0), ("g", 1e-3)]),
            (Quantity::Time, &[("s", 1.0), ("ms", 1e-3), ("µs", 1e-6), ("us", 1e-6)]),
            (Quantity::Force, &[("N", 1.0), ("kN", 1e3)]),
            (Quantity::Velocity, &[("m/s", 1.0), ("mm/s", 1e-3)]),
            (
                Quantity::Damping,
                &[("N·s/m", 1.0), ("N*s/m", 1.0), ("Ns/m", 1.0), ("N s/m", 1.0), ("N*s/mm", 1e3)],
            ),
            (Quantity::Temperature, &[("K", 1.0)]),
            (Quantity::GasConstant, &[("J/(kg·K)", 1.0), ("J/(kg*K)", 1.0), ("J/kg/K", 1.0)]),
            (Quantity::Viscosity, &[("Pa·s", 1.0), ("Pa*s", 1.0), ("mPa·s", 1e-3), ("µPa·s", 1e-6)]),
            (Quantity::Stiffness, &[("N/m", 1.0), ("N/mm", 1e3), ("kN/m", 1e3)]),
            (
                Quantity::VolumeFlow,
                &[
                    ("l/min", 1e-3 / 60.0),
                    ("L/min", 1e-3 / 60.0),
                    ("dm³/min", 1e-3 / 60.0),
                    ("dm^3/min", 1e-3 / 60.0),
                    ("l/s", 1e-3),
                    ("L/s", 1e-3),
                    ("dm³/s", 1e-3),
                    ("dm^3/s", 1e-3),
                    ("m³/s", 1.0),
                    ("m^3/s", 1.0),
                    ("m3/s", 1.0),
                ],
            ),
            (
                Quantity::Frequency,
                &[("Hz", 1.0), ("kHz", 1e3), ("rad/s", 1.0 / (2.0 * std::f64::consts::PI))],
            ),
            (Quantity::Voltage, &[("V", 1.0), ("mV", 1e-3)]),
            (
                Quantity::Angle,
                &[("rad", 1.0), ("deg", std::f64::consts::PI / 180.0), ("°", std::f64::consts::PI / 180.0)],
            ),
            (Quantity::Dimensionless, &[("%", 1e-2)]),
        ];
        for (q, units) in cases {
            for (unit, factor) in *units {
                for text in [format!("2.5 {unit}"), format!("2.5{unit}"), format!("  2.5   {unit} ")] {
                    let v = si(&text, *q);
                    assert!(close(v, 2.5 * factor), "{text:?} as {q:?}: got {v}, expected {}", 2.5 * factor);
                }
            }
            // Every listed spelling is covered by this test.
            for unit in units_for(*q).iter().flat_map(|u| u.names) {
                assert!(parse_str(&format!("1 {unit}"), *q).is_ok(), "{unit} as {q:?}");
            }
        }
    }

    #[test]
    fn celsius_adds_273_15() {
        assert!(close(si("20 °C", Quantity::Temperature), 293.15));
        assert!(close(si("20 degC", Quantity::Temperature), 293.15));
        assert!(close(si("-273.15 °C", Quantity::Temperature) + 1.0, 1.0));
        assert!(matches!(parse_str("20 C", Quantity::Temperature), Err(ValueError::UnknownUnit { .. })));
    }

    #[test]
    fn gauge_pressures_are_relative_to_exhaust() {
        for text in ["5 bar(g)", "5 barg", "5bar(g)", "500 kPa(g)", "0.5 MPa(g)", "500000 Pa(g)", "5 bar (g)"]
        {
            let m = parse_str(text, Quantity::Pressure).unwrap();
            assert!(matches!(m, Measure::Gauge(g) if close(g, 5e5)), "{text}: {m:?}");
            assert!(close(m.resolve(1e5), 6e5));
        }
        let psig = parse_str("10 psig", Quantity::Pressure).unwrap();
        assert_eq!(psig, parse_str("10 psi(g)", Quantity::Pressure).unwrap());
        assert!(close(psig.resolve(0.0), 68947.57293168361));
        assert!(matches!(parse_str("5 mm(g)", Quantity::Length), Err(ValueError::UnknownUnit { .. })));
        assert_eq!(Measure::Absolute(3.0).resolve(1e5), 3.0);
    }

    #[test]
    fn numbers_in_strings() {
        assert!(close(si("1e5 Pa", Quantity::Pressure), 1e5));
        assert!(close(si("1.5E-3 m", Quantity::Length), 1.5e-3));
        assert!(close(si("-2 N", Quantity::Force), -2.0));
        assert!(close(si("+.5 s", Quantity::Time), 0.5));
        assert!(close(si("5. mm", Quantity::Length), 5e-3));
        assert!(close(si("0.7", Quantity::Dimensionless), 0.7));
        assert!(close(si("70 %", Quantity::Dimensionless), 0.7));
    }

    #[test]
    fn rejects_wrong_unit_naming_both_quantities() {
        let e = parse_str("6 bar", Quantity::Length).unwrap_err();
        assert_eq!(
            e,
            ValueError::WrongUnit {
                unit: "bar".into(),
                unit_is: "a pressure",
                expected: "a length",
                units: "m, cm, mm, µm".into()
            }
        );
        assert_eq!(e.to_string(), "wrong unit `bar` (a pressure); expected a length in m, cm, mm, µm");
        assert!(matches!(
            parse_str("2 kg", Quantity::Time),
            Err(ValueError::WrongUnit { unit_is: "a mass", .. })
        ));
        assert!(matches!(parse_str("5 mm", Quantity::Area), Err(ValueError::WrongUnit { .. })));
    }

    #[test]
    fn rejects_unknown_unit() {
        let e = parse_str("25 inch", Quantity::Length).unwrap_err();
        assert!(matches!(&e, ValueError::UnknownUnit { unit, .. } if unit == "inch"), "{e:?}");
        assert!(e.to_string().contains("expected a length in m, cm, mm, µm"), "{e}");
        assert!(matches!(parse_str("5 BAR", Quantity::Pressure), Err(ValueError::UnknownUnit { .. })));
    }

    #[test]
    fn rejects_malformed_numbers() {
        for text in [
            "",
            "bar",
            "six bar",
            "- 5 bar",
            ".bar",
            "1.2.3 bar",
            "1,5 bar",
            "e5 Pa",
            "nan bar",
            "inf Pa",
            "NaN",
        ] {
            assert!(
                matches!(parse_str(text, Quantity::Pressure), Err(ValueError::MalformedNumber { .. })),
                "{text:?}: {:?}",
                parse_str(text, Quantity::Pressure)
            );
        }
        assert!(matches!(parse_str("nan", Quantity::Dimensionless), Err(ValueError::MalformedNumber { .. })));
    }

    #[test]
    fn rejects_missing_unit() {
        let e = parse_str("0.025", Quantity::Length).unwrap_err();
        assert!(matches!(e, ValueError::MissingUnit { si: "m", .. }), "{e:?}");
    }

    #[test]
    fn rejects_non_finite() {
        assert_eq!(parse_str("1e999 Pa", Quantity::Pressure), Err(ValueError::NotFinite));
        assert_eq!(parse_str("1e306 MPa", Quantity::Pressure), Err(ValueError::NotFinite));
        for lit in ["nan", "inf", "-inf", "+inf", "+nan", "1e999"] {
            let doc = format!("x = {lit}");
            let t = toml::de::DeTable::parse(&doc).unwrap();
            let v = t.get_ref().get("x").unwrap();
            assert_eq!(parse_value(v.get_ref(), Quantity::Length), Err(ValueError::NotFinite), "{lit}");
        }
    }

    #[test]
    fn toml_numbers_are_si() {
        let doc = "a = 3\nb = 0.025\nc = 0x10\nd = -7\ne = 1_000";
        let t = toml::de::DeTable::parse(doc).unwrap();
        let get = |k: &str| parse_value(t.get_ref().get(k).unwrap().get_ref(), Quantity::Length).unwrap();
        assert_eq!(get("a"), Measure::Absolute(3.0));
        assert_eq!(get("b"), Measure::Absolute(0.025));
        assert_eq!(get("c"), Measure::Absolute(16.0));
        assert_eq!(get("d"), Measure::Absolute(-7.0));
        assert_eq!(get("e"), Measure::Absolute(1000.0));
    }

    #[test]
    fn rejects_wrong_toml_types() {
        let doc = "a = true\nb = [1, 2]\nc = { x = 1 }\nd = 1979-05-27";
        let t = toml::de::DeTable::parse(doc).unwrap();
        for (k, found) in [("a", "a boolean"), ("b", "an array"), ("c", "a table"), ("d", "a date-time")] {
            let v = t.get_ref().get(k).unwrap();
            assert_eq!(parse_value(v.get_ref(), Quantity::Mass), Err(ValueError::WrongType { found }));
        }
    }

    #[test]
    fn pretty_picks_readable_units() {
        assert_eq!(pretty(6e5, Quantity::Pressure), "6 bar");
        assert_eq!(pretty(0.025, Quantity::Length), "25 mm");
        assert_eq!(pretty(0.3, Quantity::Length), "0.3 m");
        assert_eq!(pretty(10e-6, Quantity::Length), "10 µm");
        assert_eq!(pretty(10e-6, Quantity::Area), "10 mm²");
        assert_eq!(pretty(5e-6, Quantity::Volume), "5 cm³");
        assert_eq!(pretty(1e-4, Quantity::Time), "0.1 ms");
        assert_eq!(pretty(1e-3, Quantity::Velocity), "1 mm/s");
        assert_eq!(pretty(0.0, Quantity::Force), "0 N");
        assert_eq!(pretty(1.81e-5, Quantity::Viscosity), "18.1 µPa·s");
        assert_eq!(pretty(287.05, Quantity::GasConstant), "287.05 J/(kg·K)");
        assert_eq!(pretty(1.4, Quantity::Dimensionless), "1.4");
        assert_eq!(pretty(1e-6, Quantity::Dimensionless), "1e-6");
        assert_eq!(format_number(0.025 / 1e-3), "25");
    }

    proptest::proptest! {
        #[test]
        fn pretty_round_trips(mantissa in 1.0f64..10.0, exp in -9i32..9, neg: bool, qi in 0usize..ALL_QUANTITIES.len()) {
            let q = ALL_QUANTITIES[qi];
            let v = if neg { -1.0 } else { 1.0 } * mantissa * 10f64.powi(exp);
            let text = pretty(v, q);
            let back = parse_str(&text, q).unwrap().resolve(0.0);
            proptest::prop_assert!((back - v).abs() <= 1e-10 * v.abs(), "{} -> {} -> {}", v, text, back);
        }

        #[test]
        fn formatted_numbers_parse_back_with_every_unit(v in -1e6f64..1e6, qi in 0usize..ALL_QUANTITIES.len()) {
            let q = ALL_QUANTITIES[qi];
            for unit in units_for(q) {
                let text = format!("{v} {}", unit.names[0]);
                let back = parse_str(&text, q).unwrap().resolve(0.0);
                let expected = v * unit.factor + unit.offset;
                proptest::prop_assert!((back - expected).abs() <= 1e-12 * expected.abs().max(1.0));
            }
        }
    }
}
