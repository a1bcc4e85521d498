#!/usr/bin/env python3
"""Self-tests of the reference implementation (MODEL.md §12 facts, the §6/§7 machinery,
the §13 thermodynamic levels and the §14 ISO 6358 valve).

Run with `python3 -m pytest tools/reference` or `python3 tools/reference/test_ref.py`.
"""
import math
import os
import subprocess
import sys
import tempfile

import numpy as np

HERE = os.path.dirname(os.path.abspath(__file__))
sys.path.insert(0, HERE)

import pneusim_ref as pr  # noqa: E402
from pneusim_ref import FREE, LEFT, RIGHT  # noqa: E402


def scen(d):
    return pr.scenario_from_dict(d, strict=True)


def model(d=None):
    return pr.Model(scen(d or {}))


def states(d, **kw):
    table, res = pr.run(scen(d), **kw)
    return table, res


def events_text(res):
    return [(t, msg) for t, msg in res.events]


# --------------------------------------------------------------------------- §2
def test_constants():
    # Values from the §2 formulas with gamma = 1.4, R = 287.05.  NB: MODEL.md §12 quotes
    # C1 = 0.040418..., C2 = 0.156174..., which are the formulas evaluated with R = 287.0;
    # with R = 287.05 they are 0.0404149 and 0.1561602 (b does not depend on R).
    m = model()
    assert abs(m.C1 - 0.0404149) < 5e-8, m.C1
    assert abs(m.C2 - 0.1561602) < 5e-8, m.C2
    assert abs(m.b - 0.528282) < 5e-7, m.b
    m0 = model({"gas": {"gas_constant": 287.0}})
    assert abs(m0.C1 - 0.040418) < 5e-7 and abs(m0.C2 - 0.156174) < 5e-7
    # paper's rounded values 0.04042 / 0.1562 / 0.528
    assert abs(m.C1 - 0.04042) < 1e-5 and abs(m.C2 - 0.1562) < 1e-4


def test_cm_continuity():
    m = model()
    for r0 in (m.b, m.r_lam):
        lo, hi = m.Cm(r0 * (1 - 1e-12)), m.Cm(r0 * (1 + 1e-12))
        assert abs(lo - hi) < 1e-9 * m.C1, (r0, lo, hi)
    assert m.Cm(1.0) == 0.0
    # monotone non-increasing on [0, 1]
    r = np.linspace(0, 1, 20001)
    c = np.array([m.Cm(x) for x in r])
    assert np.all(np.diff(c) <= 1e-15)


def test_q_properties():
    m = model()
    a = 1e-5
    for p in (1e5, 3.3e5, 6e5):
        assert m.q(p, p, a) == 0.0
    rng = np.random.default_rng(1)
    for _ in range(200):
        pu, pd = rng.uniform(0.5e5, 8e5, 2)
        assert abs(m.q(pu, pd, a) + m.q(pd, pu, a)) <= 1e-15 * abs(m.q(pu, pd, a)) + 1e-20
    # monotone in p_u - p_d at fixed p_d, and at fixed p_u
    pu = np.linspace(0.5e5, 8e5, 4001)
    # (non-strictly: q is constant where the flow is choked)
    qs = np.array([m.q(x, 3e5, a) for x in pu])
    assert np.all(np.diff(qs) >= 0) and qs[-1] > 0 > qs[0]
    qs = np.array([m.q(3e5, x, a) for x in pu])
    assert np.all(np.diff(qs) <= 0)
    # strictly monotone in the unchoked range
    pu = np.linspace(2e5, 5e5, 2001)
    assert np.all(np.diff([m.q(x, 3e5, a) for x in pu]) > 0)
    # choked value
    assert abs(m.q(6e5, 1e5, a) - 0.7 * a * 6e5 * m.C1 / math.sqrt(293.15)) < 1e-15


# --------------------------------------------------------------------------- §12 chamber facts
def test_closed_valve_no_leak_no_motion():
    tab, res = states({"leakage": {"gap": 0}, "initial": {"position": 0.15, "p1": 3e5, "p2": 3e5}})
    assert np.all(tab[:, 3] == 3e5) and np.all(tab[:, 4] == 3e5)
    assert np.allclose(tab[:, 1], 0.15, rtol=0, atol=1e-15) and np.all(np.abs(tab[:, 2]) < 1e-15)


