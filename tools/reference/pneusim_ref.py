#!/usr/bin/env python3
"""Independent SciPy reference implementation of the pneusim actuator model.

Implements /work/shared/MODEL.md sections 1-14: orifice law (§2), ideal
valve (§3), chambers (§4), leakage (§5), piston mechanics with the three-mode
end-stop machine (§6), commands (§7), CSV output (§8), defaults (§9), the
scenario TOML format (§11), the thermodynamic levels isothermal / polytropic /
energy (§13) and the ISO 6358 valve flow model (§14).

It was written without looking at the Rust code, to cross-check it.

Usage:
    python3 pneusim_ref.py SCENARIO.toml --out OUT.csv [--method LSODA|Radau|BDF]
                           [--rtol 1e-10] [--atol-scale RTOL]
    python3 pneusim_ref.py SCENARIO.toml --time N     # timing only

State y = (x, v, p1, p2) (+ (T1, T2) at the energy level), SI units,
absolute pressures.
"""

from __future__ import annotations

import argparse
import math
import re
import statistics
import sys
import time
import tomllib
from dataclasses import dataclass, field

import numpy as np
from scipy.integrate import solve_ivp

# ---------------------------------------------------------------------------
# Units
# ---------------------------------------------------------------------------

PSI = 6894.757293168361

# unit string (normalised) -> (dimension, factor, offset)
_UNITS: dict[str, tuple[str, float, float]] = {}


def _u(dim: str, factor: float, *names: str, offset: float = 0.0) -> None:
    for n in names:
        _UNITS[n] = (dim, factor, offset)


_u("pressure", 1.0, "Pa")
_u("pressure", 1e3, "kPa")
_u("pressure", 1e6, "MPa")
_u("pressure", 1e5, "bar")
_u("pressure", 1e2, "mbar", "hPa")
_u("pressure", PSI, "psi")
_u("length", 1.0, "m")
_u("length", 1e-2, "cm")
_u("length", 1e-3, "mm")
_u("length", 1e-6, "um")
_u("area", 1.0, "m^2", "m2")
_u("area", 1e-4, "cm^2", "cm2")
_u("area", 1e-6, "mm^2", "mm2")
_u("volume", 1.0, "m^3", "m3")
_u("volume", 1e-6, "cm^3", "cm3", "ml")
_u("volume", 1e-9, "mm^3", "mm3")
_u("volume", 1e-3, "l", "L", "dm^3", "dm3")
_u("mass", 1.0, "kg")
_u("mass", 1e-3, "g")
_u("time", 1.0, "s")
_u("time", 1e-3, "ms")
_u("time", 1e-6, "us")
_u("force", 1.0, "N")
_u("force", 1e3, "kN")
_u("damping", 1.0, "N*s/m", "Ns/m", "N/(m/s)")
_u("velocity", 1.0, "m/s")
_u("velocity", 1e-2, "cm/s")
_u("velocity", 1e-3, "mm/s")
_u("temperature", 1.0, "K")
_u("temperature", 1.0, "degC", "C", offset=273.15)
_u("gas_constant", 1.0, "J/(kg*K)", "J/kg/K", "J/(K*kg)")
_u("viscosity", 1.0, "Pa*s", "Pas")
_u("viscosity", 1e-3, "mPa*s")
# §14 sonic conductance: 1 dm^3/(s*bar) = 1e-3 m^3 / (s * 1e5 Pa) = 1e-8 m^3/(s*Pa)
_u("conductance", 1.0, "m^3/(s*Pa)", "m3/(s*Pa)", "m^3/s/Pa", "m3/s/Pa")
_u("conductance", 1e-8, "dm^3/(s*bar)", "dm3/(s*bar)", "dm^3/s/bar", "dm3/s/bar",
   "l/(s*bar)", "L/(s*bar)", "l/s/bar", "L/s/bar")
# §13 heat transfer coefficient
_u("heat_transfer", 1.0, "W/(m^2*K)", "W/(m2*K)", "W/m^2/K", "W/m2/K", "W/(K*m^2)")


def _normalise_unit(s: str) -> str:
    s = s.strip()
    for a, b in (("·", "*"), ("⋅", "*"), ("×", "*"), ("µ", "u"), ("μ", "u"),
                 ("²", "^2"), ("³", "^3"), ("°C", "degC"), ("℃", "degC"), (" ", "")):
        s = s.replace(a, b)
    return s


class ScenarioError(ValueError):
    pass


_NUM_RE = re.compile(r"^\s*([-+]?(?:\d+\.?\d*|\.\d+)(?:[eE][-+]?\d+)?)\s*(.*?)\s*$")


def parse_quantity(value, dim: str, where: str, exhaust_pressure: float | None = None) -> float:
    """Return the SI value of a TOML number or unit string of dimension `dim`."""
    if isinstance(value, bool):
        raise ScenarioError(f"{where}: expected a number or a string with a unit, got {value!r}")
    if isinstance(value, (int, float)):
        v = float(value)
    elif isinstance(value, str):
        m = _NUM_RE.match(value)
        if not m:
            raise ScenarioError(f"{where}: cannot parse {value!r} as a quantity")
        num = float(m.group(1))
        unit = _normalise_unit(m.group(2))
        gauge = False
        gm = re.match(r"^(.*)\((g|gauge)\)$", unit)
        if gm:
            unit = gm.group(1)
            gauge = True
        if unit == "":
            v = num
        else:
            if unit not in _UNITS:
                raise ScenarioError(f"{where}: unknown unit {m.group(2)!r} in {value!r}")
            udim, fac, off = _UNITS[unit]
            if udim != dim:
                raise ScenarioError(
                    f"{where}: unit {m.group(2)!r} is a {udim}, expected a {dim} (value {value!r})")
            v = num * fac + off
        if gauge:
            if dim != "pressure":
                raise ScenarioError(f"{where}: gauge marker only allowed on pressures ({value!r})")
            if exhaust_pressure is None:
                raise ScenarioError(f"{where}: gauge pressure not allowed here ({value!r})")
            v += exhaust_pressure
    else:
        raise ScenarioError(f"{where}: expected a number or a string with a unit, got {value!r}")
    if not math.isfinite(v):
        raise ScenarioError(f"{where}: value {value!r} is not finite")
    return v


