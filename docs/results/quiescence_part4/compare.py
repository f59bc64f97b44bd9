"""Issue 12, part 4: the transport statistics of two coupled runs (one saving against today's
settings) over the same window, each with a block-bootstrap 95 % interval, and whether their
difference is compatible with zero.

    pip install h5py numpy
    python3 docs/results/quiescence_part4/compare.py BASE.h5 SAVING.h5 [--from T0] [--block S] [--out DIR]

Statistics (ANALYSIS.md's definitions, from what a run file records):
* mean activity (moving grains per flow step, /statistics/activity) and its pdf (integers),
  summarised by its Gamma shape k = mean²/variance (moments) and the fraction of flow steps with
  nothing moving; the pdfs themselves go to summary.json;
* crossing rate at the control plane (grains per second, /flow/control_plane/crossings);
* mean and skewness of the streamwise velocity of the moving samples (|v| >= v_cr) of the
  snapshots (/snapshots/*/velocity);
* mean jump length lambda/d of the complete jumps (/statistics/jumps, censored == 0).
Blocks of `--block` seconds (default 0.1 s) of flow steps, snapshots or jump start times are
resampled with replacement, 2,000 times with a fixed seed; the interval of the difference comes
from resampling both runs independently. Writes OUT/summary.json and OUT/report.md.
"""
import argparse
import json
import os

import h5py
import numpy as np

V_CR = 0.0125


def load(path, t0):
    f = h5py.File(path, "r")
    st = f["statistics"]
    t = st["time"][:]
    keep = t >= t0
    crossings_t = f["flow/control_plane/time"][:]
    crossings = f["flow/control_plane/crossings"][:].astype(float)
    snaps = []
    for name in sorted(f["snapshots"]):
        g = f["snapshots"][name]
        if g.attrs["time"] >= t0 and "closing" not in g.attrs:
            v = g["velocity"][:]
            moving = np.linalg.norm(v, axis=1) >= V_CR
            snaps.append((g.attrs["time"], v[moving, 0]))
    j = st["jumps"]
    complete = j["censored"][:] == 0
    jumps = (j["t_start"][:][complete], j["lambda_d"][:][complete])
    dt = np.median(np.diff(t))
    return {
        "file": path,
        "activity": (t[keep], st["activity"][:][keep].astype(float)),
        "crossings": (crossings_t[crossings_t >= t0], crossings[crossings_t >= t0], dt),
        "snapshots": snaps,
        "jumps": (jumps[0][jumps[0] >= t0], jumps[1][jumps[0] >= t0]),
        "t0": t0,
        "t1": t[-1],
    }


def skewness(x):
    if len(x) < 3:
        return float("nan")
    d = x - x.mean()
    return float((d**3).mean() / (d**2).mean() ** 1.5)


def statistics(run, blocks):
    """Each statistic for the given resampled block indices (None: the run as it is)."""
    t0, t1 = run["t0"], run["t1"]
    def pick(times, values, chosen):
        # The run as it is: every whole block of the window (the same data the resamples draw on).
        if chosen is None:
            chosen = range(run["blocks"])
        index = np.floor((times - t0) / BLOCK + 1e-9).astype(int)
        return np.concatenate([values[index == b] for b in chosen]) if len(chosen) else values[:0]
    ta, a = run["activity"]
    tc, c, dt = run["crossings"]
    sv = np.concatenate([v for _, v in run["snapshots"]]) if run["snapshots"] else np.zeros(0)
    st = np.concatenate([np.full(len(v), t) for t, v in run["snapshots"]]) if run["snapshots"] else np.zeros(0)
    tj, lj = run["jumps"]
    a_s, c_s, v_s, l_s = pick(ta, a, blocks), pick(tc, c, blocks), pick(st, sv, blocks), pick(tj, lj, blocks)
    return {
        "mean_activity": float(a_s.mean()) if len(a_s) else float("nan"),
        # The activity pdf by two numbers: its Gamma shape by moments (mean²/variance; k < 1:
        # often nothing moves) and how often nothing moves.
        "activity_gamma_k": float(a_s.mean() ** 2 / a_s.var()) if len(a_s) and a_s.var() > 0 else float("nan"),
        "activity_zero_fraction": float((a_s == 0).mean()) if len(a_s) else float("nan"),
        "crossing_rate": float(c_s.sum() / (len(c_s) * dt)) if len(c_s) else float("nan"),
        "moving_u_mean": float(v_s.mean()) if len(v_s) else float("nan"),
        "moving_u_skewness": skewness(v_s),
        "mean_jump_lambda_d": float(l_s.mean()) if len(l_s) else float("nan"),
    }


