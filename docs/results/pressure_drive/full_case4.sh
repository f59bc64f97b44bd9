#!/bin/bash
# Issue 14, part 4: the full-size case from wherever it stands, on one core:
#   nohup bash docs/results/pressure_drive/full_case4.sh BEDLOAD &
# Reduced case 4 runs from its spin-up to 20.5 s (the state the 3 x 3 box was started from on
# 2026-12-22, before the run files were lost), `tiled_source.sh` repeats that state into the
# tiles, and `case4_tiled.ron` runs, each step resumed from its checkpoint when there is one.
# Reduced case 4 may later go on to its 120 s with `chain.sh 4`. Run from the repository root.
set -euo pipefail
B=${1:?"the bedload binary"}
here=docs/results/pressure_drive
mkdir -p runs
[ -f runs/paper_reduced_bed.h5 ] || $B run scenes/paper_reduced_bed_pour.ron --threads 1 > runs/pour.log 2>&1
[ -f runs/paper_reduced_flow.h5 ] || $B run scenes/paper_reduced_flow.ron --threads 1 > runs/flow.log 2>&1
spinup=runs/pressure_case_4_spinup
if [ ! -f $spinup.done ]; then
  if [ -f $spinup.checkpoint.h5 ] && [ -f $spinup.h5 ]; then
    $B run $here/case4_spinup.ron --threads 1 --resume $spinup.checkpoint.h5 >> runs/spinup4.log 2>&1
  else
    $B run $here/case4_spinup.ron --threads 1 > runs/spinup4.log 2>&1
  fi
  touch $spinup.done
fi
if [ ! -f runs/case4_tile_source.done ]; then
  # The same run as case4.ron, ending at 20.5 s; a scene beside it, removed afterwards.
  scene=$here/case4_to_20_5.ron
  trap 'rm -f $scene' EXIT
  sed -e "s/duration: 120.0, until_stationary: Some(UntilStationary(span: 20.0))/duration: 20.5/" $here/case4.ron > $scene
  if [ -f runs/pressure_case_4.checkpoint.h5 ]; then
    $B run $scene --threads 1 --resume runs/pressure_case_4.checkpoint.h5 >> runs/case4.log 2>&1
  else
    $B run $scene --threads 1 > runs/case4.log 2>&1
  fi
  bash $here/tiled_source.sh $B 4
  touch runs/case4_tile_source.done
fi
tiled=runs/pressure_case_4_tiled
if [ -f $tiled.checkpoint.h5 ]; then
  $B run $here/case4_tiled.ron --threads 1 --resume $tiled.checkpoint.h5 >> runs/case4_tiled.log 2>&1
else
  $B run $here/case4_tiled.ron --threads 1 > runs/case4_tiled.log 2>&1
fi
touch $tiled.done
