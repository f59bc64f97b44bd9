#!/bin/bash
# Issue 14: one fixed-gradient case's statistics over its stationary span (or, until it has one,
# its second half), with their 95 % block-bootstrap intervals, from a copy of its run file:
#   bash docs/results/pressure_drive/report_case.sh 4 [BEDLOAD]
# Writes docs/results/pressure_drive/case<N>_stationary/: sweep.json (`analyze sweep --json`),
# sweep.txt, online.txt (`analyze online --from stationary`), report.md and the PNG figures
# (the SVGs are left out of the repository; the same command makes them).
set -euo pipefail
case=${1:?"which case: 0A 0B 1 2 3 4 5 6"}
B=${2:-bedload}
out=docs/results/pressure_drive/case${case}_stationary
run=runs/pressure_case_${case}.h5
tmp=$(mktemp -d)
# The run may be writing its file: read a copy, named as the run so the figures carry the case.
copy=$tmp/pressure_case_${case}.h5
cp $run $copy
# A report of a longer record (a run file lost and begun again) is not replaced by a shorter
# one: the sweep takes each case from whichever has run further (FORCE=1 replaces it anyway).
if [ -f $out/sweep.json ] && [ -z "${FORCE:-}" ]; then
  python3 - $copy $out/sweep.json <<'PY' || { echo "report_case.sh: $out holds a longer record than $run; kept (FORCE=1 replaces it)" >&2; rm -rf $tmp; exit 1; }
import h5py, json, sys
t = h5py.File(sys.argv[1], "r")["statistics/time"][-1]
sys.exit(0 if t >= (json.load(open(sys.argv[2]))["runs"][0].get("record_end") or 0.0) else 1)
PY
fi
rm -rf $out && mkdir -p $out
$B analyze sweep $copy --json > $out/sweep.json
$B analyze sweep $copy --plots $out > $out/sweep.txt
$B analyze online $copy --from stationary > $out/online.txt
$B analyze online $copy --from stationary --json > $tmp/online.json
python3 - "$tmp/online.json" "$out/windows.json" <<'PY'
import json, sys
r = json.load(open(sys.argv[1]))
json.dump({k: r[k] for k in ["series_from", "stationarity", "stationarity_history", "uncertainty"]}, open(sys.argv[2], "w"), indent=1)
PY
sed -i "s|$copy|$run|g" $out/sweep.json $out/sweep.txt $out/online.txt $out/report.md
find $out -name '*.svg' -delete
rm -rf $tmp