def main():
    global BLOCK
    p = argparse.ArgumentParser()
    p.add_argument("base")
    p.add_argument("saving")
    p.add_argument("--from", dest="t0", type=float, default=0.0)
    p.add_argument("--block", type=float, default=0.1)
    p.add_argument("--out", default="docs/results/quiescence_part4")
    a = p.parse_args()
    BLOCK = a.block
    runs = [load(a.base, a.t0), load(a.saving, a.t0)]
    t1 = min(r["t1"] for r in runs)
    for r in runs:
        r["t1"] = t1
    n_blocks = int(np.floor((t1 - a.t0) / BLOCK + 1e-9))
    for r in runs:
        r["blocks"] = n_blocks
    rng = np.random.default_rng(2016)
    names = list(statistics(runs[0], None))
    samples = [[], []]
    for _ in range(2000):
        for k in range(2):
            samples[k].append(statistics(runs[k], rng.integers(0, n_blocks, n_blocks)))
    summary = {"window_s": [a.t0, t1], "block_s": BLOCK, "blocks": n_blocks, "resamples": 2000, "statistics": {}}
    for name in names:
        row = {}
        for k, label in enumerate(["base", "saving"]):
            values = np.array([s[name] for s in samples[k]])
            row[label] = statistics(runs[k], None)[name]
            row[label + "_95"] = [float(np.nanpercentile(values, 2.5)), float(np.nanpercentile(values, 97.5))]
        diff = np.array([s1[name] - s0[name] for s0, s1 in zip(*samples)])
        row["difference"] = row["saving"] - row["base"]
        row["difference_95"] = [float(np.nanpercentile(diff, 2.5)), float(np.nanpercentile(diff, 97.5))]
        row["passes"] = bool(row["difference_95"][0] <= 0.0 <= row["difference_95"][1])
        summary["statistics"][name] = row
    ha = [np.bincount(r["activity"][1].astype(int)) for r in runs]
    width = max(len(h) for h in ha)
    summary["activity_pdf"] = {label: (np.pad(h, (0, width - len(h))) / h.sum()).tolist() for label, h in zip(["base", "saving"], ha)}
    summary["files"] = [a.base, a.saving]
    os.makedirs(a.out, exist_ok=True)
    with open(os.path.join(a.out, "summary.json"), "w") as f:
        json.dump(summary, f, indent=1)
    lines = [f"# {os.path.basename(a.saving)} against {os.path.basename(a.base)}", "",
             f"Window {a.t0:g}–{t1:g} s, {n_blocks} blocks of {BLOCK:g} s, 2,000 block-bootstrap resamples.", "",
             "| statistic | base (95 %) | saving (95 %) | difference (95 %) | passes |", "|---|---|---|---|---|"]
    for name, row in summary["statistics"].items():
        f3 = lambda v: f"{v:.4g}"
        lines.append(f"| {name} | {f3(row['base'])} [{f3(row['base_95'][0])}, {f3(row['base_95'][1])}] | {f3(row['saving'])} [{f3(row['saving_95'][0])}, {f3(row['saving_95'][1])}] | {f3(row['difference'])} [{f3(row['difference_95'][0])}, {f3(row['difference_95'][1])}] | {'yes' if row['passes'] else 'no'} |")
    with open(os.path.join(a.out, "report.md"), "w") as f:
        f.write("\n".join(lines) + "\n")
    print("\n".join(lines))


BLOCK = 0.1
if __name__ == "__main__":
    main()
