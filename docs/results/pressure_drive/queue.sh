#!/bin/bash
# Issue 14: several fixed-gradient cases one after another on one core, each from wherever it
# stands (`chain.sh`), so that a core goes on to the next case when one finishes:
#   nohup bash docs/results/pressure_drive/queue.sh BEDLOAD 5 6 3 2 &
# A path among the cases (anything with a /) is the binary for the cases after it, so that a
# case can go on with the build that began it while a new one starts with another:
#   nohup bash docs/results/pressure_drive/queue.sh ~/bedload_new 5 ~/bedload_old 0B 0A &
# Near the threshold most grains sleep and a case is cheap, so the low-θ cases go first.
# A case that fails stops its queue (its log in runs/ says why).
set -euo pipefail
B=${1:?"the bedload binary, then the cases"}
shift
for case in "$@"; do
  if [[ $case == */* ]]; then
    B=$case
    continue
  fi
  bash docs/results/pressure_drive/chain.sh "$case" "$B"
done
