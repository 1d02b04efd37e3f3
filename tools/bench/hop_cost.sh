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
# Every figure is the min/median/max over --repeat runs of the p50/p99 of one run.
#
#   tools/bench/hop_cost.sh --bin build/bin --out out/bench [--count 2000] [--rate 100] [--repeat 3]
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
domain=42
while [ $# -gt 0 ]; do
  case "$1" in
    --bin) bin=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --count) count=$2; shift 2 ;;
    --rate) rate=$2; shift 2 ;;
    --repeat) repeat=$2; shift 2 ;;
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
"$bin/rehab" calibrate "$root/data/bandai-namco-2" -o "$out/hop-model.yaml" >/dev/null

for run in $(seq 1 "$repeat"); do
  measure loopback $ns_a $ns_a "$run" rehab_loopback
  measure shm $ns_a $ns_a "$run" rehab_local
  measure hosts $ns_a $ns_b "$run" rehab_lan
  measure_pipeline pipeline-loopback $ns_a $ns_a "$run" rehab_loopback
  measure_pipeline pipeline-shm $ns_a $ns_a "$run" rehab_local
  measure_pipeline pipeline-hosts $ns_b $ns_a "$run" rehab_lan
  if [ ${#secure_args[@]} -gt 0 ]; then
    measure loopback-secure $ns_a $ns_a "$run" rehab_loopback "${secure_args[@]}"
    measure hosts-secure $ns_a $ns_b "$run" rehab_lan "${secure_args[@]}"
  fi
done
echo "hop_cost.sh: figures in $out/hop-*.json"
