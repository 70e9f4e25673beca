#!/usr/bin/env bash
# CI step: a short libFuzzer run of every file reader and of the CSV number parser against
# std::from_chars (fuzz_decimal) (docs/trust.md "Fuzzing").
#
#   bash scripts/fuzz_smoke.sh [BUILD_DIR]     (default build-fuzz)
#   FUZZ_SECONDS=600 bash scripts/fuzz_smoke.sh    a longer campaign (seconds per reader)
#   FUZZ_TARGETS="imu_csv params_json" ...         only some readers
#
# Builds the fuzz targets with clang (-DSINSCAL_FUZZ=ON: -fsanitize=fuzzer,address,undefined), then
# runs each one for FUZZ_SECONDS (default 4: 7 readers and the number parser, 32 s in all) from the committed seeds in
# fuzz/corpus/<reader>/, with the dictionary of fuzz/dict/. New interesting inputs go to a scratch
# corpus in BUILD_DIR (never into the repository); a crash, a sanitizer report, a timeout or an
# out-of-memory stops the script with the input saved as BUILD_DIR/artifacts/<reader>-*: copy it
# to tests/fuzz_regressions/<reader>/ (tests/cli/test_trust_fuzz_regressions.cpp replays it) and fix.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR="${1:-build-fuzz}"
JOBS="${JOBS:-2}"
FUZZ_SECONDS="${FUZZ_SECONDS:-4}"
FUZZ_TARGETS="${FUZZ_TARGETS:-imu_csv reference_csv params_json sequence_json imu_spec_json run_manifest calibration_config decimal}"
CXX_FUZZ="${CXX_FUZZ:-clang++}"

cmake -S . -B "$BUILD_DIR" -DCMAKE_CXX_COMPILER="$CXX_FUZZ" -DCMAKE_BUILD_TYPE=Release \
  -DCMAKE_CXX_FLAGS_RELEASE="-O1 -g" -DSINSCAL_FUZZ=ON -DSINSCAL_BUILD_TESTS=OFF -DSINSCAL_BUILD_BENCH=OFF
# One target at a time would build the fuzz executables one after the other: with every reader
# requested, the aggregate target builds them in parallel.
targets=()
for reader in $FUZZ_TARGETS; do targets+=("fuzz_$reader"); done
if [ "${#targets[@]}" -eq 8 ]; then targets=(sinscal_fuzzers); fi
cmake --build "$BUILD_DIR" -j"$JOBS" --target "${targets[@]}"

mkdir -p "$BUILD_DIR/artifacts" "$BUILD_DIR/corpus"
export ASAN_OPTIONS="detect_leaks=1"
export UBSAN_OPTIONS="halt_on_error=1:print_stacktrace=1"
for reader in $FUZZ_TARGETS; do
  case "$reader" in
    imu_csv|reference_csv|decimal) dict=fuzz/dict/csv.dict ;;
    *) dict=fuzz/dict/json.dict ;;
  esac
  mkdir -p "$BUILD_DIR/corpus/$reader"
  echo "fuzz_smoke: $reader for ${FUZZ_SECONDS} s"
  # stdin from /dev/null: an input naming /dev/stdin as a file must not wait for a terminal.
  if ! "$BUILD_DIR/fuzz/fuzz_$reader" -max_total_time="$FUZZ_SECONDS" -max_len=8192 -timeout=10 \
      -rss_limit_mb=2048 -dict="$dict" -print_final_stats=1 \
      -artifact_prefix="$BUILD_DIR/artifacts/$reader-" \
      "$BUILD_DIR/corpus/$reader" "fuzz/corpus/$reader" </dev/null 2>"$BUILD_DIR/fuzz_$reader.log"; then
    tail -n 60 "$BUILD_DIR/fuzz_$reader.log"
    echo "fuzz_smoke: $reader FAILED; the input is in $BUILD_DIR/artifacts/ (add it to tests/fuzz_regressions/$reader/)" >&2
    exit 1
  fi
  grep -E "stat::number_of_executed_units|stat::new_units_added" "$BUILD_DIR/fuzz_$reader.log" | tr '\n' ' '
  echo
done
echo "fuzz_smoke: no crash in $FUZZ_TARGETS"
