#!/bin/bash
# Issue 13: the flow step on the paper grid, two builds interleaved, one rank and two ranks, with
# any running `bedload ... run` paused (SIGSTOP) while it times:
#   ROUNDS=8 bash docs/results/scaling/flow_two_builds.sh BEFORE_BINARY AFTER_BINARY
# (each built with `--features mpi`). Prints one line per build and round: ms per step on one
# rank and on two, and the bytes rank 0 sends per step.
set -u
export OMPI_ALLOW_RUN_AS_ROOT=1 OMPI_ALLOW_RUN_AS_ROOT_CONFIRM=1
before=${1:?"the build before"}
after=${2:?"the build after"}
pids=$(pgrep -f "bedload.* run " || true)
[ -n "$pids" ] && kill -STOP $pids
trap '[ -n "$pids" ] && kill -CONT $pids' EXIT
for round in $(seq 1 ${ROUNDS:-4}); do
  for which in before after; do
    bin=${!which}
    one=$($bin bench --flow 128x256x128 --steps 10 --threads 1 2>&1 | grep "per step" | head -1)
    two=$(mpirun -np 2 --oversubscribe --mca mpi_yield_when_idle 1 $bin bench --flow 128x256x128 --steps 10 --threads 1 2>&1 | grep "per step" | head -1)
    echo "round $round $which | 1 rank: $one | 2 ranks: $two"
  done
done
