#!/usr/bin/env bash
# The trust CI job (docs/trust.md): the whole test suite under AddressSanitizer +
# UndefinedBehaviorSanitizer (scripts/ci_sanitize.sh, [slow] tests and notebooks skipped), the threads
# of calibrate under ThreadSanitizer (scripts/ci_tsan.sh), then a short libFuzzer run of every file reader (scripts/fuzz_smoke.sh). Run it from a clean clone after
# `bash scripts/quickstart.sh` (which installs the packages; clang and its runtime come with
# clang / libclang-rt-dev). It prints the time of every step.
set -euo pipefail
cd "$(dirname "$0")/.."
step_start=$SECONDS
step() { echo "ci_trust: $1 took $((SECONDS - step_start)) s (total $SECONDS s)"; step_start=$SECONDS; }

SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
missing=()
for p in clang libclang-rt-dev; do
  dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || missing+=("$p")
done
if [ "${#missing[@]}" -gt 0 ]; then
  $SUDO apt-get update -q
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q "${missing[@]}"
fi

bash scripts/ci_sanitize.sh build-asan
step "sanitizer build and test suite"
bash scripts/ci_tsan.sh build-tsan
step "thread sanitizer build, read-ahead tests and calibrate runs"
bash scripts/fuzz_smoke.sh build-fuzz
step "fuzz smoke run"
