#!/usr/bin/env bash
# Builds every benchmark of bench/ (Release, Google Benchmark), runs them all and writes
# docs/benchmarks.md: the figures, the machine they came from (CPU model, cores, load), and a memory
# check: the peak resident memory of `sinscal calibrate` on the short run (264 s) and on the 40-min
# imupos19 run (the samples of the first read are kept for the later passes, up to 256 MiB per file:
# the memory grows with the run up to that bound, docs/calibration.md "Passes").
#
#   bash scripts/run_benchmarks.sh [BUILD_DIR]      (default build-bench; JOBS=2, OUT=docs/benchmarks.md)
#
# It takes a few minutes (navigate 3 x 48 h alone is ~5 s per repetition). Figures from a shared
# machine vary with the other load on it; the file records the load average before and after.
# Everything in the existing file from the line
#   <!-- kept by scripts/run_benchmarks.sh: the sections below are measured by hand -->
# on (figures measured by hand, e.g. with scripts/bench_calibrate_compare.py) is kept after the generated part.
set -euo pipefail
cd "$(dirname "$0")/.."
BUILD_DIR="${1:-build-bench}"
JOBS="${JOBS:-2}"
OUT="${OUT:-docs/benchmarks.md}"

benches=()
for source in bench/bench_*.cpp; do benches+=("$(basename "$source" .cpp)"); done

# A new build dir gets no tests (faster); an existing one (e.g. the quick start's build) keeps its
# settings but for the benchmarks.
if [ -f "$BUILD_DIR/CMakeCache.txt" ]; then
  cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release -DSINSCAL_BUILD_BENCH=ON >/dev/null
else
  cmake -S . -B "$BUILD_DIR" -DCMAKE_BUILD_TYPE=Release -DSINSCAL_BUILD_BENCH=ON -DSINSCAL_BUILD_TESTS=OFF >/dev/null
fi
cmake --build "$BUILD_DIR" -j"$JOBS" --target sinscal "${benches[@]}"

work="$(mktemp -d "${TMPDIR:-/tmp}/sinscal_benchmarks_XXXXXX")"
trap 'rm -rf "$work"' EXIT
load_before="$(cut -d' ' -f1-3 /proc/loadavg)"
started="$(date -u '+%Y-%m-%d %H:%M UTC')"

for bench in "${benches[@]}"; do
  echo "run_benchmarks: $bench"
  "$BUILD_DIR/bench/$bench" --benchmark_out="$work/$bench.json" --benchmark_out_format=json \
    --benchmark_counters_tabular=true | tee "$work/$bench.txt"
done

# Memory: peak RSS of calibrate on a short and on the 40-min run (same IMU, same settings).
exe="$BUILD_DIR/cli/sinscal"
"$exe" simulate data/sequences/short.json --imu data/imus/navigation_grade.json --out "$work/short" --seed 1 --quiet
"$exe" simulate data/sequences/imupos19.json --imu data/imus/navigation_grade.json --out "$work/imupos19" --seed 1 --quiet
for run in short imupos19; do
  /usr/bin/time -v "$exe" calibrate "$work/$run/run.json" --out "$work/$run/result.json" --quiet \
    2> "$work/$run.time"
  echo "$run: $(grep -E 'Maximum resident' "$work/$run.time")"
done
load_after="$(cut -d' ' -f1-3 /proc/loadavg)"

python3 - "$work" "$OUT" "$started" "$load_before" "$load_after" "${benches[@]}" <<'PYTHON'
import json, os, re, subprocess, sys

work, out, started, load_before, load_after = sys.argv[1:6]
benches = sys.argv[6:]

def lscpu(field):
    for line in subprocess.run(["lscpu"], capture_output=True, text=True).stdout.splitlines():
        if line.split(":")[0].strip() == field:
            return line.split(":", 1)[1].strip()
    return "?"

def commit():
    try:
        return subprocess.run(["git", "rev-parse", "--short", "HEAD"], capture_output=True, text=True).stdout.strip()
    except OSError:
        return "?"

def fmt_time(value, unit):
    return f"{value:.4g} {unit}"

def fmt_rate(value, unit):
    for scale, prefix in ((1e9, "G"), (1e6, "M"), (1e3, "k")):
        if value >= scale:
            return f"{value / scale:.3g} {prefix}{unit}"
    return f"{value:.3g} {unit}"

lines = []
lines.append("# Benchmarks\n")
lines.append("Written by `scripts/run_benchmarks.sh` (Release build, Google Benchmark); rerun it to refresh.\n")
lines.append("## Machine\n")
lines.append(f"- CPU: {lscpu('Model name')}; {lscpu('CPU(s)')} logical CPUs "
             f"({lscpu('Core(s) per socket')} cores per socket, {lscpu('Thread(s) per core')} threads per core)")
