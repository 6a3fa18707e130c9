#!/usr/bin/env bash
# The peer of issue 14, measured back to back with isph on the same machine:
# PySPH 1.0b2's own 2-D dam break (pysph/examples/dam_break_2d.py: a 1 m x 2 m column in a 4 m x 4 m
# tank) with its SISPH scheme (Muta et al. 2020, an incompressible projection), dx = 0.02 m, OpenMP on
# every core, to t = 1.355 s (the t_end of cases/dam_break_2d_bench.toml), then isph on that case with
# its default solver. Prints both wall times and their ratio.
#
# Needs python3 (3.11 here) with headers, a C compiler and the PyPI index. Installs into
# target/peer-venv (not the system), compiles PySPH's kernels once in an untimed 2-step warm-up, and
# writes no output files in the timed run (--disable-output), so the times are of the stepping alone.
# Usage: bash bench/peer/pysph_dam_break.sh   (from the repository root; ~5 min install the first time)
set -euo pipefail
cd "$(dirname "$0")/../.."
source bench/peer/pysph_env.sh
threads=$(nproc)
work=$(mktemp -d)
export OMP_NUM_THREADS=$threads
"$venv/bin/pysph" run dam_break_2d --scheme sisph --dx 0.02 --openmp --max-steps 2 \
    --disable-output -d "$work/warm" > "$work/warm.log" 2>&1 || true
start=$(date +%s.%N)
"$venv/bin/pysph" run dam_break_2d --scheme sisph --dx 0.02 --openmp --tf 1.355 \
    --disable-output -d "$work/run" > "$work/pysph.log" 2>&1 || true
peer=$(echo "$(date +%s.%N) - $start" | bc -l)
grep -i "no of particles\|run took" "$work/pysph.log" | sed 's/^/pysph: /' || true
cargo build --release --quiet
start=$(date +%s.%N)
target/release/isph run cases/dam_break_2d_bench.toml --out "$work/isph.mcap" --quiet
ours=$(echo "$(date +%s.%N) - $start" | bc -l)
printf 'PySPH 1.0b2 sisph: %.1f s wall, isph (ppe, cholesky): %.1f s wall, both to t = 1.355 s on %s threads\n' \
    "$peer" "$ours" "$threads"
printf 'isph / PySPH wall time: %.2f\n' "$(echo "$ours / $peer" | bc -l)"
rm -rf "$work"