# ---------------------------------------------------------------------------
# Parameters (MODEL.md §9)
# ---------------------------------------------------------------------------

# section -> key -> (dimension, default SI)
SCHEMA: dict[str, dict[str, tuple[str, float]]] = {
    "gas": {
        "gas_constant": ("gas_constant", 287.05),
        "heat_capacity_ratio": ("dimensionless", 1.4),
        "temperature": ("temperature", 293.15),
        "viscosity": ("viscosity", 1.81e-5),
    },
    "supply": {"pressure": ("pressure", 6e5)},
    "exhaust": {"pressure": ("pressure", 1e5)},
    "valve": {
        "max_area": ("area", 10e-6),
        "discharge_coefficient": ("dimensionless", 0.7),
        "laminar_ratio": ("dimensionless", 0.999),
        # §14 (used with flow_model = "iso6358"); None = resolved after parsing
        "sonic_conductance": ("conductance", None),
        "critical_pressure_ratio": ("dimensionless", 0.3),
        "subsonic_index": ("dimensionless", 0.5),
    },
    "cylinder": {
        "bore": ("length", 25e-3),
        "stroke": ("length", 0.3),
        "dead_volume_1": ("volume", 5e-6),
        "dead_volume_2": ("volume", 5e-6),
    },
    "load": {
        "mass": ("mass", 2.0),
        "viscous_friction": ("damping", 10.0),
        "coulomb_friction": ("force", 10.0),
        "coulomb_smoothing_velocity": ("velocity", 1e-3),
        "force": ("force", 0.0),
    },
    "leakage": {"gap": ("length", 10e-6), "seal_length": ("length", 5e-3)},
    "initial": {
        "position": ("length", 0.0),
        "velocity": ("velocity", 0.0),
        "p1": ("pressure", 1e5),
        "p2": ("pressure", 1e5),
        # §13 energy level; None = gas.temperature
        "T1": ("temperature", None),
        "T2": ("temperature", None),
    },
    "simulation": {"duration": ("time", 0.5), "output_interval": ("time", 1e-4)},
    # §13
    "thermodynamics": {
        "alpha_in": ("dimensionless", 1.4),
        "alpha_out": ("dimensionless", 1.0),
        "alpha_volume": ("dimensionless", 1.2),
        "heat_transfer_coefficient": ("heat_transfer", 20.0),
        "wall_temperature": ("temperature", None),   # None = gas.temperature
    },
}

# string-valued keys: allowed values (the first is the default)
STRING_KEYS = {("thermodynamics", "model"): ("isothermal", "polytropic", "energy"),
               ("valve", "flow_model"): ("orifice", "iso6358")}
LEVELS = STRING_KEYS[("thermodynamics", "model")]
FLOW_MODELS = STRING_KEYS[("valve", "flow_model")]

# §14 ISO 8778 reference atmosphere
RHO0 = 1.185      # kg/m^3
T0_ISO = 293.15   # K

FREE, LEFT, RIGHT = 0, 1, 2
MODE_NAMES = {FREE: "free", LEFT: "at_left_stop", RIGHT: "at_right_stop"}


@dataclass
class Command:
    index: int
    trigger: str          # "t" | "above" | "below"
    value: float          # time (s) or position (m)
    u: float | None = None
    port_1: str | None = None
    port_2: str | None = None

    def describe(self) -> str:
        trig = {"t": "t =", "above": "x >=", "below": "x <="}[self.trigger]
        act = f"u={self.u}" if self.u is not None else \
            ", ".join(f"{k}={v}" for k, v in (("port_1", self.port_1), ("port_2", self.port_2)) if v)
        return f"#{self.index} ({trig} {self.value:g}: {act})"


@dataclass
class Scenario:
    p: dict[str, float]          # flat "section.key" -> SI value
    commands: list[Command]
    name: str = ""
    description: str = ""
    warnings: list[str] = field(default_factory=list)
    level: str = "isothermal"       # §13 thermodynamics.model
    flow_model: str = "orifice"     # §14 valve.flow_model

    def __getitem__(self, k: str) -> float:
        return self.p[k]


def load_scenario(path: str, strict: bool = False) -> Scenario:
    with open(path, "rb") as f:
        data = tomllib.load(f)
    return scenario_from_dict(data, strict=strict)


