#!/usr/bin/env bash
# The per-hop latency cost of crossing hosts and of DDS-Security (docs/BENCHMARKS.md "Hop cost"), measured in
# one run with rehab-dds-pingpong: the same message, rate and QoS, four ways:
#   loopback         both ends in one network namespace, the loopback profile
#   shm              both ends in one network namespace, rehab_local: shared memory (and UDP loopback)
#   hosts            each end in its own network namespace, joined by veth pairs to a bridge (a switch), the
#                    cross-host profile: what a hop between two of the rig's computers costs, minus the wire
#   loopback-secure  as loopback, with DDS-Security (PKI-DH, access control, AES-GCM)
#   hosts-secure     as hosts, with DDS-Security
# and the pipeline's pair of hops through a real rehab-mapper (arm sample out, its setpoint back), on
# loopback and across the two hosts, plain (a secure probe would need one identity allowed to publish arm
# samples and read setpoints, which the rig's access table gives nobody).
# and the path to the leg on loopback (actuator-<rate>): arm samples through a real rehab-mapper and
# rehab-actuator-bridge (simulated joints, its control tick at 100 Hz) to the actuator state, at --rate and
# at --high-rate (default 1000 Hz), per hop and end to end (rehab-dds-pingpong --role actuator).
#   cyclone-loopback Eclipse Cyclone DDS's own ping-pong (ddsperf, Debian cyclonedds-tools) on loopback at the
#                    same rate: the other vendor's floor (reliable, keep last 1, a 128-byte keyed sample,
#                    unicast on 127.0.0.1 only). ddsperf prints its round trips' percentiles once a second,
#                    not every sample: its p50 is the median of those seconds' p50s, its p99 and max the
#                    largest of their p99s and maxima (an upper bound), halved as the one-way latency;
#                    late > 2 ms and lost are not known per sample (n/a).
# Every figure is the min/median/max over --repeat runs of the p50/p99 of one run.
#
#   tools/bench/hop_cost.sh --bin build/bin --out out/bench [--count 2000] [--rate 100] [--repeat 3]
#                           [--high-rate 1000]
#
# Needs root (network namespaces). The namespaces (rr-bench-*) and their addresses (10.215.0.0/24) exist only
# for the run and are removed at exit, also on failure.
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
bin=build/bin
out=out/bench
count=2000
rate=100
repeat=3
high_rate=1000
domain=42
while [ $# -gt 0 ]; do
  case "$1" in
    --bin) bin=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --count) count=$2; shift 2 ;;
    --rate) rate=$2; shift 2 ;;
    --repeat) repeat=$2; shift 2 ;;
    --high-rate) high_rate=$2; shift 2 ;;
    *) echo "hop_cost.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
[ "$(id -u)" -eq 0 ] || { echo "hop_cost.sh: needs root for network namespaces" >&2; exit 2; }
[ -x "$bin/rehab-dds-pingpong" ] || { echo "hop_cost.sh: no $bin/rehab-dds-pingpong (build first)" >&2; exit 2; }
bin=$(cd "$bin" && pwd)
mkdir -p "$out"
out=$(cd "$out" && pwd)

ns_a=rr-bench-a ns_b=rr-bench-b ns_sw=rr-bench-sw
cleanup() {
  pkill -f "rehab-dds-pingpong --role echo --domain $domain" 2>/dev/null || true
  for ns in $ns_a $ns_b $ns_sw; do ip netns del "$ns" 2>/dev/null || true; done
  if [ -n "${keys:-}" ]; then rm -rf "$keys"; fi
}
trap cleanup EXIT
cleanup

# Two hosts on a switch: a bridge in its own namespace, a veth pair from each host to it.
ip netns add $ns_sw
ip -n $ns_sw link add br0 type bridge
ip -n $ns_sw link set br0 up
i=1
for ns in $ns_a $ns_b; do
  ip netns add "$ns"
  ip -n "$ns" link set lo up
  ip link add "rrb-h$i" netns "$ns" type veth peer name "rrb-s$i" netns $ns_sw
  ip -n $ns_sw link set "rrb-s$i" master br0 up
  ip -n "$ns" addr add "10.215.0.$i/24" dev "rrb-h$i"
  ip -n "$ns" link set "rrb-h$i" up
  ip -n "$ns" route add 224.0.0.0/4 dev "rrb-h$i"  # multicast discovery on the rig network
  i=$((i + 1))
done

