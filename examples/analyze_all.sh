#!/usr/bin/env bash
# Every `bedload analyze` mode on a small input: the shipped text inputs of examples/inputs/
# (known answers: examples/synthetic_inputs.rs) and run files made here from bundled scenes in
# seconds. Figures and report.md of each mode go to OUT/<mode> (default: analyze_examples/).
# usage: bash examples/analyze_all.sh [OUT]         (about 30 s after the build)
set -euo pipefail
cd "$(dirname "$0")/.."
out=${1:-analyze_examples}
inputs=examples/inputs
cargo build --release -q
bedload=target/release/bedload
mkdir -p "$out"
set -x
# Plain-text inputs (shipped):
$bedload analyze flux "$inputs/cantor_flux.txt" --scales 1,3,9,27,81,243 --plots "$out/flux_cantor"
$bedload analyze flux "$inputs/cascade_flux.txt" --plots "$out/flux_cascade"
$bedload analyze activity "$inputs/activity.txt" --plots "$out/activity"
$bedload analyze trajectories "$inputs/trajectories.csv" --lx 0.1 --diameter 0.0008 --plots "$out/trajectories"
# Run files, made from bundled scenes:
$bedload run scenes/coupled_tiny.ron --out "$out/coupled_tiny.h5"
$bedload analyze online "$out/coupled_tiny.h5" --plots "$out/online"
$bedload run scenes/laminar_open_channel.ron --out "$out/laminar_open_channel.h5"
$bedload analyze flow "$out/laminar_open_channel.h5" --plots "$out/flow"
for e in 0.3 0.5 0.8; do
  $bedload run "$inputs/bouncing_grains_e$e.ron" --out "$out/bouncing_grains_e$e.h5"
done
$bedload analyze run "$out/bouncing_grains_e0.5.h5" --plots "$out/run"
$bedload analyze sweep "$out"/bouncing_grains_e{0.3,0.5,0.8}.h5 --theta 0.04,0.06,0.09 --plots "$out/sweep"