with open("/proc/meminfo") as meminfo:
    total_kb = int(re.search(r"MemTotal:\s+(\d+)", meminfo.read()).group(1))
lines.append(f"- memory: {total_kb / 1048576:.1f} GiB; compiler: "
             + subprocess.run(["c++", "--version"], capture_output=True, text=True).stdout.splitlines()[0])
lines.append(f"- run: {started}, commit {commit()}; load average (1, 5, 15 min) {load_before} before, "
             f"{load_after} after")
lines.append("- The machine is shared: other engineers' builds and tests were running at the same time, so "
             "the figures are pessimistic and vary between runs (a load average above the number of CPUs means "
             "the benchmarks got only part of a core).\n")

for bench in benches:
    with open(os.path.join(work, bench + ".json")) as f:
        data = json.load(f)
    lines.append(f"## {bench}\n")
    lines.append("| benchmark | wall time | CPU time | iterations | throughput / counters |")
    lines.append("|---|---|---|---|---|")
    for b in data["benchmarks"]:
        if b.get("run_type") == "aggregate":
            continue
        unit = b.get("time_unit", "ns")
        extras = []
        if "bytes_per_second" in b:
            extras.append(fmt_rate(b["bytes_per_second"], "B/s"))
        if "items_per_second" in b:
            extras.append(fmt_rate(b["items_per_second"], "items/s"))
        skip = {"name", "run_name", "run_type", "repetitions", "repetition_index", "threads", "iterations",
                "real_time", "cpu_time", "time_unit", "bytes_per_second", "items_per_second", "family_index",
                "per_family_instance_index", "label", "aggregate_name", "aggregate_unit", "error_occurred",
                "error_message"}
        for key, value in b.items():
            if key not in skip and isinstance(value, (int, float)):
                extras.append(f"{key} = {value:.4g}")
        if b.get("label"):
            extras.append(b["label"])
        lines.append(f"| `{b['name']}` | {fmt_time(b['real_time'], unit)} | {fmt_time(b['cpu_time'], unit)} | "
                     f"{b['iterations']} | {'; '.join(extras)} |")
    lines.append("")

lines.append("## Memory of `sinscal calibrate` against the run length\n")
lines.append("Peak resident memory (`/usr/bin/time -v`, maximum resident set size) of `sinscal calibrate RUN --out "
             "RESULT --quiet` with the default settings, navigation-grade IMU, seed 1. The readers parse the CSV "
             "files in 1 MiB blocks; the samples of the first read are kept for the later reads, up to 256 MiB "
             "per file (a longer file is parsed again in every pass), so the memory grows with the run length "
             "up to that bound (about 104 bytes per IMU sample with its reference row).\n")
lines.append("| run | duration | IMU samples | imu.csv + reference.csv | peak RSS | wall time |")
lines.append("|---|---|---|---|---|---|")
rss = {}
count = {}
for run, duration in (("short", "264 s"), ("imupos19", "about 40 min")):
    folder = os.path.join(work, run)
    size = os.path.getsize(os.path.join(folder, "imu.csv")) + os.path.getsize(os.path.join(folder, "reference.csv"))
    with open(os.path.join(folder, "imu.csv")) as f:
        samples = sum(1 for _ in f) - 1
    count[run] = samples
    with open(os.path.join(work, run + ".time")) as f:
        text = f.read()
    rss[run] = int(re.search(r"Maximum resident set size \(kbytes\): (\d+)", text).group(1))
    wall = re.search(r"Elapsed \(wall clock\) time \(h:mm:ss or m:ss\): (\S+)", text).group(1)
    lines.append(f"| `{run}` | {duration} | {samples} | {size / 1e6:.1f} MB | {rss[run] / 1024:.1f} MiB | {wall} |")
lines.append("")
lines.append(f"The 40-min run holds {count['imupos19'] / count['short']:.1f}x the samples of the short one; its peak memory is "
             f"{rss['imupos19'] / rss['short']:.2f}x the short run's.\n")

# The hand-measured part of the existing file, from the marker line on, is kept.
KEEP_MARKER = "<!-- kept by scripts/run_benchmarks.sh: the sections below are measured by hand -->"
kept = ""
if os.path.exists(out):
    with open(out) as f:
        existing = f.read()
    if KEEP_MARKER in existing:
        kept = existing[existing.index(KEEP_MARKER):]
with open(out, "w") as f:
    f.write("\n".join(lines))
    if kept:
        f.write("\n" + kept)
print(f"run_benchmarks: wrote {out}")
PYTHON
