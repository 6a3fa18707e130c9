#!/usr/bin/env bash
# The AMG peer of issue 14, measured back to back with isph on the same machine and the same
# matrices: `isph bench ppe --export DIR` writes the pressure systems of its still-water tanks
# (Matrix Market) and prints its own table (pcg-amg: smoothed aggregation, Vaněk, Mandel & Brezina
# 1996, as preconditioner of CG); then PyAMG 5.4.1's smoothed-aggregation solver (its defaults:
# symmetric strength, standard aggregation, Jacobi-smoothed prolongator, symmetric Gauss-Seidel
# smoothing) with CG acceleration solves each system from zero to the same relative residual 1e-8.
# Prints one table: set-up, solve, iterations of each and the time ratio isph / PyAMG.
#
# Needs python3 and the PyPI index; installs numpy, scipy and pyamg into target/peer-venv-pyamg.
# Usage: bash bench/peer/pyamg_ppe.sh [MAX_EXP]   (from the repository root; default 5: 10^4 and 10^5
# unknowns in 2-D and 3-D; 6 adds 10^6, which needs ~20 GB and an hour here)
set -euo pipefail
cd "$(dirname "$0")/../.."
max_exp=${1:-5}
venv=${PEER_VENV:-target/peer-venv-pyamg}
if [ ! -x "$venv/bin/python" ] || ! "$venv/bin/python" -c "import pyamg" 2>/dev/null; then
    python3 -m venv "$venv"
    "$venv/bin/pip" install -q "numpy==2.3.5" "scipy==1.17.1" "pyamg==5.4.1"
fi
cargo build --release --quiet
work=$(mktemp -d)
target/release/isph bench ppe --max-exp "$max_exp" --export "$work" | tee "$work/isph.md"
OMP_NUM_THREADS=$(nproc) "$venv/bin/python" - "$work" <<'PY'
import glob, os, re, sys, time
import numpy as np, scipy.io, pyamg
work = sys.argv[1]
ours = {}
for line in open(os.path.join(work, "isph.md")):
    cells = [c.strip() for c in line.strip().strip("|").split("|")]
    if len(cells) > 9 and cells[1].startswith("pcg-amg"):
        # dim, unknowns -> set-up ms, solve ms, total ms, iterations
        ours[(cells[0], cells[2])] = (float(cells[4]), float(cells[6]), float(cells[7]), cells[9])
print()
print("| dim | unknowns | PyAMG set-up ms | PyAMG solve ms | PyAMG iterations | isph pcg-amg set-up ms | solve ms | iterations | isph / PyAMG (total time) |")
print("|---|---|---|---|---|---|---|---|---|")
for path in sorted(glob.glob(os.path.join(work, "ppe_*_A.mtx"))):
    dim = re.search(r"ppe_(\d)d_", path).group(1)
    a = scipy.io.mmread(path).tocsr()
    b = np.ravel(scipy.io.mmread(path.replace("_A.mtx", "_b.mtx")))
    t0 = time.perf_counter()
    ml = pyamg.smoothed_aggregation_solver(a, symmetry="symmetric")
    t1 = time.perf_counter()
    residuals = []
    x = ml.solve(b, x0=np.zeros_like(b), tol=1e-8, accel="cg", residuals=residuals)
    t2 = time.perf_counter()
    rel = np.linalg.norm(b - a @ x) / np.linalg.norm(b)
    setup, solve = (t1 - t0) * 1e3, (t2 - t1) * 1e3
    mine = ours.get((dim, str(a.shape[0])))
    if mine:
        ratio = mine[2] / (setup + solve)
        print(f"| {dim} | {a.shape[0]} | {setup:.1f} | {solve:.1f} | {len(residuals) - 1} (residual {rel:.1e}) | {mine[0]:.1f} | {mine[1]:.1f} | {mine[3]} | {ratio:.2f} |")
    else:
        print(f"| {dim} | {a.shape[0]} | {setup:.1f} | {solve:.1f} | {len(residuals) - 1} (residual {rel:.1e}) | — | — | — | — |")
PY
rm -rf "$work"
