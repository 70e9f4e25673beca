#!/usr/bin/env bash
# Runs two sinscal binaries on the same inputs and compares their outputs.
#
#   bash scripts/compare_outputs.sh OLD_BIN NEW_BIN OUTDIR
#
# The inputs are simulated once with OLD_BIN (the simulator is compared separately: NEW_BIN
# simulates the quick start too). Then both binaries run `calibrate` (quick start with history and
# truth, each --model, velocity-only, the real-data terms with and without the table lever arm, a
# run without a reference, a config file) and `observability --json` (each sequence, --observe,
# --model, --terms). Every output file and the printed text are compared byte for byte; where the
# bytes differ, scripts/compare_numbers.py reports the largest relative difference of the numbers
# (and whether the text between the numbers is the same). Exit status 0 if every pair is identical,
# 1 if any differs (the verdict lines say by how much), 2 on bad usage or a failed run.
set -uo pipefail

if [ "$#" -ne 3 ]; then
  echo "usage: $0 OLD_BIN NEW_BIN OUTDIR" >&2
  exit 2
fi
OLD=$(realpath "$1")
NEW=$(realpath "$2")
OUT=$3
ROOT=$(cd "$(dirname "$0")/.." && pwd)
COMPARE="$ROOT/scripts/compare_numbers.py"
SEQ="$ROOT/data/sequences"
IMUS="$ROOT/data/imus"
mkdir -p "$OUT/in" "$OUT/old" "$OUT/new"
IN=$(realpath "$OUT/in")

fail() { echo "compare_outputs: $*" >&2; exit 2; }

# ---- inputs (simulated by OLD_BIN) ----
simulate() {  # name sequence imu [extra simulate options]
  local name=$1 seq=$2 imu=$3
  shift 3
  [ -f "$IN/$name/run.json" ] && return 0
  "$OLD" simulate "$seq" --imu "$imu" --out "$IN/$name" --seed 1 --quiet "$@" || fail "simulate $name failed"
}
# An IMU spec with a table lever arm (the real-data IMU 5, -8, 12 cm off the table centre).
python3 - "$IMUS/navigation_grade_real_data.json" "$IN/real_data_table_arm.json" <<'EOF'
import json, sys
spec = json.load(open(sys.argv[1]))
spec["table_lever_arm"] = ["5 cm", "-8 cm", "12 cm"]
json.dump(spec, open(sys.argv[2], "w"), indent=1)
EOF
cat > "$IN/config_rw.json" <<'EOF'
{"filter_rate_hz": 20, "bias_random_walk": {"gyro": 1e-9, "accelerometer": 1e-7},
 "passes": {"max": 3, "convergence_sigma": 0.1, "prior_inflation": 10}, "history_interval_s": 0.5}
EOF
cat > "$IN/config_arm.json" <<'EOF'
{"table_lever_arm": {"value_m": [0.05, -0.08, 0.12]}}
EOF
simulate quick "$SEQ/imupos19.json" "$IMUS/navigation_grade.json"
simulate short_real "$SEQ/short.json" "$IMUS/navigation_grade_real_data.json"
simulate short_arm "$SEQ/short.json" "$IN/real_data_table_arm.json"
simulate ramped_real "$SEQ/imupos19_ramped.json" "$IMUS/navigation_grade_real_data.json"
simulate short_noref "$SEQ/short.json" "$IMUS/navigation_grade.json" --no-reference
simulate short_nav "$SEQ/short.json" "$IMUS/navigation_grade.json"

