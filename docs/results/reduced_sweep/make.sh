#!/bin/bash
# Issue 14, part 4: the sweep over the reduced cases that have a run file in runs/, from copies
# (a run may be writing its file), named as the runs so that the table and figures carry the cases:
#   bash docs/results/reduced_sweep/make.sh [BEDLOAD]       (MIN_RECORD=S: leave out runs shorter than S s; 5)
# Writes docs/results/reduced_sweep/: sweep.json (`analyze sweep --json`), sweep.txt, report.md,
# the sweep's PNG figures and each run's own under <run>/ (the SVGs are left out of the
# repository; the same command makes them), and cases.txt: which cases it found, and how far
# each had run.
set -euo pipefail
B=${1:-bedload}
out=docs/results/reduced_sweep
tmp=$(mktemp -d)
copies=()
: > $tmp/cases.txt
for case in 0A 0B 1 2 3 4 5 6; do
  run=runs/pressure_case_${case}.h5
  if [ -f $run ]; then
    cp $run $tmp/
    # A run with less than MIN_RECORD seconds has no second half to speak of: listed, not swept.
    if python3 - $tmp/pressure_case_${case}.h5 $case ${MIN_RECORD:-5} >> $tmp/cases.txt <<'PY'
import h5py, sys
f = h5py.File(sys.argv[1], "r")
t = f["statistics/time"][-1] if len(f["statistics/time"]) else 0.0
long_enough = t >= float(sys.argv[3])
ended = ", ended by its stationarity rule" if "stationary_judged_at" in f["statistics"].attrs else ""
print(f"case {sys.argv[2]}: {t:.2f} s of 120 s recorded (status: {f.attrs['status']}{ended})" + ("" if long_enough else f"; under {sys.argv[3]} s, left out"))
sys.exit(0 if long_enough else 1)
PY
    then
      copies+=($tmp/pressure_case_${case}.h5)
    fi
  else
    echo "case $case: no run yet" >> $tmp/cases.txt
  fi
done
# Made aside and moved in only when whole: a copy caught mid-write fails here and leaves the
# folder as it was (run the script again).
new=$tmp/out
mkdir $new
$B analyze sweep "${copies[@]}" --json > $new/sweep.json
$B analyze sweep "${copies[@]}" --plots $new > $new/sweep.txt
cp $tmp/cases.txt $new/cases.txt
sed -i "s|$tmp/|runs/|g" $new/sweep.json $new/sweep.txt $new/report.md
find $new -name '*.svg' -delete
find $out -mindepth 1 ! -name make.sh ! -name README.md -delete
cp -r $new/. $out/
rm -rf $tmp
