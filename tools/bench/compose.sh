#!/usr/bin/env bash
# The composed rig beside the separate processes, in one run (docs/BENCHMARKS.md "Composition"):
#   cpu      sensor bridge (a bundled walk in a loop), mapper and actuator bridge (simulated joints), as three
#            processes and as one rehab-rig process, at 100 Hz (speed 1) and 1 kHz (speed 10): user + system
#            CPU per sample of each process (/proc/PID/stat), and its threads' context switches per sample
#            (/proc/PID/task/*/status): voluntary ones are wake-ups (a thread slept and was woken),
#            involuntary ones preemptions. compose-cpu-<deployment>-<rate>-<run>.json.
#   latency  rehab-dds-pingpong on loopback: the raw hop between two processes (ping/echo) and within one
#            process (inprocess: two participants, as rehab-rig's nodes have; inprocess-shared: one), and
#            the pipeline's arm sample -> setpoint through a rehab-mapper process and
#            through the mapper component in the probe's process (--compose-mapper: both hops in-process).
#            compose-hop-<label>-<run>.json.
#
#   tools/bench/compose.sh --bin build/bin --out out/bench [--seconds 20] [--repeat 3] [--count 2000]
#                          [--domain 41]
# Loopback only (127.0.0.1); no root needed.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
bin=build/bin
out=out/bench
seconds=20
repeat=3
count=2000
domain=41
while [ $# -gt 0 ]; do
  case "$1" in
    --bin) bin=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --seconds) seconds=$2; shift 2 ;;
    --repeat) repeat=$2; shift 2 ;;
    --count) count=$2; shift 2 ;;
    --domain) domain=$2; shift 2 ;;
    *) echo "compose.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
for exe in rehab rehab-rig rehab-sensor-bridge rehab-mapper rehab-actuator-bridge rehab-dds-pingpong; do
  [ -x "$bin/$exe" ] || { echo "compose.sh: no $bin/$exe (build first)" >&2; exit 2; }
done
bin=$(cd "$bin" && pwd)
mkdir -p "$out"
out=$(cd "$out" && pwd)
walk="$root/data/bandai-namco-2/dataset-2_walk_normal_008.bvh"
ticks=$(getconf CLK_TCK)

source "$root/tools/bench/processes.sh"  # pids, stop_all (at exit too), cpu_ticks