def test_closed_valve_leak_held_mass_conserved():
    d = {"initial": {"position": 0, "p1": "1 bar", "p2": "4 bar"}, "simulation": {"duration": "2 s"}}
    tab, res = states(d)
    m = res.model
    assert res.segments and all(s.mode == LEFT for s in res.segments)
    x = tab[:, 1]
    V1 = m.V01 + m.A * x
    V2 = m.V02 + m.A * (m.L - x)
    mass = (tab[:, 3] * V1 + tab[:, 4] * V2) / m.RT
    assert np.max(np.abs(mass - mass[0])) < 1e-9 * mass[0]
    dp = tab[:, 4] - tab[:, 3]
    assert np.all(np.diff(dp) <= 1e-6) and dp[-1] < 0.5 * dp[0]


def test_closed_chambers_moving_isothermal():
    d = {"leakage": {"gap": 0}, "load": {"coulomb_friction": 0},
         "initial": {"position": 0.15, "velocity": 1.0, "p1": 3e5, "p2": 3e5}}
    tab, res = states(d)
    m = res.model
    assert all(s.mode == FREE for s in res.segments)
    x = tab[:, 1]
    assert np.ptp(x) > 0.01
    pv1 = tab[:, 3] * (m.V01 + m.A * x)
    pv2 = tab[:, 4] * (m.V02 + m.A * (m.L - x))
    assert np.max(np.abs(pv1 / pv1[0] - 1)) < 1e-8
    assert np.max(np.abs(pv2 / pv2[0] - 1)) < 1e-8


def test_mass_balance():
    d = {"simulation": {"duration": "0.25 s", "output_interval": "0.002 ms"},
         "initial": {"p1": "1 bar", "p2": "6 bar"}, "command": [{"t": 0, "u": 1.0}]}
    tab, res = states(d)
    m = res.model
    areas = (m.a_max, 0.0, 0.0, m.a_max)
    t, x, p1, p2 = tab[:, 0], tab[:, 1], tab[:, 3], tab[:, 4]
    md = np.array([m.mdots(a, b, areas) for a, b in zip(p1, p2)])
    from scipy.integrate import cumulative_trapezoid
    for i, (p, V) in enumerate(((p1, m.V01 + m.A * x), (p2, m.V02 + m.A * (m.L - x)))):
        mass = p * V / m.RT
        integ = cumulative_trapezoid(md[:, i], t, initial=0.0)
        err = np.max(np.abs(mass - mass[0] - integ))
        assert err < 1e-6 * np.ptp(mass), (i, err, np.ptp(mass))
    # the run includes a release and an impact
    kinds = " ".join(msg for _, msg in res.events)
    assert "release" in kinds and "impact" in kinds


def test_small_oscillation_frequency():
    d = {"leakage": {"gap": 0}, "load": {"coulomb_friction": 0, "viscous_friction": 0},
         "initial": {"position": 0.15, "velocity": 1e-4, "p1": 3e5, "p2": 3e5},
         "simulation": {"duration": "1.1 s", "output_interval": "0.01 ms"}}
    tab, res = states(d)
    m = res.model
    V1 = m.V01 + m.A * 0.15
    V2 = m.V02 + m.A * 0.15
    omega = math.sqrt(m.A ** 2 * (3e5 / V1 + 3e5 / V2) / m.M)
    t, v = tab[:, 0], tab[:, 2]
    # downward zero crossings of v (maxima of x), linear interpolation
    k = np.nonzero((v[:-1] > 0) & (v[1:] <= 0))[0]
    tc = t[k] - v[k] * (t[k + 1] - t[k]) / (v[k + 1] - v[k])
    period = (tc[-1] - tc[0]) / (len(tc) - 1)
    assert len(tc) >= 5, len(tc)
    assert abs(2 * math.pi / period / omega - 1) < 1e-4, (2 * math.pi / period, omega)


def test_held_at_stop_pressures_to_supply_and_exhaust():
    d = {"leakage": {"gap": 0}, "load": {"force": "300 N"}, "simulation": {"duration": "1 s"},
         "command": [{"t": 0, "u": 1}]}
    tab, res = states(d)
    assert all(s.mode == LEFT for s in res.segments)
    assert abs(tab[-1, 3] - 6e5) < 1.0 and abs(tab[-1, 4] - 1e5) < 1.0
    # the same at the right stop with port commands
    d = {"leakage": {"gap": 0}, "load": {"force": "-300 N"}, "simulation": {"duration": "1 s"},
         "initial": {"position": "300 mm"},
         "command": [{"t": 0, "port_1": "exhaust", "port_2": "supply"}]}
    tab, res = states(d)
    assert all(s.mode == RIGHT for s in res.segments)
    assert abs(tab[-1, 3] - 1e5) < 1.0 and abs(tab[-1, 4] - 6e5) < 1.0


