#!/usr/bin/env bash
# The CiA 402 drives' benchmark (docs/BENCHMARKS.md "CiA 402 drives", issue 22): rehab-actuator-bridge
# (backend cia402) and the reference drive (rehab-drive-sim --protocol cia402) over cannelloni on 127.0.0.1,
# at 100 Hz and at 1 kHz, the setpoints from rehab-bench-cia402 (a slow swing the envelope passes unchanged).
# Per rate and repetition:
#   - a run of --seconds: the SYNC period's jitter from the drive's pcap (stamped when the drive took each
#     frame: the receiving side), setpoint -> RPDO1 carrying it on the bus, the bridge's CPU per control
#     period from /proc (as component_cpu.sh);
#   - the same setpoints to the bridge on backend sim: its CPU per control period, in the same session;
#   - two short runs where the knee drive goes silent (rehab-drive-sim --silence knee@S): its last frame to
#     the bridge's stop (RPDO1 controlword no longer 0x000F) on the bus, in control periods; with the
#     defaults (the drive heartbeat) and with cia402.tpdo_timeout_periods=2.
# The drive simulator stands for a drive's hardware: as root it runs SCHED_FIFO 30 (chrt) so that its
# receive stamps are the bus's, not its own scheduling's; the bridge's SYNC thread takes SCHED_FIFO 40
# itself (cia402.sync_priority). Where SCHED_FIFO is permitted the bridge (either backend) and the setpoint
# source run at SCHED_FIFO 10 too, below both, as a rig computer runs its control path (docs/DRIVES.md): on
# a shared machine at load 8-9 their DDS threads otherwise stall past the setpoint deadline (30 ms), the
# bridge stops the leg (as it must) and the run measures nothing. One JSON per rate and repetition: cia402-<rate>-<run>.json (its parts beside it).
#
#   tools/bench/cia402_sync.sh --bin build/bin --out out/bench [--seconds 20] [--repeat 1] [--domain 40]
#                              [--port 21400] [--rates "100 1000"]
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
bin=build/bin
out=out/bench
seconds=20
repeat=1
domain=40  # the bench's own (hop_cost 42, component_cpu 43, memory_soak 44, scale 45-69 and 80-100)
port=21400
rates="100 1000"
while [ $# -gt 0 ]; do
  case "$1" in
    --bin) bin=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --seconds) seconds=$2; shift 2 ;;
    --repeat) repeat=$2; shift 2 ;;
    --domain) domain=$2; shift 2 ;;
    --port) port=$2; shift 2 ;;
    --rates) rates=$2; shift 2 ;;
    *) echo "cia402_sync.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
bin=$(cd "$bin" && pwd)
mkdir -p "$out"
out=$(cd "$out" && pwd)
ticks=$(getconf CLK_TCK)
skip=4  # seconds of the setpoint stream left out: discovery, the 2 s soft start

source "$root/tools/bench/processes.sh"  # pids, stop_all (at exit too), cpu_ticks

# The drive simulator as a drive's hardware: SCHED_FIFO when permitted, else as it is (said in the log).
rt=()
rt_control=()
if chrt -f 30 true 2>/dev/null; then rt=(chrt -f 30); rt_control=(chrt -f 10); else
  echo "cia402_sync.sh: SCHED_FIFO not permitted: the drive simulator's stamps include its own scheduling," \
    "and the bridge and the setpoints run at normal priority" >&2
fi

bridge_extra=()  # more --param of the bridge in run_pair
# ramp_of RATE: the setpoints' ramp (deg/s): slow enough at 1 kHz for the envelope's jerk (cia402_bench.cpp).
ramp_of() { if [ "$1" -ge 1000 ]; then echo 0.01; else echo 0.1; fi; }
bridge_port=$port
sim_port=$((port + 1))

# run_pair RATE TAG SETPOINT_SECONDS [SIM_ARGS...]: the drive, the bridge (cia402), the setpoints; the bridge's
# CPU per control period over the steady part into $cpu_us.
run_pair() {
  local rate=$1 tag=$2 sp_seconds=$3
  shift 3
  local drives="$out/cia402-drives-$rate.yaml"
  "${rt[@]}" "$bin/rehab-drive-sim" --protocol cia402 --drives "$drives" \
    --can "cannelloni:$sim_port:127.0.0.1:$bridge_port" --trace "$tag.pcap" \
    --initial-hip-deg 10 --initial-knee-deg 30 "$@" >"$tag.drive_sim.log" 2>&1 &
  pids+=($!)
  sleep 0.5
  "${rt_control[@]}" "$bin/rehab-actuator-bridge" --domain "$domain" --param backend=cia402 \
    --param "can.interface=cannelloni:$bridge_port:127.0.0.1:$sim_port" --param "cia402.drives_file=$drives" \
    --param "control.rate_hz=$rate" "${bridge_extra[@]}" >"$tag.actuator_bridge.log" 2>&1 &
  pids+=($!)
  local pid_bridge=$!
  "${rt_control[@]}" "$bin/rehab-bench-cia402" setpoints --domain "$domain" --rate "$rate" --seconds "$sp_seconds" \
    --ramp-deg-s "$(ramp_of "$rate")" \
    --drives "$drives" --log "$tag.setpoints.csv" >"$tag.setpoints.log" 2>&1 &
  local pid_sp=$!
  cpu_window "$pid_bridge" "$rate" "$sp_seconds"
  wait "$pid_sp" || { echo "cia402_sync.sh: the setpoints failed ($tag.setpoints.log)" >&2; cat "$tag.setpoints.log" >&2; return 1; }
  stop_all
}

