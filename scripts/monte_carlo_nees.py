#!/usr/bin/env python3
"""Monte Carlo consistency of `sinscal calibrate` on a sequence: simulate N seeds, calibrate each,
and compare the errors with the filter's covariance (NEES over the SPEC parameter states, and the
RMS of error/sigma per parameter). Used for the figures in docs/calibration.md.

    python3 scripts/monte_carlo_nees.py SINSCAL SEQUENCE.json IMU_SPEC.json N [--accel-dps2 A] [--program]
        [--work DIR]

--accel-dps2 gives every rotation of the sequence that angular acceleration (ramped turns).
--program removes each run's reference file and names the sequence as its program instead
("reference_kind": "program", docs/reference_formats.md), with --program-sigma-deg S as its
"program_sigma_deg".
The 95 % bands are those of a correct filter: mean NEES ~ chi2(N k)/N, RMS z ~ sqrt(chi2(N)/N)
(normal approximations, N >= 30).
"""
import argparse
import json
import math
import os
import subprocess
import tempfile

import numpy as np


def parameter_vector(p):
    v = []
    for triad in ("gyro", "accelerometer"):
        v += list(p[triad]["bias"]) + list(p[triad]["scale_factor_error"])
        C = p[triad]["installation"]
        v += [C[i][j] for i in range(3) for j in range(3) if i != j]
    return np.array(v)


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("sinscal")
    ap.add_argument("sequence")
    ap.add_argument("imu")
    ap.add_argument("n", type=int)
    ap.add_argument("--accel-dps2", type=float)
    ap.add_argument("--program", action="store_true")
    ap.add_argument("--program-sigma-deg", type=float)
    ap.add_argument("--work")
    args = ap.parse_args()
    work = args.work or tempfile.mkdtemp(prefix="sinscal_mc_")
    seq = json.load(open(args.sequence))
    if args.accel_dps2:
        for step in seq["steps"]:
            if "rotate" in step:
                step["rotate"]["accel_dps2"] = args.accel_dps2
    seq_path = os.path.join(work, "sequence.json")
    json.dump(seq, open(seq_path, "w"))
    names, Z, nees = None, [], []
    for seed in range(1, args.n + 1):
        run = os.path.join(work, f"run{seed}")
        out = os.path.join(work, f"result{seed}.json")
        subprocess.run([args.sinscal, "simulate", seq_path, "--imu", args.imu, "--out", run, "--seed", str(seed),
                        "--quiet"], check=True)
        if args.program:
            manifest = json.load(open(os.path.join(run, "run.json")))
            del manifest["reference"]
            os.remove(os.path.join(run, "reference.csv"))
            manifest["reference_kind"] = "program"
            manifest["program"] = "program.json"
            if args.program_sigma_deg:
                manifest["program_sigma_deg"] = args.program_sigma_deg
            json.dump(seq, open(os.path.join(run, "program.json"), "w"))
            json.dump(manifest, open(os.path.join(run, "run.json"), "w"))
        subprocess.run([args.sinscal, "calibrate", os.path.join(run, "run.json"), "--out", out, "--quiet"],
                       check=True)
        r = json.load(open(out))
        truth = json.load(open(os.path.join(run, "truth.json")))
        states = r["covariance"]["states"]
        P = np.array(r["covariance"]["matrix"])
        idx = [i for i, s in enumerate(states) if not s.startswith(("attitude", "velocity"))]
        P_pp = P[np.ix_(idx, idx)]
        e = parameter_vector(r) - parameter_vector(truth)
        if len(e) != len(idx):  # reduced installation models: compare the estimated entries only
            raise SystemExit("monte_carlo_nees: only the full installation model is supported")
        names = [states[i] for i in idx]
        Z.append(e / np.sqrt(np.diag(P_pp)))
        nees.append(float(e @ np.linalg.solve(P_pp, e)))
    Z, nees = np.array(Z), np.array(nees)
    n, k = Z.shape
    half = 1.96 * math.sqrt(2 * k / n)
    print(f"{n} seeds, {k} parameters: mean NEES {nees.mean():.2f}, 95 % band [{k - half:.2f}, {k + half:.2f}]; "
          f"per dof {nees.mean() / k:.3f}, band [{1 - half / k:.3f}, {1 + half / k:.3f}]")
    rms = np.sqrt((Z ** 2).mean(axis=0))
    band = 1.96 * math.sqrt(2 / n) / 2
    print(f"RMS error/sigma per parameter, 95 % band of one parameter [{1 - band:.2f}, {1 + band:.2f}]; largest:")
    for name, value in sorted(zip(names, rms), key=lambda x: -x[1])[:5]:
        print(f"  {name}: {value:.2f}")
    beyond = int((np.abs(Z) > 3).sum())
    print(f"|error| > 3 sigma: {beyond} of {Z.size} (expected {Z.size * 0.0027:.1f}); largest {np.abs(Z).max():.2f} sigma")


if __name__ == "__main__":
    main()
