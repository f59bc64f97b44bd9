"""Issue 14, part 3: one-second windows of a long coupled run, side by side for the grains and
the flow: mean activity, crossings, the driving gradient G that holds the bulk velocity, the
flow's fluctuation energy and the number of quiescent grains.

    pip install h5py numpy
    python3 docs/results/reduced_long/windows.py runs/reduced_long_case_4.h5 [--window 1.0] [--json OUT.json]
"""
import argparse
import json

import h5py
import numpy as np


def windows(path, width):
    f = h5py.File(path, "r")
    t = f["statistics/time"][()]
    activity = f["statistics/activity"][()].astype(float)
    crossings = f["flow/control_plane/crossings"][()]
    ts = f["flow/series/time"][()]
    gradient = f["flow/series/pressure_gradient"][()]
    fluctuation = f["flow/series/fluctuation_energy"][()]
    tq, quiescent = f["series/time"][()], f["series/quiescent"][()]
    rows = []
    for start in np.arange(0.0, t[-1], width):
        m, ms, mq = (t >= start) & (t < start + width), (ts >= start) & (ts < start + width), (tq >= start) & (tq < start + width)
        if not m.any():
            continue
        rows.append({
            "start": float(start), "end": float(start + width),
            "mean_activity": float(activity[m].mean()), "crossings": int(crossings[m].sum()),
            "pressure_gradient": float(gradient[ms].mean()) if ms.any() else None,
            "fluctuation_energy": float(fluctuation[ms].mean()) if ms.any() else None,
            "quiescent": float(quiescent[mq].mean()) if mq.any() else None,
        })
    return rows


def main():
    p = argparse.ArgumentParser()
    p.add_argument("run")
    p.add_argument("--window", type=float, default=1.0)
    p.add_argument("--json")
    a = p.parse_args()
    rows = windows(a.run, a.window)
    print("  window (s)   activity  crossings   G (m/s²)   fluct. E (m²/s²)  quiescent")
    for r in rows:
        print(f"{r['start']:5.1f}-{r['end']:5.1f}  {r['mean_activity']:9.3f}  {r['crossings']:9d}  {r['pressure_gradient']:.4e}  {r['fluctuation_energy']:.3e}  {r['quiescent']:9.0f}")
    g = np.array([r["pressure_gradient"] for r in rows])
    e = np.array([r["fluctuation_energy"] for r in rows])
    print(f"G over the windows: {g.min():.3e} to {g.max():.3e}; fluctuation energy {e.min():.2e} to {e.max():.2e}")
    if a.json:
        with open(a.json, "w") as out:
            json.dump({"run": a.run.split("/")[-1], "window": a.window, "windows": rows}, out, indent=1)


if __name__ == "__main__":
    main()
