#!/usr/bin/env bash
# Instructions executed per run of each scenario, counted by valgrind: a measure of cost that,
# unlike wall time, does not drift with what else runs on the machine, for comparing two
# builds of a change whose effect is a few per cent.
#
#     tools/instructions.sh [BINARY] [FILE...]      (default: target/release/pneusim, the presets)
#
# Prints `<name>  <instructions> instr/run`: the count of `pneusim bench --runs 120` minus that
# of `--runs 20`, over 100, both with `--warmup 0` (a warm-up of fixed time would add a number
# of runs that depends on the speed; start-up, parsing and the first runs cancel out). Needs valgrind
# (Debian: apt install valgrind). It counts work, not waiting: a change that shortens a chain
# of dependent operations, or the memory traffic of the output, shows in `pneusim bench` and
# not here, and the other way round. Each iteration of a `rep stos` counts as an instruction:
# a C library memset of a long run counts per byte, though it takes a few hundred cycles.
# Each count takes a few seconds.
set -euo pipefail
cd "$(dirname "$0")/.."
bin=${1:-target/release/pneusim}
shift || true
if [ $# -eq 0 ]; then
  set -- scenarios/paper/*.toml
fi
command -v valgrind >/dev/null || { echo "error: valgrind not found" >&2; exit 1; }
[ -x "$bin" ] || { echo "error: $bin not found; build it with cargo build --release" >&2; exit 1; }
count() {
  valgrind --tool=cachegrind --cache-sim=no --cachegrind-out-file=/dev/null \
    "$bin" bench --runs "$1" --seconds 0 --warmup 0 "$2" 2>&1 >/dev/null |
    awk '/I *refs/ { gsub(",", "", $NF); print $NF }'
}
for f in "$@"; do
  few=$(count 20 "$f")
  many=$(count 120 "$f")
  printf '%-30s %10d instr/run\n' "$(basename "$f" .toml)" $(((many - few) / 100))
done
