#!/usr/bin/env bash
# The dam-break front of the peer against Martin & Moyce (1952), beside isph's (issue 12): PySPH
# 1.0b2's own 2-D dam break (1 m x 2 m column, n^2 = 2) with its SISPH scheme at dx = 0.02 m to
# T = t sqrt(2g/L) = 3.2, output every 10 steps, its front taken with isph's bulk definition and as
# PySPH's x_max (bench/peer/pysph_dam_break_front.py); then `isph validate dam-break` on
# cases/dam_break_2d_bench.toml (the same geometry) at the same dx. Prints the RMS of each against
# both references over T <= 3.
# Usage: bash bench/peer/pysph_dam_break_front.sh   (from the repository root)
set -euo pipefail
cd "$(dirname "$0")/../.."
source bench/peer/pysph_env.sh
work=$(mktemp -d)
export OMP_NUM_THREADS=$(nproc)
# The example's own post-processing needs matplotlib, which the peer venv does not install, and
# fails after the run has written its output files: judge the run by those files instead.
"$venv/bin/pysph" run dam_break_2d --scheme sisph --dx 0.02 --openmp --tf 0.73 --pfreq 10 \
    -d "$work/pysph" > "$work/pysph.log" 2>&1 || true
if ! ls "$work"/pysph/dam_break_2d_*.npz > /dev/null 2>&1; then
    cat "$work/pysph.log" >&2
    exit 1
fi
"$venv/bin/python" bench/peer/pysph_dam_break_front.py "$work/pysph" 0.02 validation
cargo build --release --quiet
target/release/isph validate dam-break --scene cases/dam_break_2d_bench.toml --dx 0.02 \
    --out "$work/isph" --quiet
rm -rf "$work"