# ---- runs ----
CASES=()
# run_case name command... : runs the command with BIN and DIR substituted for each binary;
# stdout, stderr and the exit status are compared like the files.
run_case() {
  local name=$1
  shift
  CASES+=("$name")
  local which bin dir rc
  for which in old new; do
    bin=$OLD
    [ "$which" = new ] && bin=$NEW
    dir="$OUT/$which/$name"
    rm -rf "$dir"
    mkdir -p "$dir"
    local args=()
    local a
    for a in "$@"; do
      a=${a//@DIR@/$dir}
      args+=("$a")
    done
    "$bin" "${args[@]}" >"$dir/stdout.txt" 2>"$dir/stderr.txt"
    rc=$?
    echo "$rc" >"$dir/exit_status.txt"
    # The printed paths name the binary's own folder.
    sed -i "s#$dir#@DIR@#g" "$dir/stdout.txt" "$dir/stderr.txt"
  done
}

run_case quick calibrate "$IN/quick/run.json" --out @DIR@/result.json --history @DIR@/history.csv \
  --truth "$IN/quick/truth.json"
run_case quick_lower calibrate "$IN/quick/run.json" --out @DIR@/result.json --model lower-triangular \
  --truth "$IN/quick/truth.json"
run_case quick_misalignment calibrate "$IN/quick/run.json" --out @DIR@/result.json --model misalignment \
  --truth "$IN/quick/truth.json"
run_case quick_velocity calibrate "$IN/quick/run.json" --out @DIR@/result.json --observe velocity \
  --history @DIR@/history.csv
run_case short_config calibrate "$IN/short_nav/run.json" --out @DIR@/result.json --config "$IN/config_rw.json" \
  --history @DIR@/history.csv --truth "$IN/short_nav/truth.json"
run_case short_terms_all calibrate "$IN/short_real/run.json" --out @DIR@/result.json --terms all \
  --history @DIR@/history.csv --truth "$IN/short_real/truth.json"
run_case short_terms_arm calibrate "$IN/short_arm/run.json" --out @DIR@/result.json --terms all,table-lever-arm \
  --truth "$IN/short_arm/truth.json"
run_case short_arm_velocity calibrate "$IN/short_arm/run.json" --out @DIR@/result.json --terms all,table-lever-arm \
  --observe velocity
run_case short_arm_known calibrate "$IN/short_arm/run.json" --out @DIR@/result.json --config "$IN/config_arm.json" \
  --terms all --truth "$IN/short_arm/truth.json"
run_case short_arm_unmodelled calibrate "$IN/short_arm/run.json" --out @DIR@/result.json
run_case ramped_terms_all calibrate "$IN/ramped_real/run.json" --out @DIR@/result.json --terms all \
  --truth "$IN/ramped_real/truth.json"
run_case ramped_terms_all_misalignment calibrate "$IN/ramped_real/run.json" --out @DIR@/result.json --terms all \
  --model misalignment --observe velocity
run_case noref calibrate "$IN/short_noref/run.json" --out @DIR@/result.json --history @DIR@/history.csv \
  --truth "$IN/short_noref/truth.json"
run_case noref_misalignment calibrate "$IN/short_noref/run.json" --out @DIR@/result.json --model misalignment
run_case simulate_quick simulate "$SEQ/imupos19.json" --imu "$IMUS/navigation_grade.json" --out @DIR@/sim --seed 1 --quiet

for seq in imupos19 short imupos19_ramped three_axis; do
  for observe in velocity velocity+attitude; do
    for model in full lower-triangular misalignment; do
      run_case "obs_${seq}_${observe}_${model}" observability "$SEQ/$seq.json" --observe "$observe" --model "$model" \
        --json @DIR@/obs.json
    done
  done
  run_case "obs_${seq}_terms_all" observability "$SEQ/$seq.json" --terms all --json @DIR@/obs.json
done
run_case obs_short_arm_known observability "$SEQ/short.json" --config "$IN/config_arm.json" --terms all \
  --json @DIR@/obs.json
run_case obs_short_config observability "$SEQ/short.json" --config "$IN/config_rw.json" --json @DIR@/obs.json

# ---- comparison ----
identical=0
different=0
for name in "${CASES[@]}"; do
  for f in $(cd "$OUT/old/$name" && find . -type f | sort); do
    f=${f#./}
    old_file="$OUT/old/$name/$f"
    new_file="$OUT/new/$name/$f"
    if [ ! -f "$new_file" ]; then
      echo "MISSING    $name/$f (only the old binary wrote it)"
      different=$((different + 1))
    elif cmp -s "$old_file" "$new_file"; then
      identical=$((identical + 1))
    else
      echo "DIFFERENT  $name/$f: $(python3 "$COMPARE" "$old_file" "$new_file")"
      different=$((different + 1))
    fi
  done
  for f in $(cd "$OUT/new/$name" && find . -type f | sort); do
    f=${f#./}
    [ -f "$OUT/old/$name/$f" ] || { echo "EXTRA      $name/$f (only the new binary wrote it)"; different=$((different + 1)); }
  done
done
echo "compare_outputs: ${#CASES[@]} runs, $identical files identical, $different different"
[ "$different" -eq 0 ]
