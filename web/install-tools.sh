#!/usr/bin/env bash
# Installs (idempotently) what the web build of Umbra Studio needs: the wasm32 target; Trunk and
# wasm-bindgen-cli at the versions the workspace pins, built from crates.io (nothing downloads a
# binary); and from npm (web/package-lock.json) binaryen's wasm-opt, which Trunk runs on the
# module (`data-wasm-opt` in web/index.html; npm's binaryen is the upstream build compiled to
# wasm and run by Node.js — Debian's binaryen 108 produces a module Chromium rejects), and
# playwright-core for the browser tests. Trunk and wasm-bindgen-cli are built without TLS:
# everything they fetch or serve is local (Trunk runs `--offline` and serves on 127.0.0.1), and
# rustls with its `ring` C build is a large part of their build. Trunk is also built without its
# update check, unoptimised (its speed does not matter: it runs cargo); wasm-bindgen at
# opt-level 1, without LTO.
# Sourced by scripts/run.sh and scripts/test.sh: defines `install_web_tools`.

TRUNK_VERSION=0.21.14
WASM_BINDGEN_VERSION=0.2.130

# The web build optimizes for size (`env "${WEB_BUILD_ENV[@]}" trunk build --release`): fat LTO,
# one codegen unit, opt-level s — 12.3 → 8.9 MB raw, 4.3 → 3.5 MB gzip (9.4 MB / 3.6 MB with the
# simulated cells). Only this build uses it.
# shellcheck disable=SC2034 # used by the scripts that source this file
WEB_BUILD_ENV=(CARGO_PROFILE_RELEASE_LTO=true CARGO_PROFILE_RELEASE_CODEGEN_UNITS=1 CARGO_PROFILE_RELEASE_OPT_LEVEL=s)

install_web_tools() {
  rustup target add wasm32-unknown-unknown >/dev/null
  # Tools are built outside this workspace: without a clippy wrapper the caller may have set.
  local fast_build=(env -u RUSTC_WORKSPACE_WRAPPER -u CLIPPY_ARGS CARGO_PROFILE_RELEASE_LTO=false CARGO_PROFILE_RELEASE_CODEGEN_UNITS=16 CARGO_PROFILE_RELEASE_OPT_LEVEL=1)
  if [[ "$(trunk --version 2>/dev/null)" != "trunk $TRUNK_VERSION" ]]; then
    echo "installing trunk $TRUNK_VERSION (a few minutes, once)"
    # Unoptimised: Trunk only starts cargo and wasm-bindgen and copies files, and its ~300
    # dependencies build in a fraction of the time.
    env -u RUSTC_WORKSPACE_WRAPPER -u CLIPPY_ARGS CARGO_PROFILE_RELEASE_LTO=false CARGO_PROFILE_RELEASE_CODEGEN_UNITS=256 \
      CARGO_PROFILE_RELEASE_OPT_LEVEL=0 cargo install --locked trunk --version "$TRUNK_VERSION" --no-default-features
  fi
  if [[ "$(wasm-bindgen --version 2>/dev/null)" != "wasm-bindgen $WASM_BINDGEN_VERSION" ]]; then
    echo "installing wasm-bindgen-cli $WASM_BINDGEN_VERSION (a few minutes, once)"
    # Not --locked: its lockfile names a crate version the registry lacks. Without TLS (only its
    # test runner talks HTTP, to a local WebDriver).
    "${fast_build[@]}" cargo install wasm-bindgen-cli --version "$WASM_BINDGEN_VERSION" --no-default-features
  fi
  local web_dir
  web_dir="$(cd "$(dirname "${BASH_SOURCE[0]}")" && pwd)"
  if ! (cd "$web_dir" && npm ls --silent >/dev/null 2>&1); then
    npm ci --prefix "$web_dir" --no-audit --no-fund --loglevel=error
  fi
  # Trunk finds wasm-opt on the PATH.
  export PATH="$web_dir/node_modules/.bin:$PATH"
}
