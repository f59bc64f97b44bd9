#!/bin/bash
# Issue 14, part 4: the start of a full-size case (case<N>_tiled.ron), reduced case N's state at
# its latest checkpoint, run on for 0.002 s into runs/case<N>_tile_source.h5 so that the file
# holds a closing snapshot and field to repeat into the 3 x 3 tiles:
#   bash docs/results/pressure_drive/tiled_source.sh [BEDLOAD] [N]     (N: 4 unless given)
# Run from the repository root (runs/ a link to a folder outside it). Leaves case N alone.
set -euo pipefail
B=${1:-bedload}
case=${2:-4}
source=runs/case${case}_tile_source
cp runs/pressure_case_${case}.checkpoint.h5 $source.checkpoint.h5
t=$(python3 -c "import h5py; print(h5py.File('$source.checkpoint.h5', 'r').attrs['time'] + 0.002)")
# A scene of the same run (only its end and output differ) beside case<N>.ron, removed afterwards.
scene=docs/results/pressure_drive/case${case}_tile_source.ron
trap 'rm -f $scene' EXIT
sed -e "s/duration: 120.0, until_stationary: Some(UntilStationary(span: 20.0))/duration: $t/" \
    -e "s#runs/pressure_case_${case}.h5\"#runs/case${case}_tile_source.h5\"#" docs/results/pressure_drive/case${case}.ron > $scene
rm -f $source.h5
$B run $scene --threads 1 --resume $source.checkpoint.h5 --out $source.h5 > $source.log 2>&1
