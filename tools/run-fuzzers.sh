#!/usr/bin/env bash
# Builds the libFuzzer targets (tests/fuzz, clang with ASan and UBSan) and
# runs each for a bounded number of inputs from the committed seed corpus
# (tests/fuzz/corpus/TARGET), two targets at a time. Fails on any crash,
# sanitizer report or escaped exception; libFuzzer then leaves the input as
# build/fuzz/TARGET-crash-* (or -leak-*, -timeout-*, -oom-*) and this script
# names it. docs/formats.md, "Fuzzing".
#
# usage: tools/run-fuzzers.sh [--runs-scale N] [--merge]
#   (default)        the CI run: 100 000 inputs for each of the four targets
#   --runs-scale N   every count × N (a campaign: --runs-scale 100 gives
#                    10⁷ inputs to each target; docs/formats.md gives the
#                    time it takes)
#   --merge          afterwards, merge what the run found into the seed
#                    corpus (only inputs that reach a new edge), to commit
#                    as regression cases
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
case "$scale" in ''|*[!0-9]*|0) echo "run-fuzzers: --runs-scale takes a whole number ≥ 1"; exit 2 ;; esac
if ! command -v clang++ >/dev/null; then
  echo "run-fuzzers: FAIL: clang++ not found (tools/install-dependencies.sh installs clang)"
  exit 1
fi
started=$(date +%s)
build=build/fuzz
cmake -S tests/fuzz -B "$build" -DCMAKE_CXX_COMPILER=clang++ >/dev/null
cmake --build "$build" -j2

# target:inputs:max_len, the slowest first (two run at a time). All four
# take the input in memory. max_len bounds an input's work: the replay's
# 5000 bytes hold at most 200 SensorSamples (25 bytes each on the wire), so
# at most 200 control steps.
targets=(replay:100000:5000 scenario:100000:4096 frames:100000:4096 config_blob:100000:4096)
# A small quarantine: the freed memory ASan keeps poisoned (256 MB by
# default) is recycled through fresh pages at every input, a third of the
# replay's CPU time; 16 MB still holds everything one input frees. A caller's
# ASAN_OPTIONS come after, so they win.
export ASAN_OPTIONS="quarantine_size_mb=16${ASAN_OPTIONS:+:$ASAN_OPTIONS}"

# libFuzzer's comparison hooks see pointer values too: with the address
# space laid out at random, two runs of the same -seed part ways after a few
# thousand inputs. Without the randomisation a run repeats input for input.
same_layout=()
if setarch "$(uname -m)" -R true 2>/dev/null; then
  same_layout=(setarch "$(uname -m)" -R)
else
  echo "run-fuzzers: note: setarch -R is refused here: a run will not repeat input for input"
fi

# Runs one target; its output goes to $build/NAME.out, its verdict (one
# line) to $build/NAME.result.
run_target() {
  local name=$1 runs=$2 max_len=$3 work="$build/work/$1" begun
  rm -rf "$work" "$build/$name".result "$build/$name"-{crash,leak,timeout,oom,slow-unit}-* && mkdir -p "$work"
  begun=$(date +%s)
  # New inputs go to the work folder (first), never into the committed corpus.
  if ! (cd "$build" && "${same_layout[@]}" "./fuzz_$name" -runs="$runs" -seed=1 -max_len="$max_len" -timeout=10 -rss_limit_mb=2048 \
          -artifact_prefix="$name-" -print_final_stats=1 "work/$name" "../../tests/fuzz/corpus/$name") \
          >"$build/$name.out" 2>&1; then
    local input
    input=$(grep -o "Test unit written to [^ ]*" "$build/$name.out" | tail -n 1 | sed -e 's|.* to ||' -e 's|^\./||' || true)
    input=${input:+$build/$input}
    echo "FAIL: fuzz_$name failed; the input is ${input:-(none written: see $build/$name.out)}" >"$build/$name.result"
    return 1
  fi
  local done_runs cpu
  done_runs=$(grep -o 'stat::number_of_executed_units: *[0-9]*' "$build/$name.out" | grep -o '[0-9]*$' || echo 0)
  # The target's CPU time (this subshell's children: user + system), which a busy machine does not stretch.
  times >"$build/$name.times"  # (not in a $( ): a subshell's own times start at 0)
  cpu=$(tail -n 1 "$build/$name.times" | awk '{ split($1, u, /[ms]/); split($2, s, /[ms]/); printf "%.1f", u[1] * 60 + u[2] + s[1] * 60 + s[2] }')
  echo "$done_runs $(( $(date +%s) - begun )) $cpu" >"$build/$name.result"
  if [ "$merge" = 1 ]; then
    # Edges only (-use_counters=0): an input that only hits a known edge more often is not kept.
    if ! (cd "$build" && "./fuzz_$name" -merge=1 -use_counters=0 -max_len="$max_len" \
            "../../tests/fuzz/corpus/$name" "work/$name") \
           >"$build/$name.merge.out" 2>&1; then
      echo "FAIL: the merge into tests/fuzz/corpus/$name failed: see $build/$name.merge.out" >"$build/$name.result"
      return 1
    fi
  fi
}

running=0
for entry in "${targets[@]}"; do
  IFS=: read -r name runs max_len <<<"$entry"
  if [ "$running" -ge 2 ]; then
    wait -n || true
    running=$(( running - 1 ))
  fi
  run_target "$name" $(( runs * scale )) "$max_len" &
  running=$(( running + 1 ))
done
wait || true

total=0 failed=0
for entry in "${targets[@]}"; do
  name=${entry%%:*}
  [ -s "$build/$name.result" ] || echo "FAIL: fuzz_$name stopped without a verdict" >"$build/$name.result"
  read -r done_runs seconds cpu _ <"$build/$name.result"
  if [ "$done_runs" = FAIL: ]; then
    tail -n 40 "$build/$name.out"
    echo "run-fuzzers: $(cat "$build/$name.result") (reproduce: $build/fuzz_$name FILE)"
    failed=1
  else
    total=$(( total + done_runs ))
    echo "run-fuzzers: fuzz_$name: $done_runs inputs in $seconds s ($cpu s of CPU), no crash"
  fi
done
[ "$failed" = 0 ] || exit 1
echo "run-fuzzers: $total inputs, no crash ($(( $(date +%s) - started )) s with the build)"
