"""Issue 14, part 3: one-second windows of a long coupled run, side by side for the grains and
the flow: mean activity, crossings, the driving gradient G, the bulk velocity U, the flow's
fluctuation energy and the number of quiescent grains; with --bed-surface z_b (m), each
window's Shields number at the bed surface, theta = (<G> (h - z_b) - h dU/dt) / ((s - 1) g d),
dU/dt over the window (zero when U is held; the drift of U under a fixed gradient), as
`bedload analyze` takes it over a run's second half.

    pip install h5py numpy
    python3 docs/results/reduced_long/windows.py runs/reduced_long_case_4.h5 [--window 1.0] [--bed-surface 3.31e-3] [--json OUT.json]
"""
import argparse
import json
import re

import h5py
import numpy as np


def scene_numbers(f):
    """h, d, rho_s, rho_f from the scene text the run file keeps."""
    scene = f.attrs["scene"]
    scene = scene.decode() if isinstance(scene, bytes) else scene
    number = lambda pattern: float(re.search(pattern, scene).group(1))
    return (number(r"lz:\s*([0-9.eE+-]+)"), number(r"diameter:\s*([0-9.eE+-]+)"),
            number(r"Grains\([^)]*density:\s*([0-9.eE+-]+)"), number(r"Fluid\(density:\s*([0-9.eE+-]+)"))


def windows(path, width, bed_surface=None):
    f = h5py.File(path, "r")
    t = f["statistics/time"][()]
    activity = f["statistics/activity"][()].astype(float)
    crossings = f["flow/control_plane/crossings"][()]
    ts = f["flow/series/time"][()]
    gradient = f["flow/series/pressure_gradient"][()]
    fluctuation = f["flow/series/fluctuation_energy"][()]
    bulk = f["flow/series/bulk_velocity"][()]
    tq, quiescent = f["series/time"][()], f["series/quiescent"][()]
    h, d, rho_s, rho_f = scene_numbers(f)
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
            "bulk_velocity": float(bulk[ms].mean()) if ms.any() else None,
        })
        if bed_surface is not None and ms.sum() > 1:
            k = np.flatnonzero(ms)
            acceleration = (bulk[k[-1]] - bulk[k[0]]) / (ts[k[-1]] - ts[k[0]])
            stress = gradient[ms].mean() * (h - bed_surface) - h * acceleration
            rows[-1]["acceleration"] = float(acceleration)
            rows[-1]["theta_bed"] = float(stress / ((rho_s / rho_f - 1.0) * 9.81 * d))
    return rows


def main():
    p = argparse.ArgumentParser()
    p.add_argument("run")
    p.add_argument("--window", type=float, default=1.0)
    p.add_argument("--bed-surface", type=float, help="z_b (m), for theta at the bed surface")
    p.add_argument("--json")
    a = p.parse_args()
    rows = windows(a.run, a.window, a.bed_surface)
    print("  window (s)   activity  crossings   G (m/s²)   U (m/s)   fluct. E (m²/s²)  quiescent   theta_bed")
    for r in rows:
        theta = f"{r['theta_bed']:.4f}" if "theta_bed" in r else "-"
        print(f"{r['start']:5.1f}-{r['end']:5.1f}  {r['mean_activity']:9.3f}  {r['crossings']:9d}  {r['pressure_gradient']:.4e}  {r['bulk_velocity']:.5f}  {r['fluctuation_energy']:.3e}  {r['quiescent']:9.0f}   {theta}")
    g = np.array([r["pressure_gradient"] for r in rows])
    e = np.array([r["fluctuation_energy"] for r in rows])
    print(f"G over the windows: {g.min():.3e} to {g.max():.3e}; fluctuation energy {e.min():.2e} to {e.max():.2e}")
    if a.json:
        with open(a.json, "w") as out:
            json.dump({"run": a.run.split("/")[-1], "window": a.window, "windows": rows}, out, indent=1)


if __name__ == "__main__":
    main()
