#!/usr/bin/env bash
# Helpers shared by the scripts (sourced, not run).

# The target directory cargo builds into, for the workspace or the manifest given as $1
# (honours CARGO_TARGET_DIR and the cargo configuration).
cargo_target_dir() {
  cargo metadata --format-version 1 --no-deps --locked ${1:+--manifest-path "$1"} |
    python3 -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])'
}

# A TCP port on 127.0.0.1 that is free right now.
free_port() {
  python3 -c 'import socket; s = socket.socket(); s.bind(("127.0.0.1", 0)); print(s.getsockname()[1])'
}
