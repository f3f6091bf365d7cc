#!/usr/bin/env bash
# Monitoring a running BehaviorTree.CPP 4.8.2 process (groot2/benches/monitor.rs): attach latency
# and update rate on a 1,000-node tree published at 100 Hz, against what the process logs
# itself. The studio's frame time while it shows such a run is `frame/monitor` in
# studio/benches/frame.rs (`cargo bench --bench frame -- frame/monitor`). Installs
# behaviortreepy if missing.
#
#     scripts/bench-groot2.sh
set -euo pipefail
cd "$(dirname "$0")/.."
if ! python3 -c "import importlib.metadata as m, sys; sys.exit(m.version('behaviortreepy') != '0.1.4')" 2>/dev/null; then
  python3 -m pip install --quiet --disable-pip-version-check behaviortreepy==0.1.4
fi
cargo bench --locked --workspace --bench monitor
