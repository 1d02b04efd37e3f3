#!/usr/bin/env bash
# How many patients' pipelines one computer holds (docs/BENCHMARKS.md "Scale"): N patients at once, each on
# its own DDS domain (45-69, then 80-100: the bench's own, clear of the tests' 0-9, the other bench scripts'
# 42-44, the Cyclone interop test's 70-74 and the console's 75-79), each one rehab-mapper and one
# rehab-actuator-bridge (simulated joints) and, in the sensor bridge's place, rehab-dds-pingpong --role
# pipeline: it publishes a bundled walk's arm at 100 Hz as the sensor bridge does and times each sample until
# its setpoint arrives, as the actuator bridge receives it (a second reader of the same writer). N grows
# until the computer is saturated at two N in a row: samples lost (or a probe failed), the processes' CPU
# reaching 90 % of all cores, or their CPU per patient falling below 70 % of what one patient took at the
# first N (they no longer get the CPU they need: on a shared machine, other programs take the rest); or
# until the domains run out. Whether N held the goal (every patient's p99 < 2 ms,
# nothing lost) is the report's verdict per N; it does not stop the run, since on a shared machine another
# program's stall can break a p99 at any N.
# --deployment clinic: the N mapper processes are one rehab-clinic mapping the N patients (a clinic file of
# N patients, one per domain; docs/COMPONENTS.md "A clinic server"); the rest is the same, so the two curves
# differ only in how the mappers run.
# Per N and repetition, scale-N-RUN.json (scale-clinic-N-RUN.json): every patient's latency summary, and the
# CPU of all the processes and of the mappers alone (the N rehab-mapper or the one rehab-clinic) over the
# measured window (user + system from /proc, % of one core; the window starts 3 s after the processes, past
# discovery), the mappers' threads, beside the load average.
#
#   tools/bench/scale.sh --bin build/bin --out out/bench [--seconds 10] [--repeat 2] [--max 46]
#                        [--deployment processes|clinic]
#   tools/bench/scale.sh --bin build/bin --out out/bench --quick     # N = 1, 2, 4 for 3 s: a smoke run
set -euo pipefail

root="$(cd "$(dirname "${BASH_SOURCE[0]}")/../.." && pwd)"
bin=build/bin
out=out/bench
seconds=10
repeat=2
max=46
steps=(1 2 4 6 8 12 16 20 24 32 40 46)
quick=false
deployment=processes
while [ $# -gt 0 ]; do
  case "$1" in
    --bin) bin=$2; shift 2 ;;
    --out) out=$2; shift 2 ;;
    --seconds) seconds=$2; shift 2 ;;
    --repeat) repeat=$2; shift 2 ;;
    --max) max=$2; shift 2 ;;
    --quick) seconds=3; repeat=1; steps=(1 2 4); quick=true; shift ;;
    --deployment) deployment=$2; shift 2 ;;
    *) echo "scale.sh: unknown option $1" >&2; exit 2 ;;
  esac
done
case "$deployment" in
  processes) prefix=scale ;;
  clinic) prefix=scale-clinic ;;
  *) echo "scale.sh: --deployment $deployment: must be processes or clinic" >&2; exit 2 ;;