# --------------------------------------------------------------------------- presets
def preset(name):
    return pr.load_scenario(os.path.join(HERE, "scenarios", "paper", name + ".toml"), strict=True)


def test_fig3_physics():
    sc = preset("fig3_end_to_end")
    tab, res = pr.run(sc)
    m = res.model
    t, x, v, p1, p2, F = tab.T
    modes = [s.mode for s in res.segments]
    assert modes == [LEFT, FREE, RIGHT], modes
    t_rel = res.segments[1].t0
    t_hit = res.segments[2].t0
    # released exactly when F_net reaches F_C
    y_rel = res.segments[1].sol(t_rel)
    assert abs(m.fnet(y_rel) - m.FC) < 1e-6
    assert np.all(x[t < t_rel] == 0) and np.all(x[t >= t_hit] == m.L)
    moving = (t > t_rel) & (t < t_hit)
    assert np.all(np.diff(x[moving]) >= 0) and np.all(v[moving] >= 0)
    assert np.all((x >= 0) & (x <= m.L))
    assert 0 < t_rel < 0.02 and 0.05 < t_hit < 0.3
    # final pressures near supply / exhaust (leakage keeps them a few hundred Pa off)
    assert abs(p1[-1] - 6e5) < 1e3 and abs(p2[-1] - 1e5) < 1e3
    assert np.allclose(F, (p1 - p2) * m.A, rtol=1e-12, atol=1e-9)


def test_fig8_trigger_and_settling():
    sc = preset("fig8_stop_mid")
    tab, res = pr.run(sc)
    fired = [(t, msg) for t, msg in res.events if "command #1" in msg]
    assert len(fired) == 1
    tf = fired[0][0]
    y = None
    for s in res.segments:
        if s.t0 <= tf <= s.t1:
            y = s.sol(tf)
    assert abs(y[0] - 0.05) < 1e-9
    t, x, v, p1, p2, F = tab.T
    assert abs(p1[-1] - 6e5) < 10 and abs(p2[-1] - 6e5) < 10 and abs(v[-1]) < 1e-3
    assert 0.05 < x[-1] < 0.3


def test_lsoda_radau_agree():
    sc = preset("fig5_start_0p1")
    a, _ = pr.run(sc, method="LSODA", rtol=1e-10)
    b, _ = pr.run(sc, method="Radau", rtol=1e-10)
    for j in range(1, 6):
        rng = np.ptp(a[:, j])
        assert np.max(np.abs(a[:, j] - b[:, j])) < 1e-6 * rng, j


# --------------------------------------------------------------------------- §6 / §7 machinery
def test_t0_mode_rules_and_free_at_once():
    # at left stop, F_net <= F_C -> left stop
    _, r = states({"initial": {"p1": 1e5, "p2": 1e5}, "simulation": {"duration": "1 ms"}})
    assert r.segments[0].mode == LEFT
    # x = 0 with F_net > F_C -> free at t = 0, moves right
    tab, r = states({"initial": {"p1": 3e5, "p2": 1e5}, "simulation": {"duration": "5 ms"}})
    assert r.segments[0].mode == FREE and tab[-1, 1] > 0
    # x = 0, moving left, F_net > F_C: impact at once, then free at once with v = 0
    tab, r = states({"initial": {"p1": 3e5, "p2": 1e5, "velocity": -0.5}, "simulation": {"duration": "5 ms"}})
    assert abs(tab[0, 2]) == 0 and tab[-1, 1] > 0
    assert any("free at once" in msg for _, msg in r.events)
    # x = L, v >= 0, F_net >= -F_C -> right stop
    _, r = states({"initial": {"position": 0.3, "p1": 2e5, "p2": 1e5}, "simulation": {"duration": "1 ms"}})
    assert r.segments[0].mode == RIGHT
    # x = L moving right with F_net < -F_C -> free at once, moves left
    tab, r = states({"initial": {"position": 0.3, "velocity": 0.2, "p1": 1e5, "p2": 3e5},
                     "simulation": {"duration": "5 ms"}})
    assert tab[0, 2] == 0 and tab[-1, 1] < 0.3


