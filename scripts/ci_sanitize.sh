#!/usr/bin/env bash
# CI step: the whole test suite under AddressSanitizer + UndefinedBehaviorSanitizer (docs/trust.md).
#
#   bash scripts/ci_sanitize.sh [BUILD_DIR]          (default build-asan; JOBS=2 by default)
#
# Build: -DSINSCAL_SANITIZE=ON (ASan + UBSan, UB is fatal), benchmarks off, Debug with -O1 (Eigen's
# and the standard library's assertions stay on; -O1 keeps the run time of the suite within the CI
# budget where -O0 roughly triples it). Run: every test that is not tagged [slow]; the [slow] ones
# (long Monte Carlo and multi-hour runs that the Release suite covers) are listed by Catch itself,
# so the tag in the test source is the only place that decides. The notebooks (CTest label
# notebooks: Python plotting around sinscal commands the other tests already run) are skipped too,
# and so are the CTest tests labelled slow (the install consumer: a CMake project built against the
# instrumented static libraries without the sanitizer flags cannot link). The Python module is not
# built: an instrumented extension cannot load into an uninstrumented interpreter.
# A sanitizer report aborts the process (abort_on_error), so a command-line test sees a signal
# rather than an exit status 1 that could pass for "bad input".
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR="${1:-build-asan}"
JOBS="${JOBS:-2}"

cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Debug -DCMAKE_CXX_FLAGS_DEBUG="-O1 -g" \
  -DSINSCAL_SANITIZE=ON -DSINSCAL_BUILD_BENCH=OFF -DSINSCAL_BUILD_TESTS=ON -DSINSCAL_BUILD_PYTHON=OFF
cmake --build "$BUILD_DIR" -j"$JOBS"

export ASAN_OPTIONS="abort_on_error=1:detect_leaks=1:strict_string_checks=1:check_initialization_order=1:detect_stack_use_after_return=1"
export UBSAN_OPTIONS="abort_on_error=1:halt_on_error=1:print_stacktrace=1"

# The [slow] tests of every test executable, as a CTest exclusion regex ("<folder>: <name>").
exclude=""
for exe in "$BUILD_DIR"/tests/*/tests_*; do
  [ -x "$exe" ] || continue
  folder="$(basename "$exe")"
  folder="${folder#tests_}"
  while IFS= read -r name; do
    [ -n "$name" ] || continue
    escaped="$(printf '%s' "$name" | sed 's/[][\.*^$+?(){}|\\/]/\\&/g')"
    # CTest names are "<folder>:<name>" (catch_discover_tests drops the prefix's trailing space).
    exclude="${exclude:+$exclude|}^${folder}: ?${escaped}\$"
  done < <("$exe" --list-test-names-only "[slow]" | sed -e 's/^ *//' -e 's/ *$//')
done
if [ -n "$exclude" ]; then
  echo "ci_sanitize: skipping the [slow] tests: ${exclude//|/ }"
  ctest --test-dir "$BUILD_DIR" -j"$JOBS" --output-on-failure -LE "notebooks|slow" -E "$exclude"
else
  ctest --test-dir "$BUILD_DIR" -j"$JOBS" --output-on-failure -LE "notebooks|slow"
fi
