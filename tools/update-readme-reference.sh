#!/usr/bin/env bash
# Replaces the scenario reference in README.md with the output of `pneusim reference`.
set -euo pipefail
cd "$(dirname "$0")/.."
ref=$(cargo run --quiet --release -- reference)
python3 - "$ref" <<'PY'
import sys
start, end = "<!-- scenario-reference:start -->", "<!-- scenario-reference:end -->"
s = open("README.md").read()
a, b = s.index(start) + len(start), s.index(end)
open("README.md", "w").write(s[:a] + "\n" + sys.argv[1].strip() + "\n" + s[b:])
PY
