#!/usr/bin/env bash
# The CPU each component burns per sample (docs/BENCHMARKS.md "Components"): the real processes on loopback
# (sensor bridge replaying a bundled walk in a loop, mapper, actuator bridge with its simulated joints), their
# user + system CPU read from /proc/PID/stat over a measured window after a warm-up, at 100 Hz (speed 1)
# and at 1 kHz (speed 10). One JSON per rate and repetition: cpu-<rate>-<run>.json.
#
#   tools/bench/component_cpu.sh --bin build/bin --out out/bench [--seconds 20] [--repeat 3] [--domain 43]
#                                [--qos-profiles FILE] [--tag NAME]
# --qos-profiles: the XML profiles every component loads (default: their own, components/config); with --tag,
# the JSONs are cpu-<tag>-<rate>-<run>.json: a before/after pair measured in one session, each with its own
# binaries and profiles.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
bin=build/bin
out=out/bench
seconds=20
repeat=3
domain=43
qos_args=()
tag=""
while [ $# -gt 0 ]; do
  case "$1" in
    --bin) bin=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --seconds) seconds=$2; shift 2 ;;
    --repeat) repeat=$2; shift 2 ;;
    --domain) domain=$2; shift 2 ;;
    --qos-profiles) qos_args=(--qos-profiles "$(cd "$(dirname "$2")" && pwd)/$(basename "$2")"); shift 2 ;;
    --tag) tag="$2-"; shift 2 ;;
    *) echo "component_cpu.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
bin=$(cd "$bin" && pwd)
mkdir -p "$out"
out=$(cd "$out" && pwd)
walk="$root/data/bandai-namco-2/dataset-2_walk_normal_008.bvh"
ticks=$(getconf CLK_TCK)

source "$root/tools/bench/processes.sh"  # pids, stop_all (at exit too), cpu_ticks

# switches PID: context switches of all its threads so far (voluntary and not): where a sample's cost goes
# when it crosses threads.
switches() { cat /proc/"$1"/task/*/status | awk '/ctxt_switches/ { s += $2 } END { print s }'; }

"$bin/rehab" calibrate "$root/data/bandai-namco-2" -o "$out/cpu-model.yaml" >/dev/null

for speed in 1 10; do
  rate=$((100 * speed))
  for run in $(seq 1 "$repeat"); do
    log="$out/cpu-$tag$rate-$run"
    "$bin/rehab-actuator-bridge" --domain $domain "${qos_args[@]}" >"$log.actuator_bridge.log" 2>&1 &
    pids+=($!); pid_actuator=$!
    "$bin/rehab-mapper" --domain $domain "${qos_args[@]}" --model "$out/cpu-model.yaml" >"$log.mapper.log" 2>&1 &
    pids+=($!); pid_mapper=$!
    "$bin/rehab-sensor-bridge" --domain $domain "${qos_args[@]}" --file "$walk" --speed "$speed" --loop \
      --param replay.min_subscribers=1 >"$log.sensor_bridge.log" 2>&1 &
    pids+=($!); pid_sensor=$!
    sleep 5  # discovery, the first cycles, the soft start: not the steady state measured
    declare -A before before_switches
    for name in sensor_bridge mapper actuator_bridge; do
      pid_var="pid_${name%%_*}"
      before[$name]=$(cpu_ticks "${!pid_var}")
      before_switches[$name]=$(switches "${!pid_var}")
    done
    sleep "$seconds"
    {
      printf '{"rate_hz":%d,"seconds":%s,"components":{' "$rate" "$seconds"
      sep=""
      for name in sensor_bridge mapper actuator_bridge; do
        pid_var="pid_${name%%_*}"
        after=$(cpu_ticks "${!pid_var}")
        after_switches=$(switches "${!pid_var}")
        awk -v n="$name" -v b="${before[$name]}" -v a="$after" -v hz="$ticks" -v s="$seconds" -v r="$rate" \
          -v cs="$((after_switches - before_switches[$name]))" -v sep="$sep" 'BEGIN {
            cpu = (a - b) / hz
            printf "%s\"%s\":{\"cpu_s\":%.3f,\"cpu_percent\":%.2f,\"cpu_us_per_sample\":%.1f,", sep, n, cpu, 100 * cpu / s, 1e6 * cpu / (s * r)
            printf "\"switches_per_sample\":%.2f}", cs / (s * r) }'
        sep=","
      done
      printf '}}\n'
    } >"$log.json"
    stop_all
  done
done
echo "component_cpu.sh: figures in $out/cpu-*.json"