def scenario_from_dict(data: dict, strict: bool = False) -> Scenario:
    warnings: list[str] = []

    def unknown(msg: str) -> None:
        if strict:
            raise ScenarioError(msg)
        warnings.append(msg)

    p: dict[str, float] = {}
    strings = {k: v[0] for k, v in STRING_KEYS.items()}
    for sec, keys in SCHEMA.items():
        for k, (_dim, dflt) in keys.items():
            p[f"{sec}.{k}"] = dflt
    name = str(data.get("name", ""))
    description = str(data.get("description", ""))

    # exhaust pressure first (needed for gauge pressures)
    raw_exh = data.get("exhaust", {}).get("pressure") if isinstance(data.get("exhaust"), dict) else None
    if raw_exh is not None:
        p["exhaust.pressure"] = parse_quantity(raw_exh, "pressure", "exhaust.pressure")

    for sec, body in data.items():
        if sec in ("name", "description"):
            continue
        if sec == "command":
            continue
        if not isinstance(body, dict):
            unknown(f"unknown top-level key {sec!r}")
            continue
        for k, val in body.items():
            if (sec, k) in STRING_KEYS:
                allowed = STRING_KEYS[(sec, k)]
                if not isinstance(val, str) or val not in allowed:
                    raise ScenarioError(
                        f"{sec}.{k} = {val!r}: must be one of "
                        + ", ".join(repr(a) for a in allowed))
                strings[(sec, k)] = val
                continue
            if sec not in SCHEMA or k not in SCHEMA[sec]:
                unknown(f"unknown key {sec}.{k} (ignored)")
                continue
            dim = SCHEMA[sec][k][0]
            where = f"{sec}.{k}"
            exh = p["exhaust.pressure"] if dim == "pressure" and where != "exhaust.pressure" else None
            p[where] = parse_quantity(val, dim, where, exhaust_pressure=exh)

    # minimal validation
    for k in ("load.mass", "cylinder.bore", "cylinder.stroke", "simulation.duration",
              "supply.pressure", "exhaust.pressure", "gas.temperature", "initial.p1",
              "initial.p2", "simulation.output_interval", "gas.gas_constant",
              "load.coulomb_smoothing_velocity", "gas.viscosity"):
        if not p[k] > 0:
            raise ScenarioError(f"{k} = {p[k]!r}: must be > 0")
    for k in ("cylinder.dead_volume_1", "cylinder.dead_volume_2", "leakage.gap", "valve.max_area",
              "load.viscous_friction", "load.coulomb_friction"):
        if p[k] < 0:
            raise ScenarioError(f"{k} = {p[k]!r}: must be >= 0")
    if p["leakage.gap"] > 0 and not p["leakage.seal_length"] > 0:
        raise ScenarioError("leakage.seal_length must be > 0 when leakage.gap > 0")
    if not (0 <= p["initial.position"] <= p["cylinder.stroke"]):
        raise ScenarioError(f"initial.position = {p['initial.position']!r}: must lie in [0, stroke]")
    if p["simulation.output_interval"] > p["simulation.duration"]:
        raise ScenarioError("simulation.output_interval must not exceed simulation.duration")
    if not p["gas.heat_capacity_ratio"] > 1:
        raise ScenarioError("gas.heat_capacity_ratio must be > 1")
    if not (0 < p["valve.laminar_ratio"] <= 1):
        raise ScenarioError("valve.laminar_ratio must be in (0, 1]")

    # §13 / §14 defaults that depend on other keys, and their validation
    level = strings[("thermodynamics", "model")]
    flow_model = strings[("valve", "flow_model")]
    for k in ("thermodynamics.wall_temperature", "initial.T1", "initial.T2"):
        if p[k] is None:
            p[k] = p["gas.temperature"]
        if not p[k] > 0:
            raise ScenarioError(f"{k} = {p[k]!r}: must be > 0 (K)")
    for k in ("thermodynamics.alpha_in", "thermodynamics.alpha_out",
              "thermodynamics.alpha_volume", "thermodynamics.heat_transfer_coefficient"):
        if p[k] < 0:
            raise ScenarioError(f"{k} = {p[k]!r}: must be >= 0")
    if p["valve.sonic_conductance"] is None:
        # not in MODEL.md §9/§14: this reference uses the conductance whose choked flow equals
        # the orifice law's choked flow at T = T0 (Cq*a_max*C1 = C*rho0*sqrt(T0)), and warns.
        g, R = p["gas.heat_capacity_ratio"], p["gas.gas_constant"]
        C1 = math.sqrt(g / R * (2.0 / (g + 1.0)) ** ((g + 1.0) / (g - 1.0)))
        p["valve.sonic_conductance"] = (p["valve.discharge_coefficient"] * p["valve.max_area"] * C1
                                        / (RHO0 * math.sqrt(T0_ISO)))
        if flow_model == "iso6358":
            warnings.append(
                f"valve.sonic_conductance not given: using the orifice-equivalent "
                f"{p['valve.sonic_conductance']:.6g} m^3/(s*Pa) "
                f"({p['valve.sonic_conductance'] / 1e-8:.6g} dm^3/(s*bar))")
    if p["valve.sonic_conductance"] < 0:
        raise ScenarioError(f"valve.sonic_conductance = {p['valve.sonic_conductance']!r}: must be >= 0")
    if not (0 <= p["valve.critical_pressure_ratio"] < 1):
        raise ScenarioError(f"valve.critical_pressure_ratio = {p['valve.critical_pressure_ratio']!r}: "
                            f"must be in [0, 1)")
    if not p["valve.subsonic_index"] > 0:
        raise ScenarioError(f"valve.subsonic_index = {p['valve.subsonic_index']!r}: must be > 0")
    if flow_model == "iso6358" and not p["valve.laminar_ratio"] > p["valve.critical_pressure_ratio"]:
        raise ScenarioError("valve.laminar_ratio must be > valve.critical_pressure_ratio with "
                            "flow_model = \"iso6358\"")

    cmds: list[Command] = []
    raw_cmds = data.get("command", [])
    if not isinstance(raw_cmds, list):
        raise ScenarioError("command must be an array of tables ([[command]])")
    for i, c in enumerate(raw_cmds):
        where = f"command[{i}]"
        trig = [k for k in ("t", "when_position_above", "when_position_below") if k in c]
        if len(trig) != 1:
            raise ScenarioError(f"{where}: needs exactly one trigger (t, when_position_above, "
                                f"when_position_below), has {trig}")
        tk = trig[0]
        if tk == "t":
            val = parse_quantity(c["t"], "time", f"{where}.t")
            if val < 0:
                raise ScenarioError(f"{where}.t = {val}: must be >= 0")
            kind = "t"
        else:
            val = parse_quantity(c[tk], "length", f"{where}.{tk}")
            kind = "above" if tk == "when_position_above" else "below"
        cmd = Command(i, kind, val)
        if "u" in c:
            if "port_1" in c or "port_2" in c:
                raise ScenarioError(f"{where}: either u or port_1/port_2, not both")
            u = parse_quantity(c["u"], "dimensionless", f"{where}.u")
            if not -1 <= u <= 1:
                raise ScenarioError(f"{where}.u = {u}: must be in [-1, 1]")
            cmd.u = u
        else:
            for pk in ("port_1", "port_2"):
                if pk in c:
                    if c[pk] not in ("supply", "exhaust", "closed"):
                        raise ScenarioError(f"{where}.{pk} = {c[pk]!r}: must be supply, exhaust or closed")
                    setattr(cmd, pk, c[pk])
            if cmd.port_1 is None and cmd.port_2 is None:
                raise ScenarioError(f"{where}: needs u or port_1/port_2")
        for k in c:
            if k not in ("t", "when_position_above", "when_position_below", "u", "port_1", "port_2"):
                unknown(f"{where}: unknown key {k!r} (ignored)")
        cmds.append(cmd)

    return Scenario(p, cmds, name, description, warnings, level, flow_model)


