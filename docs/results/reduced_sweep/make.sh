#!/bin/bash
# Issue 14, part 4: the sweep over the reduced cases, each from its run file in runs/ (a copy: a
# run may be writing its file) or, where the run file is gone or has not yet gone as far, from
# the report `report_case.sh` wrote of it (docs/results/pressure_drive/case<N>_stationary/sweep.json,
# with its figures):
#   bash docs/results/reduced_sweep/make.sh [BEDLOAD]       (MIN_RECORD=S: leave out runs shorter than S s; 5)
# Writes docs/results/reduced_sweep/: sweep.json (`analyze sweep --json`), sweep.txt, report.md,
# the sweep's PNG figures and each run's own under <run>/ (the SVGs are left out of the
# repository; the same command makes them), cases.txt: which cases it found, where from, and
# how far each had run, and table.md: the README's table (`table.py`).
set -euo pipefail
B=${1:-bedload}
out=docs/results/reduced_sweep
tmp=$(mktemp -d)
inputs=()
: > $tmp/cases.txt
for case in 0A 0B 1 2 3 4 5 6; do
  run=runs/pressure_case_${case}.h5
  report=docs/results/pressure_drive/case${case}_stationary/sweep.json
  [ -f $run ] && cp $run $tmp/
  # Prints where the case comes from and exits 10 for its run file, 11 for its report, 12 for
  # neither (a failure exits 1).
  set +e
  python3 - $tmp/pressure_case_${case}.h5 $report $case ${MIN_RECORD:-5} >> $tmp/cases.txt <<'PY'
import h5py, json, os, sys
copy, report, case, min_record = sys.argv[1], sys.argv[2], sys.argv[3], float(sys.argv[4])
reported = json.load(open(report))["runs"][0] if os.path.exists(report) else None
def run_line():
    f = h5py.File(copy, "r")
    t = f["statistics/time"][-1] if len(f["statistics/time"]) else 0.0
    ended = ", ended by its stationarity rule" if "stationary_judged_at" in f["statistics"].attrs else ""
    return t, f"{t:.2f} s of 120 s recorded (status: {f.attrs['status']}{ended})"
if os.path.exists(copy):
    t, line = run_line()
    if t >= min_record and (reported is None or t >= (reported.get("record_end") or 0.0)):
        print(f"case {case}: run file, {line}")
        sys.exit(10)
    why = f"run file at {line}, shorter than " + ("its report's" if reported else f"{min_record:g} s")
else:
    why = "no run file"
if reported:
    ended = ", ended by its stationarity rule" if reported.get("ended_stationary") else ""
    print(f"case {case}: {report} ({why}), {reported['record_end']:.2f} s of 120 s recorded (status: {reported['status']}{ended})")
    sys.exit(11)
print(f"case {case}: {why}; no report, left out")
sys.exit(12)
PY
  from=$?
  set -e
  case $from in
    10) inputs+=($tmp/pressure_case_${case}.h5) ;;
    11) inputs+=($report) ;;
    12) ;;
    *) echo "make.sh: reading case $case failed" >&2; exit 1 ;;
  esac
done
# Made aside and moved in only when whole: a copy caught mid-write fails here and leaves the
# folder as it was (run the script again).
new=$tmp/out
mkdir $new
$B analyze sweep "${inputs[@]}" --json > $new/sweep.json
$B analyze sweep "${inputs[@]}" --plots $new > $new/sweep.txt
cp $tmp/cases.txt $new/cases.txt
python3 $out/table.py $new/sweep.json > $new/table.md
sed -i "s|$tmp/|runs/|g" $new/sweep.json $new/sweep.txt $new/report.md
find $new -name '*.svg' -delete
find $out -mindepth 1 ! -name make.sh ! -name table.py ! -name README.md -delete
cp -r $new/. $out/
rm -rf $tmp
