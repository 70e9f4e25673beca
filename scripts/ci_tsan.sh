#!/usr/bin/env bash
# Trust step: the threads of calibrate under ThreadSanitizer (docs/trust.md "Sanitizers").
#
#   bash scripts/ci_tsan.sh [BUILD_DIR]          (default build-tsan; JOBS=2 by default)
#
# calibrate reads its data ahead on worker threads (runs/include/sinscal/runs/prefetching_source.hpp),
# parses both files on a worker while the passes read them (shared_recording.hpp)
# and keeps the first read in memory (memoized_source.hpp). Built with -fsanitize=thread (Debug, -O1):
# the read-ahead and memoized-source tests of tests_runs, then `sinscal calibrate` of a simulated
# short run (the glitch pre-scan and both passes, each with its read-ahead thread) and of a run with
# a malformed row (the error handed from the worker to the caller). A data race or a lock-order
# inversion is a report, and halt_on_error makes it exit status 66, which fails the script.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR="${1:-build-tsan}"
JOBS="${JOBS:-2}"

cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g -fsanitize=thread" \
  -DCMAKE_EXE_LINKER_FLAGS="-fsanitize=thread" -DSINSCAL_BUILD_BENCH=OFF -DSINSCAL_BUILD_TESTS=ON
cmake --build "$BUILD_DIR" -j"$JOBS" --target tests_runs sinscal

export TSAN_OPTIONS="halt_on_error=1:exitcode=66:second_deadlock_stack=1"
"$BUILD_DIR"/tests/runs/tests_runs "[prefetch],[memoized],[recording]"

work="$(mktemp -d)"
trap 'rm -rf "$work"' EXIT
sinscal="$BUILD_DIR/cli/sinscal"
"$sinscal" simulate data/sequences/short.json --imu data/imus/navigation_grade.json --out "$work/run" --seed 1 >/dev/null
"$sinscal" calibrate "$work/run/run.json" --out "$work/result.json" --quiet
# A malformed row past the first chunks: the worker meets it, the caller reports it (exit 1, no race).
cp -r "$work/run" "$work/bad"
sed -i '20000s/^\([^,]*\),[^,]*,/\1,oops,/' "$work/bad/imu.csv"
set +e
"$sinscal" calibrate "$work/bad/run.json" --out "$work/bad_result.json" --quiet 2>"$work/bad.err"
status=$?
set -e
if [ "$status" -ne 1 ] || ! grep -q "imu.csv" "$work/bad.err"; then
  echo "ci_tsan: the malformed run gave exit $status, expected 1 with the file named:" >&2
  cat "$work/bad.err" >&2
  exit 1
fi
echo "ci_tsan: no report (read-ahead and memoized-source tests, calibrate of a clean and a malformed run)"
