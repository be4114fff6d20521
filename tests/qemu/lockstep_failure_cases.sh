#!/usr/bin/env bash
# What hmcl-sim --target qemu does when the target is missing, silent, dies
# or is the wrong program: each case must end with exit status 3 and a
# message that names the cause, keeping what was recorded. Nothing is
# measured against the clock: `timeout` is only a hang guard (a case that
# hits it fails as "hung"), generous for a slow, shared machine.
#
# usage: lockstep_failure_cases.sh CASE[_on_uart] HMCL_SIM FIRMWARE_IMAGE UNIT_TEST_IMAGE WORKDIR
# (CASE_on_uart: the same on the UART link, --qemu-link uart, rather than the
# default semihosting link.)
# exit 0: the case behaved; 1: it did not, or QEMU or an image it needs is
# missing (never skipped).
set -uo pipefail
case_name=$1 sim=$2 firmware=$3 unit_tests=$4 work=$5
link_options=()
if [[ $case_name == *_on_uart ]]; then link_options=(--qemu-link uart); fi
hang_guard_s=120
mkdir -p "$work"
rm -f "$work/$case_name".*

need() {
  for f in "$@"; do
    if [ ! -f "$f" ]; then echo "FAIL: $f not built (cmake --preset qemu && cmake --build --preset qemu)"; exit 1; fi
  done
  if ! command -v qemu-system-arm >/dev/null; then echo "FAIL: qemu-system-arm not installed"; exit 1; fi
}

hung() {  # hung STATUS: fail if the hang guard ended the run
  if [ "$1" = 124 ] || [ "$1" = 137 ]; then
    echo "FAIL: hung: hmcl-sim had not ended after $hang_guard_s s (killed by the hang guard)"; exit 1
  fi
}

run() {  # run hmcl-sim under the hang guard; sets status and output
  output=$(timeout -k 10 "$hang_guard_s" "$@" 2>&1)
  status=$?
  echo "$output"
  hung "$status"
}

expect() {  # expect STATUS REGEX
  if [ "$status" != "$1" ]; then echo "FAIL: exit status $status, expected $1"; exit 1; fi
  if ! grep -Eq "$2" <<<"$output"; then echo "FAIL: the message does not match /$2/"; exit 1; fi
  echo "ok: exit status $status, message matches /$2/"
}

csv_rows() {  # rows (without the header) in the CSV file $1; 0 if none
  local lines=0
  if [ -f "$1" ]; then lines=$(wc -l <"$1" 2>/dev/null) || lines=0; fi
  echo $(( lines > 1 ? lines - 1 : 0 ))
}

case "${case_name%_on_uart}" in
  qemu_missing)
    run env HMCL_QEMU=/nonexistent/qemu-system-arm "$sim" --scenario pv --target qemu --image "$firmware" --quiet
    expect 3 "QEMU not found: '/nonexistent/qemu-system-arm'"
    ;;
  image_missing)
    run "$sim" --scenario pv --target qemu --image "$work/no-such-image.elf" --quiet
    expect 2 "firmware image '.*no-such-image.elf' not found: build it with 'cmake --preset qemu"
    ;;
  no_hello)  # a "QEMU" that starts and says nothing: reported as such, not a hang
    printf '#!/bin/sh\nexec sleep 60\n' >"$work/silent-qemu.sh"
    chmod +x "$work/silent-qemu.sh"
    run env HMCL_QEMU="$work/silent-qemu.sh" HMCL_LINK_TIMEOUT_MS=1500 "$sim" --scenario pv --target qemu \
      --image "$0" --quiet
    expect 3 "no Hello from the target within 1500 ms"
    ;;
  exits_before_hello)  # a real image that is not the lockstep firmware: prints text, exits
    need "$unit_tests"
    run "$sim" --scenario pv --target qemu "${link_options[@]}" --image "$unit_tests" --quiet
    expect 3 "the target closed the link: QEMU exited with status 0.*while waiting for Hello"
    ;;
  dies_mid_run)  # QEMU killed once the run has written 100 CSV rows: the CSV and the log so far are kept
    need "$firmware"
    csv="$work/$case_name.csv" log="$work/$case_name.log" pid_file="$work/$case_name.qemu-pid"
    # The wrapper records QEMU's pid (exec keeps it) so that this script can kill QEMU itself.
    printf '#!/bin/sh\necho $$ >"%s"\nexec qemu-system-arm "$@"\n' "$pid_file" >"$work/$case_name-qemu.sh"
    chmod +x "$work/$case_name-qemu.sh"
    timeout -k 10 "$hang_guard_s" env HMCL_QEMU="$work/$case_name-qemu.sh" "$sim" --scenario pv --target qemu \
      "${link_options[@]}" --image "$firmware" --csv "$csv" --log "$log" --quiet >"$work/$case_name.out" 2>&1 &
    sim_pid=$!
    # Wait (hang guard only) until the run in progress has written 100 rows.
    rows=0 waited=0
    while rows=$(csv_rows "$csv.tmp"); (( rows < 100 )); do
      if ! kill -0 "$sim_pid" 2>/dev/null; then
        wait "$sim_pid"; status=$?
        cat "$work/$case_name.out"; hung "$status"
        echo "FAIL: hmcl-sim ended (status $status) before writing 100 CSV rows ($rows in $csv.tmp)"; exit 1
      fi
      if (( waited >= hang_guard_s * 10 )); then
        kill -KILL "$sim_pid" 2>/dev/null
        echo "FAIL: hung: $rows CSV rows after $hang_guard_s s, waiting for 100"; exit 1
      fi
      sleep 0.1; waited=$((waited + 1))
    done
    if [ ! -s "$pid_file" ]; then echo "FAIL: the QEMU wrapper did not record QEMU's pid"; exit 1; fi
    kill -KILL "$(cat "$pid_file")"
    wait "$sim_pid"; status=$?
    output=$(cat "$work/$case_name.out")
    echo "$output"
    hung "$status"
    # (reading its reply or writing the next sample, whichever notices first)
    expect 3 "the target closed the link: QEMU (exited with status 137|was killed by signal 9).*while (waiting for|sending)"
    if [ -e "$csv" ] || [ -e "$log" ]; then echo "FAIL: the failed run left a whole $csv or $log"; exit 1; fi
    for kept in "$csv.partial" "$log.partial"; do
      if [ ! -s "$kept" ]; then echo "FAIL: $kept was not kept"; exit 1; fi
    done
    kept_rows=$(csv_rows "$csv.partial")
    if (( kept_rows < rows )); then echo "FAIL: only $kept_rows rows kept, $rows had been written"; exit 1; fi
    echo "ok: $kept_rows CSV rows (at least the $rows written before the kill) and" \
         "$(stat -c %s "$log.partial") log bytes kept"
    ;;
  *)
    echo "unknown case '$case_name'"; exit 2 ;;
esac