def test_impact_inelastic_and_release_threshold():
    sc = pr.load_scenario(os.path.join(HERE, "scenarios", "retract_full_from_right.toml"), strict=True)
    tab, res = pr.run(sc)
    m = res.model
    assert [s.mode for s in res.segments] == [RIGHT, FREE, LEFT]
    t_rel = res.segments[1].t0
    assert abs(m.fnet(res.segments[1].sol(t_rel)) + m.FC) < 1e-6
    t = tab[:, 0]
    t_hit = res.segments[2].t0
    assert np.all(tab[t >= t_hit, 1] == 0) and np.all(tab[t >= t_hit, 2] == 0)


def test_trigger_true_at_t0_and_file_order():
    d = {"initial": {"position": 0.1, "p1": 2e5, "p2": 2e5}, "simulation": {"duration": "2 ms"},
         "command": [{"when_position_above": 0.05, "u": 1.0},
                     {"t": 0, "port_2": "closed"},
                     {"when_position_below": 0.2, "port_1": "exhaust"}]}
    _, res = states(d)
    fired = [(t, msg) for t, msg in res.events if "fired" in msg]
    assert [t for t, _ in fired] == [0.0, 0.0, 0.0]
    assert [msg.split()[1] for _, msg in fired] == ["#0", "#1", "#2"]
    # final areas: s1 = 0, e1 = a_max (port_1 exhaust), s2 = e2 = 0 (port_2 closed)
    assert "areas=('0', '1e-05', '0', '0')" in fired[-1][1]


def test_each_command_fires_once():
    sc = pr.load_scenario(os.path.join(HERE, "scenarios", "trigger_below_retract.toml"), strict=True)
    _, res = pr.run(sc)
    fired = [msg for _, msg in res.events if "fired" in msg]
    assert len(fired) == 3 and len(set(fired)) == 3


# --------------------------------------------------------------------------- parsing / CLI
def test_units():
    q = pr.parse_quantity
    assert q("6 bar", "pressure", "k") == 6e5
    assert abs(q("87 psi", "pressure", "k") - 87 * 6894.757293168361) < 1e-9
    assert q("5 bar(g)", "pressure", "k", exhaust_pressure=1e5) == 6e5
    assert q("25 mm", "length", "k") == 0.025
    assert abs(q("10 µm", "length", "k") - 1e-5) < 1e-20
    assert abs(q("5 cm^3", "volume", "k") - 5e-6) < 1e-20
    assert abs(q("5 cm³", "volume", "k") - 5e-6) < 1e-20
    assert abs(q("10 mm^2", "area", "k") - 1e-5) < 1e-20
    assert q("1 mm/s", "velocity", "k") == 1e-3
    assert q("10 N*s/m", "damping", "k") == 10 and q("10 N·s/m", "damping", "k") == 10
    assert abs(q("20 degC", "temperature", "k") - 293.15) < 1e-12
    assert abs(q("20 °C", "temperature", "k") - 293.15) < 1e-12
    assert q("1 l", "volume", "k") == 1e-3
    assert q("250 ms", "time", "k") == 0.25
    for bad in ("6 mm", "x bar", "6 furlong"):
        try:
            q(bad, "pressure", "supply.pressure")
        except pr.ScenarioError:
            pass
        else:
            raise AssertionError(bad)


def test_validation_errors():
    for d in ({"load": {"mass": 0}}, {"initial": {"position": 0.5}},
              {"command": [{"u": 1}]}, {"command": [{"t": 0, "when_position_above": 0.1, "u": 1}]},
              {"command": [{"t": 0, "u": 1.5}]}, {"simulation": {"output_interval": 1.0}},
              {"cylinder": {"bore": "25 bar"}}, {"cylinder": {"colour": 1}}):
        try:
            scen(d)
        except pr.ScenarioError:
            pass
        else:
            raise AssertionError(d)


def test_cli_csv():
    with tempfile.TemporaryDirectory() as td:
        out = os.path.join(td, "o.csv")
        subprocess.run([sys.executable, os.path.join(HERE, "pneusim_ref.py"),
                        os.path.join(HERE, "scenarios", "paper", "fig4_start_0p2.toml"),
                        "--out", out, "--rtol", "1e-8"], check=True)
        with open(out) as f:
            assert f.readline().strip() == "t,x,v,p1,p2,force"
        data = np.loadtxt(out, delimiter=",", skiprows=1)
        assert data.shape == (5001, 6)
        assert np.allclose(data[:, 0], np.arange(5001) * 1e-4, rtol=0, atol=1e-15)
        r = subprocess.run([sys.executable, os.path.join(HERE, "compare.py"), out, out])
        assert r.returncode == 0