# ---------------------------------------------------------------------------
# Model equations
# ---------------------------------------------------------------------------

class Model:
    def __init__(self, sc: Scenario):
        p = sc.p
        self.R = R = p["gas.gas_constant"]
        self.gamma = g = p["gas.heat_capacity_ratio"]
        self.T = T = p["gas.temperature"]
        self.mu = p["gas.viscosity"]
        self.ps = p["supply.pressure"]
        self.pa = p["exhaust.pressure"]
        self.a_max = p["valve.max_area"]
        self.Cq = p["valve.discharge_coefficient"]
        self.r_lam = p["valve.laminar_ratio"]
        self.D = D = p["cylinder.bore"]
        self.L = p["cylinder.stroke"]
        self.V01 = p["cylinder.dead_volume_1"]
        self.V02 = p["cylinder.dead_volume_2"]
        self.M = p["load.mass"]
        self.cv = p["load.viscous_friction"]
        self.FC = p["load.coulomb_friction"]
        self.vs = p["load.coulomb_smoothing_velocity"]
        self.Fload = p["load.force"]
        h = p["leakage.gap"]
        ls = p["leakage.seal_length"]
        self.A = math.pi * D * D / 4.0
        self.C1 = math.sqrt(g / R * (2.0 / (g + 1.0)) ** ((g + 1.0) / (g - 1.0)))
        self.C2 = math.sqrt(2.0 * g / (R * (g - 1.0)))
        self.b = (2.0 / (g + 1.0)) ** (g / (g - 1.0))
        self.e1 = 2.0 / g
        self.e2 = (g + 1.0) / g
        self.Cm_lam = self._cm_nolam(self.r_lam)
        self.kG = (h ** 3 * math.pi * D / (24.0 * self.mu * R * T * ls)) if h > 0 else 0.0
        self.sqrtT = math.sqrt(T)
        self.RT = R * T
        # ---- §13 / §14 (unused by the isothermal orifice level, whose code path is unchanged)
        self.level = sc.level
        self.flow_model = sc.flow_model
        self.iso = sc.flow_model == "iso6358"
        self.nstate = 6 if sc.level == "energy" else 4
        self.alpha_in = p["thermodynamics.alpha_in"]
        self.alpha_out = p["thermodynamics.alpha_out"]
        self.alpha_v = p["thermodynamics.alpha_volume"]
        self.hw = p["thermodynamics.heat_transfer_coefficient"]
        self.Tw = p["thermodynamics.wall_temperature"]
        self.T10 = p["initial.T1"]
        self.T20 = p["initial.T2"]
        self.Csonic = p["valve.sonic_conductance"]
        self.b_iso = p["valve.critical_pressure_ratio"]
        self.m_iso = p["valve.subsonic_index"]
        self.phi_lam = self._phi_nolam(self.r_lam)
        # leakage coefficient without the temperature: G = kG0 (p1^2 - p2^2) / T_up
        self.kG0 = (h ** 3 * math.pi * D / (24.0 * self.mu * R * ls)) if h > 0 else 0.0
        self.piD = math.pi * D

    # --- §2 -----------------------------------------------------------------
    def _cm_nolam(self, r: float) -> float:
        if r <= self.b:
            return self.C1
        val = r ** self.e1 - r ** self.e2
        return self.C2 * math.sqrt(val) if val > 0 else 0.0

    def Cm(self, r: float) -> float:
        if r <= self.b:
            return self.C1
        if r <= self.r_lam:
            val = r ** self.e1 - r ** self.e2
            return self.C2 * math.sqrt(val) if val > 0 else 0.0
        return self.Cm_lam * (1.0 - r) / (1.0 - self.r_lam)

    def q(self, pu: float, pd: float, a: float) -> float:
        """Signed mass flow u -> d through geometric area a (kg/s)."""
        if a == 0.0:
            return 0.0
        if pu >= pd:
            if pu <= 0.0:
                return 0.0
            return self.Cq * a * pu * self.Cm(pd / pu) / self.sqrtT
        if pd <= 0.0:
            return 0.0
        return -self.Cq * a * pd * self.Cm(pu / pd) / self.sqrtT

    # --- §14 -----------------------------------------------------------------
    def _phi_nolam(self, r: float) -> float:
        b = self.b_iso
        if r <= b:
            return 1.0
        z = (r - b) / (1.0 - b)
        val = 1.0 - z * z
        return val ** self.m_iso if val > 0 else 0.0

    def phi(self, r: float) -> float:
        """ISO 6358 flow function phi(r), r = p_low/p_high."""
        b = self.b_iso
        if r <= b:
            return 1.0
        if r <= self.r_lam:
            z = (r - b) / (1.0 - b)
            val = 1.0 - z * z
            return val ** self.m_iso if val > 0 else 0.0
        return self.phi_lam * (1.0 - r) / (1.0 - self.r_lam)

    # --- §2 / §14 with upstream temperatures (polytropic / energy levels, ISO 6358) ---------
    def q_path(self, pu: float, pd: float, s: float, Tu: float, Td: float) -> float:
        """Signed mass flow u -> d through a valve path of opening fraction s (kg/s).

        Tu / Td are the temperatures of the u / d nodes; the upstream one of the actual flow
        direction is used (pu >= pd: Tu).  Orifice (§2): area a = a_max*s; ISO 6358 (§14):
        conductance s*C."""
        if s == 0.0:
            return 0.0
        if pu >= pd:
            if pu <= 0.0:
                return 0.0
            ph, r, Tup, sgn = pu, pd / pu, Tu, 1.0
        else:
            if pd <= 0.0:
                return 0.0
            ph, r, Tup, sgn = pd, pu / pd, Td, -1.0
        if self.iso:
            return sgn * s * self.Csonic * RHO0 * ph * math.sqrt(T0_ISO / Tup) * self.phi(r)
        return sgn * self.Cq * (self.a_max * s) * ph * self.Cm(r) / math.sqrt(Tup)

    def leak_T(self, p1: float, p2: float, T1: float, T2: float) -> float:
        """§5 leakage (1 -> 2 positive) with the upstream chamber's temperature in mu*R*T."""
        if self.kG0 == 0.0:
            return 0.0
        Tup = T1 if p1 >= p2 else T2
        return self.kG0 * (p1 * p1 - p2 * p2) / Tup

    def chamber_flows(self, p1: float, p2: float, T1: float, T2: float, fr: tuple):
        """Signed flows INTO each chamber with their upstream temperatures.

        Returns ([(mdot, T_up), ...] for chamber 1, [...] for chamber 2); the three flows of a
        chamber are: supply path, exhaust path, leakage.  Supply and exhaust nodes are at
        gas.temperature; an outflow carries the chamber's own temperature; incoming leakage the
        other chamber's.  At exactly zero flow the chamber's own temperature is reported (the
        product mdot*T_up is 0 either way).  In the isothermal/polytropic levels call with
        T1 = T2 = T."""
        T = self.T
        s_s1, s_e1, s_s2, s_e2 = fr
        ps, pa = self.ps, self.pa
        qs1 = self.q_path(ps, p1, s_s1, T, T1)      # supply -> 1
        qe1 = self.q_path(p1, pa, s_e1, T1, T)      # 1 -> exhaust
        qs2 = self.q_path(ps, p2, s_s2, T, T2)      # supply -> 2
        qe2 = self.q_path(p2, pa, s_e2, T2, T)      # 2 -> exhaust
        if self.level == "energy":
            G = self.leak_T(p1, p2, T1, T2)          # 1 -> 2
        else:
            G = self.leak(p1, p2)
        c1 = ((qs1, T if qs1 > 0.0 else T1),
              (-qe1, T if qe1 < 0.0 else T1),
              (-G, T2 if G < 0.0 else T1))
        c2 = ((qs2, T if qs2 > 0.0 else T2),
              (-qe2, T if qe2 < 0.0 else T2),
              (G, T1 if G > 0.0 else T2))
        return c1, c2

    def mdots_general(self, y, fr: tuple) -> tuple[float, float]:
        """Net mass flows into chamber 1 and 2 for any level / flow model (for tests)."""
        T1, T2 = (y[4], y[5]) if self.level == "energy" else (self.T, self.T)
        c1, c2 = self.chamber_flows(y[2], y[3], T1, T2, fr)
        return sum(f for f, _ in c1), sum(f for f, _ in c2)

    def wall_areas(self, x: float) -> tuple[float, float]:
        A = self.A
        return (2.0 * A + self.piD * (x + self.V01 / A),
                2.0 * A + self.piD * (self.L - x + self.V02 / A))

    def make_rhs_general(self, fr: tuple, mode: int):
        """RHS for the polytropic and energy levels and for the ISO 6358 valve (§13, §14)."""
        A, L, V01, V02, R, T, M = self.A, self.L, self.V01, self.V02, self.R, self.T, self.M
        RT, g, Fload = self.RT, self.gamma, self.Fload
        friction, flows = self.friction, self.chamber_flows
        free = mode == FREE
        level = self.level
        ai, ao, av = self.alpha_in, self.alpha_out, self.alpha_v
        hw, Tw = self.hw, self.Tw
        wall_areas = self.wall_areas

        def mech(x, v, p1, p2):
            if free:
                return v, ((p1 - p2) * A - friction(v) - Fload) / M, A * v
            return 0.0, 0.0, 0.0        # at a stop: v = 0, so dV/dt = 0

        if level == "energy":
            def rhs(t, y):
                x, v, p1, p2, T1, T2 = y[0], y[1], y[2], y[3], y[4], y[5]
                dx, dv, dV1 = mech(x, v, p1, p2)
                dV2 = -dV1
                V1 = V01 + A * x
                V2 = V02 + A * (L - x)
                c1, c2 = flows(p1, p2, T1, T2, fr)
                Aw1, Aw2 = wall_areas(x)
                out = [dx, dv]
                dT = []
                for c, p, V, dV, Ti, Aw in ((c1, p1, V1, dV1, T1, Aw1), (c2, p2, V2, dV2, T2, Aw2)):
                    H = sum(f * Tu for f, Tu in c)
                    S = sum(f for f, _ in c)
                    Q = hw * Aw * (Tw - Ti)
                    dp = (g * R / V) * H + (g - 1.0) * Q / V - g * p * dV / V
                    mi = p * V / (R * Ti)
                    out.append(dp)
                    dT.append(Ti * (dp / p + dV / V - S / mi))
                return out + dT
            return rhs

        if level == "polytropic":
            def rhs(t, y):
                x, v, p1, p2 = y[0], y[1], y[2], y[3]
                dx, dv, dV1 = mech(x, v, p1, p2)
                V1 = V01 + A * x
                V2 = V02 + A * (L - x)
                c1, c2 = flows(p1, p2, T, T, fr)
                out = [dx, dv]
                for c, p, V, dV in ((c1, p1, V1, dV1), (c2, p2, V2, -dV1)):
                    m_in = sum(f for f, _ in c if f > 0.0)
                    m_out = -sum(f for f, _ in c if f < 0.0)
                    out.append((RT / V) * (ai * m_in - ao * m_out) - av * p * dV / V)
                return out
            return rhs

        # isothermal level with the ISO 6358 valve
        def rhs(t, y):
            x, v, p1, p2 = y[0], y[1], y[2], y[3]
            dx, dv, dV1 = mech(x, v, p1, p2)
            V1 = V01 + A * x
            V2 = V02 + A * (L - x)
            c1, c2 = flows(p1, p2, T, T, fr)
            m1 = sum(f for f, _ in c1)
            m2 = sum(f for f, _ in c2)
            return [dx, dv, (RT * m1 - p1 * dV1) / V1, (RT * m2 + p2 * dV1) / V2]
        return rhs

    # --- §3 -----------------------------------------------------------------
    def fractions_for(self, cmd: Command, fr: tuple) -> tuple:
        """Opening fractions s in [0, 1] of the paths (s1, e1, s2, e2): |u| or 1 for a port."""
        s_s1, s_e1, s_s2, s_e2 = fr
        if cmd.u is not None:
            u = cmd.u
            pos = u if u > 0.0 else 0.0
            neg = -u if u < 0.0 else 0.0
            return (pos, neg, neg, pos)
        conn = {"supply": (1.0, 0.0), "exhaust": (0.0, 1.0), "closed": (0.0, 0.0)}
        if cmd.port_1 is not None:
            s_s1, s_e1 = conn[cmd.port_1]
        if cmd.port_2 is not None:
            s_s2, s_e2 = conn[cmd.port_2]
        return (s_s1, s_e1, s_s2, s_e2)

    # --- §4, §5 -------------------------------------------------------------
    def leak(self, p1: float, p2: float) -> float:
        return self.kG * (p1 * p1 - p2 * p2)

    def mdots(self, p1: float, p2: float, areas: tuple) -> tuple[float, float]:
        a_s1, a_e1, a_s2, a_e2 = areas
        G = self.leak(p1, p2)
        m1 = self.q(self.ps, p1, a_s1) - self.q(p1, self.pa, a_e1) - G
        m2 = self.q(self.ps, p2, a_s2) - self.q(p2, self.pa, a_e2) + G
        return m1, m2

    def friction(self, v: float) -> float:
        return self.cv * v + self.FC * math.tanh(v / self.vs)

    def make_rhs(self, areas: tuple, mode: int):
        A, L, V01, V02, RT, M = self.A, self.L, self.V01, self.V02, self.RT, self.M
        Fload = self.Fload
        mdots, friction = self.mdots, self.friction
        free = mode == FREE

        def rhs(t, y):
            x, v, p1, p2 = y[0], y[1], y[2], y[3]
            m1, m2 = mdots(p1, p2, areas)
            V1 = V01 + A * x
            V2 = V02 + A * (L - x)
            if free:
                dp1 = (RT * m1 - p1 * A * v) / V1
                dp2 = (RT * m2 + p2 * A * v) / V2
                dv = ((p1 - p2) * A - friction(v) - Fload) / M
                return [v, dv, dp1, dp2]
            return [0.0, 0.0, RT * m1 / V1, RT * m2 / V2]

        return rhs

    def fnet(self, y) -> float:
        return (y[2] - y[3]) * self.A - self.Fload


