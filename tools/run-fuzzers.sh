#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz, clang with ASan and UBSan) and
# runs each for a bounded number of inputs from the committed seed corpus
# (tests/fuzz/corpus/TARGET). Fails on any crash, sanitizer report or
# escaped exception; libFuzzer then leaves the input as build/fuzz/crash-*
# (or leak-*, timeout-*) and this script names it. docs/formats.md, "Fuzzing".
#
# usage: tools/run-fuzzers.sh [--runs-scale N] [--merge]
#   (default)        the CI run: 60 000 + 30 000 + 8 000 + 8 000 inputs
#   --runs-scale N   every count × N (a campaign: --runs-scale 100 gives
#                    over 10⁷ inputs, about an hour of the frame and blob
#                    targets and a day of the other two on one core)
#   --merge          afterwards, merge what the run found into the seed
#                    corpus (only inputs that add coverage), to commit as
#                    regression cases
set -euo pipefail
cd "$(dirname "$0")/.."
scale=1 merge=0
while [ $# -gt 0 ]; do
  case "$1" in
    --runs-scale) scale=$2; shift 2 ;;
    --merge) merge=1; shift ;;
    *) echo "usage: tools/run-fuzzers.sh [--runs-scale N] [--merge]"; exit 2 ;;
  esac
done
if ! command -v clang++ >/dev/null; then
  echo "run-fuzzers: FAIL: clang++ not found (tools/install-dependencies.sh installs clang)"
  exit 1
fi
build=build/fuzz
cmake -S tests/fuzz -B "$build" -DCMAKE_CXX_COMPILER=clang++ >/dev/null
cmake --build "$build" -j2

# target:inputs. The scenario and replay targets read a file per input
# (about 200 inputs/s here), the other two take bytes (10⁴-10⁵ inputs/s).
targets=(frames:60000 config_blob:30000 scenario:8000 replay:8000)
total=0
# The scenario and replay targets write each input to a file: a folder of
# this run's own, removed however the run ends.
scratch=$(mktemp -d "${TMPDIR:-/tmp}/hmcl-fuzz.XXXXXX")
trap 'rm -rf "$scratch"' EXIT
export TMPDIR=$scratch
for entry in "${targets[@]}"; do
  name=${entry%%:*}
  runs=$(( ${entry##*:} * scale ))
  work="$build/work/$name"
  rm -rf "$work" && mkdir -p "$work"
  started=$(date +%s)
  # New inputs go to the scratch folder (first), never into the committed corpus.
  if ! (cd "$build" && "./fuzz_$name" -runs="$runs" -seed=1 -timeout=10 -rss_limit_mb=2048 \
          -print_final_stats=1 "work/$name" "../../tests/fuzz/corpus/$name") >"$build/$name.out" 2>&1; then
    tail -n 40 "$build/$name.out"
    echo "run-fuzzers: FAIL: fuzz_$name crashed; the input is $(ls -t "$build"/crash-* "$build"/leak-* "$build"/timeout-* 2>/dev/null | head -n 1)"
    exit 1
  fi
  done_runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$build/$name.out" | grep -o '[0-9]*$' || echo 0)
  total=$(( total + done_runs ))
  echo "run-fuzzers: fuzz_$name: $done_runs inputs in $(( $(date +%s) - started )) s, no crash"
  if [ "$merge" = 1 ]; then
    (cd "$build" && "./fuzz_$name" -merge=1 "../../tests/fuzz/corpus/$name" "work/$name") >/dev/null 2>&1
  fi
done
echo "run-fuzzers: $total inputs, no crash"
