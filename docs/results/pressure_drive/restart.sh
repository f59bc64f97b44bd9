#!/bin/bash
# Issue 14: start the two cores' queues (`queue.sh`) again in the background, e.g. after a new
# session; each case goes on from its checkpoint, or from nothing if runs/ lost it:
#   bash docs/results/pressure_drive/restart.sh BEDLOAD "1 2 5" "0A 0B"
# Run from the repository root. Makes runs/ a link to ~/runs/reduced if it is missing. Core B
# waits until core A's first case has begun its spin-up, so that the pour and the unladen flow
# both queues share are made once.
set -euo pipefail
B=${1:?"the bedload binary, then core A's cases, then core B's, each quoted"}
A=${2:?"core A's cases, e.g. \"1 2 5\""}
C=${3:?"core B's cases, e.g. \"0A 0B\""}
if pgrep -f "pressure_drive/queue.sh" > /dev/null; then
  echo "a queue is already running:" >&2
  pgrep -af "pressure_drive/queue.sh" >&2
  exit 1
fi
mkdir -p ~/runs/reduced
[ -e runs ] || ln -sfn ~/runs/reduced runs
first=${A%% *}
nohup sh -c "bash docs/results/pressure_drive/queue.sh $B $A" > /dev/null 2>&1 &
nohup sh -c "while [ ! -f runs/spinup$first.log ]; do sleep 10; done; bash docs/results/pressure_drive/queue.sh $B $C" > /dev/null 2>&1 &
echo "core A: $A; core B: $C (logs in runs/)"
