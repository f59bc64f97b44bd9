"""Issue 13: a strong-scaling model of the full paper case (case 4: 48,510 grains, 128 x 256 x 128,
120 s at the fast DEM step, 400 substeps per flow step), per flow step on P ranks of one thread.

Measured on this 2-core machine (README, "Several ranks (MPI)" and "Flow speed"), one thread:
  DEM: 4.0 s per 400 steps of the paper bed, all grains awake; 2 ranks: 1.86-1.95x;
  flow: 0.72 s per step on the paper grid; 27 transforms of the whole grid 448 ms (16.6 ms each);
  exchange: 1.2 GB/s (what the 2-rank flow run moved, its waits included);
  lists rebuilt about once per 475 DEM steps (reduced case 4 driven at U = 0.114 m/s, second half
  of docs/results/pressure_drive/case4_spinup.ron, with quiescence).
Assumed (not measured here): collective latencies of 1 us per rank for MPI_Alltoallv and 2 us x
log2 P for an allreduce or a small allgather, and that bandwidth stays 1.2 GB/s per rank.

    python3 docs/results/scaling/model.py    # prints the README's table
"""
import math

DEM_STEP = 4.0 / 400          # s per DEM step, one rank, all grains awake
SUBSTEPS = 400                # DEM steps per flow step at the fast step
FLOW_STEPS = 120.0 / 7.28e-4  # flow steps in 120 s
BANDWIDTH = 1.2e9             # B/s
GRAINS = 48_510
REBUILDS_PER_FLOW_STEP = SUBSTEPS / 475
STATE_AND_HISTORIES = 12e6    # B gathered by every rank at a rebuild
FLOW_STEP_GATHER = 192 * GRAINS  # B: every grain's state and impulse, each flow step
WHOLE_GRID_TRANSFORMS = 6 * 0.448 / 27  # s: frozen velocity back, body force forward, on every rank


def flow(p):
    """The flow model of the README (compute 1/P but the z solves over at most 11 groups, plus
    the product and velocity exchange)."""
    compute = 0.72 * (0.8 / p + 0.2 / min(p, 11))
    # N (formed from the products on the planes' owner: 3 fields where the 6 products were 280 MB)
    # 140 MB x (P - 1)/P^2; the velocity between substeps only on the planes the
    # other ranks read, 2 x 46 MB x (P - 1)/P^2; after the step the whole velocity, 46 MB x (P - 1)/P.
    sent = 0.0 if p == 1 else (140e6 + 92e6) * (p - 1) / p**2 + 46e6 * (p - 1) / p
    return compute + sent / BANDWIDTH


def collectives(p):
    """Per DEM substep: the ghost Alltoallv, and three small ones (the displacement allreduce,
    the contact counts' allgather, the ranks' agreement to go on)."""
    if p == 1:
        return 0.0
    return 1e-6 * p + 3 * 2e-6 * math.log2(p)


def step(p):
    share = 0.0 if p == 1 else (p - 1) / p
    parts = {
        "flow": flow(p),
        "DEM compute": DEM_STEP * SUBSTEPS / p,
        "DEM collectives": SUBSTEPS * collectives(p),
        "gathers": (REBUILDS_PER_FLOW_STEP * STATE_AND_HISTORIES + FLOW_STEP_GATHER) * share / BANDWIDTH,
        "unsplit transforms": WHOLE_GRID_TRANSFORMS,
    }
    return parts, sum(parts.values())


one = step(1)[1]
print("| P | flow | DEM compute | DEM collectives | gathers | unsplit transforms | s per flow step | speed-up | 120 s take |")
print("|---:|---:|---:|---:|---:|---:|---:|---:|---:|")
for p in [1, 2, 8, 16, 24, 32, 64, 256, 1024]:
    parts, total = step(p)
    days = total * FLOW_STEPS / 86400
    cells = " | ".join(f"{v:.3f}" for v in parts.values())
    print(f"| {p:,} | {cells} | {total:.3f} | {one / total:.1f} | {days:.2f} d |")
under = next(p for p in range(1, 4097) if step(p)[1] * FLOW_STEPS < 86400)
print(f"\nfewest ranks for 120 s in under a day: {under}")
