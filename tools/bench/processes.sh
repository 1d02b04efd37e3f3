# Sourced by the bench scripts that start the rig's processes (component_cpu.sh, memory_soak.sh, scale.sh):
# the started processes, stopped at exit also on failure, and their CPU from /proc.
#
#   source "$(dirname "${BASH_SOURCE[0]}")/processes.sh"
#   "$bin/rehab-mapper" ... & pids+=($!)
#   before=$(cpu_ticks "${pids[@]}"); sleep 10; after=$(cpu_ticks "${pids[@]}")
#   stop_all

pids=()
# stop_all: SIGINT to every started process (a clean shutdown), then waits for each.
stop_all() {
  local p
  for p in "${pids[@]}"; do kill -INT "$p" 2>/dev/null || true; done
  for p in "${pids[@]}"; do wait "$p" 2>/dev/null || true; done
  pids=()
}
trap stop_all EXIT

# cpu_ticks PID...: user + system clock ticks of the processes so far (fields 14 and 15 of /proc/PID/stat),
# summed; a process that is gone is an error (its figure would be missing). Bash builtins only: a saturated
# machine (scale.sh at 20 patients) took seconds to fork an awk per process, long enough for the first
# processes to end before the last were read.
cpu_ticks() {
  local p sum=0 stat
  local -a fields
  for p in "$@"; do
    if ! { read -r stat <"/proc/$p/stat"; } 2>/dev/null; then
      echo "cpu_ticks: process $p is gone" >&2
      return 1
    fi
    read -r -a fields <<<"${stat##*) }"  # from field 3 (the state): the command name may hold blanks
    sum=$((sum + fields[11] + fields[12]))
  done
  echo "$sum"
}