# ---------------------------------------------------------------------------
# Simulation with the §6 mode machine and §7 commands
# ---------------------------------------------------------------------------

@dataclass
class Segment:
    t0: float
    t1: float
    sol: object           # OdeSolution
    mode: int


@dataclass
class Result:
    model: Model
    segments: list[Segment]
    events: list[tuple[float, str]]
    t_end: float
    nfev: int = 0


def _event(fun, direction: float):
    fun.terminal = True
    fun.direction = direction
    return fun


def simulate(sc: Scenario, method: str = "LSODA", rtol: float = 1e-10,
             atol_scale: float | None = None, t_end: float | None = None,
             max_step: float = np.inf, atol_abs: float | None = None) -> Result:
    m = Model(sc)
    if atol_scale is None:
        atol_scale = rtol
    if atol_abs is not None:
        atol = atol_abs     # one absolute tolerance for every state, as solve_ivp's own atol
    elif m.nstate == 4:
        atol = atol_scale * np.array([m.L, 1.0, m.ps, m.ps])
    else:
        atol = atol_scale * np.array([m.L, 1.0, m.ps, m.ps, m.T, m.T])
    general = not (m.level == "isothermal" and m.flow_model == "orifice")
    dt = sc["simulation.output_interval"]
    n_out = int(round(sc["simulation.duration"] / dt))
    if t_end is None:
        t_end = max(sc["simulation.duration"], n_out * dt)

    cmds = sc.commands
    fired = [False] * len(cmds)
    events: list[tuple[float, str]] = []
    areas = (0.0, 0.0, 0.0, 0.0)   # closed before the first command
    fr = (0.0, 0.0, 0.0, 0.0)      # opening fractions of the four paths (§14 s)
    A, L, FC = m.A, m.L, m.FC
    # Root functions are offset by these tiny margins so that none starts exactly at zero:
    # with F_C = 0 a piston is released at F_net = 0 with no acceleration, and solve_ivp
    # counts a root function that starts at 0 as crossing at once (a re-impact at the stop
    # it has just left, or a release at the instant of impact), which stalled the event loop.
    # The offsets move impacts by 1e-12 L and releases by 1e-12 ps A: far below any tolerance.
    EPS_X = 1e-12 * L
    EPS_F = 1e-12 * m.ps * A

    y0 = [sc["initial.position"], sc["initial.velocity"], sc["initial.p1"], sc["initial.p2"]]
    if m.nstate == 6:
        y0 += [sc["initial.T1"], sc["initial.T2"]]
    y = np.array(y0, dtype=float)
    t = 0.0

    def enter_stop(which: int, y: np.ndarray, t: float, why: str) -> int:
        """Inelastic impact / placement at a stop, with the 'free at once' rule."""
        y[0] = 0.0 if which == LEFT else L
        y[1] = 0.0
        fn = m.fnet(y)
        if (which == LEFT and fn > FC) or (which == RIGHT and fn < -FC):
            events.append((t, f"{why}: reached {MODE_NAMES[which]}, F_net={fn:.6g} already points "
                              f"away by more than F_C -> free at once"))
            return FREE
        events.append((t, f"{why}: {MODE_NAMES[which]} (F_net={fn:.6g})"))
        return which

    # --- t = 0 mode rule
    fn0 = m.fnet(y)
    if y[0] <= 0 and y[1] <= 0 and fn0 <= FC:
        mode = LEFT
        y[0], y[1] = 0.0, 0.0
        events.append((0.0, f"t=0: at_left_stop (F_net={fn0:.6g})"))
    elif y[0] >= L and y[1] >= 0 and fn0 >= -FC:
        mode = RIGHT
        y[0], y[1] = L, 0.0
        events.append((0.0, f"t=0: at_right_stop (F_net={fn0:.6g})"))
    else:
        mode = FREE
        events.append((0.0, f"t=0: free (F_net={fn0:.6g})"))

    def fire_commands(t: float, y: np.ndarray, forced: set[int]):
        nonlocal areas, fr
        for c in cmds:
            if fired[c.index]:
                continue
            if c.index in forced:
                ok = True
            elif c.trigger == "t":
                ok = c.value <= t
            elif c.trigger == "above":
                ok = y[0] >= c.value
            else:
                ok = y[0] <= c.value
            if ok:
                fired[c.index] = True
                fr = m.fractions_for(c, fr)
                areas = tuple(m.a_max * s for s in fr)
                if m.iso:
                    events.append((t, f"command {c.describe()} fired; "
                                      f"fractions={tuple(f'{s:.3g}' for s in fr)}"))
                else:
                    events.append((t, f"command {c.describe()} fired; "
                                      f"areas={tuple(f'{a:.3g}' for a in areas)}"))

    segments: list[Segment] = []
    nfev = 0
    stall = 0
    fire_commands(t, y, set())

    while t < t_end:
        # a free piston at a stop, moving outward (e.g. x0 = 0 with v0 < 0 but large F_net):
        if mode == FREE and y[0] <= 0 and y[1] < 0:
            mode = enter_stop(LEFT, y, t, "impact")
        elif mode == FREE and y[0] >= L and y[1] > 0:
            mode = enter_stop(RIGHT, y, t, "impact")

        t_next = t_end
        for c in cmds:
            if not fired[c.index] and c.trigger == "t" and t < c.value < t_next:
                t_next = c.value

        evs = []
        kinds = []
        if mode == FREE:
            evs.append(_event(lambda tt, yy: yy[0] + EPS_X, -1.0)); kinds.append(("impact", LEFT))
            evs.append(_event(lambda tt, yy: yy[0] - L - EPS_X, +1.0)); kinds.append(("impact", RIGHT))
            for c in cmds:
                if fired[c.index] or c.trigger == "t":
                    continue
                X = c.value
                if c.trigger == "above":
                    evs.append(_event(lambda tt, yy, X=X: yy[0] - X, +1.0))
                else:
                    evs.append(_event(lambda tt, yy, X=X: yy[0] - X, -1.0))
                kinds.append(("command", c.index))
        elif mode == LEFT:
            evs.append(_event(lambda tt, yy: (yy[2] - yy[3]) * A - m.Fload - FC - EPS_F, +1.0))
            kinds.append(("release", LEFT))
        else:
            evs.append(_event(lambda tt, yy: (yy[2] - yy[3]) * A - m.Fload + FC + EPS_F, -1.0))
            kinds.append(("release", RIGHT))

        rhs = m.make_rhs_general(fr, mode) if general else m.make_rhs(areas, mode)
        sol = solve_ivp(rhs, (t, t_next), y, method=method, rtol=rtol,
                        atol=atol, dense_output=True, events=evs, max_step=max_step)
        nfev += sol.nfev
        if sol.status < 0:
            raise RuntimeError(f"integration failed at t={t}: {sol.message}")
        t_new = float(sol.t[-1])
        y_new = np.array(sol.y[:, -1], dtype=float)
        if t_new > t:
            segments.append(Segment(t, t_new, sol.sol, mode))
            stall = 0
        else:
            stall += 1
            if stall > 100:
                raise RuntimeError(f"event loop stalled at t={t}")
        t, y = t_new, y_new

        forced: set[int] = set()
        if sol.status == 1:
            for k, te in enumerate(sol.t_events):
                if len(te) == 0 or te[-1] != t_new:
                    continue
                kind, arg = kinds[k]
                if kind == "impact":
                    mode = enter_stop(arg, y, t, "impact")
                elif kind == "release":
                    mode = FREE
                    y[1] = 0.0
                    events.append((t, f"release from {MODE_NAMES[arg]} (F_net={m.fnet(y):.6g})"))
                else:
                    forced.add(arg)
        fire_commands(t, y, forced)

    return Result(m, segments, events, t_end, nfev)


