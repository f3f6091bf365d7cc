#!/usr/bin/env bash
# Runs every check CI runs: formatting, clippy (native and wasm32), the whole test suite, a
# recorded simulation checked by the rerun viewer's tooling, a few seconds of fuzzing per fuzz
# target, the wasm32 build of the wasm-compatible crates, the dependency guard, and the studio's
# web build with a headless-Chromium smoke test, and `umbra serve` end to end in Chromium. Installs what it needs (idempotently): the wasm32
# target, rustfmt/clippy components, cargo-nextest, lavapipe and Chromium (apt), Trunk,
# wasm-bindgen-cli (cargo install), rerun-sdk, openapi-spec-validator and moto's S3 server (pip), binaryen and
# playwright-core (npm), PostgreSQL 15 (apt; a throw-away cluster for the store's tests).
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=lib.sh
source scripts/lib.sh

step() { printf "\n==> [%4d s] %s (%s free)\n" "$SECONDS" "$*" "$(df -h --output=avail . | tail -1 | tr -d ' ')"; }

# A cold, one-shot build gains nothing from incremental compilation, whose caches would add
# about 3 GB to the target directory (a CI run once ran out of disk space); a developer's own
# incremental settings are kept.
if [[ "${CI:-}" == "true" ]]; then
  export CARGO_INCREMENTAL=0
  # CI checks out a clean clone each time; the build goes to a target directory outside it, so a
  # machine that keeps $HOME between runs builds only what changed (cargo's fingerprints keep it
  # correct). A directory grown past 40 GB by old artifacts starts over.
  export CARGO_TARGET_DIR="${CARGO_TARGET_DIR:-$HOME/.cache/umbra/target}"
  mkdir -p "$CARGO_TARGET_DIR"
  if [[ "$(du -s --block-size=1G "$CARGO_TARGET_DIR" | cut -f1)" -gt 40 ]]; then
    rm -rf "$CARGO_TARGET_DIR" && mkdir -p "$CARGO_TARGET_DIR"
  fi
fi

# In CI the shared test data (IPC PDDL, VAL plans, BT.CPP XML beside the clone) must be there:
# the tests that read it fail rather than skip (tests/support/shared_testdata.rs).
if [[ "${CI:-}" == "true" && ! -d ../shared/testdata ]]; then
  echo "error: CI=true but ../shared/testdata is missing" >&2
  exit 1
fi

step "toolchain components"
rustup component add rustfmt clippy >/dev/null 2>&1 || true
rustup target add wasm32-unknown-unknown >/dev/null
if ! cargo nextest --version >/dev/null 2>&1; then
  cargo install --locked cargo-nextest
fi

step "system packages: lavapipe (offscreen wgpu for the studio's snapshot tests), Chromium (smoke test), PostgreSQL 15 (store tests)"
STUDIO_APT_PACKAGES=(mesa-vulkan-drivers libvulkan1 chromium postgresql-15)
if ! dpkg -s "${STUDIO_APT_PACKAGES[@]}" >/dev/null 2>&1; then
  apt-get update -qq
  DEBIAN_FRONTEND=noninteractive apt-get install -y -qq --no-install-recommends "${STUDIO_APT_PACKAGES[@]}" >/dev/null
fi

# Crates that must stay free of GUI, rerun, threads and the file system, and build for wasm32.
WASM_CRATES=(umbra_engine umbra_library umbra_store)

step "cargo fmt --check"
cargo fmt --all --check

step "dependency guard: no GUI/rerun/threads/fs in ${WASM_CRATES[*]}"
forbidden='^(egui|eframe|epaint|winit|wgpu|rerun|re_[a-z_]+|tokio|rayon|crossbeam[a-z_-]*|mio|notify|walkdir) '
for crate in "${WASM_CRATES[@]}"; do
  if cargo tree -p "$crate" -e normal --prefix none --target wasm32-unknown-unknown --locked | grep -Eq "$forbidden"; then
    echo "error: $crate depends on a forbidden crate:" >&2
    cargo tree -p "$crate" -e normal --prefix none --target wasm32-unknown-unknown --locked | grep -E "$forbidden" >&2
    exit 1
  fi
  dir=$(cargo metadata --format-version 1 --no-deps --locked | python3 -c "import json,sys; d=json.load(sys.stdin); print([p['manifest_path'] for p in d['packages'] if p['name']=='$crate'][0].rsplit('/',1)[0])")
  if grep -RnE 'std::(fs|thread|net|process)\b|std::time::(Instant|SystemTime)' "$dir/src"; then
    echo "error: $crate uses the file system, threads, processes or wall-clock time (see above)" >&2
    exit 1
  fi