# --------------------------------------------------------------------------- §13 / §14
def level_scen(name):
    return pr.load_scenario(os.path.join(HERE, "scenarios", "levels", name + ".toml"), strict=True)


def _closed_energy(**init):
    """Energy level, closed valve, no leakage / friction / heat transfer, free piston."""
    d = {"thermodynamics": {"model": "energy", "heat_transfer_coefficient": 0},
         "leakage": {"gap": 0}, "load": {"coulomb_friction": 0, "viscous_friction": 0},
         "initial": {"position": 0.15, "velocity": 1.0, "p1": 3e5, "p2": 3e5},
         "simulation": {"duration": "0.2 s", "output_interval": "0.05 ms"}}
    d["initial"].update(init)
    return d


def test_polytropic_alpha1_equals_isothermal():
    iso, _ = pr.run(preset("fig3_end_to_end"))
    pol, res = pr.run(level_scen("polytropic_alpha1_fig3"))
    assert res.model.level == "polytropic" and pol.shape == iso.shape
    for j in range(1, 6):
        rel = np.max(np.abs(pol[:, j] - iso[:, j])) / np.ptp(iso[:, j])
        assert rel < 1e-6, (j, rel)
    # and the default exponents do differ
    pold, _ = pr.run(level_scen("polytropic_fig3"))
    assert np.max(np.abs(pold[:, 4] - iso[:, 4])) > 1e3


def test_polytropic_rhs_classification():
    # chamber 1 fed from the supply and receiving leakage (p2 > p1): both are inflows (alpha_in);
    # chamber 2 exhausting and losing leakage: both are outflows (alpha_out).
    sc = scen({"thermodynamics": {"model": "polytropic", "alpha_in": 1.3, "alpha_out": 1.1,
                                  "alpha_volume": 1.2}})
    m = pr.Model(sc)
    fr = (1.0, 0.0, 0.0, 1.0)
    y = [0.1, 0.7, 2e5, 4e5]
    f = m.make_rhs_general(fr, FREE)(0.0, y)
    T = m.T
    qs1 = m.q_path(m.ps, 2e5, 1.0, T, T)
    qe2 = m.q_path(4e5, m.pa, 1.0, T, T)
    G = m.leak(2e5, 4e5)
    assert qs1 > 0 and qe2 > 0 and G < 0
    V1, V2 = m.V01 + m.A * 0.1, m.V02 + m.A * 0.2
    dp1 = m.RT / V1 * (1.3 * (qs1 - G)) - 1.2 * 2e5 * m.A * 0.7 / V1
    dp2 = m.RT / V2 * (-1.1 * (qe2 - G)) + 1.2 * 4e5 * m.A * 0.7 / V2
    assert abs(f[2] - dp1) < 1e-9 * abs(dp1) and abs(f[3] - dp2) < 1e-9 * abs(dp2), (f, dp1, dp2)
    # at a stop dV/dt = 0: only the flow terms remain
    f = m.make_rhs_general(fr, LEFT)(0.0, [0.0, 0.0, 2e5, 4e5])
    assert f[0] == 0 and f[1] == 0
    assert abs(f[2] - m.RT / m.V01 * 1.3 * (m.q_path(m.ps, 2e5, 1.0, T, T) - m.leak(2e5, 4e5))) < 1e-6


def test_energy_adiabatic_closed_invariants():
    tab, res = pr.run(level_scen("energy_adiabatic_closed_moving"))
    m = res.model
    assert tab.shape[1] == 8 and all(s.mode == FREE for s in res.segments)
    x, p1, p2, T1, T2 = tab[:, 1], tab[:, 3], tab[:, 4], tab[:, 6], tab[:, 7]
    assert np.ptp(x) > 0.02 and np.ptp(T1) > 10
    g = m.gamma
    V1, V2 = m.V01 + m.A * x, m.V02 + m.A * (m.L - x)
    for inv in (p1 * V1 ** g, p2 * V2 ** g, T1 * V1 ** (g - 1), T2 * V2 ** (g - 1)):
        assert np.max(np.abs(inv / inv[0] - 1)) < 1e-8, np.max(np.abs(inv / inv[0] - 1))