def sample(res: Result, times: np.ndarray) -> np.ndarray:
    """States at `times` from the segments' dense output (right-continuous at events)."""
    segs = res.segments
    starts = np.array([s.t0 for s in segs])
    idx = np.clip(np.searchsorted(starts, times, side="right") - 1, 0, len(segs) - 1)
    m = res.model
    out = np.empty((len(times), m.nstate))
    for i in np.unique(idx):
        sel = idx == i
        s = segs[i]
        tt = np.clip(times[sel], s.t0, s.t1)
        ys = np.atleast_2d(s.sol(tt)).T
        if s.mode == LEFT:
            ys[:, 0], ys[:, 1] = 0.0, 0.0
        elif s.mode == RIGHT:
            ys[:, 0], ys[:, 1] = m.L, 0.0
        out[sel] = ys
    return out


def output_times(sc: Scenario) -> np.ndarray:
    dt = sc["simulation.output_interval"]
    n = int(round(sc["simulation.duration"] / dt))
    return np.arange(n + 1) * dt


def timing_options(method: str | None = None, rtol: float | None = None,
                   atol_scale: float | None = None, max_step: float = np.inf,
                   atol_abs: float | None = None) -> dict:
    """Keyword arguments of `run` for a timed run (`--time`, `speed_ratio.py`): the baseline
    solve_ivp(LSODA, rtol=1e-6) unless `method` or `rtol` say otherwise; atol is the scaled
    vector unless `atol_abs` is given."""
    return dict(method=method or "LSODA", rtol=rtol if rtol is not None else 1e-6,
                atol_scale=atol_scale, max_step=max_step, atol_abs=atol_abs)


