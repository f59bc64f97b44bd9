"""Whether two run files hold the same bits: every dataset of the first is in the second with the
same shape and bytes (wall-clock datasets excepted). How the idle-sleeper change of stop 18 was
checked against the binary before it:

    pip install h5py numpy
    bedload_before run A.ron && bedload run B.ron    # the same scene, output paths apart
    python3 docs/results/quiescence_part4/same_bits.py A.h5 B.h5
"""
import sys

import h5py
import numpy as np

WALL_CLOCK = ("wall", "elapsed", "steps_per")


def main(first, second):
    a, b = h5py.File(first, "r"), h5py.File(second, "r")
    names = []
    a.visititems(lambda n, o: names.append(n) if isinstance(o, h5py.Dataset) else None)
    differ = 0
    for n in names:
        if n not in b:
            print("missing", n)
            differ += 1
            continue
        x, y = a[n][()], b[n][()]
        if isinstance(x, np.ndarray):
            same = x.shape == y.shape and x.dtype == y.dtype and x.tobytes() == y.tobytes()
        else:
            same = x == y
        if not same and not any(w in n for w in WALL_CLOCK):
            print("differs", n)
            differ += 1
    print(f"{len(names)} datasets, {differ} differ")
    return 1 if differ else 0


if __name__ == "__main__":
    sys.exit(main(sys.argv[1], sys.argv[2]))