# switches PID voluntary|nonvoluntary: that kind of context switch of all its threads so far.
switches() { cat /proc/"$1"/task/*/status 2>/dev/null | awk -v k="$2_ctxt_switches:" '$1 == k { s += $2 } END { print s + 0 }'; }
threads() { ls /proc/"$1"/task | wc -l; }

"$bin/rehab" calibrate "$root/data/bandai-namco-2" -o "$out/compose-model.yaml" >/dev/null

# measure_cpu DEPLOYMENT RATE RUN NAME=PID...: the JSON of one window of $seconds.
measure_cpu() {
  local deployment=$1 rate=$2 run=$3
  shift 3
  local -A before before_vol before_invol
  local entry name pid
  sleep 5  # discovery, the first cycles, the soft start: not the steady state measured
  for entry in "$@"; do
    name=${entry%%=*} pid=${entry#*=}
    before[$name]=$(cpu_ticks "$pid")
    before_vol[$name]=$(switches "$pid" voluntary)
    before_invol[$name]=$(switches "$pid" nonvoluntary)
  done
  sleep "$seconds"
  {
    printf '{"deployment":"%s","rate_hz":%d,"seconds":%s,"processes":{' "$deployment" "$rate" "$seconds"
    local sep=""
    for entry in "$@"; do
      name=${entry%%=*} pid=${entry#*=}
      awk -v n="$name" -v b="${before[$name]}" -v a="$(cpu_ticks "$pid")" -v hz="$ticks" -v s="$seconds" \
        -v r="$rate" -v vol="$(($(switches "$pid" voluntary) - before_vol[$name]))" \
        -v invol="$(($(switches "$pid" nonvoluntary) - before_invol[$name]))" -v th="$(threads "$pid")" \
        -v sep="$sep" 'BEGIN {
          cpu = (a - b) / hz
          printf "%s\"%s\":{\"cpu_s\":%.3f,\"cpu_percent\":%.2f,\"cpu_us_per_sample\":%.1f,", sep, n, cpu, 100 * cpu / s, 1e6 * cpu / (s * r)
          printf "\"wakeups_per_sample\":%.3f,\"preemptions_per_sample\":%.3f,\"threads\":%d}", vol / (s * r), invol / (s * r), th }'
      sep=","
    done
    printf '}}\n'
  } >"$out/compose-cpu-$deployment-$rate-$run.json"
}

for speed in 1 10; do
  rate=$((100 * speed))
  for run in $(seq 1 "$repeat"); do
    log="$out/compose-cpu-separate-$rate-$run"
    "$bin/rehab-actuator-bridge" --domain "$domain" >"$log.actuator_bridge.log" 2>&1 &
    pids+=($!); pid_actuator=$!
    "$bin/rehab-mapper" --domain "$domain" --model "$out/compose-model.yaml" >"$log.mapper.log" 2>&1 &
    pids+=($!); pid_mapper=$!
    "$bin/rehab-sensor-bridge" --domain "$domain" --file "$walk" --speed "$speed" --loop \
      --param replay.min_subscribers=1 >"$log.sensor_bridge.log" 2>&1 &
    pids+=($!); pid_sensor=$!
    measure_cpu separate "$rate" "$run" sensor_bridge=$pid_sensor mapper=$pid_mapper actuator_bridge=$pid_actuator
    stop_all

    log="$out/compose-cpu-composed-$rate-$run"
    "$bin/rehab-rig" --domain "$domain" --component actuator_bridge --component mapper \
      --component sensor_bridge --param "mapper:model.file=$out/compose-model.yaml" \
      --param "sensor_bridge:replay.file=$walk" --param "sensor_bridge:replay.speed=$speed" \
      --param sensor_bridge:replay.loop=true --param sensor_bridge:replay.min_subscribers=1 >"$log.log" 2>&1 &
    pids+=($!); pid_rig=$!
    measure_cpu composed "$rate" "$run" rig=$pid_rig
    stop_all
  done
done

for run in $(seq 1 "$repeat"); do
  "$bin/rehab-dds-pingpong" --role echo --domain "$domain" --timeout 600 >/dev/null 2>"$out/compose-hop-echo-$run.log" &
  pids+=($!)
  "$bin/rehab-dds-pingpong" --role ping --domain "$domain" --count "$count" --rate 100 --label processes \
    --json "$out/compose-hop-processes-$run.json" >/dev/null
  stop_all
  "$bin/rehab-dds-pingpong" --role inprocess --domain "$domain" --count "$count" --rate 100 --label inprocess \
    --json "$out/compose-hop-inprocess-$run.json" >/dev/null
  "$bin/rehab-dds-pingpong" --role inprocess --shared-participant --domain "$domain" --count "$count" --rate 100 \
    --label inprocess-shared --json "$out/compose-hop-inprocess-shared-$run.json" >/dev/null
  "$bin/rehab-mapper" --domain "$domain" --model "$out/compose-model.yaml" >/dev/null 2>"$out/compose-hop-mapper-$run.log" &
  pids+=($!)
  "$bin/rehab-dds-pingpong" --role pipeline --domain "$domain" --count "$count" --rate 100 \
    --label pipeline-processes --json "$out/compose-hop-pipeline-processes-$run.json" >/dev/null
  stop_all
  "$bin/rehab-dds-pingpong" --role pipeline --compose-mapper "$out/compose-model.yaml" --domain "$domain" \
    --count "$count" --rate 100 --label pipeline-composed \
    --json "$out/compose-hop-pipeline-composed-$run.json" >/dev/null 2>"$out/compose-hop-composed-$run.log"
done
echo "compose.sh: figures in $out/compose-*.json"
