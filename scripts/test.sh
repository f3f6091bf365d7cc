#!/usr/bin/env bash
# Runs every check CI runs: formatting, clippy (native and wasm32), the whole test suite, the
# wasm32 build of the wasm-compatible crates, and the dependency guard. Installs what it needs
# (idempotently): the wasm32 target, rustfmt/clippy components, cargo-nextest if missing.
set -euo pipefail
cd "$(dirname "$0")/.."

step() { printf '\n==> %s\n' "$*"; }

step "toolchain components"
rustup component add rustfmt clippy >/dev/null 2>&1 || true
rustup target add wasm32-unknown-unknown >/dev/null
if ! cargo nextest --version >/dev/null 2>&1; then
  cargo install --locked cargo-nextest
fi

# Crates that must stay free of GUI, rerun, threads and the file system, and build for wasm32.
WASM_CRATES=(umbra_engine)

step "cargo fmt --check"
cargo fmt --all --check

step "clippy (native, all targets)"
cargo clippy --workspace --all-targets --locked -- -D warnings

step "clippy (wasm32) for ${WASM_CRATES[*]}"
for crate in "${WASM_CRATES[@]}"; do
  cargo clippy -p "$crate" --target wasm32-unknown-unknown --locked -- -D warnings
done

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

step "tests (nextest)"
cargo nextest run --workspace --locked --no-fail-fast

step "doc tests"
cargo test --workspace --doc --locked

step "wasm32 build of ${WASM_CRATES[*]}"
for crate in "${WASM_CRATES[@]}"; do
  cargo check -p "$crate" --target wasm32-unknown-unknown --locked
done

step "all checks passed"