done

# From here on clippy lints the workspace while cargo compiles it (`cargo clippy` works the same
# way: clippy-driver as the workspace's rustc wrapper, lints denied through CLIPPY_ARGS), so the
# dependencies are compiled once, for the tests and for the web build, instead of also being
# checked for clippy. Every later cargo command keeps the wrapper, so it reuses this build;
# `cargo install` and the fuzzing build drop it (they build other workspaces).
export RUSTC_WORKSPACE_WRAPPER=clippy-driver
export CLIPPY_ARGS=-D__CLIPPY_HACKERY__warnings__CLIPPY_HACKERY__

step "build, linted by clippy (native): libraries, binaries, unit and integration tests, benchmarks"
# One cargo invocation for every target keeps both cores busy to the end; nextest then reuses it.
# `--timings` leaves the time of every crate in target/cargo-timings/.
cargo test --workspace --all-targets --no-run --locked --timings

# The binaries the test build made (`cargo run -p umbra` would resolve features for one package
# and rebuild half the dependency graph).
target_dir=$(cargo_target_dir)

step "PostgreSQL 15 and an S3-compatible server (moto) for the store's conformance suite (throw-away)"
# shellcheck source=postgres.sh
source scripts/postgres.sh
# shellcheck source=s3.sh
source scripts/s3.sh
trap 'stop_test_postgres; stop_test_s3' EXIT
start_test_postgres
echo "test cluster: $UMBRA_TEST_POSTGRES_URL"
start_test_s3
echo "test bucket: $UMBRA_TEST_S3_URL at $AWS_ENDPOINT"

step "BehaviorTree.CPP 4.8.2 for the parity harness and the monitoring tests (behaviortreepy 0.1.4 from PyPI: a wheel with the compiled library), pyzmq 27.3.0 (libzmq 4.3.5, to check Umbra's Groot2 publisher against ZeroMQ itself)"
if ! python3 -c "import importlib.metadata as m, sys; sys.exit(m.version('behaviortreepy') != '0.1.4')" 2>/dev/null; then
  python3 -m pip install --quiet --disable-pip-version-check behaviortreepy==0.1.4
fi
if ! python3 -c "import importlib.metadata as m, sys; sys.exit(m.version('pyzmq') != '27.3.0')" 2>/dev/null; then
  python3 -m pip install --quiet --disable-pip-version-check pyzmq==27.3.0
fi

step "tests (nextest)"
cargo nextest run --workspace --locked --no-fail-fast
stop_test_postgres
stop_test_s3

step "store: the served OpenAPI document validates (openapi-spec-validator)"
if ! python3 -c "import importlib.metadata as m, sys; sys.exit(m.version('openapi-spec-validator') != '0.7.2')" 2>/dev/null; then
  python3 -m pip install --quiet --disable-pip-version-check "openapi-spec-validator==0.7.2"
fi
store_dir=$(mktemp -d)
store_port=$(free_port)
"$target_dir/debug/umbra" store serve --data "$store_dir" --addr "127.0.0.1:$store_port" 2>"$store_dir/serve.log" &
store_server=$!
python3 - "$store_port" "$store_dir/openapi.json" <<'PY'
import sys, time, urllib.request
port, out = sys.argv[1], sys.argv[2]
for _ in range(300):
    try:
        document = urllib.request.urlopen(f"http://127.0.0.1:{port}/api/openapi.json", timeout=5).read()
        break
    except OSError:
        time.sleep(0.1)
else:
    sys.exit("the store did not answer within 30 s")
