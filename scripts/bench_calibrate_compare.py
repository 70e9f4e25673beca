#!/usr/bin/env python3
"""Times `sinscal calibrate` of the 40-min quick-start run end to end for two binaries.

    python3 scripts/bench_calibrate_compare.py OLD_BIN NEW_BIN [--repeats N] [--work DIR]

The input (data/sequences/imupos19.json with data/imus/navigation_grade.json, seed 1: the quick
start's run, 244,200 samples at 100 Hz) is simulated once with OLD_BIN. Both binaries then run
`calibrate RUN --out RESULT --quiet` alternately (old, new, old, new, ...), so that a changing
load on a shared machine affects both alike. Printed: the median and the minimum of the wall time
and of the CPU time (user + system of the child) of each binary, and new/old ratios of the
medians. With --callgrind, each binary also runs once under `valgrind --tool=callgrind
--separate-threads=yes` (instruction counts are repeatable on a shared machine): printed are the
instructions of all threads and of the main thread (the critical path when the readers' threads
have a core of their own), and the new/old ratios. Exit status 0, 1 if a run fails, 2 on bad usage.
"""
import argparse
import glob
import os
import resource
import statistics
import subprocess
import sys
import tempfile
import time

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
RUN_SECONDS = 2442.0  # the quick-start run's length (244,200 samples at 100 Hz)


def run_timed(command):
    before = resource.getrusage(resource.RUSAGE_CHILDREN)
    start = time.perf_counter()
    completed = subprocess.run(command, stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
    wall = time.perf_counter() - start
    after = resource.getrusage(resource.RUSAGE_CHILDREN)
    if completed.returncode != 0:
        sys.stderr.write(completed.stderr.decode(errors="replace"))
        sys.exit(f"bench_calibrate_compare: {' '.join(command)} failed (exit {completed.returncode})")
    cpu = (after.ru_utime - before.ru_utime) + (after.ru_stime - before.ru_stime)
    return wall, cpu


def callgrind_instructions(command):
    """(all threads, main thread) instructions of one run under callgrind."""
    with tempfile.TemporaryDirectory() as folder:
        out = os.path.join(folder, "callgrind.out")
        completed = subprocess.run(["valgrind", "--tool=callgrind", "--separate-threads=yes",
                                    f"--callgrind-out-file={out}"] + command,
                                   stdout=subprocess.DEVNULL, stderr=subprocess.PIPE)
        if completed.returncode != 0:
            sys.stderr.write(completed.stderr.decode(errors="replace"))
            sys.exit(f"bench_calibrate_compare: callgrind of {' '.join(command)} failed")
        per_thread = {}
        for path in glob.glob(out + "*"):
            with open(path) as f:
                for line in f:
                    if line.startswith("totals:"):
                        per_thread[path] = int(line.split()[1])
        main_thread = per_thread.get(out + "-01", per_thread.get(out, 0))
        return sum(per_thread.values()), main_thread


def main():
    parser = argparse.ArgumentParser(description=__doc__.splitlines()[0])
    parser.add_argument("old_bin")
    parser.add_argument("new_bin")
    parser.add_argument("--repeats", type=int, default=15)
    parser.add_argument("--work", default="/tmp/sinscal_bench_calibrate")
    parser.add_argument("--callgrind", action="store_true", help="also count instructions (valgrind)")
    args = parser.parse_args()
    if args.repeats < 1:
        parser.error("--repeats must be at least 1")
    binaries = {"old": os.path.realpath(args.old_bin), "new": os.path.realpath(args.new_bin)}
    for name, path in binaries.items():
        if not os.access(path, os.X_OK):
            parser.error(f"{name} binary {path} is not executable")

    run_dir = os.path.join(args.work, "quick")
    if not os.path.exists(os.path.join(run_dir, "run.json")):
        os.makedirs(args.work, exist_ok=True)
        subprocess.run([binaries["old"], "simulate", os.path.join(ROOT, "data/sequences/imupos19.json"),
                        "--imu", os.path.join(ROOT, "data/imus/navigation_grade.json"), "--out", run_dir,
                        "--seed", "1", "--quiet"], check=True)

    times = {name: {"wall": [], "cpu": []} for name in binaries}
    for name in binaries:  # one untimed run each: the input file in the page cache
        run_timed([binaries[name], "calibrate", os.path.join(run_dir, "run.json"), "--out",
                   os.path.join(args.work, f"result_{name}.json"), "--quiet"])
    for _ in range(args.repeats):
        for name, path in binaries.items():
            wall, cpu = run_timed([path, "calibrate", os.path.join(run_dir, "run.json"), "--out",
                                   os.path.join(args.work, f"result_{name}.json"), "--quiet"])
            times[name]["wall"].append(wall)
            times[name]["cpu"].append(cpu)

    loadavg = open("/proc/loadavg").read().split()[:3]
    print(f"calibrate of the quick-start run ({RUN_SECONDS:.0f} s of data), {args.repeats} interleaved "
          f"repeats, load average {' '.join(loadavg)}")
    print(f"{'binary':8}{'wall median':>13}{'wall min':>10}{'cpu median':>12}{'cpu min':>9}{'x real time':>13}")
    medians = {}
    for name, t in times.items():
        medians[name] = (statistics.median(t["wall"]), statistics.median(t["cpu"]))
        print(f"{name:8}{medians[name][0]:12.3f}s{min(t['wall']):9.3f}s{medians[name][1]:11.3f}s"
              f"{min(t['cpu']):8.3f}s{RUN_SECONDS / medians[name][0]:13.0f}")
    print(f"new/old: wall {medians['new'][0] / medians['old'][0]:.3f}, cpu {medians['new'][1] / medians['old'][1]:.3f}")
    if args.callgrind:
        counts = {name: callgrind_instructions([path, "calibrate", os.path.join(run_dir, "run.json"), "--out",
                                                os.path.join(args.work, f"result_{name}.json"), "--quiet"])
                  for name, path in binaries.items()}
        for name, (total, main_thread) in counts.items():
            print(f"{name:8}instructions {total:.4g} (all threads), {main_thread:.4g} (main thread)")
        print(f"new/old: instructions {counts['new'][0] / counts['old'][0]:.3f} (all threads), "
              f"{counts['new'][1] / counts['old'][1]:.3f} (main thread)")
    return 0


if __name__ == "__main__":
    sys.exit(main())
