#!/usr/bin/env python3
"""Regenerates the golden traces in this folder with the independent SciPy implementation of
MODEL.md in tools/reference (not with pneusim itself), at rtol = 1e-10.

    pip install numpy scipy
    python3 tests/golden/regenerate.py

Each golden file keeps every 5th output sample (0.5 ms at the default 0.1 ms interval) with
10 significant digits; the test `crates/pneusim-cli/tests/golden.rs` runs the same scenario
with pneusim at its default accuracy and compares at those instants.
"""
import csv
import glob
import os
import subprocess
import sys
import tempfile

ROOT = os.path.dirname(os.path.dirname(os.path.dirname(os.path.abspath(__file__))))
HERE = os.path.join(ROOT, "tests", "golden")
SOURCES = (
    sorted(glob.glob(os.path.join(ROOT, "scenarios", "paper", "*.toml")))
    + sorted(glob.glob(os.path.join(ROOT, "tools", "reference", "scenarios", "*.toml")))
    + sorted(glob.glob(os.path.join(ROOT, "tools", "reference", "scenarios", "levels", "*.toml")))
)
KEEP_EVERY = 5


def main():
    for src in SOURCES:
        name = os.path.splitext(os.path.basename(src))[0]
        with tempfile.TemporaryDirectory() as tmp:
            full = os.path.join(tmp, name + ".csv")
            subprocess.run(
                [sys.executable, os.path.join(ROOT, "tools", "reference", "pneusim_ref.py"), src,
                 "--out", full, "--rtol", "1e-10"],
                check=True, stdout=subprocess.DEVNULL,
            )
            with open(full, newline="") as f:
                rows = list(csv.reader(f))
        out = os.path.join(HERE, name + ".csv")
        with open(out, "w", newline="") as f:
            w = csv.writer(f, lineterminator="\n")
            w.writerow(rows[0])
            for k, row in enumerate(rows[1:]):
                if k % KEEP_EVERY == 0 or k == len(rows) - 2:
                    w.writerow([f"{float(v):.10g}" for v in row])
        print("wrote", os.path.relpath(out, ROOT), "from", os.path.relpath(src, ROOT))


if __name__ == "__main__":
    main()
