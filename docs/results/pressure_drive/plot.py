"""Issue 14, part 2: the reduced case driven by a fixed pressure gradient, seen over time: the bulk
velocity U(t) the gradient leaves, theta at the bed surface per window (the drift of U taken
off, as `../reduced_long/windows.py --bed-surface` takes it) against Table 2's, and the activity.

    python3 docs/results/pressure_drive/plot.py runs/pressure_case_4.h5 --bed-surface 3.31e-3 --theta 0.06 --out docs/results/pressure_drive/case4
"""
import argparse
import os
import sys

import h5py
import matplotlib

matplotlib.use("Agg")
import matplotlib.pyplot as plt

sys.path.insert(0, os.path.join(os.path.dirname(__file__), "..", "reduced_long"))
from windows import windows  # noqa: E402


def main():
    p = argparse.ArgumentParser()
    p.add_argument("run")
    p.add_argument("--bed-surface", type=float, required=True)
    p.add_argument("--theta", type=float, required=True, help="Table 2's theta, drawn for reference")
    p.add_argument("--window", type=float, default=0.5)
    p.add_argument("--out", required=True, help="path without extension: writes .png and .svg")
    a = p.parse_args()
    f = h5py.File(a.run, "r")
    t, u = f["flow/series/time"][()], f["flow/series/bulk_velocity"][()]
    rows = [r for r in windows(a.run, a.window, a.bed_surface) if "theta_bed" in r]
    mid = [0.5 * (r["start"] + r["end"]) for r in rows]
    fig, axes = plt.subplots(3, 1, figsize=(7, 7), sharex=True)
    axes[0].plot(t, u, lw=1)
    axes[0].set_ylabel("U (m/s)")
    axes[1].plot(mid, [r["theta_bed"] for r in rows], "o-", ms=3)
    axes[1].axhline(a.theta, color="k", ls="--", lw=0.8, label=f"Table 2: {a.theta}")
    axes[1].set_ylabel("θ at the bed surface")
    axes[1].legend()
    axes[2].plot(mid, [r["mean_activity"] for r in rows], "o-", ms=3)
    axes[2].set_ylabel("grains moving")
    axes[2].set_xlabel("t (s)")
    fig.suptitle(f"{os.path.basename(a.run)}: fixed G, {a.window} s windows")
    fig.tight_layout()
    for ext in ("png", "svg"):
        fig.savefig(f"{a.out}.{ext}", dpi=120)


if __name__ == "__main__":
    main()
