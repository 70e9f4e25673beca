#!/usr/bin/env bash
# Issue 8's parser target as one command: sinscal's IMU CSV reader against a plain read(2) of the same
# file, each in a fresh process (bench/csv_read_once.cpp), interleaved ROUNDS times:
#   cold: the page cache dropped before every run (needs root: /proc/sys/vm/drop_caches), so the
#         read comes from the disk, as for a recording copied in from elsewhere;
#   warm: the file in the page cache, as right after `sinscal simulate`.
# Prints every run, then per case the median time and throughput and the ratio of the reader's
# throughput to the plain read's (1.0 = the parser runs at the speed of reading the file).
#
#   bash scripts/bench_csv_read.sh [FILE] [ROUNDS]   (default out/imupos19/imu.csv of the quick start, 5;
#                                                      BUILD_DIR=build)
set -euo pipefail
cd "$(dirname "$0")/.."
FILE="${1:-out/imupos19/imu.csv}"
ROUNDS="${2:-5}"
BUILD_DIR="${BUILD_DIR:-build}"
exe="$BUILD_DIR/bench/csv_read_once"
if [ ! -f "$FILE" ]; then
  echo "bench_csv_read: $FILE: no such file (run the quick start first, or pass an IMU CSV file)" >&2
  exit 1
fi
cmake --build "$BUILD_DIR" --target csv_read_once >/dev/null

can_drop=0
if [ -w /proc/sys/vm/drop_caches ]; then can_drop=1; fi
drop() { sync; echo 3 > /proc/sys/vm/drop_caches; }

results="$(mktemp "${TMPDIR:-/tmp}/sinscal_csv_read_XXXXXX")"
trap 'rm -f "$results"' EXIT
echo "bench_csv_read: $FILE, $ROUNDS rounds, $(nproc) CPUs, load average $(cut -d' ' -f1-3 /proc/loadavg)"
for round in $(seq "$ROUNDS"); do
  for cache in cold warm; do
    if [ "$cache" = cold ] && [ "$can_drop" = 0 ]; then continue; fi
    for mode in --raw "" "--threads 0"; do
      if [ "$cache" = cold ]; then drop; else cat "$FILE" > /dev/null; fi
      # shellcheck disable=SC2086
      line="$("$exe" "$FILE" $mode)"
      echo "$round $cache $line" | tee -a "$results"
    done
  done
done
if [ "$can_drop" = 0 ]; then echo "bench_csv_read: not root: the cold runs were skipped"; fi

python3 - "$results" <<'PYTHON'
import re, statistics, sys
runs = {}
for line in open(sys.argv[1]):
    m = re.match(r"(\d+) (\w+) (.+?) (\d+) bytes (\d+) rows ([\d.]+) ms ([\d.]+) MB/s", line)
    if m:
        runs.setdefault((m.group(2), m.group(3)), []).append((float(m.group(6)), float(m.group(7))))
print("\n| page cache | pass | median time | median throughput | range | ratio to the plain read |")
print("|---|---|---|---|---|---|")
for cache in ("cold", "warm"):
    raw = runs.get((cache, "raw-read"))
    if not raw:
        continue
    raw_rate = statistics.median(r for _, r in raw)
    for (c, mode), values in runs.items():
        if c != cache:
            continue
        rate = statistics.median(r for _, r in values)
        times = [t for t, _ in values]
        print(f"| {cache} | {mode} | {statistics.median(times):.1f} ms | {rate / 1000:.2f} GB/s | "
              f"{min(times):.1f}-{max(times):.1f} ms | {rate / raw_rate:.2f} |")
PYTHON
