#!/bin/bash
# Issue 14: one fixed-gradient case from wherever it stands, in the background if you like:
#   bash docs/results/pressure_drive/chain.sh 4 [BEDLOAD]     (BEDLOAD: the binary; default `bedload`)
# Pours the shared bed and develops the unladen flow if runs/ lacks them, spins the case up,
# then runs it at its fixed gradient, resuming from its checkpoint when there is one. Run from
# the repository root; runs/ should be a link to a folder outside the repository. Logs in runs/.
set -euo pipefail
case=${1:?"which case: 0A 0B 1 2 3 4 5 6"}
B=${2:-bedload}
here=docs/results/pressure_drive
mkdir -p runs
[ -f runs/paper_reduced_bed.h5 ] || $B run scenes/paper_reduced_bed_pour.ron --threads 1 > runs/pour.log 2>&1
[ -f runs/paper_reduced_flow.h5 ] || $B run scenes/paper_reduced_flow.ron --threads 1 > runs/flow.log 2>&1
spinup=runs/pressure_case_${case}_spinup
if [ ! -f $spinup.done ]; then
  # An interrupted spin-up goes on from its checkpoint; a finished one leaves the marker.
  if [ -f $spinup.checkpoint.h5 ] && [ -f $spinup.h5 ]; then
    $B run $here/case${case}_spinup.ron --threads 1 --resume $spinup.checkpoint.h5 >> runs/spinup${case}.log 2>&1
  else
    $B run $here/case${case}_spinup.ron --threads 1 > runs/spinup${case}.log 2>&1
  fi
  touch $spinup.done
fi
# A finished run leaves runs/pressure_case_<N>.done; a later call does nothing.
[ -f runs/pressure_case_${case}.done ] && exit 0
if [ -f runs/pressure_case_${case}.checkpoint.h5 ]; then
  $B run $here/case${case}.ron --threads 1 --resume runs/pressure_case_${case}.checkpoint.h5 >> runs/case${case}.log 2>&1
else
  $B run $here/case${case}.ron --threads 1 > runs/case${case}.log 2>&1
fi
touch runs/pressure_case_${case}.done