keys=$(mktemp -d)
rmdir "$keys"  # rehab keys init makes it
"$bin/rehab" keys init "$keys" >/dev/null
"$bin/rehab" keys issue "$keys" bench >/dev/null
secure_args=(--secure "$keys" --identity bench)

# address NS: the namespace's rig-network address (the allow-list of its participants).
address() { [ "$1" = "$ns_a" ] && echo 10.215.0.1 || echo 10.215.0.2; }
# net_args NS PROFILE: the DDS options of a participant in NS with PROFILE (the tools' flags).
net_args() {
  if [ "$2" = rehab_loopback ] || [ "$2" = rehab_local ]; then echo "--participant-profile $2"; else
    echo "--participant-profile $2 --interfaces $(address "$1")"; fi
}

# measure LABEL NS_ECHO NS_PING RUN PROFILE ARGS...: one run, its JSON in $out/hop-LABEL-RUN.json
measure() {
  local label=$1 ns_echo=$2 ns_ping=$3 run=$4 profile=$5
  shift 5
  # shellcheck disable=SC2046
  ip netns exec "$ns_echo" "$bin/rehab-dds-pingpong" --role echo --domain $domain --timeout 600 \
    $(net_args "$ns_echo" "$profile") "$@" >/dev/null 2>"$out/hop-$label-$run.echo.log" &
  local echo_pid=$!
  # shellcheck disable=SC2046
  ip netns exec "$ns_ping" "$bin/rehab-dds-pingpong" --role ping --domain $domain --count "$count" \
    --rate "$rate" --label "$label" --json "$out/hop-$label-$run.json" $(net_args "$ns_ping" "$profile") "$@"
  kill "$echo_pid" 2>/dev/null || true
  wait "$echo_pid" 2>/dev/null || true
}

# measure_pipeline LABEL NS_MAPPER NS_PROBE RUN PROFILE: the probe's arm samples through a mapper and back.
measure_pipeline() {
  local label=$1 ns_mapper=$2 ns_probe=$3 run=$4 profile=$5 mapper_net=()
  [ "$profile" = rehab_loopback ] || [ "$profile" = rehab_local ] ||
    mapper_net=(--param dds.interfaces="$(address "$ns_mapper")")
  ip netns exec "$ns_mapper" "$bin/rehab-mapper" --domain $domain --model "$out/hop-model.yaml" \
    --param dds.participant_profile="$profile" "${mapper_net[@]}" >/dev/null 2>"$out/hop-$label-$run.mapper.log" &
  local mapper_pid=$!
  # shellcheck disable=SC2046
  ip netns exec "$ns_probe" "$bin/rehab-dds-pingpong" --role pipeline --domain $domain --count "$count" \
    --rate "$rate" --label "$label" --json "$out/hop-$label-$run.json" $(net_args "$ns_probe" "$profile")
  kill -INT "$mapper_pid" 2>/dev/null || true
  wait "$mapper_pid" 2>/dev/null || true
}
# measure_actuator RATE RUN: the probe's arm samples through a mapper and an actuator bridge on loopback, to
# the actuator state; $out/hop-actuator-RATE-RUN.json.
measure_actuator() {
  local rate_hz=$1 run=$2 label="actuator-$1"
  ip netns exec $ns_a "$bin/rehab-actuator-bridge" --domain $domain >/dev/null 2>"$out/hop-$label-$run.bridge.log" &
  local bridge_pid=$!
  ip netns exec $ns_a "$bin/rehab-mapper" --domain $domain --model "$out/hop-model.yaml" >/dev/null \
    2>"$out/hop-$label-$run.mapper.log" &
  local mapper_pid=$!
  ip netns exec $ns_a "$bin/rehab-dds-pingpong" --role actuator --domain $domain --count "$count" \
    --rate "$rate_hz" --label "$label" --json "$out/hop-$label-$run.json" --participant-profile rehab_loopback
  kill -INT "$mapper_pid" "$bridge_pid" 2>/dev/null || true
  wait "$mapper_pid" "$bridge_pid" 2>/dev/null || true
}