esac
domains=($(seq 45 69) $(seq 80 100))
[ "$max" -le ${#domains[@]} ] || { echo "scale.sh: --max $max: only ${#domains[@]} free domains" >&2; exit 2; }
for b in rehab rehab-mapper rehab-clinic rehab-actuator-bridge rehab-dds-pingpong; do
  [ -x "$bin/$b" ] || { echo "scale.sh: no $bin/$b (build first)" >&2; exit 2; }
done
bin=$(cd "$bin" && pwd)
mkdir -p "$out"
out=$(cd "$out" && pwd)
ticks=$(getconf CLK_TCK)

source "$root/tools/bench/processes.sh"  # pids, stop_all (at exit too), cpu_ticks

"$bin/rehab" calibrate "$root/data/bandai-namco-2" -o "$out/scale-model.yaml" >/dev/null
count=$(((seconds + 4) * 100))  # the probes outlast the measured window (3 s in, --seconds long)

misses=0
for n in "${steps[@]}"; do
  [ "$n" -le "$max" ] || break
  held=true saturated=false
  for run in $(seq 1 "$repeat"); do
    log="$out/$prefix-$n-$run"
    mappers=()
    for i in $(seq 0 $((n - 1))); do
      d=${domains[$i]}
      "$bin/rehab-actuator-bridge" --domain "$d" >/dev/null 2>"$log.p$i.bridge.log" &
      pids+=($!)
      if [ "$deployment" = processes ]; then
        "$bin/rehab-mapper" --domain "$d" --model "$out/scale-model.yaml" >/dev/null 2>"$log.p$i.mapper.log" &
        pids+=($!)
        mappers+=($!)
      fi
    done
    if [ "$deployment" = clinic ]; then
      {
        echo "patients:"
        for i in $(seq 0 $((n - 1))); do
          echo "  - {id: patient-$i, domain: ${domains[$i]}, parameters: {model: {file: '$out/scale-model.yaml'}}}"
        done
      } >"$log.clinic.yaml"
      "$bin/rehab-clinic" --patients "$log.clinic.yaml" >/dev/null 2>"$log.clinic.log" &
      pids+=($!)
      mappers+=($!)
      sleep 1
      kill -0 "${mappers[0]}" 2>/dev/null ||
        { echo "scale.sh: rehab-clinic did not start: $log.clinic.log" >&2; cat "$log.clinic.log" >&2; exit 1; }
    fi
    components=("${pids[@]}")
    probes=()
    for i in $(seq 0 $((n - 1))); do
      "$bin/rehab-dds-pingpong" --role pipeline --domain "${domains[$i]}" --count "$count" --rate 100 \
        --wait 60 --label "patient-$i" --json "$log.p$i.json" >/dev/null 2>"$log.p$i.probe.log" &
      probes+=($!)
    done
    # The measured window: from 3 s after the start (discovery, the probes' 0.5 s warm-up) to near the end.
    sleep 3
    before=$(cpu_ticks "${components[@]}" "${probes[@]}")
    mappers_before=$(cpu_ticks "${mappers[@]}")
    window_start=$SECONDS
    sleep "$seconds"
    # On a saturated computer this script itself runs late: a probe may have sent its last sample and ended
    # before the window closes. The CPU figure is then unknown (left out of the JSON) and the step saturated.
    cpu="" mappers_cpu="" overrun=false
    if after=$(cpu_ticks "${components[@]}" "${probes[@]}" 2>/dev/null) &&
      mappers_after=$(cpu_ticks "${mappers[@]}" 2>/dev/null); then
      window=$((SECONDS - window_start))
      cpu=$(awk -v b="$before" -v a="$after" -v hz="$ticks" -v w="$window" \
        'BEGIN { printf "%.1f", 100 * (a - b) / hz / (w > 0 ? w : 1) }')
      mappers_cpu=$(awk -v b="$mappers_before" -v a="$mappers_after" -v hz="$ticks" -v w="$window" \
        'BEGIN { printf "%.1f", 100 * (a - b) / hz / (w > 0 ? w : 1) }')
      mapper_threads=0
      for p in "${mappers[@]}"; do
        tasks=(/proc/"$p"/task/*)  # a process gone meanwhile leaves the pattern itself: not counted
        if [ -e "${tasks[0]}" ]; then mapper_threads=$((mapper_threads + ${#tasks[@]})); fi
      done
    else
      overrun=true
      echo "scale.sh: $n patients, run $run: a process ended before the measured window did (the computer is saturated)" >&2
    fi
    failed=0
    for p in "${probes[@]}"; do wait "$p" || failed=$((failed + 1)); done
    load=$(cut -d' ' -f1-3 /proc/loadavg)
    {
      printf '{"deployment":"%s","patients":%d,"run":%d,"rate_hz":100,"seconds":%d,"probes_failed":%d,' \
        "$deployment" "$n" "$run" "$seconds" "$failed"
      printf '"load_average":"%s",' "$load"
      if [ -n "$cpu" ]; then
        printf '"cpu_percent_of_a_core":%s,"mappers_cpu_percent_of_a_core":%s,"mapper_threads":%d,' \
          "$cpu" "$mappers_cpu" "$mapper_threads"
      fi
      printf '"window_overrun":%s,' "$overrun"
      printf '"patient_runs":['
      sep=""
      for i in $(seq 0 $((n - 1))); do
        if [ -s "$log.p$i.json" ]; then printf '%s%s' "$sep" "$(cat "$log.p$i.json")"; sep=","; fi
      done
      printf ']}\n'
    } >"$log.json"
    stop_all
    rm -f "$log".p*.json
    # Held: every probe measured, nothing lost, every patient's p99 under 2 ms.
    measured=$(grep -o '"p99_us":[0-9.]*' "$log.json" | wc -l)
    slow=$(grep -o '"p99_us":[0-9.]*' "$log.json" | awk -F: '$2 >= 2000' | wc -l)
    lost=$(grep -o '"lost":[0-9]*' "$log.json" | awk -F: '{ s += $2 } END { print s + 0 }')
    if [ "$failed" -ne 0 ] || [ "$measured" -ne "$n" ] || [ "$slow" -ne 0 ] || [ "$lost" -ne 0 ]; then
      held=false
    fi
    [ "$overrun" = false ] || held=false
    [ -n "${cpu_per_patient_first:-}" ] || [ -z "$cpu" ] ||
      cpu_per_patient_first=$(awk -v c="$cpu" -v n="$n" 'BEGIN { print c / n }')
    if [ "$overrun" = true ] || [ "$failed" -ne 0 ] || [ "$measured" -ne "$n" ] || [ "$lost" -ne 0 ] ||
      awk -v c="$cpu" -v n="$n" -v cores="$(nproc)" -v first="$cpu_per_patient_first" \
        'BEGIN { exit !(c >= 90 * cores || c / n < 0.7 * first) }'; then
      saturated=true
    fi
  done
  echo "scale.sh: $deployment, $n patients: $([ "$held" = true ] && echo 'p99 < 2 ms, nothing lost' || echo 'goal missed')$(
    [ "$saturated" = true ] && echo ', saturated')"
  if [ "$saturated" = true ]; then misses=$((misses + 1)); else misses=0; fi
  [ "$misses" -lt 2 ] || [ "$quick" = true ] || break
done
echo "scale.sh: figures in $out/$prefix-*.json"