def test_energy_conservation_closed():
    # asymmetric start: different pressures and temperatures, no impact
    tab, res = states(_closed_energy(velocity=0.0, p1="4 bar", p2="2 bar", T1=320.0, T2=280.0))
    m = res.model
    assert all(s.mode == FREE for s in res.segments)
    x, v, p1, p2 = tab[:, 1], tab[:, 2], tab[:, 3], tab[:, 4]
    assert np.ptp(x) > 0.03
    V1, V2 = m.V01 + m.A * x, m.V02 + m.A * (m.L - x)
    E = (p1 * V1 + p2 * V2) / (m.gamma - 1) + 0.5 * m.M * v * v
    ke = 0.5 * m.M * np.max(v * v)
    assert ke > 0.1
    assert np.max(np.abs(E - E[0])) < 1e-8 * E[0], np.max(np.abs(E - E[0]))
    # masses stay constant too
    for p, V, T in ((p1, V1, tab[:, 6]), (p2, V2, tab[:, 7])):
        mass = p * V / (m.R * T)
        assert np.max(np.abs(mass / mass[0] - 1)) < 1e-8


def test_energy_huge_hw_close_to_isothermal():
    iso, _ = pr.run(preset("fig3_end_to_end"))
    en, res = pr.run(level_scen("energy_huge_hw_fig3"))
    en20, _ = pr.run(level_scen("energy_fig3"))
    assert res.model.hw == 1e5
    dev = {j: np.max(np.abs(en[:, j] - iso[:, j])) / np.ptp(iso[:, j]) for j in (1, 3, 4, 5)}
    dev20 = {j: np.max(np.abs(en20[:, j] - iso[:, j])) / np.ptp(iso[:, j]) for j in (1, 3, 4, 5)}
    assert dev[1] < 1e-3 and dev[3] < 3e-2 and dev[4] < 3e-2 and dev[5] < 3e-2, dev
    for j in dev:
        assert dev[j] < 0.2 * dev20[j], (j, dev[j], dev20[j])
    assert np.max(np.abs(en[:, 6:8] - 293.15)) < 10 < np.max(np.abs(en20[:, 6:8] - 293.15))
    # v away from the impact instants
    t = iso[:, 0]
    ok = np.abs(t - 0.1607) > 2e-3
    assert np.max(np.abs(en[ok, 2] - iso[ok, 2])) < 3e-2 * np.ptp(iso[:, 2])


def test_energy_mass_balance():
    sc = level_scen("energy_fig3")
    sc.p["simulation.duration"] = 0.25
    sc.p["simulation.output_interval"] = 2e-6
    tab, res = pr.run(sc)
    m = res.model
    fr = (1.0, 0.0, 0.0, 1.0)
    t, x = tab[:, 0], tab[:, 1]
    Y = np.column_stack([x, tab[:, 2], tab[:, 3], tab[:, 4], tab[:, 6], tab[:, 7]])
    md = np.array([m.mdots_general(y, fr) for y in Y])
    from scipy.integrate import cumulative_trapezoid
    V = (m.V01 + m.A * x, m.V02 + m.A * (m.L - x))
    for i in range(2):
        mass = tab[:, 3 + i] * V[i] / (m.R * tab[:, 6 + i])
        integ = cumulative_trapezoid(md[:, i], t, initial=0.0)
        err = np.max(np.abs(mass - mass[0] - integ))
        assert err < 1e-6 * np.ptp(mass), (i, err, np.ptp(mass))


def test_energy_held_wall_heat_and_leak_temperature():
    # held, closed, no leak: mass constant -> p/T constant, T -> T_w
    d = {"thermodynamics": {"model": "energy", "wall_temperature": "30 degC"}, "leakage": {"gap": 0},
         "initial": {"p1": "1 bar", "p2": "4 bar", "T1": 350.0, "T2": 260.0},
         "simulation": {"duration": "3 s", "output_interval": "1 ms"}}
    tab, res = states(d)
    assert all(s.mode == LEFT for s in res.segments)
    for j, T0 in ((3, 350.0), (4, 260.0)):
        r = tab[:, j] / tab[:, j + 3]
        assert np.max(np.abs(r / r[0] - 1)) < 1e-8
    assert abs(tab[-1, 6] - 303.15) < abs(350 - 303.15) * 0.2
    assert abs(tab[-1, 7] - 303.15) < abs(260 - 303.15) * 0.5
    # leakage: upstream chamber's temperature in mu*R*T, T_up of the incoming leak = other chamber
    m = res.model
    m2 = model({"thermodynamics": {"model": "energy"}})
    G = m2.leak_T(1e5, 4e5, 300.0, 350.0)
    assert abs(G - m2.kG0 * (1e10 - 16e10) / 350.0) < 1e-15 * abs(G)
    assert abs(m2.leak_T(4e5, 1e5, 350.0, 300.0) + G) < 1e-15 * abs(G)
    c1, c2 = m2.chamber_flows(1e5, 4e5, 300.0, 350.0, (0.0, 0.0, 0.0, 0.0))
    assert c1[2] == (-G, 350.0) and c2[2] == (G, 350.0)
    # orifice outflow uses sqrt of the chamber's temperature, inflow the supply's
    c1, c2 = m2.chamber_flows(1e5, 4e5, 300.0, 350.0, (1.0, 0.0, 0.0, 1.0))
    assert abs(c2[1][0] + m2.Cq * m2.a_max * 4e5 * m2.Cm(0.25) / math.sqrt(350.0)) < 1e-18
    assert c2[1][1] == 350.0 and c1[0][1] == m2.T
    assert abs(c1[0][0] - m2.Cq * m2.a_max * 6e5 * m2.Cm(1 / 6) / math.sqrt(m2.T)) < 1e-18
    # back-flow of a hot chamber into the supply carries the chamber's temperature
    c1, _ = m2.chamber_flows(7e5, 1e5, 400.0, 300.0, (1.0, 0.0, 0.0, 0.0))
    assert c1[0][0] < 0 and c1[0][1] == 400.0
    assert abs(c1[0][0] + m2.Cq * m2.a_max * 7e5 * m2.Cm(6 / 7) / math.sqrt(400.0)) < 1e-18


