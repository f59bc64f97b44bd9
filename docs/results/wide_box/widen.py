"""Issue 14: a start state for a reduced case in a box twice as wide, made from a run of the
reduced box: the last snapshot's grains and the last flow field, each laid twice side by side in
y (the copy at y + l_y), with a seeded perturbation of 2 % of the fluctuations' rms added to the
copy's velocity so that the two halves do not stay mirror images. Writes only what a `Run`
placement and a `File` initial read (/snapshots/000000, /flow/fields/000000).

    pip install h5py numpy
    python3 docs/results/wide_box/widen.py runs/reduced_long_case_1.h5 runs/wide_case_1_start.h5
"""
import sys

import h5py
import numpy as np


def last(group):
    return group[sorted(group.keys())[-1]]


def main(source, target, seed=14):
    f = h5py.File(source, "r")
    ly = float(f.attrs["ly"])
    snapshot = last(f["snapshots"])
    x, v, w = (snapshot[n][()] for n in ("position", "velocity", "angular_velocity"))
    field = last(f["flow/fields"])
    u, vf, wf = (field[n][()] for n in ("u", "v", "w"))
    print(f"{source}: {len(x)} grains at t = {snapshot.attrs['time']:.6f} s; field {u.shape} at t = {field.attrs.get('time', float('nan'))}")
    copy = x.copy()
    copy[:, 1] += ly
    rng = np.random.default_rng(seed)
    out = h5py.File(target, "w")
    out.attrs["note"] = f"{source} widened twice in y by docs/results/wide_box/widen.py (seed {seed})"
    g = out.create_group("snapshots/000000")
    g["position"] = np.vstack([x, copy])
    g["velocity"] = np.vstack([v, v])
    g["angular_velocity"] = np.vstack([w, w])
    h = out.create_group("flow/fields/000000")
    for name, a in (("u", u), ("v", vf), ("w", wf)):
        # Fluctuations about each plane's mean set the perturbation's size.
        rms = np.sqrt(((a - a.mean(axis=(1, 2), keepdims=True)) ** 2).mean())
        second = a + 0.02 * rms * rng.standard_normal(a.shape)
        if name == "w":
            second[0] = 0.0
            second[-1] = 0.0
        h[name] = np.concatenate([a, second], axis=1)
    out.close()
    print(f"wrote {target}: {2 * len(x)} grains, field {h5py.File(target, 'r')['flow/fields/000000/u'].shape}")


if __name__ == "__main__":
    main(sys.argv[1], sys.argv[2])
