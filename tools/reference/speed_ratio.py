#!/usr/bin/env python3
"""How much faster pneusim runs the presets than SciPy's LSODA on the same equations.

    python3 tools/reference/speed_ratio.py [--pairs 100] [--atol 1e-6] [--pneusim target/release/pneusim]

For each preset of `scenarios/paper/`, takes `--pairs` interleaved pairs: one run of this
directory's reference implementation (`solve_ivp(LSODA, rtol=1e-6)`, integration and sampling
of the output grid, in this process) and one `pneusim bench --runs 20 --seconds 0 --warmup 0`
(the median of 20 whole runs). Interleaving matters on shared machines, where the speed of both
drifts by tens of per cent within minutes. Both run on one processor (this process's affinity,
which the `pneusim` processes inherit): a process that starts on a processor that was idle runs
its first 50 ms to a second or more about 1.5× slower than afterwards (the processor's clock
ramps up), and SciPy's loop keeps its own processor busy, so a `pneusim` process left to the
scheduler was often timed on the other, idle one. Prints, per preset, the median and 10th
percentile of both and the ratio of the medians.

Without `--atol` SciPy gets the scaled atol of `pneusim_ref.py --time` (1e-6 × the stroke,
1 m/s, p_s, p_s); with `--atol 1e-6`, solve_ivp's own default on every state in SI units.
"""

import argparse
import os
import statistics
import subprocess
import sys
import time
from pathlib import Path

HERE = Path(__file__).resolve().parent
ROOT = HERE.parent.parent
sys.path.insert(0, str(HERE))

import pneusim_ref as ref  # noqa: E402


def quantile(xs, p):
    xs = sorted(xs)
    return xs[int(p * (len(xs) - 1))]


def bench(binary, scenario):
    """Median µs per run of 20 runs of `pneusim bench` on one scenario."""
    out = subprocess.run(
        [str(binary), "bench", "--runs", "20", "--seconds", "0", "--warmup", "0", str(scenario)],
        capture_output=True, text=True, check=True,
    ).stdout
    return float(out.split()[1])


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--pairs", type=int, default=100, help="interleaved pairs per preset (default 100)")
    ap.add_argument("--atol", type=float, default=None, help="SciPy's atol on every state (default: scaled)")
    ap.add_argument("--pneusim", type=Path, default=ROOT / "target" / "release" / "pneusim")
    a = ap.parse_args()
    if not a.pneusim.exists():
        sys.exit(f"error: {a.pneusim} not found; build it with `cargo build --release`")
    if a.pairs < 1:
        sys.exit(f"error: --pairs {a.pairs}: at least 1")
    # One processor for this process and the pneusim processes it starts (see above).
    if hasattr(os, "sched_setaffinity"):
        os.sched_setaffinity(0, {min(os.sched_getaffinity(0))})
    kw = ref.timing_options(atol_abs=a.atol)
    atol = f"atol={a.atol:g}" if a.atol is not None else "scaled atol"
    print(f"# SciPy LSODA rtol=1e-6, {atol}; {a.pairs} pairs per preset")
    print(f"{'preset':18s} {'pneusim us':>10s} {'p10':>7s} {'SciPy ms':>9s} {'p10':>7s} {'ratio':>6s}")
    for scenario in sorted((ROOT / "scenarios" / "paper").glob("*.toml")):
        sc = ref.load_scenario(str(scenario))
        ref.run(sc, **kw)  # warm-up
        scipy_us, pneusim_us = [], []
        for _ in range(a.pairs):
            t0 = time.perf_counter()
            ref.run(sc, **kw)
            scipy_us.append((time.perf_counter() - t0) * 1e6)
            pneusim_us.append(bench(a.pneusim, scenario))
        ms, mp = statistics.median(scipy_us), statistics.median(pneusim_us)
        print(f"{scenario.stem:18s} {mp:10.1f} {quantile(pneusim_us, 0.1):7.1f} {ms / 1000:9.2f} "
              f"{quantile(scipy_us, 0.1) / 1000:7.2f} {ms / mp:5.0f}×", flush=True)


if __name__ == "__main__":
    main()