# measure_cyclone LABEL NS RUN: ddsperf ping (at --rate, for --count samples plus a 2 s warm-up that is not
# counted) against ddsperf pong, both in NS on loopback; the one-way figures in $out/hop-LABEL-RUN.json.
measure_cyclone() {
  local label=$1 ns=$2 run=$3 seconds
  seconds=$(awk -v c="$count" -v r="$rate" 'BEGIN { s = c / r; print (s == int(s) ? s : int(s) + 1) + 2 }')
  local config="$out/hop-cyclone.xml"
  cat >"$config" <<'XML'
<CycloneDDS><Domain id="any">
  <General><Interfaces><NetworkInterface address="127.0.0.1"/></Interfaces><AllowMulticast>false</AllowMulticast></General>
  <Discovery><Peers><Peer address="127.0.0.1"/></Peers><ParticipantIndex>auto</ParticipantIndex></Discovery>
</Domain></CycloneDDS>
XML
  CYCLONEDDS_URI="file://$config" ip netns exec "$ns" ddsperf -i $domain -D $((seconds + 3)) pong \
    >"$out/hop-$label-$run.pong.log" 2>&1 &
  local pong_pid=$!
  sleep 0.5
  CYCLONEDDS_URI="file://$config" ip netns exec "$ns" ddsperf -i $domain -D "$seconds" ping "${rate}Hz" size 128 \
    >"$out/hop-$label-$run.ping.log" 2>&1 || true
  kill "$pong_pid" 2>/dev/null || true
  wait "$pong_pid" 2>/dev/null || true
  # Lines "... size 128 mean Xus min Xus 50% Xus 90% Xus 99% Xus max Xus cnt N", one per second; the first
  # two seconds are the warm-up.
  awk -v label="$label" -v rate="$rate" '
    function median(a, n,   i, j, t) {  # mawk has no asort
      for (i = 2; i <= n; i++) { t = a[i]; for (j = i - 1; j >= 1 && a[j] > t; j--) a[j + 1] = a[j]; a[j + 1] = t }
      return a[int((n + 1) / 2)]
    }
    / size [0-9]+ mean / {
      for (i = 1; i <= NF; i++) { v[$i] = $(i + 1); }
      sub(/us$/, "", v["50%"]); sub(/us$/, "", v["90%"]); sub(/us$/, "", v["99%"]); sub(/us$/, "", v["max"])
      n++; if (n <= 2) next
      m++; p50[m] = v["50%"] / 2; p90[m] = v["90%"] / 2
      if (v["99%"] / 2 > p99) p99 = v["99%"] / 2
      if (v["max"] / 2 > mx) mx = v["max"] / 2
      received += v["cnt"]
    }
    END {
      if (m == 0) { printf "hop_cost.sh: ddsperf reported no round trips (%s)\n", label > "/dev/stderr"; exit 1 }
      sent = rate * m  # about: a window is 1.000-1.004 s, so lost (and late) are not known exactly: n/a
      printf "{\"label\":\"%s\",\"role\":\"ddsperf\",\"rate_hz\":%s,\"profile\":\"cyclone unicast 127.0.0.1\",", label, rate
      printf "\"secure\":false,\"one_way\":{\"sent\":%d,\"received\":%d,", sent, received
      printf "\"p50_us\":%.1f,\"p90_us\":%.1f,\"p99_us\":%.1f,\"max_us\":%.1f,\"per_second_windows\":%d}}\n", median(p50, m), median(p90, m), p99, mx, m
    }' "$out/hop-$label-$run.ping.log" >"$out/hop-$label-$run.json" || rm -f "$out/hop-$label-$run.json"
}

"$bin/rehab" calibrate "$root/data/bandai-namco-2" -o "$out/hop-model.yaml" >/dev/null

for run in $(seq 1 "$repeat"); do
  measure loopback $ns_a $ns_a "$run" rehab_loopback
  if command -v ddsperf >/dev/null; then measure_cyclone cyclone-loopback $ns_a "$run"; fi
  measure shm $ns_a $ns_a "$run" rehab_local
  measure hosts $ns_a $ns_b "$run" rehab_lan
  measure_pipeline pipeline-loopback $ns_a $ns_a "$run" rehab_loopback
  measure_pipeline pipeline-shm $ns_a $ns_a "$run" rehab_local
  measure_pipeline pipeline-hosts $ns_b $ns_a "$run" rehab_lan
  measure_actuator "$rate" "$run"
  measure_actuator "$high_rate" "$run"
  if [ ${#secure_args[@]} -gt 0 ]; then
    measure loopback-secure $ns_a $ns_a "$run" rehab_loopback "${secure_args[@]}"
    measure hosts-secure $ns_a $ns_b "$run" rehab_lan "${secure_args[@]}"
  fi
done
echo "hop_cost.sh: figures in $out/hop-*.json"
