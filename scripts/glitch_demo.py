#!/usr/bin/env python3
"""Glitches in a recording: simulate a run, corrupt it, calibrate, compare with the truth
(docs/formats.md "Glitches"; the figures there come from this script).

    python3 scripts/glitch_demo.py SINSCAL [--sequence S.json] [--imu I.json] [--seed N]
                                   [--spikes K] [--rows K] [--config CAL.json] [--work DIR]

Corrupts K/2 gyro increments (0.003-0.02 rad), K/2 accelerometer increments (0.05-0.5 m/s), one
sample each, and K reference rows (rotated by 0.3-2 deg about a random axis), at random rows at
least 3 apart. Reports: exit status, glitches found and how many of the injected ones are named by
line, false positives, the largest |error| / sigma over the 24 SPEC parameters and chi2 / n.
Also calibrates the clean run (false positives on clean data). Exit 0 when the criteria hold:
every parameter within 4 sigma, chi2 / n <= 2.5, at least 10 of 12 (5/6 of the injected) named.
"""
import argparse
import json
import math
import os
import random
import subprocess
import sys
import tempfile

MAX_Z = 4.0            # every parameter within 4 sigma of the truth
MAX_CHI2_PER_N = 2.5   # mean of z^2 over the 24 parameters
MIN_NAMED_FRACTION = 10.0 / 12.0


def parameters(p):
    v = []
    for triad in ("gyro", "accelerometer"):
        v += list(p[triad]["bias"]) + list(p[triad]["scale_factor_error"])
        C = p[triad]["installation"]
        v += [C[i][j] for i in range(3) for j in range(3) if i != j]
    return v


def quat_mul(a, b):
    w1, x1, y1, z1 = a
    w2, x2, y2, z2 = b
    return [w1 * w2 - x1 * x2 - y1 * y2 - z1 * z2, w1 * x2 + x1 * w2 + y1 * z2 - z1 * y2,
            w1 * y2 - x1 * z2 + y1 * w2 + z1 * x2, w1 * z2 + x1 * y2 - y1 * x2 + z1 * w2]


def random_rows(rng, count, lo, hi, taken):
    rows = []
    while len(rows) < count:
        r = rng.randrange(lo, hi)
        if all(abs(r - t) >= 3 for t in taken + rows):
            rows.append(r)
    return rows


def corrupt(folder, rng, spikes, bad_rows):
    """Rewrites imu.csv and reference.csv in place; returns the injected (file, line) set."""
    injected = []
    with open(os.path.join(folder, "imu.csv")) as f:
        imu = f.read().splitlines()
    for k, line_index in enumerate(random_rows(rng, spikes, 2, len(imu) - 2, [])):
        values = [float(x) for x in imu[line_index].split(",")]
        gyro = k < spikes // 2
        column = 1 + rng.randrange(3) + (0 if gyro else 3)
        size = rng.uniform(0.003, 0.02) if gyro else rng.uniform(0.05, 0.5)
        values[column] += size * rng.choice((-1.0, 1.0))
        imu[line_index] = ",".join(repr(x) for x in values)
        injected.append(("imu.csv", line_index + 1))
    with open(os.path.join(folder, "imu.csv"), "w") as f:
        f.write("\n".join(imu) + "\n")
    with open(os.path.join(folder, "reference.csv")) as f:
        ref = f.read().splitlines()
    for line_index in random_rows(rng, bad_rows, 3, len(ref) - 2, []):
        values = [float(x) for x in ref[line_index].split(",")]
        axis = [rng.gauss(0, 1) for _ in range(3)]
        n = math.sqrt(sum(a * a for a in axis))
        angle = math.radians(rng.uniform(0.3, 2.0))
        dq = [math.cos(angle / 2)] + [a / n * math.sin(angle / 2) for a in axis]
        q = quat_mul(values[1:5], dq)
        ref[line_index] = ",".join(repr(x) for x in [values[0]] + q)
        injected.append(("reference.csv", line_index + 1))
    with open(os.path.join(folder, "reference.csv"), "w") as f:
        f.write("\n".join(ref) + "\n")
    return injected


def calibrate(sinscal, folder, config):
    out = os.path.join(folder, "result.json")
    extra = ["--config", config] if config else []
    run = subprocess.run([sinscal, "calibrate", os.path.join(folder, "run.json"), "--out", out, "--quiet"] + extra,
                         capture_output=True, text=True)
    result = json.load(open(out)) if run.returncode == 0 else None
    return run, result


def score(folder, result):
    truth = parameters(json.load(open(os.path.join(folder, "truth.json"))))
    estimate = parameters(result)
    sigma = parameters(result["sigma"])
    z = [(e - t) / s for e, t, s in zip(estimate, truth, sigma)]
    return max(abs(x) for x in z), sum(x * x for x in z) / len(z)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("sinscal")
    ap.add_argument("--sequence", default="data/sequences/imupos19.json")
    ap.add_argument("--imu", default="data/imus/navigation_grade.json")
    ap.add_argument("--seed", type=int, default=1)
    ap.add_argument("--spikes", type=int, default=6)
    ap.add_argument("--rows", type=int, default=6)
    ap.add_argument("--config", help="calibration config (e.g. data/configs/tactical_grade.json)")
    ap.add_argument("--work")
    a = ap.parse_args()
    work = a.work or tempfile.mkdtemp(prefix="sinscal_glitch_")
    ok = True
    for name, corrupted in (("clean", False), ("corrupted", True)):
        folder = os.path.join(work, name)
        subprocess.run([a.sinscal, "simulate", a.sequence, "--imu", a.imu, "--out", folder, "--seed", str(a.seed)],
                       check=True, capture_output=True)
        injected = corrupt(folder, random.Random(a.seed), a.spikes, a.rows) if corrupted else []
        run, result = calibrate(a.sinscal, folder, a.config)
        print(f"{name}: exit {run.returncode}")
        if result is None:
            print(run.stderr.strip()[:3000])
            ok = False
            continue
        found = {(g["file"], g["line"]) for g in result["glitches"]}
        named = len(found & set(injected))
        false_positives = len(found - set(injected))
        max_z, chi2_n = score(folder, result)
        print(f"  glitches reported {len(result['glitches'])}, injected {len(injected)} of which named {named}, "
              f"false positives {false_positives}")
        print(f"  largest |error|/sigma {max_z:.2f}, chi2/n {chi2_n:.2f}, passes {result['pass_count']}, "
              f"converged {result['converged']}")
        ok = ok and max_z <= MAX_Z and chi2_n <= MAX_CHI2_PER_N and false_positives == 0 and result["converged"]
        if corrupted:
            ok = ok and named >= MIN_NAMED_FRACTION * len(injected)
    print("criteria met" if ok else "criteria NOT met")
    return 0 if ok else 1


if __name__ == "__main__":
    sys.exit(main())
