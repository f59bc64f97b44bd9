#!/usr/bin/env python3
"""How a case's activity swings against its flow (issue 14, case 0-B's first look):
    python3 docs/results/pressure_drive/swing.py COPY_OF_RUN_FILE [--from 1.0] [--bin 0.1]
Bins the activity (statistics/activity) and the flow's series (flow/series: bulk_velocity,
fluctuation_energy) into bins of --bin seconds, and prints their ranges from --from on and the
correlation of the activity at t with each series at t + lag. Read a copy: the run may be writing
its file."""
import argparse

import h5py
import numpy as np

parser = argparse.ArgumentParser()
parser.add_argument("file")
parser.add_argument("--from", dest="start", type=float, default=1.0)
parser.add_argument("--bin", type=float, default=0.1)
args = parser.parse_args()

with h5py.File(args.file, "r") as h:
    ta, activity = h["statistics/time"][:], h["statistics/activity"][:].astype(float)
    tf = h["flow/series/time"][:]
    series = {k: h["flow/series/" + k][:] for k in ("bulk_velocity", "fluctuation_energy")}

end = min(ta[-1], tf[-1])
edges = np.arange(0.0, end - args.bin, args.bin)


def binned(t, v):
    return np.array([v[(t >= a) & (t < a + args.bin)].mean() for a in edges])


a = binned(ta, activity)
kept = edges >= args.start
lags = [-20, -10, -5, 0, 5, 10, 20]
margin = max(lags)
print(f"record to {end:.2f} s; bins of {args.bin} s from {args.start} s")
print(f"activity: {a[kept].min():.0f} to {a[kept].max():.0f} grains")
for name, v in series.items():
    b = binned(tf, v)
    # corr(A(t), V(t + lag)); the ends that a shift wraps around are left out.
    corr = [np.corrcoef(a[kept][:-margin], np.roll(b, -lag)[kept][:-margin])[0, 1] for lag in lags]
    print(f"{name}: {b[kept].min():.4g} to {b[kept].max():.4g}")
    print("  lag (s)  " + "  ".join(f"{lag * args.bin:+5.1f}" for lag in lags))
    print("  corr     " + "  ".join(f"{c:+5.2f}" for c in corr))
