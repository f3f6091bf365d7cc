#!/usr/bin/env bash
# Coverage-guided fuzzing of every Umbra reader with libFuzzer (cargo-fuzz). The targets are the
# functions of the `umbra_fuzz` crate (fuzz/src/lib.rs); their round-trip properties are checked
# on every input. Only this fuzzing build uses nightly features (`RUSTC_BOOTSTRAP=1` for
# `-Z sanitizer`-style instrumentation flags); the product build stays on stable Rust.
#
#   scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]     default: 600 s each, every target
#
# Each target starts from its seeds (assets/ and ../shared/testdata, written to a temporary
# directory by `fuzz-seeds`) and its committed corpus (fuzz/corpus/TARGET/), which it extends;
# after the run the corpus is minimized (`cargo fuzz cmin`). With UMBRA_FUZZ_SCRATCH=1 a scratch
# copy of the corpus is fuzzed instead and nothing in the repository changes (CI's smoke run).
# A crash stops the run with the input in fuzz/artifacts/TARGET/: add it to
# fuzz/regressions/TARGET/ under a name that says what broke, with a named test in
# fuzz/tests/regressions.rs, and fix it. At the end the script prints each target's executions
# per second and coverage (libFuzzer's `cov`/`ft` counters) as a table.
set -euo pipefail
cd "$(dirname "$0")/.."

CARGO_FUZZ_VERSION=0.13.2
seconds="${1:-600}"
shift || true
all_targets=(btcpp_xml tree_json fol_formula pddl_domain pddl_problem pddl_plan kb_file demo_csv library_json)
targets=("$@")
if [[ ${#targets[@]} -eq 0 ]]; then
  targets=("${all_targets[@]}")
fi

if [[ "$(cargo fuzz --version 2>/dev/null)" != "cargo-fuzz $CARGO_FUZZ_VERSION" ]]; then
  echo "installing cargo-fuzz $CARGO_FUZZ_VERSION (once)"
  # Unoptimised: it only starts cargo and the fuzzer, and builds in a fraction of the time.
  CARGO_PROFILE_RELEASE_OPT_LEVEL=0 CARGO_PROFILE_RELEASE_CODEGEN_UNITS=256 \
    env -u RUSTC_WORKSPACE_WRAPPER -u CLIPPY_ARGS cargo install --locked cargo-fuzz --version "$CARGO_FUZZ_VERSION"
fi

seeds=$(mktemp -d)
logs=$(mktemp -d)
corpus_root=fuzz/corpus
if [[ "${UMBRA_FUZZ_SCRATCH:-0}" == "1" ]]; then
  corpus_root=$(mktemp -d)
  cp -r fuzz/corpus/. "$corpus_root/"
fi
trap 'rm -rf "$seeds" "$logs"; [[ "$corpus_root" == fuzz/corpus ]] || rm -rf "$corpus_root"' EXIT
# Built with the whole workspace's features and the test profile (whose output is `debug/`), so
# it reuses the test build's artifacts.
cargo build --quiet --locked --workspace --profile test --bin fuzz-seeds
target_dir=$(cargo metadata --format-version 1 --no-deps --locked | python3 -c 'import json, sys; print(json.load(sys.stdin)["target_directory"])')
"$target_dir/debug/fuzz-seeds" "$seeds"

export RUSTC_BOOTSTRAP=1
# No sanitizer: the code under test has no `unsafe` (the workspace denies it), so ASan would
# only slow the search down; debug assertions and overflow checks stay on.
flags=(--fuzz-dir fuzz/libfuzzer --sanitizer none --debug-assertions)
# Short runs (CI's smoke run) use the dev profile at opt-level 1, which builds in about half the
# time of the optimised build; long runs fuzz several times faster fully optimised.
if [[ "$seconds" -lt 60 ]]; then
  flags+=(--dev)
  export CARGO_PROFILE_DEV_OPT_LEVEL=1
fi
# The fuzzing workspace is built without a clippy wrapper the caller may have set.
unset RUSTC_WORKSPACE_WRAPPER CLIPPY_ARGS
cargo fuzz build "${flags[@]}"

for target in "${targets[@]}"; do
  mkdir -p "$corpus_root/$target" "fuzz/artifacts/$target"
  echo "==> fuzzing $target for $seconds s"
  cargo fuzz run "${flags[@]}" "$target" "$corpus_root/$target" "$seeds/$target" -- \
    -max_total_time="$seconds" -max_len=65536 -timeout=20 -rss_limit_mb=4096 -print_final_stats=1 \
    -artifact_prefix="fuzz/artifacts/$target/" 2>&1 | tee "$logs/$target.log" | grep -E '^(#[0-9]+[[:space:]]+(INITED|DONE|pulse)|==|stat::)' || true
  if ! grep -q "^Done [0-9]* runs\|^stat::number_of_executed_units" "$logs/$target.log"; then
    echo "error: fuzzing $target failed; the input is in fuzz/artifacts/$target/" >&2
    tail -40 "$logs/$target.log" >&2
    exit 1
  fi
  if [[ "${UMBRA_FUZZ_MINIMIZE:-1}" == "1" ]]; then
    cargo fuzz cmin "${flags[@]}" "$target" "$corpus_root/$target" >/dev/null 2>&1
  fi
done

printf '\n%-14s %12s %10s %8s %8s %8s\n' target execs execs/s cov ft corpus
for target in "${targets[@]}"; do
  log="$logs/$target.log"
  execs=$(grep -oE 'stat::number_of_executed_units: *[0-9]+' "$log" | grep -oE '[0-9]+$' || echo 0)
  rate=$(grep -oE 'stat::average_exec_per_sec: *[0-9]+' "$log" | grep -oE '[0-9]+$' || echo 0)
  last=$(grep -E '^#[0-9]+[[:space:]]' "$log" | tail -1 || true)
  cov=$(grep -oE 'cov: [0-9]+' <<<"$last" | grep -oE '[0-9]+' || echo 0)
  ft=$(grep -oE 'ft: [0-9]+' <<<"$last" | grep -oE '[0-9]+' || echo 0)
  corpus=$(find "$corpus_root/$target" -type f | wc -l)
  printf '%-14s %12s %10s %8s %8s %8s\n' "$target" "$execs" "$rate" "$cov" "$ft" "$corpus"
done
