#!/usr/bin/env python3
"""Monte Carlo consistency of `sinscal calibrate` without a reference attitude on PSINS's 19-position
demo (data/sequences/psins19.json, data/imus/psins_demo.json) with white noise added: simulate N
seeds, calibrate each with the terms the data hold, and compare the errors with the covariance in the
accelerometer frame (the rotation common to both triads, which no run without a reference
determines, removed as the printed table does: dC' = dC - [rho x] for both triads, rho making the
accelerometer's dC' lower triangular; first order, P' = T P T^T, the accelerometer's three upper
entries dropped).

    python3 scripts/monte_carlo_nees_no_reference.py SINSCAL N [--arw DEG_PER_SQRT_H] [--vrw UG_PER_SQRT_HZ]
        [--terms TERMS] [--sequence SEQUENCE.json --imu IMU_SPEC.json] [--config CAL.json] [--work DIR]

--sequence and --imu replace the demo (e.g. data/sequences/short.json with
data/imus/navigation_grade.json and --terms none); --arw and --vrw then replace the spec's noise only
when given.

Prints the mean NEES per degree of freedom with the 95 % band of a consistent filter
(chi2(N k) / (N k), normal approximation), the RMS error/sigma per parameter group, and how many runs
converged.
"""
import argparse
import json
import math
import os
import subprocess
import tempfile

import numpy as np

ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))


def truth_by_state(truth):
    values = {}
    for triad in ("gyro", "accelerometer"):
        for i in range(3):
            values[f"{triad}.bias[{i}]"] = truth[triad]["bias"][i]
            values[f"{triad}.scale_factor_error[{i}]"] = truth[triad]["scale_factor_error"][i]
            for j in range(3):
                if i != j:
                    values[f"{triad}.installation[{i}][{j}]"] = truth[triad]["installation"][i][j]
    extra = truth.get("real_data_terms", {})
    for c, column in enumerate(extra.get("accelerometer.lever_arm", [])):
        for i, x in enumerate(column):
            values[f"accelerometer.lever_arm[{c}][{i}]"] = x
    for i, x in enumerate(extra.get("accelerometer.quadratic_scale_factor", [])):
        values[f"accelerometer.quadratic_scale_factor[{i}]"] = x
    values["time_offset"] = extra.get("time_offset", 0.0)
    return values


