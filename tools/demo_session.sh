#!/usr/bin/env bash
# The main job, `tools/rig demo`: a real rig session on this computer's loopback, with the real component
# processes on DDS (docs/COMPONENTS.md), on the bundled Bandai walks (data/bandai-namco-2, non-commercial
# licence: data/README.md).
#
#   1. calibration session: rehab-calibration collects the sensor bridge's replay of 25 Bandai walks (arm and
#      leg streams), fits the model and publishes it; the last walk of each of the seven styles is held out;
#   2. seven training sessions, one per held-out walk: rehab-mapper takes the published model (again at the
#      start of each session, from rest), the sensor bridge replays the walk (arm stream, and the leg stream
#      as ground truth), the mapper drives the simulated actuator (a fresh actuator bridge per session);
#      every topic of each session is recorded by `rehab record` into its own rosbag2 bag;
#   3. scoring: `rehab evaluate` and `rehab report` on the seven bags (the modes ranked against the baseline
#      over about 40 cycles of varied walking, Tables I-III, and each bag's live output checked against the
#      offline replay of the same arm stream), and `rehab report --sessions` on them: the progress page;
#   4. self calibration (issue 15): a short `self` session of rehab-calibration on the healthy pair (left arm,
#      right leg) of three normal walks (one walk has too few cycles to calibrate, two too few to hold one out
#      in the quality report and the blend's cross-validation), once alone and once blended with a population
#      model of the six other styles (other people), then `rehab evaluate --compare` of population, self and
#      blend on the next normal walk (the held-out one), the blend's report (which model the rig plays, and
#      why) and `rehab report --compare`'s page of the three models on that walk, into OUT_DIR/self/;
#   5. a training session on CiA 402 drives (issue 22): the held-out normal walk drives the reference CiA 402
#      drive (rehab-drive-sim --protocol cia402) over CANopen, CAN over UDP on loopback, its every frame in
#      OUT_DIR/cia402/session.pcap;
#   6. a training session from wearable IMUs (issue 23): the same walk as synthetic IMUs (the calibration
#      procedure, then the walk), calibrated, its angles offline against the walk's own, then live: `rehab play`
#      of the arm's sensor_msgs/msg/Imu topics into the sensor bridge's imu source, the mapper, the actuator;
#      into OUT_DIR/imu/.
#
# All along, rehab-console (docs/CONSOLE.md) serves the live session on http://127.0.0.1:8765/ (another free
# port if 8765 is taken), with a random operator token in the printed link; the demo does not depend on it.
#
# Usage: tools/demo_session.sh BUILD_DIR OUT_DIR   (called by tools/rig demo after the build)
# Environment: REHAB_DEMO_DOMAIN (DDS domain id, default 9), REHAB_DEMO_SPEED (training replay speed, 1:
# real time, so the simulated leg moves at the walk's own pace, about 90 s for the seven walks; faster
# replays drive the joints faster than the walk did, and the motion envelope limits them, docs/SAFETY.md), REHAB_DEMO_SECURE=1 (`tools/rig demo
# --secure`: DDS-Security, docs/DEPLOYMENT.md: a rig CA and every identity made in OUT_DIR/keys, and every
# component and tool run with --secure; the tools as the operator, the recorder as the recorder).
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/.." && pwd)"
bin="$1"/bin
out="$2"
domain="${REHAB_DEMO_DOMAIN:-9}"
speed="${REHAB_DEMO_SPEED:-1}"
bandai="$root/data/bandai-namco-2"
# The last walk of each style (active, elderly, exhausted, feminine, masculine, normal, youthful).
held_out=()
for style in active elderly exhausted feminine masculine normal youthful; do
  held_out+=("$(printf '%s\n' "$bandai"/dataset-2_walk_"$style"_*.bvh | sort | tail -n 1)")
done
rehab="$bin/rehab"
dds=(--domain "$domain")

rm -rf "$out"
mkdir -p "$out/logs"