def test_iso6358_phi_continuity_and_flow():
    for b, mm, rl in ((0.3, 0.5, 0.999), (0.2, 0.7, 0.99), (0.528, 0.5, 0.995)):
        m = model({"valve": {"flow_model": "iso6358", "sonic_conductance": 1e-8,
                             "critical_pressure_ratio": b, "subsonic_index": mm, "laminar_ratio": rl}})
        for r0 in (m.b_iso, m.r_lam):
            lo, hi = m.phi(r0 * (1 - 1e-12)), m.phi(r0 * (1 + 1e-12))
            assert abs(lo - hi) < 1e-8, (b, r0, lo, hi)
        assert m.phi(0.0) == 1.0 and m.phi(b) == 1.0 and m.phi(1.0) == 0.0
        r = np.linspace(0, 1, 20001)
        ph = np.array([m.phi(x) for x in r])
        assert np.all(np.diff(ph) <= 1e-15) and np.all(ph >= 0)
    # flow: s*C*rho0*p_high*sqrt(T0/T_up)*phi, antisymmetric, zero at equal pressures
    m = model({"valve": {"flow_model": "iso6358", "sonic_conductance": "1.38 dm^3/(s*bar)"}})
    assert abs(m.Csonic - 1.38e-8) < 1e-22
    q = m.q_path(6e5, 1e5, 0.4, 293.15, 293.15)
    assert abs(q - 0.4 * 1.38e-8 * 1.185 * 6e5) < 1e-15 * q
    q = m.q_path(6e5, 1e5, 1.0, 350.0, 293.15)
    assert abs(q - 1.38e-8 * 1.185 * 6e5 * math.sqrt(293.15 / 350.0)) < 1e-15 * q
    assert m.q_path(3e5, 3e5, 1.0, 300, 300) == 0.0
    assert m.q_path(2e5, 5e5, 1.0, 300, 330) == -m.q_path(5e5, 2e5, 1.0, 330, 300)
    # orifice-equivalent C gives the same choked flow as the default orifice
    m0 = model()
    C = m0.Cq * m0.a_max * m0.C1 / (pr.RHO0 * math.sqrt(pr.T0_ISO))
    mi = model({"valve": {"flow_model": "iso6358", "sonic_conductance": C}})
    assert abs(mi.q_path(6e5, 1e5, 1.0, 293.15, 293.15) - m0.q(6e5, 1e5, m0.a_max)) < 1e-15
    # missing conductance -> that equivalent, with a warning
    sc = scen({"valve": {"flow_model": "iso6358"}})
    assert abs(sc["valve.sonic_conductance"] - C) < 1e-22 and sc.warnings