def accelerometer_frame_map(names):
    """T over the parameter states: dC'(i,j) = dC(i,j) - [rho x](i,j), rho linear in the accelerometer's
    upper entries (filter/no_reference.hpp accelerometer_frame_rotation)."""
    index = {n: k for k, n in enumerate(names)}
    T = np.eye(len(names))
    # rho = (-dCa(1,2), dCa(0,2), -dCa(0,1)) as weights on those states.
    rho = [{"accelerometer.installation[1][2]": -1.0}, {"accelerometer.installation[0][2]": 1.0},
           {"accelerometer.installation[0][1]": -1.0}]
    # [rho x](i, j): (0,1) = -rho_z, (0,2) = rho_y, (1,0) = rho_z, (1,2) = -rho_x, (2,0) = -rho_y, (2,1) = rho_x.
    skew = {(0, 1): (2, -1.0), (0, 2): (1, 1.0), (1, 0): (2, 1.0), (1, 2): (0, -1.0), (2, 0): (1, -1.0), (2, 1): (0, 1.0)}
    for triad in ("gyro", "accelerometer"):
        for (i, j), (axis, sign) in skew.items():
            row = index.get(f"{triad}.installation[{i}][{j}]")
            if row is None:
                continue
            for name, weight in rho[axis].items():
                T[row, index[name]] -= sign * weight
    return T


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("sinscal")
    ap.add_argument("n", type=int)
    ap.add_argument("--arw", type=float, help="angle random walk [deg/sqrt(h)] (demo default 0.001)")
    ap.add_argument("--vrw", type=float, help="velocity random walk [ug/sqrt(Hz)] (demo default 5)")
    ap.add_argument("--sequence", default=os.path.join(ROOT, "data/sequences/psins19.json"))
    ap.add_argument("--imu", default=os.path.join(ROOT, "data/imus/psins_demo.json"))
    ap.add_argument("--terms", default="size-effect,quadratic-scale-factor,time-offset")
    ap.add_argument("--config", help="calibration config passed to calibrate")
    ap.add_argument("--work")
    args = ap.parse_args()
    work = args.work or tempfile.mkdtemp(prefix="sinscal_mc_noref_")
    os.makedirs(work, exist_ok=True)
    spec = json.load(open(args.imu))
    demo = os.path.basename(args.imu) == "psins_demo.json"
    if args.arw is None and demo:
        args.arw = 0.001
    if args.vrw is None and demo:
        args.vrw = 5.0
    if args.arw is not None:
        spec["gyro"]["angle_random_walk"] = f"{args.arw} deg/sqrt(h)"
    if args.vrw is not None:
        spec["accelerometer"]["velocity_random_walk"] = f"{args.vrw} ug/sqrt(Hz)"
    spec_path = os.path.join(work, "imu.json")
    json.dump(spec, open(spec_path, "w"))
    sequence = args.sequence
    nees, dof, converged, z = [], None, 0, {}
    for seed in range(1, args.n + 1):
        run = os.path.join(work, f"run{seed}")
        out = os.path.join(work, f"result{seed}.json")
        subprocess.run([args.sinscal, "simulate", sequence, "--imu", spec_path, "--out", run, "--seed", str(seed)],
                       check=True, stdout=subprocess.DEVNULL, stderr=subprocess.DEVNULL)
        manifest = json.load(open(os.path.join(run, "run.json")))
        manifest.pop("reference", None)
        manifest["reference_kind"] = "none"
        json.dump(manifest, open(os.path.join(run, "none.json"), "w"))
        config = ["--config", args.config] if args.config else []
        subprocess.run([args.sinscal, "calibrate", os.path.join(run, "none.json"), "--out", out, "--terms", args.terms,
                        "--quiet"] + config, check=True)
        r = json.load(open(out))
        converged += bool(r["converged"])
        truth = truth_by_state(json.load(open(os.path.join(run, "truth.json"))))
        states = r["covariance"]["states"]
        P = np.array(r["covariance"]["matrix"])
        idx = [k for k, s in enumerate(states) if not s.startswith(("attitude", "velocity"))]
        names = [states[k] for k in idx]
        e = np.array([r["state_estimate"][n] - truth[n] for n in names])
        T = accelerometer_frame_map(names)
        e_frame = T @ e
        P_frame = T @ P[np.ix_(idx, idx)] @ T.T
        keep = [k for k, n in enumerate(names)
                if n not in ("accelerometer.installation[0][1]", "accelerometer.installation[0][2]",
                             "accelerometer.installation[1][2]")]
        e_k = e_frame[keep]
        P_k = P_frame[np.ix_(keep, keep)]
        nees.append(float(e_k @ np.linalg.solve(P_k, e_k)))
        dof = len(keep)
        for k in keep:
            group = names[k].split("[")[0]
            z.setdefault(group, []).append(e_frame[k] / math.sqrt(P_frame[k, k]))
    n = args.n
    mean = sum(nees) / n
    half = 1.96 * math.sqrt(2.0 / (n * dof))
    print(f"{n} seeds of {os.path.basename(sequence)} with {os.path.basename(args.imu)}, ARW {args.arw} deg/sqrt(h), "
          f"VRW {args.vrw} ug/sqrt(Hz) (None: the spec's), terms {args.terms}: "
          f"{converged} converged")
    print(f"mean NEES {mean:.2f} of {dof} dof, per dof {mean / dof:.3f} (95 % band [{1 - half:.3f}, {1 + half:.3f}])")
    for group, values in z.items():
        rms = math.sqrt(sum(v * v for v in values) / len(values))
        largest = max(abs(v) for v in values)
        print(f"  RMS error/sigma {group:42s} {rms:.3f}  largest {largest:.2f}  ({len(values)} values)")
    outside = sum(1 for values in z.values() for v in values if abs(v) > 3.0)
    print(f"parameters beyond 3 sigma: {outside} of {sum(len(v) for v in z.values())}")


if __name__ == "__main__":
    main()
