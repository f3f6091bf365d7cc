#!/usr/bin/env bash
# Coverage-guided fuzzing of every Umbra reader with libFuzzer (libfuzzer-sys). The targets are
# the functions of the `umbra_fuzz` crate (fuzz/src/lib.rs); their round-trip properties are
# checked on every input. The build is a plain stable `cargo build` of fuzz/libfuzzer with
# SanitizerCoverage instrumentation (the RUSTFLAGS below are the ones `cargo fuzz build
# --sanitizer none` passes), so no extra tool is installed and nothing needs nightly features.
#
#   scripts/fuzz.sh [SECONDS_PER_TARGET] [TARGET...]     default: 600 s each, every target
#
# Each target starts from its seeds (assets/ and ../shared/testdata, written to a temporary
# directory by `fuzz-seeds`) and its committed corpus (fuzz/corpus/TARGET/), which it extends;
# after the run the corpus is minimized (libFuzzer's `-merge=1`). With UMBRA_FUZZ_SCRATCH=1 a
# scratch copy of the corpus is fuzzed instead and nothing in the repository changes (CI's smoke
# run). A crash stops the run with the input in fuzz/artifacts/TARGET/: add it to
# fuzz/regressions/TARGET/ under a name that says what broke, with a named test in
# fuzz/tests/regressions.rs, and fix it. At the end the script prints each target's executions
# per second and coverage (libFuzzer's `cov`/`ft` counters) as a table.
set -euo pipefail
cd "$(dirname "$0")/.."
# shellcheck source=lib.sh
source scripts/lib.sh

seconds="${1:-600}"
shift || true
all_targets=(btcpp_xml tree_json fol_formula pddl_domain pddl_problem pddl_plan kb_file demo_csv library_json)
targets=("$@")
if [[ ${#targets[@]} -eq 0 ]]; then
  targets=("${all_targets[@]}")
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
target_dir=$(cargo_target_dir)
"$target_dir/debug/fuzz-seeds" "$seeds"

# SanitizerCoverage for libFuzzer: inline 8-bit edge counters with their PC table, comparison
# tracing (so the fuzzer learns the keywords and magic numbers of each format), stack depth, and
# no branch folding (more distinct edges). No sanitizer: the code under test has no `unsafe` (the
# workspace denies it), so ASan would only slow the search down. Debug assertions and overflow
# checks stay on. `--target` keeps these flags away from build scripts and proc macros.
rustflags=(
  -Cpasses=sancov-module
  -Cllvm-args=-sanitizer-coverage-level=4
  -Cllvm-args=-sanitizer-coverage-inline-8bit-counters
  -Cllvm-args=-sanitizer-coverage-pc-table
  -Cllvm-args=-sanitizer-coverage-trace-compares
  -Cllvm-args=-sanitizer-coverage-stack-depth
  -Cllvm-args=-simplifycfg-branch-fold-threshold=0
  --cfg fuzzing
  -Cdebug-assertions
)
host=$(rustc -vV | sed -n 's/^host: //p')
manifest=fuzz/libfuzzer/Cargo.toml
build=(cargo build --quiet --locked --manifest-path "$manifest" --target "$host" --bins)
# Short runs (CI's smoke run) use the dev profile at opt-level 1, which builds in about half the
# time of the optimised build; long runs fuzz several times faster fully optimised, in one codegen
# unit (with several, the coverage passes keep LLVM from inlining across them).
if [[ "$seconds" -lt 60 ]]; then
  profile_dir=debug
  export CARGO_PROFILE_DEV_OPT_LEVEL=1
else
  profile_dir=release
  build+=(--release --config 'profile.release.debug="line-tables-only"')
  rustflags+=(-Ccodegen-units=1)
fi
# The fuzzing workspace is built without a clippy wrapper the caller may have set.
unset RUSTC_WORKSPACE_WRAPPER CLIPPY_ARGS
RUSTFLAGS="${rustflags[*]} ${RUSTFLAGS:-}" "${build[@]}"
fuzz_target_dir=$(cargo_target_dir "$manifest")
bin_dir="$fuzz_target_dir/$host/$profile_dir"
# The bounds of one input, for fuzzing and minimizing alike.
input_limits=(-max_len=65536 -timeout=20 -rss_limit_mb=4096)

for target in "${targets[@]}"; do
  mkdir -p "$corpus_root/$target" "fuzz/artifacts/$target"
  echo "==> fuzzing $target for $seconds s"
  "$bin_dir/$target" "$corpus_root/$target" "$seeds/$target" \
    -max_total_time="$seconds" "${input_limits[@]}" -print_final_stats=1 \
    -artifact_prefix="fuzz/artifacts/$target/" 2>&1 | tee "$logs/$target.log" | grep -E '^(#[0-9]+[[:space:]]+(INITED|DONE|pulse)|==|stat::)' || true
  if ! grep -q "^Done [0-9]* runs\|^stat::number_of_executed_units" "$logs/$target.log"; then
    echo "error: fuzzing $target failed; the input is in fuzz/artifacts/$target/" >&2
    tail -40 "$logs/$target.log" >&2
    exit 1
  fi
  if [[ "${UMBRA_FUZZ_MINIMIZE:-1}" == "1" ]]; then
    # What `cargo fuzz cmin` does: merge the corpus into an empty directory, keeping only the
    # inputs that add coverage, then put the result in its place.
    minimized="$logs/$target.min"
    mkdir "$minimized"
    "$bin_dir/$target" -merge=1 "${input_limits[@]}" "$minimized" "$corpus_root/$target" >/dev/null 2>&1
    rm -rf "${corpus_root:?}/$target" && mv "$minimized" "$corpus_root/$target"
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
