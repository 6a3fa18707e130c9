#!/usr/bin/env bash
# The DEM peer of issue 14, measured back to back with isph on the same machine: isph's
# cases/dem_box_fill.toml (flux grains d = 0.5 mm, 3230 kg/m³, settling into a 10 x 20 x 50 mm box
# of wall particles) and LIGGGHTS 3.8 (Debian package `liggghts`) from the same start positions with
# the same contact law:
# - linear springs k_n = 100 N/m, k_t = 2/7 k_n (LIGGGHTS `hooke/stiffness`), absolute dashpots
#   η = 2ζ√(m* k) with ζ of e = 0.5 (m* = m/2 between grains, m* = m against a wall particle, as isph),
#   tangential history with Coulomb friction 0.1, constant directional rolling torque μ_r = 0.05
#   (LIGGGHTS `cdt`, isph's type A; LIGGGHTS takes R* = R_g R_w/(R_g + R_w) against a wall sphere,
#   isph R_g);
# - the box's wall particles as fixed spheres of diameter Δx (isph's contact radius Δx/2);
# - velocity Verlet at the same step h (isph's t_c/20, a hair shorter: isph takes fixed scene steps
#   of 40 h, which it splits into 40 DEM steps, one neighbour list each), for t_end/h steps (isph's
#   last scene step may take a few fewer).
# Prints wall time (whole process, set-up and the two frames isph writes included), ns per
# grain-step and the bed core's packing fraction of each (computed the same way from both codes'
# final positions), and the ratio.
#
# Needs the Debian package `liggghts` (installed with apt-get when run as root) and python3.
# With ISPH_BASELINE=/path/to/another/isph, that binary runs the same fill right after isph
# (the before of a change, measured in the same sitting).
# Usage: bash bench/peer/liggghts_box_fill.sh [T_END] [NP]   (from the repository root; defaults
# 0.05 s and 2 MPI processes for LIGGGHTS; isph uses every core). The full box is 76 800 grains:
# about 2 min for isph and 1 min for LIGGGHTS here.
set -euo pipefail
cd "$(dirname "$0")/../.."
t_end=${1:-0.05}
np=${2:-2}
if ! command -v liggghts > /dev/null; then
    if [ "$(id -u)" = 0 ]; then
        apt-get update -q > /dev/null
        DEBIAN_FRONTEND=noninteractive apt-get install -y -q liggghts > /dev/null
    else
        echo "needs the Debian package liggghts (apt-get install liggghts)" >&2
        exit 1
    fi
fi
cargo build --release --quiet
isph=target/release/isph
work=$(mktemp -d)
trap 'rm -rf "$work"' EXIT
scene=cases/dem_box_fill.toml
helper=bench/peer/liggghts_box_fill.py
d=0.0005
rho=3230.0
dx=0.000525

