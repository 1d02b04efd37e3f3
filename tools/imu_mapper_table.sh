#!/usr/bin/env bash
# The table "the mapper fed from IMUs vs fed from mocap angles" (docs/IMU.md): every bundled Bandai-Namco
# walk as a synthetic IMU bag (rehab imu synth, seed = its rank), calibrated from itself (imu calibrate) and
# read back as angles (imu angles --walk-only); then, leaving one walking style out at a time, a model
# calibrated on the other styles' mocap walks (rehab calibrate: its own cross-validation chooses everything)
# scores the held-out style's walks twice with `rehab evaluate`: from their BVH angles and from their IMU
# angles; and a third time from the IMU arm with the mocap leg as the reference (the synthetic walk's own
# hip and knee, `imu synth --truth`, on the same 100 Hz samples): the mapper fed from IMUs, scored against the
# true leg. Played RMSE of hip and knee, pooled over the 7 folds (sample-weighted), per mode.
#
#   tools/imu_mapper_table.sh [OUT_DIR]      # default out/imu_mapper_table; needs build/bin/rehab
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
rehab="$root/build/bin/rehab"
out="${1:-$root/out/imu_mapper_table}"
[ -x "$rehab" ] || { echo "imu_mapper_table: $rehab not built" >&2; exit 2; }
rm -rf "$out"
mkdir -p "$out/imu" "$out/arm" "$out/models" "$out/json"
mapfile -t walks < <(ls "$root"/data/bandai-namco-2/*.bvh | sort)
rank=0
for w in "${walks[@]}"; do
  rank=$((rank + 1))
  name=$(basename "$w" .bvh)
  "$rehab" imu synth "$w" -o "$out/bags/$name" --seed "$rank" --start-ns 1700000000000000000 \
    --truth "$out/bags/$name.truth.csv" >/dev/null
  "$rehab" imu calibrate "$out/bags/$name" -o "$out/bags/$name.cal.yaml" >/dev/null
  "$rehab" imu angles "$out/bags/$name" --calibration "$out/bags/$name.cal.yaml" -o "$out/imu/$name.csv" \
    --walk-only >/dev/null
  # The IMU CSV's arm with the truth's leg on the same samples (both at the bag's 100 Hz; start_time_s is each
  # one's first row in the bag's time).
  python3 - "$out/imu/$name.csv" "$out/bags/$name.truth.csv" "$out/arm/$name.csv" <<'PY'
import sys
def read(path):
    meta, rows = [], []
    for line in open(path):
        if line.startswith("#"):
            meta.append(line)
        elif line.startswith("time_s"):
            header = line
        elif line.strip():
            rows.append(line.rstrip("\n").split(","))
    start = float(next(m for m in meta if m.startswith("# start_time_s:")).split(":")[1])
    return meta, header, rows, start
imu_meta, header, imu, imu_start = read(sys.argv[1])
_, _, truth, truth_start = read(sys.argv[2])
offset = round((imu_start - truth_start) * 100)
with open(sys.argv[3], "w") as out:
    first = None
    body = []
    for k, row in enumerate(imu):
        j = k + offset
        if j < 0 or j >= len(truth):
            continue
        if first is None:
            first = k
        body.append(",".join(["%g" % ((k - first) / 100.0), row[1], row[2], truth[j][3], truth[j][4]]))
    for m in imu_meta:
        if m.startswith("# start_time_s:"):
            m = "# start_time_s: %.2f\n" % (imu_start + first / 100.0)
        out.write(m)
    out.write("# leg: the synthetic walk's own hip and knee (imu synth --truth), the arm from the IMUs\n")
    out.write(header)
    out.write("\n".join(body) + "\n")
PY
done
rm -rf "$out/bags"
styles=$(for w in "${walks[@]}"; do basename "$w" | sed -E 's/dataset-2_walk_([a-z]+)_.*/\1/'; done | sort -u)
for s in $styles; do
  train=() mocap=() imu=() arm=()
  for w in "${walks[@]}"; do
    name=$(basename "$w" .bvh)
    if [[ $name == *"_walk_${s}_"* ]]; then
      mocap+=("$w")
      imu+=("$out/imu/$name.csv")
      arm+=("$out/arm/$name.csv")
    else
      train+=("$w")
    fi
  done
  "$rehab" calibrate "${train[@]}" -o "$out/models/$s.yaml" >/dev/null
  "$rehab" evaluate --model "$out/models/$s.yaml" "${mocap[@]}" --json "$out/json/mocap_$s.json" >/dev/null
  "$rehab" evaluate --model "$out/models/$s.yaml" "${imu[@]}" --json "$out/json/imu_$s.json" >/dev/null
  "$rehab" evaluate --model "$out/models/$s.yaml" "${arm[@]}" --json "$out/json/arm_$s.json" >/dev/null
done
python3 - "$out/json" <<'PY'
import json, math, os, sys
d = sys.argv[1]
modes = ["baseline", "paper", "whole-cycle", "whole-cycle-phase"]
pool = {}  # (source, mode, joint) -> [sum of squared errors, samples]
cycles = {"mocap": 0, "imu": 0, "arm": 0}
for f in sorted(os.listdir(d)):
    source = f.split("_")[0]
    j = json.load(open(os.path.join(d, f)))
    cycles[source] += j["cycles"]["used"]
    for m in modes:
        for joint in ("hip", "knee"):
            c = j["modes"][m]["concurrent"][joint]
            p = pool.setdefault((source, m, joint), [0.0, 0])
            p[0] += c["rmse_deg"] ** 2 * c["samples"]
            p[1] += c["samples"]
rmse = lambda k: math.sqrt(pool[k][0] / pool[k][1])
print("leave-one-style-out, 7 folds; cycles scored: mocap %d, IMU %d, IMU arm + mocap leg %d"
      % (cycles["mocap"], cycles["imu"], cycles["arm"]))
print("| mode | hip, mocap | hip, IMU | hip, IMU arm + mocap leg | knee, mocap | knee, IMU | knee, IMU arm + mocap leg |")
print("| --- | ---: | ---: | ---: | ---: | ---: | ---: |")
for m in modes:
    h = [rmse((src, m, "hip")) for src in ("mocap", "imu", "arm")]
    k = [rmse((src, m, "knee")) for src in ("mocap", "imu", "arm")]
    print("| %s | %.2f | %.2f (%+.2f) | %.2f (%+.2f) | %.2f | %.2f (%+.2f) | %.2f (%+.2f) |"
          % (m, h[0], h[1], h[1] - h[0], h[2], h[2] - h[0], k[0], k[1], k[1] - k[0], k[2], k[2] - k[0]))
PY
