#!/usr/bin/env bash
# The table "the mapper fed from IMUs vs fed from mocap angles" (docs/IMU.md): every bundled Bandai-Namco
# walk as a synthetic IMU bag (rehab imu synth, seed = its rank), calibrated from itself (imu calibrate) and
# read back as angles (imu angles --walk-only); then, leaving one walking style out at a time, a model
# calibrated on the other styles' mocap walks (rehab calibrate: its own cross-validation chooses everything)
# scores the held-out style's walks twice with `rehab evaluate`: from their BVH angles and from their IMU
# angles. Played RMSE of hip and knee, pooled over the 7 folds (sample-weighted), per mode.
#
#   tools/imu_mapper_table.sh [OUT_DIR]      # default out/imu_mapper_table; needs build/bin/rehab
set -euo pipefail
root=$(cd "$(dirname "$0")/.." && pwd)
rehab="$root/build/bin/rehab"
out="${1:-$root/out/imu_mapper_table}"
[ -x "$rehab" ] || { echo "imu_mapper_table: $rehab not built" >&2; exit 2; }
rm -rf "$out"
mkdir -p "$out/imu" "$out/models" "$out/json"
mapfile -t walks < <(ls "$root"/data/bandai-namco-2/*.bvh | sort)
rank=0
for w in "${walks[@]}"; do
  rank=$((rank + 1))
  name=$(basename "$w" .bvh)
  "$rehab" imu synth "$w" -o "$out/bags/$name" --seed "$rank" --start-ns 1700000000000000000 >/dev/null
  "$rehab" imu calibrate "$out/bags/$name" -o "$out/bags/$name.cal.yaml" >/dev/null
  "$rehab" imu angles "$out/bags/$name" --calibration "$out/bags/$name.cal.yaml" -o "$out/imu/$name.csv" \
    --walk-only >/dev/null
done
rm -rf "$out/bags"
styles=$(for w in "${walks[@]}"; do basename "$w" | sed -E 's/dataset-2_walk_([a-z]+)_.*/\1/'; done | sort -u)
for s in $styles; do
  train=() mocap=() imu=()
  for w in "${walks[@]}"; do
    name=$(basename "$w" .bvh)
    if [[ $name == *"_walk_${s}_"* ]]; then
      mocap+=("$w")
      imu+=("$out/imu/$name.csv")
    else
      train+=("$w")
    fi
  done
  "$rehab" calibrate "${train[@]}" -o "$out/models/$s.yaml" >/dev/null
  "$rehab" evaluate --model "$out/models/$s.yaml" "${mocap[@]}" --json "$out/json/mocap_$s.json" >/dev/null
  "$rehab" evaluate --model "$out/models/$s.yaml" "${imu[@]}" --json "$out/json/imu_$s.json" >/dev/null
done
python3 - "$out/json" <<'PY'
import json, math, os, sys
d = sys.argv[1]
modes = ["baseline", "paper", "whole-cycle", "whole-cycle-phase"]
pool = {}  # (source, mode, joint) -> [sum of squared errors, samples]
cycles = {"mocap": 0, "imu": 0}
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
print("leave-one-style-out, 7 folds; cycles scored: mocap %d, IMU %d" % (cycles["mocap"], cycles["imu"]))
print("| mode | hip, mocap | hip, IMU | IMU - mocap | knee, mocap | knee, IMU | IMU - mocap |")
print("| --- | ---: | ---: | ---: | ---: | ---: | ---: |")
for m in modes:
    h = [rmse(("mocap", m, "hip")), rmse(("imu", m, "hip"))]
    k = [rmse(("mocap", m, "knee")), rmse(("imu", m, "knee"))]
    print("| %s | %.2f | %.2f | %+.2f | %.2f | %.2f | %+.2f |" % (m, h[0], h[1], h[1] - h[0], k[0], k[1], k[1] - k[0]))
PY