# Start positions: isph's (the jittered lattice) from the first frame of a one-step run.
"$isph" run "$scene" --set time.max_steps=1 --out "$work/start.mcap" --quiet
"$isph" export "$work/start.mcap" --vtk "$work/start" --quiet > /dev/null
first=$(ls "$work"/start/*.vtu | head -1)
read -r grains walls < <(python3 "$helper" data "$first" "$work/atoms.data" "$d" "$rho" "$dx")

# The contact law of isph's `[[dem.materials]]` entry, in LIGGGHTS's absolute form, and the step:
# t_c = pi/(w0 sqrt(1 - zeta^2)), w0 = sqrt(k_n/m*), m* = m/2, h = t_c/20 (isph's steps_per_contact).
read -r kn kt gn_gg gt_gg gn_gw gt_gw dem_dt steps < <(python3 - "$t_end" << 'EOF'
import math, sys
t_end = float(sys.argv[1])
kn, e, d, rho = 100.0, 0.5, 0.0005, 3230.0
kt = 2.0 / 7.0 * kn
zeta = -math.log(e) / math.sqrt(math.pi**2 + math.log(e) ** 2)
m = rho * math.pi / 6 * d**3
eta = lambda k, ms: 2 * zeta * math.sqrt(ms * k)
tc = math.pi / (math.sqrt(kn / (m / 2)) * math.sqrt(1 - zeta**2))
h = tc / 20 * (1 - 1e-9)
print(kn, kt, eta(kn, m / 2), eta(kt, m / 2), eta(kn, m), eta(kt, m), repr(h), round(t_end / h))
EOF
)
cat > "$work/in.box_fill" << EOF
atom_style granular
atom_modify map array
boundary f f f
newton off
communicate single vel yes
units si
read_data $work/atoms.data
neighbor $(python3 -c "print(0.25 * $d)") bin
neigh_modify delay 0 exclude type 2 2
fix m1 all property/global kn peratomtypepair 2 $kn $kn $kn $kn
fix m2 all property/global kt peratomtypepair 2 $kt $kt $kt $kt
fix m3 all property/global gamman_abs peratomtypepair 2 $gn_gg $gn_gw $gn_gw $gn_gw
fix m4 all property/global gammat_abs peratomtypepair 2 $gt_gg $gt_gw $gt_gw $gt_gw
fix m5 all property/global coefficientFriction peratomtypepair 2 0.1 0.1 0.1 0.1
fix m6 all property/global coefficientRollingFriction peratomtypepair 2 0.05 0.05 0.05 0.05
pair_style gran model hooke/stiffness tangential history rolling_friction cdt absolute_damping on tangential_damping on
pair_coeff * *
group grains type 1
timestep $dem_dt
fix gravity grains gravity 9.81 vector 0.0 0.0 -1.0
fix integrate grains nve/sphere
thermo 1000
run $steps
write_dump grains custom $work/final.dump id type x y z
EOF

# The wall time of one isph binary on the fill.
time_isph() {
    local start
    start=$(date +%s.%N)
    "$1" run "$scene" --set "time.t_end=$t_end" --set "time.output_interval=$t_end" \
        --set "time.dt=$(python3 -c "print(repr(40 * $dem_dt))")" --out "$2" --quiet
    echo "$(date +%s.%N) - $start" | bc -l
}
ours=$(time_isph "$isph" "$work/isph.mcap")
if [ -n "${ISPH_BASELINE:-}" ]; then
    baseline=$(time_isph "$ISPH_BASELINE" "$work/baseline.mcap")
fi
"$isph" export "$work/isph.mcap" --vtk "$work/end" --quiet > /dev/null
last=$(ls "$work"/end/*.vtu | tail -1)
ours_packing=$(python3 "$helper" packing "$last" "$d")

mpi=(mpirun -np "$np")
if [ "$(id -u)" = 0 ]; then
    mpi+=(--allow-run-as-root --oversubscribe)
fi
start=$(date +%s.%N)
"${mpi[@]}" liggghts -in "$work/in.box_fill" -log "$work/liggghts.log" > "$work/liggghts.out" 2>&1
peer=$(echo "$(date +%s.%N) - $start" | bc -l)
peer_packing=$(python3 "$helper" packing "$work/final.dump" "$d")
grep "Loop time" "$work/liggghts.log" | sed 's/^/liggghts: /' || true

per=$(echo "$grains * $steps" | bc -l)
printf '%s grains, %s wall particles, %s DEM steps of %s s to t = %s s\n' "$grains" "$walls" "$steps" "$dem_dt" "$t_end"
printf 'isph (%s threads): %.1f s wall, %.0f ns per grain-step, bed packing %s\n' \
    "$(nproc)" "$ours" "$(echo "$ours * 1000000000 / $per" | bc -l)" "$ours_packing"
printf 'LIGGGHTS 3.8 (%s MPI processes): %.1f s wall, %.0f ns per grain-step, bed packing %s\n' \
    "$np" "$peer" "$(echo "$peer * 1000000000 / $per" | bc -l)" "$peer_packing"
printf 'isph / LIGGGHTS wall time: %.2f\n' "$(echo "$ours / $peer" | bc -l)"
if [ -n "${baseline:-}" ]; then
    printf 'baseline isph (%s): %.1f s wall, %.0f ns per grain-step; isph / baseline %.2f\n' \
        "$ISPH_BASELINE" "$baseline" "$(echo "$baseline * 1000000000 / $per" | bc -l)" \
        "$(echo "$ours / $baseline" | bc -l)"
fi
