#!/bin/bash
# Issue 14: a fixed-gradient case that its rule ended, run on from its last checkpoint to
# UNTIL s without `time.until_stationary`, into the same run file:
#   bash docs/results/pressure_drive/continue_case.sh 0B 120.0 ~/bedload_5ad295d
# For a case that a build before the rule's fourth condition (the flow balanced) ended, and that
# must keep that build's bits: it runs on to its 120 s, and `analyze` (a later build) judges the
# record by the whole rule. Goes on from wherever it stands; run from the repository root.
set -euo pipefail
case=${1:?"which case: 0A 0B 1 2 3 4 5 6"}
until=${2:?"the time to run to (s)"}
B=${3:-bedload}
here=docs/results/pressure_drive
scene=$here/case${case}_to_${until//./_}.ron
trap 'rm -f $scene' EXIT
sed -e "s/duration: 120.0, until_stationary: Some(UntilStationary(span: 20.0))/duration: $until/" $here/case${case}.ron > $scene
$B run $scene --threads 1 --resume runs/pressure_case_${case}.checkpoint.h5 >> runs/case${case}.log 2>&1
