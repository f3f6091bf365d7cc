#!/usr/bin/env bash
# Serves Umbra Studio to a browser: builds the web app (release, offline) and serves it on
# http://127.0.0.1:8080 (set PORT to change). It opens with embedded defaults — the thesis
# Fig 2.5 pick-and-place tree and the conveyor scenario to run it against — so there is nothing
# else to start. Installs what it needs, once: the wasm32 target, Trunk and wasm-bindgen-cli.
# The native app is `cargo run --release -p umbra_studio`.
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=../web/install-tools.sh
source web/install-tools.sh
install_web_tools
port="${PORT:-8080}"
echo "Umbra Studio will be at http://127.0.0.1:$port once built (Ctrl+C stops)."
exec env "${WEB_BUILD_ENV[@]}" trunk serve --release --offline --address 127.0.0.1 --port "$port" "$@"
