#!/usr/bin/env python3
"""Monte Carlo consistency of `sinscal calibrate` without a reference attitude on PSINS's 19-position
demo (data/sequences/psins19.json, data/imus/psins_demo.json) with white noise added: simulate N
seeds, calibrate each with the terms the data hold, and compare the errors with the covariance in the
accelerometer frame (the rotation common to both triads, which no run without a reference
determines, removed: both triads' compensation matrices M = (I + dC)(I + K)^-1 rotated by the R that
makes the accelerometer's R M_a lower triangular, and split again into dC and K, exactly; P' = T P T^T
with T that map's Jacobian at the estimate, the accelerometer's three upper entries dropped). The
first-order map dC' = dC - [rho x] misses that a rotation also moves the scale factors by about
|rho| |dC|: 1e-3 on hand sessions with 0.03 rad installation errors, ten times their sigma.

    python3 scripts/monte_carlo_nees_no_reference.py SINSCAL N [--arw DEG_PER_SQRT_H] [--vrw UG_PER_SQRT_HZ]
        [--terms TERMS] [--sequence SEQUENCE.json --imu IMU_SPEC.json] [--config CAL.json] [--work DIR]

--sequence and --imu replace the demo (e.g. data/sequences/short.json with
data/imus/navigation_grade.json and --terms none); --arw and --vrw then replace the spec's noise only
when given.

Prints the mean NEES per degree of freedom with the 95 % band of a consistent filter
(chi2(N k) / (N k), normal approximation), the RMS error/sigma per parameter group, and how many runs
converged. --max-nees-per-dof B: exit status 1 above B, --require-converged: exit status 1 if a run does
not converge, --check-groups: exit status 1 if a group's RMS error/sigma is above the upper edge of its
95 % band (over-confident; below the band, pessimistic, passes) (tests/cli/CMakeLists.txt runs all three).

Hand sessions (docs/verification.md): --sequence data/sequences/hand_session.json --imu
data/imus/tactical_grade.json --config data/configs/tactical_grade.json --terms none (or mems_grade).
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


def rms_band(k):
    """The 95 % band of the RMS of k standard normal values: sqrt(chi2(k) / k) at 2.5 % and 97.5 %, by the
    Wilson-Hilferty cube-root approximation (Wilson & Hilferty 1931; within 0.2 % of the exact quantile
    for k >= 20)."""
    z = 1.959963984540054
    h = 2.0 / (9.0 * k)
    return tuple(math.sqrt((1.0 - h + s * z * math.sqrt(h)) ** 3) for s in (-1.0, 1.0))


TRIADS = ("gyro", "accelerometer")
OFF_DIAGONAL = [(i, j) for i in range(3) for j in range(3) if i != j]
UPPER = [(0, 1), (0, 2), (1, 2)]


def triad_state_names(triad):
    return ([f"{triad}.bias[{i}]" for i in range(3)] + [f"{triad}.scale_factor_error[{i}]" for i in range(3)] +
            [f"{triad}.installation[{i}][{j}]" for i, j in OFF_DIAGONAL])


def compensation_matrix(values, triad):
    """M = (I + dC)(I + K)^-1: x_b = M (x_meas - bias) (docs/formats.md section 2)."""
    dC = np.zeros((3, 3))
    for i, j in OFF_DIAGONAL:
        dC[i, j] = values[f"{triad}.installation[{i}][{j}]"]
    k = np.array([values[f"{triad}.scale_factor_error[{i}]"] for i in range(3)])
    return (np.eye(3) + dC) @ np.diag(1.0 / (1.0 + k))


def ql_rotation(M):
    """Q of M = Q L (Q a rotation, L lower triangular with a positive diagonal): QR of the reversed matrix."""
    J = np.eye(3)[::-1]
    Q, U = np.linalg.qr(J @ M @ J)
    S = np.diag(np.sign(np.diag(U)))
    return J @ (Q @ S) @ J


def accelerometer_frame(values):
    """Both triads' parameters in the accelerometer frame, exactly: the body frame rotated by R = Q^T so
    that the accelerometer's R M_a is lower triangular (its installation's upper entries zero), and the
    gyro's R M_g split again into (I + dC)(I + K)^-1 (zero diagonal of dC). A rotation of the body frame is
    not a pure change of the additive installation entries: at second order it moves the scale factors
    (by about |rotation| |dC|, 1e-3 for hand sessions' 0.03 rad), which the first-order map missed."""
    out = dict(values)
    Ma = compensation_matrix(values, "accelerometer")
    R = ql_rotation(Ma).T
    for triad in TRIADS:
        M = R @ compensation_matrix(values, triad)
        k = 1.0 / np.diag(M) - 1.0
        dC = M @ np.diag(1.0 + k) - np.eye(3)
        for i in range(3):
            out[f"{triad}.scale_factor_error[{i}]"] = float(k[i])
        for i, j in OFF_DIAGONAL:
            out[f"{triad}.installation[{i}][{j}]"] = float(dC[i, j])
    return out


def accelerometer_frame_jacobian(values, names):
    """d accelerometer_frame / d states at values (central differences; the map is smooth near identity)."""
    step = 1e-7
    T = np.eye(len(names))
    triad_names = [n for n in names if n.startswith(TRIADS)]
    index = {n: k for k, n in enumerate(names)}
    for n in triad_names:
        if ".bias[" in n:
            continue
        hi, lo = dict(values), dict(values)
        hi[n] += step
        lo[n] -= step
        f_hi, f_lo = accelerometer_frame(hi), accelerometer_frame(lo)
        for m in triad_names:
            T[index[m], index[n]] = (f_hi[m] - f_lo[m]) / (2.0 * step)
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
    ap.add_argument("--max-nees-per-dof", type=float,
                    help="exit 1 if the mean NEES per dof exceeds this or a run does not finish (the CTest check)")
    ap.add_argument("--require-converged", action="store_true",
                    help="exit 1 if a run does not converge (the CTest check)")
    ap.add_argument("--check-groups", action="store_true",
                    help="exit 1 if a group's RMS error/sigma is above its 95 %% band (the CTest check)")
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
        estimate = {n: r["state_estimate"][n] for n in names}
        estimate_frame, truth_frame = accelerometer_frame(estimate), accelerometer_frame(truth)
        e_frame = np.array([estimate_frame[n] - truth_frame[n] for n in names])
        T = accelerometer_frame_jacobian(estimate, names)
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
    over = []
    for group, values in z.items():
        rms = math.sqrt(sum(v * v for v in values) / len(values))
        largest = max(abs(v) for v in values)
        lo, hi = rms_band(len(values))
        if rms > hi:
            over.append(f"{group} {rms:.3f} above {hi:.3f}")
        print(f"  RMS error/sigma {group:42s} {rms:.3f}  largest {largest:.2f}  ({len(values)} values, "
              f"95 % band [{lo:.3f}, {hi:.3f}])")
    outside = sum(1 for values in z.values() for v in values if abs(v) > 3.0)
    count = sum(len(v) for v in z.values())
    # Poisson with the normal tail's 0.27 % per value: the chance of at least this many beyond 3 sigma.
    expected = count * math.erfc(3.0 / math.sqrt(2.0))
    at_least = 1.0 - sum(math.exp(-expected) * expected ** i / math.factorial(i) for i in range(outside))
    print(f"parameters beyond 3 sigma: {outside} of {count} (expected {expected:.2f}; P(at least {outside}) "
          f"{at_least:.2f})")
    if args.max_nees_per_dof is not None and not mean / dof <= args.max_nees_per_dof:
        raise SystemExit(f"monte_carlo_nees_no_reference: NEES per dof {mean / dof:.3f} above {args.max_nees_per_dof}")
    if args.check_groups and over:
        raise SystemExit("monte_carlo_nees_no_reference: RMS error/sigma above its 95 % band: " + "; ".join(over))
    if args.require_converged and converged < n:
        raise SystemExit(f"monte_carlo_nees_no_reference: {n - converged} of {n} runs did not converge")


if __name__ == "__main__":
    main()