def run(sc: Scenario, **kw) -> tuple[np.ndarray, Result]:
    """Simulate and return (table with columns t,x,v,p1,p2,force[,T1,T2], result)."""
    res = simulate(sc, **kw)
    tk = output_times(sc)
    Y = sample(res, tk)
    force = (Y[:, 2] - Y[:, 3]) * res.model.A
    cols = [tk, Y[:, :4], force]
    if Y.shape[1] > 4:
        cols.append(Y[:, 4:6])      # energy level: T1, T2 after the first six (§13)
    return np.column_stack(cols), res


def csv_header(table: np.ndarray) -> str:
    return "t,x,v,p1,p2,force" + (",T1,T2" if table.shape[1] == 8 else "")


def write_csv(path: str, table: np.ndarray) -> None:
    np.savetxt(path, table, delimiter=",", header=csv_header(table), comments="", fmt="%.15g")


def summary(table: np.ndarray, res: Result) -> str:
    lines = [f"{t:.9f}  {msg}" for t, msg in res.events]
    t, x, v, p1, p2, F = table.T[:6]
    iv = int(np.argmax(np.abs(v)))
    lines.append(f"max |v| = {abs(v[iv]):.6g} m/s at t = {t[iv]:.6g} s (v = {v[iv]:.6g})")
    lines.append(f"final: t = {t[-1]:.6g} x = {x[-1]:.6g} v = {v[-1]:.6g} p1 = {p1[-1]:.6g} "
                 f"p2 = {p2[-1]:.6g} force = {F[-1]:.6g}")
    if table.shape[1] == 8:
        T1, T2 = table[:, 6], table[:, 7]
        lines.append(f"T1: final {T1[-1]:.6g} K, min {T1.min():.6g}, max {T1.max():.6g}; "
                     f"T2: final {T2[-1]:.6g} K, min {T2.min():.6g}, max {T2.max():.6g}")
    lines.append(f"level = {res.model.level}, flow model = {res.model.flow_model}")
    lines.append(f"segments = {len(res.segments)}, nfev = {res.nfev}")
    return "\n".join(lines)


