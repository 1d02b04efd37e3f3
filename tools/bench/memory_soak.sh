#!/usr/bin/env bash
# Memory over a long session (docs/BENCHMARKS.md "Memory"): the real pipeline on loopback (sensor bridge
# replaying a bundled walk in a loop at --speed, mapper, actuator bridge with its simulated joints), the
# resident set size (VmRSS) of each process sampled once a second for --minutes of wall time, i.e.
# minutes x speed of walking. One JSON: memory.json with every sample and, per component, the median RSS of
# the first and of the last tenth of the run (after a warm-up) and their difference: flat means that
# difference stays within allocator noise while the session goes on.
#
#   tools/bench/memory_soak.sh --bin build/bin --out out/bench [--minutes 6] [--speed 10]
#                              [--qos-profiles FILE] [--tag NAME]
# --qos-profiles: the XML profiles every component loads (default: their own, components/config); with --tag,
# the outputs are memory-<tag>.json and .csv: a before/after pair measured in one session.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
bin=build/bin
out=out/bench
minutes=6
speed=10
domain=44
qos_args=()
tag=""
while [ $# -gt 0 ]; do
  case "$1" in
    --bin) bin=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --minutes) minutes=$2; shift 2 ;;
    --speed) speed=$2; shift 2 ;;
    --qos-profiles) qos_args=(--qos-profiles "$(cd "$(dirname "$2")" && pwd)/$(basename "$2")"); shift 2 ;;
    --tag) tag="-$2"; shift 2 ;;
    *) echo "memory_soak.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
bin=$(cd "$bin" && pwd)
mkdir -p "$out"
out=$(cd "$out" && pwd)
walk="$root/data/bandai-namco-2/dataset-2_walk_normal_008.bvh"

source "$root/tools/bench/processes.sh"  # pids, stop_all (at exit too), cpu_ticks

# rss_kib PID: the resident set size in KiB (VmRSS of /proc/PID/status), or "" once the process is gone.
rss_kib() { awk '/^VmRSS:/ { print $2 }' "/proc/$1/status" 2>/dev/null || true; }

"$bin/rehab" calibrate "$root/data/bandai-namco-2" -o "$out/memory-model.yaml" >/dev/null
"$bin/rehab-actuator-bridge" --domain $domain "${qos_args[@]}" >"$out/memory$tag.actuator_bridge.log" 2>&1 &
pids+=($!); pid_actuator=$!
"$bin/rehab-mapper" --domain $domain "${qos_args[@]}" --model "$out/memory-model.yaml" >"$out/memory$tag.mapper.log" 2>&1 &
pids+=($!); pid_mapper=$!
"$bin/rehab-sensor-bridge" --domain $domain "${qos_args[@]}" --file "$walk" --speed "$speed" --loop \
  --param replay.min_subscribers=1 >"$out/memory$tag.sensor_bridge.log" 2>&1 &
pids+=($!); pid_sensor=$!

samples=$(awk -v m="$minutes" 'BEGIN { n = int(m * 60); print (n < 10 ? 10 : n) }')
csv="$out/memory$tag.csv"
echo "t_s,sensor_bridge_kib,mapper_kib,actuator_bridge_kib" >"$csv"
for t in $(seq 1 "$samples"); do
  sleep 1
  s=$(rss_kib $pid_sensor) m=$(rss_kib $pid_mapper) a=$(rss_kib $pid_actuator)
  if [ -z "$s" ] || [ -z "$m" ] || [ -z "$a" ]; then
    echo "memory_soak.sh: a component exited early (logs: $out/memory$tag.*.log)" >&2
    exit 1
  fi
  echo "$t,$s,$m,$a" >>"$csv"
done
stop_all

# Warm-up: the first tenth (discovery, the first cycles, the soft start, histories filling) is left out.
awk -F, -v speed="$speed" -v minutes="$minutes" 'NR > 1 { t[NR-1] = $1; s[NR-1] = $2; m[NR-1] = $3; a[NR-1] = $4; n = NR - 1 }
  function median(arr, from, to,    k, v, i, j, x) {
    k = 0
    for (i = from; i <= to; ++i) v[++k] = arr[i]
    for (i = 2; i <= k; ++i) { x = v[i]; for (j = i - 1; j >= 1 && v[j] > x; --j) v[j + 1] = v[j]; v[j + 1] = x }
    return k % 2 ? v[(k + 1) / 2] : (v[k / 2] + v[k / 2 + 1]) / 2
  }
  END {
    w = int(n / 10); if (w < 1) w = 1
    printf "{\"minutes\":%s,\"speed\":%s,\"walking_minutes\":%.1f,\"samples\":%d,\"components\":{", minutes, speed, minutes * speed, n
    split("sensor_bridge mapper actuator_bridge", names, " ")
    for (c = 1; c <= 3; ++c) {
      for (i = 1; i <= n; ++i) col[i] = (c == 1 ? s[i] : c == 2 ? m[i] : a[i])
      first = median(col, w + 1, 2 * w); last = median(col, n - w + 1, n)
      peak = 0; for (i = w + 1; i <= n; ++i) if (col[i] > peak) peak = col[i]
      printf "%s\"%s\":{\"first_kib\":%d,\"last_kib\":%d,\"peak_kib\":%d,\"growth_kib\":%d}", (c > 1 ? "," : ""), names[c], first, last, peak, last - first
    }
    printf "}}\n"
  }' "$csv" >"$out/memory$tag.json"
echo "memory_soak.sh: $out/memory$tag.json ($samples samples, $(awk -v m="$minutes" -v s="$speed" 'BEGIN { print m * s }') min of walking)"
