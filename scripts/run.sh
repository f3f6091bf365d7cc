#!/usr/bin/env bash
# Builds the `umbra` CLI and runs the Fig 2.5 pick-and-place tree against a conveyor whose green
# cube is missing at first (it arrives at tick 12), printing the status of every ticked node.
set -euo pipefail
cd "$(dirname "$0")/.."
cargo run --release --locked -p umbra -- tree run assets/trees/pick_and_place_reactive.json \
  --kb assets/kb/conveyor_missing_green.json --script assets/scripts/conveyor.json --ticks 16 --show-kb "$@"