if [ "${REHAB_DEMO_SECURE:-0}" = 1 ]; then
  echo "=== 0. DDS-Security: the rig's keys in $out/keys ==="
  "$rehab" keys init "$out/keys" --name rehab-demo >/dev/null
  for id in sensor_bridge mapper calibration actuator_bridge recorder operator console; do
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

# The operator console, to watch the session live: never in the demo's way (if it does not start or exits,
# the demo goes on), and counted among the readers the replays wait for while it runs.
console_pid=""
console_port=8765
if (exec 3<>/dev/tcp/127.0.0.1/8765) 2>/dev/null; then console_port=0; fi  # taken: any free port
console_token="$(head -c 16 /dev/urandom | od -An -tx1 | tr -d ' \n')"
"$bin/rehab-console" "${dds[@]}" --port "$console_port" --param operator_token="$console_token" \
  >"$out/logs/console.log" 2>&1 &
console_pid=$!
pids+=("$console_pid")
console_url=""
for _ in $(seq 50); do
  console_url="$(sed -n 's|^rehab-console: listening on \(http://[^ ]*\)$|\1|p' "$out/logs/console.log" | head -n 1)"
  [ -n "$console_url" ] && break
  kill -0 "$console_pid" 2>/dev/null || break
  sleep 0.2
done
if [ -n "$console_url" ]; then
  echo "Console (live, open in a browser): ${console_url}#token=${console_token}"
  echo "  Foxglove Studio / Lichtblick: Open connection -> Foxglove WebSocket -> ${console_url/http:/ws:}"
else
  echo "Console: not started (logs/console.log); the demo goes on without it"
fi
echo
# console_readers: 1 while the console runs (it reads the arm stream and the setpoints), else 0.
console_readers() { if [ -n "$console_pid" ] && kill -0 "$console_pid" 2>/dev/null; then echo 1; else echo 0; fi; }

