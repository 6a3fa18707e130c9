"""The front of PySPH's dam break against Martin & Moyce (1952), with isph's definition of the front.

Reads the output directory of `pysph run dam_break_2d` (a 1 m x 2 m column, n^2 = 2) and prints the
front Z = x_front / L at T = t sqrt(2 g / L) and its RMS difference from the two Martin & Moyce
references in validation/ over T <= 3, for two fronts:
- bulk: isph's `study::validate::front` -- the largest x of the fluid particles within 2 dx of the
  floor with at least 2 fluid neighbours within 1.5 dx, plus dx/2, measured from the column's
  initial face position (so the initial column gives Z = 1);
- x_max: PySPH's own post-processing (the largest x of any fluid particle, spray included).
Usage: python pysph_dam_break_front.py OUTPUT_DIR DX VALIDATION_DIR
"""
import glob
import math
import os
import sys

import numpy as np
from pysph.solver.utils import load

G = 9.81
L = 1.0
T_MAX = 3.0


def reference(path):
    rows = []
    with open(path) as f:
        for line in f:
            line = line.strip()
            if not line or line.startswith('#') or line.startswith('T'):
                continue
            t, z = line.split(',')[:2]
            rows.append((float(t), float(z)))
    return rows


def interpolate(series, t):
    for (t0, z0), (t1, z1) in zip(series, series[1:]):
        if t0 <= t <= t1:
            return z0 + (z1 - z0) * (t - t0) / (t1 - t0) if t1 > t0 else z0
    return None


def rms(series, ref):
    d = [interpolate(series, t) - z for t, z in ref
         if t <= T_MAX and interpolate(series, t) is not None]
    return math.sqrt(sum(e * e for e in d) / len(d)), len(d)


def main():
    out, dx, vdir = sys.argv[1], float(sys.argv[2]), sys.argv[3]
    files = sorted(glob.glob(os.path.join(out, 'dam_break_2d_*.hdf5')) +
                   glob.glob(os.path.join(out, 'dam_break_2d_*.npz')),
                   key=lambda f: int(f.rsplit('_', 1)[1].split('.')[0]))
    factor = math.sqrt(2.0 * G / L)
    first = load(files[0])['arrays']
    x0 = first['fluid'].get('x').min() - 0.5 * dx
    yb = first['boundary'].get('y')
    floor = yb[yb < first['fluid'].get('y').min()].max()
    bulk, spray = [], []
    for f in files:
        data = load(f)
        t = data['solver_data']['t'] * factor
        x, y = data['arrays']['fluid'].get('x'), data['arrays']['fluid'].get('y')
        band = np.where(y < floor + 2.0 * dx)[0]
        best = -np.inf
        for i in band:
            close = np.count_nonzero(np.hypot(x - x[i], y - y[i]) < 1.5 * dx) - 1
            if close >= 2:
                best = max(best, x[i])
        bulk.append((t, (best - x0 + 0.5 * dx) / L))
        spray.append((t, (x.max() - x0 + 0.5 * dx) / L))
    for name in ('martin_moyce_1952_table2_front_ocellaris.csv',
                 'martin_moyce_1952_n2_2_a2.25in_pysph.csv'):
        ref = reference(os.path.join(vdir, name))
        (rb, n), (rs, _) = rms(bulk, ref), rms(spray, ref)
        print('PySPH front vs %s: RMS %.3f (bulk), %.3f (x_max) over %d points, T <= %g'
              % (name, rb, rs, n, T_MAX))
    for t in (1.0, 2.0, 3.0):
        print('PySPH Z(T=%g) = %.3f (bulk), %.3f (x_max)'
              % (t, interpolate(bulk, t), interpolate(spray, t)))


if __name__ == '__main__':
    main()