def main(argv=None) -> int:
    ap = argparse.ArgumentParser(
        description="Independent SciPy reference implementation of MODEL.md §1-14 "
                    "(isothermal / polytropic / energy levels; orifice / ISO 6358 valve).",
        epilog="--time N runs the simulation (integration + dense-output sampling, no file "
               "writing) N times and prints the median seconds per run. Unless --method/--rtol/"
               "--atol-scale are given, --time uses LSODA with rtol=1e-6 and atol = 1e-6 * "
               "(stroke, 1 m/s, supply pressure, supply pressure). Without --time the defaults "
               "are LSODA, rtol=1e-10, atol = 1e-10 * (stroke, 1 m/s, p_s, p_s). At the energy "
               "level the atol vector adds gas.temperature * SCALE for T1, T2.")
    ap.add_argument("scenario")
    ap.add_argument("--out", help="CSV output file (t,x,v,p1,p2,force[,T1,T2])")
    ap.add_argument("--method", default=None, help="solve_ivp method (default LSODA; also Radau, BDF)")
    ap.add_argument("--rtol", type=float, default=None, help="relative tolerance (default 1e-10; 1e-6 with --time)")
    ap.add_argument("--atol-scale", type=float, default=None,
                    help="atol = SCALE*(stroke, 1 m/s, ps, ps); default SCALE = rtol")
    ap.add_argument("--atol", type=float, default=None,
                    help="one absolute tolerance for every state in SI units instead of the scaled "
                         "vector (1e-6 is solve_ivp's own default)")
    ap.add_argument("--max-step", type=float, default=np.inf)
    ap.add_argument("--time", type=int, default=None, metavar="N", help="time N runs, print median s/run")
    ap.add_argument("--summary", action="store_true", help="print the event log and key numbers to stderr")
    ap.add_argument("--strict", action="store_true", help="unknown keys are errors (default: warnings)")
    a = ap.parse_args(argv)

    try:
        sc = load_scenario(a.scenario, strict=a.strict)
    except (ScenarioError, tomllib.TOMLDecodeError, OSError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    for w in sc.warnings:
        print(f"warning: {w}", file=sys.stderr)
    method = a.method or "LSODA"

    if a.time is not None:
        kw = timing_options(a.method, a.rtol, a.atol_scale, a.max_step, a.atol)
        rtol = kw["rtol"]
        ts = []
        for _ in range(max(1, a.time)):
            t0 = time.perf_counter()
            run(sc, **kw)
            ts.append(time.perf_counter() - t0)
        med = statistics.median(ts)
        print(f"{med:.6f}")
        print(f"# {sc.name or a.scenario}: median {med*1e3:.2f} ms/run over {len(ts)} runs "
              f"({method}, rtol={rtol:g}, "
              + (f"atol={a.atol:g})" if a.atol is not None
                 else f"atol scale={a.atol_scale if a.atol_scale is not None else rtol:g})"),
              file=sys.stderr)
        return 0

    rtol = a.rtol if a.rtol is not None else 1e-10
    table, res = run(sc, method=method, rtol=rtol, atol_scale=a.atol_scale, max_step=a.max_step,
                     atol_abs=a.atol)
    if a.out:
        write_csv(a.out, table)
    if a.summary or not a.out:
        print(summary(table, res), file=sys.stderr)
    return 0


if __name__ == "__main__":
    sys.exit(main())