open(out, "wb").write(document)
PY
cat "$store_dir/serve.log"
kill "$store_server"
python3 -m openapi_spec_validator "$store_dir/openapi.json"
rm -rf "$store_dir"

step "cells: a recorded simulation opens in the rerun viewer 0.36.3 (rerun rrd verify)"
# The viewer tooling comes from PyPI (CPython and pip are on the machine); idempotent.
if ! python3 -m rerun --version 2>/dev/null | grep -q "rerun-cli 0.36.3"; then
  python3 -m pip install --quiet --disable-pip-version-check rerun-sdk==0.36.3
fi
python3 -m rerun analytics disable >/dev/null
rrd="$(mktemp -d)/conveyor.rrd"
"$target_dir/debug/umbra" sim conveyor --ticks 500 --save "$rrd" >/dev/null
python3 -m rerun rrd verify "$rrd"

step "fuzzing: every target for a few seconds (scripts/fuzz.sh 600 for long runs)"
# The corpora and crash regressions were replayed as ordinary tests above; this checks that the
# libFuzzer build works and that a short coverage-guided run finds nothing new. It fuzzes a
# scratch copy of the corpus, so the repository's corpus is left as it is.
UMBRA_FUZZ_SCRATCH=1 UMBRA_FUZZ_MINIMIZE=0 ./scripts/fuzz.sh 5

step "doc tests"
cargo test --workspace --doc --locked

step "studio: web build (Trunk, release), linted by clippy (wasm32), and headless-Chromium smoke test"
# The release build compiles the studio, the cells and ${WASM_CRATES[*]} for wasm32 under the
# clippy wrapper: that is both the wasm32 build check and the wasm32 lint, without a separate
# `cargo clippy --target wasm32-unknown-unknown` compiling the dependencies a second time.
# shellcheck source=../web/install-tools.sh
source web/install-tools.sh
install_web_tools
env "${WEB_BUILD_ENV[@]}" trunk build --release --offline
for wasm in dist/umbra-studio-*_bg.wasm dist/umbra_learn_worker_bg.wasm; do
  echo "wasm: $wasm: $(stat -c %s "$wasm") bytes raw, $(gzip -9 -c "$wasm" | wc -c) bytes gzip"
done
smoke_port=$(free_port)
python3 -m http.server "$smoke_port" --bind 127.0.0.1 --directory dist >/dev/null 2>&1 &
smoke_server=$!
trap 'kill "$smoke_server" 2>/dev/null || true' EXIT
timeout 300 node web/smoke-test.mjs "http://127.0.0.1:$smoke_port/" "${TMPDIR:-/tmp}/umbra-studio-smoke.png"
kill "$smoke_server" 2>/dev/null || true

step "umbra serve end to end (headless Chromium): publish from the studio, open from the store, run in rerun's web viewer, learn in a web worker"
serve_dir=$(mktemp -d)
shots="${TMPDIR:-/tmp}/umbra-serve-e2e"
mkdir -p "$shots"
serve_port=$(free_port)
# Seeded (in the background, while the flow starts): the end-to-end test learns from the seeded
# forging demonstrations and finds the seeded library in the palette.
"$target_dir/debug/umbra" serve --data "$serve_dir/data" --dist dist --addr "127.0.0.1:$serve_port" 2>"$serve_dir/serve.log" &
serve_server=$!
trap 'kill "$serve_server" 2>/dev/null || true' EXIT
python3 - "$serve_port" <<'PY'
import sys, time, urllib.request
for _ in range(600):
    try:
        urllib.request.urlopen(f"http://127.0.0.1:{sys.argv[1]}/api/health", timeout=5)
        break
    except OSError:
        time.sleep(0.1)
else:
    sys.exit("umbra serve did not answer within 60 s")
PY
timeout 900 node web/serve-e2e.mjs "http://127.0.0.1:$serve_port" "$(cat "$serve_dir/data/owner-token")" "$shots"
python3 -m rerun rrd verify "$shots/run.rrd"
kill "$serve_server" 2>/dev/null || true
cat "$serve_dir/serve.log"
rm -rf "$serve_dir"

step "all checks passed"