echo "=== 1. Calibration session on the rig (DDS domain $domain, loopback) ==="
calibration_trials=()
for f in "$bandai"/*.bvh; do
  case " ${held_out[*]} " in *" $f "*) ;; *) calibration_trials+=("$f") ;; esac
done
echo "  ${#calibration_trials[@]} walks; held out: $(for f in "${held_out[@]}"; do basename "$f" .bvh; done | tr '\n' ' ')"
start calibration "$bin/rehab-calibration" "${dds[@]}" --model "$out/model.yaml"
calibration_pid=$!
# calibration_readers: 1 while the calibration component runs, else 0. It reads the arm and leg streams for
# as long as it runs, also through the training sessions (it stays up to publish the model each new mapper
# configuration takes), so every replay's subscriber counts must include it: without it, a count of 3 arm
# subscribers (mapper, recorder, console) was met by the calibration, the recorder and the console while the
# sensor bridge had not matched the mapper yet, and the mapper's volatile reader never got the samples
# written before that match (docs/RELIABILITY.md "The recorder loses nothing": setpoints from seq 35).
calibration_readers() { if kill -0 "$calibration_pid" 2>/dev/null; then echo 1; else echo 0; fi; }
"$rehab" lifecycle set calibration session_start "${dds[@]}" --expect session=collecting --timeout 30 >/dev/null
for f in "${calibration_trials[@]}"; do
  printf '  replaying %s\n' "$(basename "$f")"
  replay "$f" --speed 10 --param replay.publish_leg=true --param replay.min_subscribers=$((1 + $(console_readers))) \
    --param replay.min_leg_subscribers=$((1 + $(console_readers)))
done
"$rehab" lifecycle set calibration session_stop "${dds[@]}" --expect sessions_fitted=1 --timeout 120 |
  grep -E '^  (fit_|cycles_|sessions_fitted|model_file)' || true
echo "  model: $out/model.yaml (also published on rt/rehab/calibration/model)"

echo
echo "=== 2. Training sessions: the ${#held_out[@]} held-out walks (not used in calibration) at ${speed}x ==="
mkdir -p "$out/sessions"
# One mapper for all sessions, reconfigured from rest at each; a fresh actuator bridge per session, as a rig
# switched off after each (each bag then starts with the bridge's first state). A session ends normally:
# the replay's end closes the arm stream with end_of_stream, the mapper passes it on, and the actuator
# brakes to a hold without a protective stop (docs/SAFETY.md "The end of a session"); only a real fault
# latches one, and the progress page counts those.
start mapper "$bin/rehab-mapper" "${dds[@]}"
"$rehab" lifecycle get mapper "${dds[@]}" --expect models_received=1 --timeout 30 >/dev/null
# whole BAG: the recorder's audit (its log) says every sample stream starts at its first sample, seq 0 (the
# arm and leg streams, the setpoints, the actuator's state and safety streams: each writer numbers its
# samples from its start), with none missing or lost after it ("ok"); rehab record's exit status says the
# same of every topic.
whole() {
  local log="$out/logs/record_$(basename "$1").log" topic
  for topic in arm/joint_states leg/joint_states leg/setpoints actuator/joint_states actuator/safety; do
    grep -q "/rehab/$topic: [0-9]* received, seq 0\.\..*  ok\$" "$log" || return 1
  done
}
bags=()
configured=1  # the mapper's configurations so far, each with the model received once
for walk in "${held_out[@]}"; do
  name="$(basename "$walk" .bvh)"
  bag="$out/sessions/${name#dataset-2_}"
  printf '  session %s\n' "$(basename "$bag")"
  if [ "${#bags[@]}" -gt 0 ]; then
    # A new session starts the mapper from rest: cleanup drops its OnlineMapper, configure builds a new
    # one from the model the calibration component still publishes. (A running mapper takes the restarted
    # stamps as a new trial but hands over from where the leg was left, which the offline replay of the
    # session cannot know.)
    "$rehab" lifecycle set mapper deactivate "${dds[@]}" --expect state=inactive >/dev/null
    "$rehab" lifecycle set mapper cleanup "${dds[@]}" --expect state=unconfigured >/dev/null
    "$rehab" lifecycle set mapper configure "${dds[@]}" >/dev/null
    configured=$((configured + 1))
    "$rehab" lifecycle get mapper "${dds[@]}" --expect models_received=$configured --timeout 30 >/dev/null
    "$rehab" lifecycle set mapper activate "${dds[@]}" --expect state=active >/dev/null
  fi
  # The recorder first, then the session's writers, each writing its first sample only once it has matched
  # the recorder (docs/RELIABILITY.md "The recorder loses nothing"). The recorder stops by itself 2 s after
  # the last arm sample (--idle watches the arm stream): the last setpoints and actuator states are in by
  # then. It reads the streams transient local, but a writer's history is no substitute for the match: a
  # writer that had written before it matched the recorder left its first samples to that history, and
  # Fast DDS did not always send them (the bag's actuator states began at seq 131, or at 67 with the
  # recorder started first; rehab record exit 4).
  start "record_$(basename "$bag")" "$rehab" record "${dds[@]}" -o "$bag" --idle 2 \
    rt/rehab/arm/joint_states rt/rehab/leg/joint_states rt/rehab/leg/setpoints rt/rehab/leg/restored_cycle \
    rt/rehab/actuator/joint_states rt/rehab/actuator/safety rt/diagnostics
  record_pid=$!
  record_log="$out/logs/record_$(basename "$bag").log"
  for _ in $(seq 300); do
    grep -q '^Recording ' "$record_log" && break
    kill -0 "$record_pid" 2>/dev/null || break
    sleep 0.1
  done
  grep -q '^Recording ' "$record_log" || { echo "demo: rehab record did not start ($record_log)" >&2; exit 1; }
  # The actuator bridge publishes its safety state from its configuration and its joint states from its
  # activation, and waits for nobody: configured once its safety writer has matched the recorder (and the
  # console), activated once its state writer has too.
  start "actuator_bridge_$(basename "$bag")" "$bin/rehab-actuator-bridge" "${dds[@]}" \
    --param lifecycle.autostart=false
  actuator_pid=$!
  "$rehab" lifecycle get actuator_bridge "${dds[@]}" --expect safety_subscribers=$((1 + $(console_readers))) \
    --timeout 30 >/dev/null
  "$rehab" lifecycle set actuator_bridge configure "${dds[@]}" --expect state=inactive >/dev/null
  "$rehab" lifecycle get actuator_bridge "${dds[@]}" --expect state_subscribers=$((1 + $(console_readers))) \
    --timeout 30 >/dev/null
  "$rehab" lifecycle set actuator_bridge activate "${dds[@]}" --expect state=active >/dev/null
  # Nothing may be missed: the mapper's setpoints go to the actuator bridge and the recorder (and the
  # console) before any arm sample is replayed.
  "$rehab" lifecycle get mapper "${dds[@]}" --expect setpoint_subscribers=$((2 + $(console_readers))) \
    --timeout 30 >/dev/null
  # Every reader of the streams counted, or the replay may start before it has matched the one left out:
  # arm: the mapper, the recorder, the calibration component (and the console); leg (ground truth): the
  # recorder, the calibration component (and the console).
  replay "$walk" --speed "$speed" --param replay.publish_leg=true \
    --param replay.min_subscribers=$((2 + $(calibration_readers) + $(console_readers))) \
    --param replay.min_leg_subscribers=$((1 + $(calibration_readers) + $(console_readers)))
  record_rc=0
  wait "$record_pid" || record_rc=$?
  kill -INT "$actuator_pid" 2>/dev/null || true
  wait "$actuator_pid" || true
  # What the actuator's safety state machine did (docs/SAFETY.md): a soft start, tracking, the hold at the
  # stream's end, the ramp-out when the bridge is switched off; a protective stop only on a real fault.
  actuator_log="$out/logs/actuator_bridge_$(basename "$bag").log"
  grep -o 'safety .*' "$actuator_log" | sed 's/^/      /' || true
  if grep -q '(stop: ' "$actuator_log"; then
    echo "  demo: warning: a protective stop in this session ($actuator_log): the stream broke off" >&2
  fi
  # One attempt, as a patient's session has: a bag not whole is the demo's failure, with the audit that says
  # what is missing, never recorded again.
  if [ "$record_rc" != 0 ] || ! whole "$bag"; then
    echo "demo: $bag was not recorded whole (rehab record exit $record_rc):" >&2
    grep -E '^  /rehab/' "$record_log" | sed 's/^/  /' >&2 || true
    echo "demo: the recorder's log: $record_log; the bag's audit: $bag/audit.yaml" >&2
    exit 1
  fi
  bags+=("$bag")
done
# The calibration component is done once the last session's mapper has its model.
"$rehab" lifecycle set all shutdown "${dds[@]}" >/dev/null
stop_all
echo "  bags: $out/sessions/ (rosbag2, sqlite3, one per session)"

echo
echo "=== 3. Scoring the recorded sessions ==="
"$rehab" evaluate --model "$out/model.yaml" "${bags[@]}" --json "$out/session.json" --report "$out"
"$rehab" report --model "$out/model.yaml" --sessions "${bags[@]}" -o "$out/progress"

echo
echo "=== 4. Self calibration: the patient's healthy pair, then population vs self vs blend ==="
mkdir -p "$out/self"
# The three normal walks before the held-out one: the "patient"'s short self session; the held-out walk is
# the next walk of the same style, played by each model.
next_walk="$(printf '%s\n' "$bandai"/dataset-2_walk_normal_*.bvh | sort | tail -n 1)"
mapfile -t self_walks < <(printf '%s\n' "$bandai"/dataset-2_walk_normal_*.bvh | sort | tail -n 4 | head -n 3)
# self_session NAME [PARAM...]: one self session of rehab-calibration on the healthy pair of self_walks.
self_session() {
  local name="$1"
  shift
  start "calibration_$name" "$bin/rehab-calibration" "${dds[@]}" --model "$out/self/$name.yaml" \
    --param session.kind=self --param self.min_cycles=10 "$@"
  "$rehab" lifecycle set calibration session_start "${dds[@]}" --expect session=collecting --timeout 30 >/dev/null
  local f
  for f in "${self_walks[@]}"; do
    printf '  %s: replaying the healthy pair of %s\n' "$name" "$(basename "$f")"
    replay "$f" --speed 10 --param replay.publish_healthy=true --param replay.min_subscribers=0 \
      --param replay.min_healthy_subscribers=1
  done
  "$rehab" lifecycle set calibration session_stop "${dds[@]}" --expect sessions_fitted=1 --timeout 120 |
    grep -E '^  (fit_cycles_used|fit_residual_|self_|blend_)' | tee "$out/self/$name.quality.txt" || true
  "$rehab" lifecycle set all shutdown "${dds[@]}" >/dev/null
  stop_all
}
# The population prior: the walks of the six other styles (the demo's model of step 1 has seen this walker's
# other walks, so it would not stand for other people).
mapfile -t other_styles < <(printf '%s\n' "$bandai"/dataset-2_walk_*.bvh | grep -v '_walk_normal_' | sort)
"$rehab" calibrate "${other_styles[@]}" -o "$out/self/population.yaml" >"$out/self/population.txt"
self_session self
self_session blend --param self.prior_file="$out/self/population.yaml"
compare() {
  "$rehab" evaluate "$next_walk" --compare "$out/self/$1.yaml" "$out/self/$2.yaml" \
    --json "$out/self/compare_$1_$2.json" >"$out/self/compare_$1_$2.txt"
  echo "  $1 (A) vs $2 (B) on $(basename "$next_walk"):"
  grep -E 'A - B|lower|cannot tell' "$out/self/compare_$1_$2.txt" | sed 's/^/    /' || true
}
compare population self
compare population blend
compare self blend
# The pages: the blend's report (which model the rig plays and why, the healthy leg mirrored beside the
# population's curves) and the three models on the next walk's cycles.
"$rehab" report --model "$out/self/blend.yaml" "$next_walk" -o "$out/self/report" >/dev/null
"$rehab" report --compare "$out/self/population.yaml" "$out/self/self.yaml" "$out/self/blend.yaml" "$next_walk" \
  -o "$out/self/compare" >/dev/null

echo
echo "=== 5. A training session on CiA 402 drives over CANopen: the reference drive, CAN over UDP ==="
# rehab-drive-sim --protocol cia402 is the reference drive (two CANopen nodes on a simulated leg, docs/DRIVES.md);
# the actuator bridge (backend cia402) is its CANopen master over cannelloni on loopback (the two sides' default
# ports), configures it by SDO, enables it by the CiA 402 state machine and drives it by RPDO and SYNC at the
# control rate. The session's every CAN frame goes to a pcap trace (Wireshark: `tshark -r FILE -d
# can.subdissector,canopen`). A drive silent for 100 ms is lost (on a dedicated rig computer, the 30 ms default).
mkdir -p "$out/cia402"
cia_walk="$(printf '%s\n' "${held_out[@]}" | grep '_normal_')"
start mapper_cia402 "$bin/rehab-mapper" "${dds[@]}" --model "$out/model.yaml"
start drive_sim_cia402 "$bin/rehab-drive-sim" --protocol cia402 --initial-hip-deg 5 --initial-knee-deg 15
start actuator_bridge_cia402 "$bin/rehab-actuator-bridge" "${dds[@]}" --param backend=cia402 \
  --param can.trace="$out/cia402/session.pcap" --param cia402.drive_heartbeat_timeout_s=0.1
actuator_pid=$!
"$rehab" lifecycle get actuator_bridge "${dds[@]}" --expect state=active --timeout 30 >/dev/null
"$rehab" lifecycle get mapper "${dds[@]}" --expect setpoint_subscribers=1 --timeout 30 >/dev/null
printf '  session %s on the CiA 402 drives\n' "$(basename "$cia_walk" .bvh)"
replay "$cia_walk" --speed "$speed" --param replay.min_subscribers=1
sleep 1  # the hold after the stream's end
"$rehab" lifecycle get actuator_bridge "${dds[@]}" --timeout 10 >"$out/cia402/actuator_bridge.txt" || true
kill -INT "$actuator_pid" 2>/dev/null || true
wait "$actuator_pid" || true
stop_all
cia_log="$out/logs/actuator_bridge_cia402.log"
grep -E "drive \(node|safety " "$cia_log" | sed 's/^rehab-actuator-bridge: /      /' || true
if grep -q '(stop: ' "$cia_log"; then
  echo "  demo: warning: a protective stop in the CiA 402 session ($cia_log)" >&2
fi
echo "  CAN trace: $out/cia402/session.pcap ($(stat -c %s "$out/cia402/session.pcap" 2>/dev/null || echo 0) bytes)"


echo
echo "=== 6. A training session from wearable IMUs (issue 23) ==="
# The held-out normal walk as three synthetic IMUs on the driving arm and three on the leg (rehab imu synth,
# docs/IMU.md: random mountings up to 30 deg, a consumer MEMS IMU's noise and biases), the calibration
# procedure a therapist runs (the N-pose, elbow flexions, arm swings) before the walk. Calibrated from that
# procedure (rehab imu calibrate); its angles offline (rehab imu angles) against the walk's own; then live:
# `rehab play` publishes the arm's three sensor_msgs/msg/Imu topics as a ROS 2 IMU driver would, and the sensor
# bridge's imu source (the rig's fusion, the calibration file) feeds the mapper and the actuator.
mkdir -p "$out/imu"
imu_walk="$cia_walk"
imu_topics=(/rehab/imu/thorax/data_raw /rehab/imu/right_upper_arm/data_raw /rehab/imu/right_forearm/data_raw)
"$rehab" imu synth "$imu_walk" -o "$out/imu/bag" --truth "$out/imu/truth.csv" >"$out/logs/imu_synth.log"
"$rehab" imu calibrate "$out/imu/bag" -o "$out/imu/calibration.yaml" >"$out/logs/imu_calibrate.log"
"$rehab" imu angles "$out/imu/bag" --calibration "$out/imu/calibration.yaml" -o "$out/imu/angles.csv" \
  --walk-only >"$out/logs/imu_angles.log"
# arm_rmse IMU_CSV TRUTH_CSV: shoulder and elbow RMSE of the IMU angles against the walk's own, rows matched by
# each file's start_time_s (both at the bag's rate).
arm_rmse() {
  awk 'BEGIN { FS = "," }
    FNR == 1 { file++ }
    /^# start_time_s:/ { sub(/^# start_time_s: */, ""); start[file] = $0 + 0; next }
    /^# rate_hz:/ { sub(/^# rate_hz: */, ""); rate = $0 + 0; next }
    /^#/ || /^time_s/ || NF == 0 { next }
    { n[file]++; sh[file, n[file]] = $2; el[file, n[file]] = $3 }
    END {
      d = (start[1] - start[2]) * rate
      off = (d >= 0) ? int(d + 0.5) : -int(-d + 0.5)
      for (k = 1; k <= n[1]; k++) {
        j = k + off
        if (j < 1 || j > n[2] || (sh[1, k] sh[2, j] el[1, k] el[2, j]) ~ /nan/) continue
        ds = sh[1, k] - sh[2, j]; de = el[1, k] - el[2, j]; ss += ds * ds; se += de * de; m++
      }
      if (m == 0) { print "no samples in common"; exit 1 }
      printf "shoulder RMSE %.2f deg, elbow RMSE %.2f deg over %d samples of the walk\n", sqrt(ss / m), sqrt(se / m), m
    }' "$1" "$2"
}
echo "  IMU angles against the walk's own (offline; the live bridge computes the same): $(arm_rmse "$out/imu/angles.csv" "$out/imu/truth.csv")"
if [ "${REHAB_DEMO_SECURE:-0}" = 1 ]; then
  # The rig's permissions (rehab keys init) grant no identity the IMU topics yet: not run secure.
  echo "  live IMU session: left out with --secure (the rig's DDS permissions have no IMU topics yet)"
