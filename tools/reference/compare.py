#!/usr/bin/env python3
"""Compare two pneusim-style CSV files column by column.

    python3 compare.py A.csv B.csv [--tol 1e-3]

For every column present in both files (matched by header name) prints
    max |a - b| / (max(a) - min(a))
i.e. the largest deviation relative to the range of the column in A (the
reference).  If a column of A is constant, max(|a|) is used instead (or 1 if
that is zero).  If the files have different time grids, B is linearly
interpolated onto A's t column (a warning is printed).  Exit status 1 if any
column exceeds --tol, 0 otherwise, 2 on unreadable input.
"""
import argparse
import sys

import numpy as np


def read_csv(path):
    with open(path) as f:
        header = f.readline().strip().split(",")
    data = np.loadtxt(path, delimiter=",", skiprows=1, ndmin=2)
    if data.shape[1] != len(header):
        raise ValueError(f"{path}: {len(header)} header names but {data.shape[1]} columns")
    return [h.strip() for h in header], data


def relative_error(a, b):
    """(max |a − b| / scale, index k of that maximum, |a_k − b_k|, range of a): the scale is
    the range of the reference column `a`, or max |a| (1 if that is 0 too) where `a` is
    constant."""
    d = np.abs(a - b)
    k = int(np.argmax(d))
    rng = float(np.max(a) - np.min(a))
    scale = rng if rng > 0 else (float(np.max(np.abs(a))) or 1.0)
    return float(d[k] / scale), k, float(d[k]), rng


def main(argv=None):
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("a", help="reference CSV (its column ranges are the scale)")
    ap.add_argument("b", help="CSV to check")
    ap.add_argument("--tol", type=float, default=1e-3, help="max allowed relative deviation (default 1e-3)")
    ap.add_argument("--columns", default=None, help="comma-separated subset of columns to compare")
    args = ap.parse_args(argv)
    try:
        ha, A = read_csv(args.a)
        hb, B = read_csv(args.b)
    except (OSError, ValueError) as e:
        print(f"error: {e}", file=sys.stderr)
        return 2
    common = [h for h in ha if h in hb]
    if args.columns:
        want = [c.strip() for c in args.columns.split(",")]
        common = [h for h in common if h in want]
    if not common:
        print("error: no common columns", file=sys.stderr)
        return 2

    ia = {h: i for i, h in enumerate(ha)}
    ib = {h: i for i, h in enumerate(hb)}
    same_grid = (A.shape[0] == B.shape[0] and "t" in ia and "t" in ib
                 and np.allclose(A[:, ia["t"]], B[:, ib["t"]], rtol=0, atol=1e-12))
    if not same_grid:
        if "t" not in ia or "t" not in ib:
            if A.shape[0] != B.shape[0]:
                print("error: different row counts and no t column", file=sys.stderr)
                return 2
        else:
            print(f"warning: time grids differ ({A.shape[0]} vs {B.shape[0]} rows); "
                  f"interpolating B onto A's t", file=sys.stderr)
    ta = A[:, ia["t"]] if "t" in ia else None

    worst = 0.0
    fail = False
    print(f"{'column':>10} {'max|a-b|':>14} {'range(a)':>14} {'relative':>12}  at t")
    for h in common:
        a = A[:, ia[h]]
        if same_grid or ta is None:
            b = B[:, ib[h]]
        else:
            b = np.interp(ta, B[:, ib["t"]], B[:, ib[h]])
        rel, k, deviation, rng = relative_error(a, b)
        worst = max(worst, rel)
        flag = "  FAIL" if rel > args.tol else ""
        fail |= rel > args.tol
        tk = f"{ta[k]:.6g}" if ta is not None else str(k)
        print(f"{h:>10} {deviation:14.6g} {rng:14.6g} {rel:12.3e}  {tk}{flag}")
    print(f"worst relative deviation {worst:.3e} (tol {args.tol:g}): {'FAIL' if fail else 'OK'}")
    return 1 if fail else 0


if __name__ == "__main__":
    sys.exit(main())
