#!/usr/bin/env bash
# The whole CTest suite RUNS times in a row with BUSY busy loops at nice 19 beside it (issue 25: a test that
# asserts "no stop" or "nothing lost" must hold on a busy machine, or say that the machine stalled).
#
#   tools/loaded_runs.sh [--build DIR] [--runs N] [--busy N] [--out DIR]
#
# Defaults: build/, 5 runs, 2 busy loops, out/loaded/. Each run's ctest log is out/loaded/run<k>.log; the
# summary (one line per run: passed, failed, wall time, load average) is out/loaded/summary.txt. It stops at
# the first failing run and exits 1; the busy loops stop on every exit path.
set -euo pipefail
root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
build="$root/build" runs=5 busy=2 out="$root/out/loaded"
while [ "$#" -gt 0 ]; do
  case "$1" in
    --build) build="$2"; shift 2 ;;
    --runs) runs="$2"; shift 2 ;;
    --busy) busy="$2"; shift 2 ;;
    --out) out="$2"; shift 2 ;;
    *) echo "loaded_runs: unknown option '$1' (--build DIR, --runs N, --busy N, --out DIR)" >&2; exit 2 ;;
  esac
done
for n in "$runs" "$busy"; do
  case "$n" in '' | *[!0-9]*) echo "loaded_runs: --runs and --busy take whole numbers, not '$n'" >&2; exit 2 ;; esac
done
[ -f "$build/CTestTestfile.cmake" ] || { echo "loaded_runs: $build is not a built tree (no CTestTestfile.cmake)" >&2; exit 2; }
mkdir -p "$out"
pids=()
stop_loops() { for p in "${pids[@]}"; do kill "$p" 2>/dev/null || true; done; }
trap stop_loops EXIT
for ((i = 0; i < busy; ++i)); do
  nice -n 19 bash -c 'while :; do :; done' &
  pids+=("$!")
done
summary="$out/summary.txt"
echo "$(date -u +%FT%TZ) $runs runs of $build with $busy busy loops at nice 19" >>"$summary"
for ((k = 1; k <= runs; ++k)); do
  log="$out/run$k.log"
  start=$(date +%s)
  status=0
  ctest --test-dir "$build" --output-on-failure -j"$(nproc)" --timeout 600 >"$log" 2>&1 || status=$?
  line="run $k: $(grep -E '^[0-9]+% tests passed' "$log" || echo 'no ctest summary'), $(( $(date +%s) - start )) s, load $(cut -d' ' -f1-3 /proc/loadavg)"
  echo "$line" | tee -a "$summary"
  if [ "$status" -ne 0 ]; then
    grep -E '^\s+[0-9]+ - ' "$log" | tee -a "$summary" || true
    exit 1
  fi
done
