#!/usr/bin/env bash
# The main job, `tools/rig demo`: a real rig session on this computer's loopback, with the real component
# processes on DDS (docs/COMPONENTS.md), on the bundled Bandai walks (data/bandai-namco-2, non-commercial
# licence: data/README.md).
#
#   1. calibration session: rehab-calibration collects the sensor bridge's replay of every Bandai walk but
#      one (arm and leg streams), fits the model and publishes it;
#   2. training session: rehab-mapper takes the published model, the sensor bridge replays the held-out walk
#      (arm stream, and the leg stream as ground truth), the mapper drives the simulated actuator; every
#      topic is recorded by `rehab record` into a rosbag2 bag;
#   3. scoring: `rehab evaluate` and `rehab report` on the recorded bag (Tables I-III, the baseline, and the
#      live output checked against the offline replay of the same arm stream).
#
# Usage: tools/demo_session.sh BUILD_DIR OUT_DIR   (called by tools/rig demo after the build)
# Environment: REHAB_DEMO_DOMAIN (DDS domain id, default 9), REHAB_DEMO_SPEED (training replay speed, 1:
# real time, so the simulated leg moves at the walk's own pace; faster replays drive the joints faster than
# the walk did, and the motion envelope limits them, docs/SAFETY.md), REHAB_DEMO_SECURE=1 (`tools/rig demo
# --secure`: DDS-Security, docs/DEPLOYMENT.md: a rig CA and every identity made in OUT_DIR/keys, and every
# component and tool run with --secure; the tools as the operator, the recorder as the recorder).
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="$1"/bin
out="$2"
domain="${REHAB_DEMO_DOMAIN:-9}"
speed="${REHAB_DEMO_SPEED:-1}"
bandai="$root/data/bandai-namco-2"
held_out="$bandai/dataset-2_walk_normal_008.bvh"
rehab="$bin/rehab"
dds=(--domain "$domain")

rm -rf "$out"
mkdir -p "$out/logs"

if [ "${REHAB_DEMO_SECURE:-0}" = 1 ]; then
  echo "=== 0. DDS-Security: the rig's keys in $out/keys ==="
  "$rehab" keys init "$out/keys" --name rehab-demo >/dev/null
  for id in sensor_bridge mapper calibration actuator_bridge recorder operator; do
    "$rehab" keys issue "$out/keys" "$id" --days 30 >/dev/null
  done
  "$rehab" keys check "$out/keys" | sed 's/^/  /'
  dds+=(--secure "$out/keys")
  echo
fi

pids=()
stop_all() {
  local p
  for p in "${pids[@]}"; do kill -INT "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
  pids=()
}
trap 'echo "demo: failed; component logs in $out/logs" >&2; stop_all' ERR
trap stop_all EXIT INT TERM

# start NAME COMMAND...: a long-running component in the background, its output in logs/NAME.log.
start() {
  local name="$1"
  shift
  "$@" >"$out/logs/$name.log" 2>&1 &
  pids+=($!)
}

# replay FILE [PARAM...]: one sensor-bridge run of FILE that stops by itself once every sample is delivered.
replay() {
  local file="$1"
  shift
  "$bin/rehab-sensor-bridge" "${dds[@]}" --file "$file" --param replay.exit_when_done=true "$@" \
    >>"$out/logs/sensor_bridge.log" 2>&1
}

echo "=== 1. Calibration session on the rig (DDS domain $domain, loopback) ==="
calibration_trials=()
for f in "$bandai"/*.bvh; do [ "$f" = "$held_out" ] || calibration_trials+=("$f"); done
start calibration "$bin/rehab-calibration" "${dds[@]}" --model "$out/model.yaml"
"$rehab" lifecycle set calibration session_start "${dds[@]}" --expect session=collecting --timeout 30 >/dev/null
for f in "${calibration_trials[@]}"; do
  printf '  replaying %s\n' "$(basename "$f")"
  replay "$f" --speed 10 --param replay.publish_leg=true --param replay.min_subscribers=1
done
"$rehab" lifecycle set calibration session_stop "${dds[@]}" --expect sessions_fitted=1 --timeout 120 |
  grep -E '^  (fit_|cycles_|sessions_fitted|model_file)' || true
echo "  model: $out/model.yaml (also published on rt/rehab/calibration/model)"

echo
echo "=== 2. Training session: $(basename "$held_out") (not used in calibration) at ${speed}x ==="
start mapper "$bin/rehab-mapper" "${dds[@]}"
start actuator_bridge "$bin/rehab-actuator-bridge" "${dds[@]}"
"$rehab" lifecycle get mapper "${dds[@]}" --expect models_received=1 --timeout 30 >/dev/null
# The mapper holds the model now; the calibration component is done.
"$rehab" lifecycle set calibration shutdown "${dds[@]}" >/dev/null
# The recorder stops by itself 2 s after the last arm sample (--idle watches the arm stream): the last
# setpoints and actuator states are in by then.
start record "$rehab" record "${dds[@]}" -o "$out/session" --idle 2 \
  rt/rehab/arm/joint_states rt/rehab/leg/joint_states rt/rehab/leg/setpoints rt/rehab/leg/restored_cycle \
  rt/rehab/actuator/joint_states rt/rehab/actuator/safety rt/diagnostics
record_pid=$!
# Nothing may be missed: the mapper's setpoints go to the actuator bridge and the recorder before any arm
# sample is replayed.
"$rehab" lifecycle get mapper "${dds[@]}" --expect setpoint_subscribers=2 --timeout 30 >/dev/null
# Arm subscribers: the mapper and the recorder; the leg stream (ground truth) only the recorder.
replay "$held_out" --speed "$speed" --param replay.publish_leg=true \
  --param replay.min_subscribers=2 --param replay.min_leg_subscribers=1
wait "$record_pid"
"$rehab" lifecycle set all shutdown "${dds[@]}" >/dev/null
stop_all
echo "  bag: $out/session (rosbag2, sqlite3)"
# What the actuator's safety state machine did (docs/SAFETY.md): a soft start, tracking, and the protective
# stop it must latch when the arm stream (and so the setpoints) ends.
echo "  actuator safety states:"
grep -o 'safety .*' "$out/logs/actuator_bridge.log" | sed 's/^/    /' || true

echo
echo "=== 3. Scoring the recorded session ==="
"$rehab" evaluate --model "$out/model.yaml" "$out/session" --json "$out/session.json" --report "$out"

echo
echo "Outputs in $out: model.yaml, session/ (the recorded bag), session.json, logs/"
echo "Report (figures and Tables I-III, open in a browser): $out/index.html"