# cpu_window PID RATE SECONDS: the CPU per control period (us) of PID from skip s into the stream to 1 s
# before its end, into $cpu_us.
cpu_window() {
  local pid=$1 rate=$2 total=$3
  local window=$((total - skip - 1))
  sleep "$skip"
  local before after
  before=$(cpu_ticks "$pid")
  sleep "$window"
  after=$(cpu_ticks "$pid")
  cpu_us=$(awk -v b="$before" -v a="$after" -v hz="$ticks" -v s="$window" -v r="$rate" \
    'BEGIN { printf "%.1f", 1e6 * (a - b) / hz / (s * r) }')
}

for rate in $rates; do
  period_ms=$((1000 / rate))
  sed "s/^  interpolation_period_ms: .*/  interpolation_period_ms: $period_ms/" \
    "$root/components/config/drives.yaml" >"$out/cia402-drives-$rate.yaml"
  for run in $(seq 1 "$repeat"); do
    log="$out/cia402-$rate-$run"
    # (1) backend cia402: jitter, latency, CPU.
    run_pair "$rate" "$log" "$seconds" --run-s $((seconds + 30))
    cia402_cpu=$cpu_us
    # (2) backend sim, the same setpoints: its CPU.
    "${rt_control[@]}" "$bin/rehab-actuator-bridge" --domain "$domain" --param backend=sim --param "control.rate_hz=$rate" \
      --param sim.initial.hip_deg=10 --param sim.initial.knee_deg=30 >"$log.sim.actuator_bridge.log" 2>&1 &
    pids+=($!)
    pid_bridge=$!
    "${rt_control[@]}" "$bin/rehab-bench-cia402" setpoints --domain "$domain" --rate "$rate" --seconds "$seconds" \
      --ramp-deg-s "$(ramp_of "$rate")" \
      --drives "$out/cia402-drives-$rate.yaml" --log "$log.sim.setpoints.csv" >"$log.sim.setpoints.log" 2>&1 &
    pid_sp=$!
    cpu_window "$pid_bridge" "$rate" "$seconds"
    wait "$pid_sp" || { echo "cia402_sync.sh: the setpoints failed ($log.sim.setpoints.log)" >&2; exit 1; }
    stop_all
    sim_cpu=$cpu_us
    "$bin/rehab-bench-cia402" analyze --trace "$log.pcap" --setpoints "$log.setpoints.csv" \
      --drives "$out/cia402-drives-$rate.yaml" --rate "$rate" --skip-s "$skip" --json "$log.trace.json"
    # (3) the knee drive silent 6 s after its first SYNC (the soft start done, the leg tracking): with the
    # defaults (the drive heartbeat, 30 ms), then with the TPDO watchdog of 2 periods.
    for watch in heartbeat tpdo; do
      bridge_extra=()
      [ "$watch" = tpdo ] && bridge_extra=(--param cia402.tpdo_timeout_periods=2)
      run_pair "$rate" "$log.silence-$watch" 9 --run-s 40 --silence knee@6
      "$bin/rehab-bench-cia402" analyze --trace "$log.silence-$watch.pcap" \
        --setpoints "$log.silence-$watch.setpoints.csv" --drives "$out/cia402-drives-$rate.yaml" --rate "$rate" \
        --skip-s "$skip" --silence-node 3 --json "$log.silence-$watch.json"
    done
    bridge_extra=()
    # silence_field WATCH: the periods of that silence run, or null.
    silence_field() {
      local v
      v=$(grep -o '"silence_to_stop_periods":[^,}]*' "$log.silence-$1.json" | cut -d: -f2)
      echo "${v:-null}"
    }
    # One JSON: the trace's figures, the silences', the two CPUs.
    {
      sed 's/}[[:space:]]*$//' "$log.trace.json" | tr -d '\n'
      printf ',"bridge_cpu_us_per_period_cia402":%s,"bridge_cpu_us_per_period_sim":%s' "$cia402_cpu" "$sim_cpu"
      printf ',"silence_to_stop_periods_heartbeat":%s,"silence_to_stop_periods":%s}\n' \
        "$(silence_field heartbeat)" "$(silence_field tpdo)"
    } >"$log.json"
    cat "$log.json"
  done
done
echo "cia402_sync.sh: figures in $out/cia402-*.json"