else
  start mapper_imu "$bin/rehab-mapper" "${dds[@]}" --model "$out/model.yaml"
  start actuator_bridge_imu "$bin/rehab-actuator-bridge" "${dds[@]}"
  actuator_pid=$!
  start sensor_bridge_imu "$bin/rehab-sensor-bridge" "${dds[@]}" --source imu \
    --param imu.calibration="$out/imu/calibration.yaml" --param imu.reliable=true
  "$rehab" lifecycle get actuator_bridge "${dds[@]}" --expect state=active --timeout 30 >/dev/null
  "$rehab" lifecycle get mapper "${dds[@]}" --expect setpoint_subscribers=1 --timeout 30 >/dev/null
  imu_seconds="$("$rehab" bag info "$out/imu/bag" | sed -n 's/^Duration: *\([0-9.]*\) s$/\1/p')"
  printf '  session %s from IMUs (%s s of IMU data: the calibration procedure, then the walk)\n' \
    "$(basename "$imu_walk" .bvh)" "$imu_seconds"
  "$rehab" play "$out/imu/bag" "${dds[@]}" --topics "${imu_topics[@]}" --min-subscribers 1 --wait-timeout 30 \
    >"$out/logs/imu_play.log" 2>&1 &
  play_pid=$!
  # The session ends as an operator ends it: a driver streams as long as it runs, so the sensor bridge is
  # deactivated while the IMUs still stream, and its end_of_stream brakes the actuator to a hold.
  sleep "$(awk -v d="$imu_seconds" 'BEGIN { print (d > 3 ? d - 1.5 : 1) }')"
  "$rehab" lifecycle set sensor_bridge deactivate "${dds[@]}" --expect state=inactive >/dev/null
  wait "$play_pid"
  "$rehab" lifecycle get sensor_bridge "${dds[@]}" --timeout 10 >"$out/imu/sensor_bridge.txt" || true
  kill -INT "$actuator_pid" 2>/dev/null || true
  wait "$actuator_pid" || true
  stop_all
  imu_actuator_log="$out/logs/actuator_bridge_imu.log"
  grep -o 'safety .*' "$imu_actuator_log" | sed 's/^/      /' || true
  if grep -q '(stop: ' "$imu_actuator_log"; then
    echo "  demo: warning: a protective stop in the IMU session ($imu_actuator_log)" >&2
  fi
  printf '  live: %s arm samples from the IMUs, %s sample sets complete, %s dropped (%s)\n' \
    "$(sed -n 's/^  imu_samples_published: //p' "$out/imu/sensor_bridge.txt")" \
    "$(sed -n 's/^  imu_sets_complete: //p' "$out/imu/sensor_bridge.txt")" \
    "$(awk '/^  imu_(missing|lagging)_/ { n += $2 } END { print n + 0 }' "$out/imu/sensor_bridge.txt")" \
    "$out/imu/sensor_bridge.txt"
fi
echo
echo "Outputs in $out: model.yaml, sessions/ (the recorded bags), session.json, logs/, self/ (step 4), cia402/ (step 5), imu/ (step 6)"
echo "Report (the modes ranked, figures and Tables I-III, open in a browser): $out/index.html"
echo "Progress over the sessions (played error, cycles, stops, clamps): $out/progress/index.html"
echo "Self calibration (which model the rig plays, and why): $out/self/report/index.html"
echo "Population, self and blend on the next walk: $out/self/compare/index.html"
