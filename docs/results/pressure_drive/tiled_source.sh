#!/bin/bash
# Issue 14, part 4: the start of the full-size case 4 (case4_tiled.ron), reduced case 4's state at
# its latest checkpoint, run on for 0.002 s into runs/case4_tile_source.h5 so that the file holds
# a closing snapshot and field to repeat into the 3 x 3 tiles:
#   bash docs/results/pressure_drive/tiled_source.sh [BEDLOAD]
# Run from the repository root (runs/ a link to a folder outside it). Leaves case 4 alone.
set -euo pipefail
B=${1:-bedload}
cp runs/pressure_case_4.checkpoint.h5 runs/case4_tile_source.checkpoint.h5
t=$(python3 -c "import h5py; print(h5py.File('runs/case4_tile_source.checkpoint.h5', 'r').attrs['time'] + 0.002)")
# A scene of the same run (only its end and output differ) beside case4.ron, removed afterwards.
scene=docs/results/pressure_drive/case4_tile_source.ron
trap 'rm -f $scene' EXIT
sed -e "s/duration: 120.0, until_stationary: Some(UntilStationary(span: 20.0))/duration: $t/" \
    -e 's#runs/pressure_case_4.h5"#runs/case4_tile_source.h5"#' docs/results/pressure_drive/case4.ron > $scene
rm -f runs/case4_tile_source.h5
$B run $scene --threads 1 --resume runs/case4_tile_source.checkpoint.h5 --out runs/case4_tile_source.h5 > runs/case4_tile_source.log 2>&1