def test_iso6358_runs():
    tab, res = pr.run(level_scen("iso6358_fig3"))
    assert [s.mode for s in res.segments] == [LEFT, FREE, RIGHT]
    assert abs(tab[-1, 3] - 6e5) < 1e3 and abs(tab[-1, 4] - 1e5) < 1e3
    tp, resp = pr.run(level_scen("iso6358_partial_u0p4"))
    assert "fractions=('0.4', '0', '0', '0.4')" in " ".join(msg for _, msg in resp.events)
    # slower with 0.4*C: later impact
    assert resp.segments[-1].t0 > 1.5 * res.segments[-1].t0
    # polytropic / energy + iso6358 through the same general path; isothermal iso6358 agrees
    # with an iso6358 polytropic run with alpha = 1
    sc = level_scen("iso6358_fig3")
    sc.level = "polytropic"
    for k in ("alpha_in", "alpha_out", "alpha_volume"):
        sc.p["thermodynamics." + k] = 1.0
    tq, _ = pr.run(sc)
    for j in range(1, 6):
        assert np.max(np.abs(tq[:, j] - tab[:, j])) < 1e-6 * np.ptp(tab[:, j])


def test_levels_parsing_and_validation():
    assert abs(pr.parse_quantity("1.38 dm^3/(s*bar)", "conductance", "k") - 1.38e-8) < 1e-22
    assert abs(pr.parse_quantity("1.38 dm³/(s·bar)", "conductance", "k") - 1.38e-8) < 1e-22
    assert pr.parse_quantity("2e-8 m^3/(s*Pa)", "conductance", "k") == 2e-8
    assert pr.parse_quantity("20 W/(m^2*K)", "heat_transfer", "k") == 20.0
    sc = scen({"gas": {"temperature": "25 degC"}, "thermodynamics": {"model": "energy"}})
    assert sc.level == "energy" and sc["initial.T1"] == sc["initial.T2"] == 298.15
    assert sc["thermodynamics.wall_temperature"] == 298.15
    assert scen({})["thermodynamics.alpha_in"] == 1.4 and scen({}).level == "isothermal"
    for d in ({"thermodynamics": {"model": "adiabatic"}}, {"valve": {"flow_model": "iso"}},
              {"thermodynamics": {"heat_transfer_coefficient": -1}},
              {"initial": {"T1": "-300 degC"}}, {"valve": {"critical_pressure_ratio": 1.0}},
              {"valve": {"subsonic_index": 0}}, {"valve": {"sonic_conductance": "1 bar"}},
              {"thermodynamics": {"colour": 1}}):
        try:
            scen(d)
        except pr.ScenarioError:
            pass
        else:
            raise AssertionError(d)
    sc = pr.scenario_from_dict({"thermodynamics": {"model": "energy", "colour": 1}}, strict=False)
    assert sc.level == "energy" and any("colour" in w for w in sc.warnings)


def test_level_scenarios_all_run_and_energy_csv():
    d = os.path.join(HERE, "scenarios", "levels")
    names = sorted(f for f in os.listdir(d) if f.endswith(".toml"))
    assert len(names) >= 11
    for n in names:
        sc = pr.load_scenario(os.path.join(d, n), strict=True)
        assert sc.name == n[:-5] and sc.description
        tab, res = pr.run(sc, rtol=1e-7)
        assert tab.shape[1] == (8 if sc.level == "energy" else 6), n
        assert np.all(np.isfinite(tab)) and np.all(tab[:, 3:5] > 0)
        if sc.level == "energy":
            assert np.all(tab[:, 6:8] > 100), n
    with tempfile.TemporaryDirectory() as td:
        out = os.path.join(td, "o.csv")
        subprocess.run([sys.executable, os.path.join(HERE, "pneusim_ref.py"),
                        os.path.join(d, "energy_fig3.toml"), "--out", out, "--rtol", "1e-8"], check=True)
        with open(out) as f:
            assert f.readline().strip() == "t,x,v,p1,p2,force,T1,T2"
        data = np.loadtxt(out, delimiter=",", skiprows=1)
        assert data.shape == (5001, 8) and data[0, 6] == 293.15


def test_energy_lsoda_radau_agree():
    sc = level_scen("energy_partial_retract_u_neg0p5")
    a, _ = pr.run(sc, method="LSODA", rtol=1e-10)
    b, _ = pr.run(sc, method="Radau", rtol=1e-10)
    for j in range(1, 8):
        if j == 2:
            continue   # v jumps at the impact
        assert np.max(np.abs(a[:, j] - b[:, j])) < 1e-6 * np.ptp(a[:, j]), j


if __name__ == "__main__":
    names = [n for n in sorted(globals()) if n.startswith("test_")]
    failed = 0
    for n in names:
        try:
            globals()[n]()
            print(f"ok    {n}")
        except Exception as e:  # noqa: BLE001
            failed += 1
            print(f"FAIL  {n}: {type(e).__name__}: {e}")
    print(f"{len(names) - failed}/{len(names)} passed")
    sys.exit(1 if failed else 0)
