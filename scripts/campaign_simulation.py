#!/usr/bin/env python3
"""A simulated calibration campaign (docs/campaign.md): 11 runs of one IMU from -20 to 60 degC (four at
25 degC) and a held-out run at 33 degC. The truth of every docs/formats.md section 2 parameter is
    p(T) = c0 + c1 (T - 25) + c2 (T - 25)^2, plus a turn-on draw per run (biases and scale factors),
written as one IMU spec per run ({"value": p(T), "sigma": turn-on sigma}, the draw from the run's seed);
each run is simulated, given its temperature (run.json "temperature_c"), calibrated, and the 11 results
are fitted with `sinscal campaign`. Checked against the truth:
  - the linear and quadratic coefficients: mean z^2 <= 2 over all 48, none beyond 5.5 sigma;
  - the repeatability of the 12 biases and scale factors within a factor 2 of the turn-on sigma;
  - the held-out run's calibration against the model's prediction at 33 degC (prediction and turn-on
    covariance plus the run's own): mean z^2 <= 2.5 over the 24 parameters.

    python3 scripts/campaign_simulation.py --exe build/cli/sinscal --sequence data/sequences/short.json \
        --out out/campaign [--check] [--accel-dps2 60] [--seed 1]

Writes OUT/summary.json (the numbers above) and OUT/model.json; --check exits 1 when a criterion fails.
"""
import argparse
import json
import math
import os
import subprocess
import sys

import numpy as np

REPO_ROOT = os.path.dirname(os.path.dirname(os.path.abspath(__file__)))
TEMPERATURES_C = [-20.0, -10.0, 0.0, 10.0, 25.0, 25.0, 25.0, 25.0, 40.0, 50.0, 60.0]
HELD_OUT_C = 33.0
T0 = 25.0

DEG_PER_HOUR = math.pi / 180.0 / 3600.0
MICRO_G = 9.80665e-6
PPM = 1e-6
ARCSEC = math.pi / 180.0 / 3600.0

OFF_DIAGONAL = [(0, 1), (0, 2), (1, 0), (1, 2), (2, 0), (2, 1)]

# Criteria of the campaign (issue 31).
MAX_MEAN_Z2_COEFFICIENTS = 2.0   # linear and quadratic coefficients
MAX_ABS_Z_COEFFICIENTS = 5.5     # with 8 degrees of freedom the sigma's own uncertainty counts
REPEATABILITY_FACTOR = 2.0       # estimated / simulated turn-on sigma within [1/2, 2]
MAX_MEAN_Z2_HELD_OUT = 2.5


def truth_model():
    """(c0, c1, c2, turn-on sigma) per state name, SI. c0: the navigation-grade IMU of data/imus;
    c1, c2: temperature sensitivities that the campaign determines to several sigma; turn-on sigma on the
    biases and scale factors, 5-6 times the short run's calibration sigma (0.005 deg/h, 0.3 ppm, 0.34 ug,
    0.55 ppm), so that the repeatability, not the runs' own errors, dominates the scatter (installation is
    mechanical: no turn-on change)."""
    model = {}
    def add(name, c0, c1, c2, turn_on):
        model[name] = (c0, c1, c2, turn_on)
    g_c0 = [0.01, -0.012, 0.008]
    g_c1 = [0.002, -0.0015, 0.0018]      # deg/h/degC
    g_c2 = [8e-5, -6e-5, 7e-5]           # deg/h/degC^2
    for i in range(3):
        add(f"gyro.bias[{i}]", g_c0[i] * DEG_PER_HOUR, g_c1[i] * DEG_PER_HOUR, g_c2[i] * DEG_PER_HOUR,
            0.025 * DEG_PER_HOUR)
    gk_c0 = [20, -30, 15]
    gk_c1 = [0.3, -0.2, 0.25]            # ppm/degC
    gk_c2 = [0.005, -0.004, 0.006]       # ppm/degC^2
    for i in range(3):
        add(f"gyro.scale_factor_error[{i}]", gk_c0[i] * PPM, gk_c1[i] * PPM, gk_c2[i] * PPM, 1.5 * PPM)
    gC_c0 = {(0, 1): -12, (0, 2): 18, (1, 0): 15, (1, 2): -20, (2, 0): -10, (2, 1): 25}
    for n, (i, j) in enumerate(OFF_DIAGONAL):
        add(f"gyro.installation[{i}][{j}]", gC_c0[(i, j)] * ARCSEC, (0.3 - 0.1 * n) * ARCSEC,
            (0.008 - 0.003 * n) * ARCSEC, 0.0)
    a_c0 = [50, -40, 60]
    a_c1 = [0.5, -0.4, 0.6]              # ug/degC
    a_c2 = [0.01, 0.008, -0.009]         # ug/degC^2
    for i in range(3):
        add(f"accelerometer.bias[{i}]", a_c0[i] * MICRO_G, a_c1[i] * MICRO_G, a_c2[i] * MICRO_G, 2.0 * MICRO_G)
    ak_c0 = [40, -25, 30]
    ak_c1 = [0.4, -0.3, 0.35]            # ppm/degC
    ak_c2 = [0.01, -0.008, 0.009]        # ppm/degC^2
    for i in range(3):
        add(f"accelerometer.scale_factor_error[{i}]", ak_c0[i] * PPM, ak_c1[i] * PPM, ak_c2[i] * PPM, 3.0 * PPM)
    aC_c0 = {(0, 1): 20, (0, 2): -15, (1, 0): -18, (1, 2): 12, (2, 0): 22, (2, 1): -16}
    for n, (i, j) in enumerate(OFF_DIAGONAL):
        add(f"accelerometer.installation[{i}][{j}]", aC_c0[(i, j)] * ARCSEC, (-0.25 + 0.1 * n) * ARCSEC,
            (-0.006 + 0.002 * n) * ARCSEC, 0.0)
    return model


def value_at(entry, T):
    c0, c1, c2, _ = entry
    t = T - T0
    return c0 + c1 * t + c2 * t * t


def imu_spec(base, model, T):
    """The spec of one run: the base spec's noise, the parameters at T with their turn-on sigma."""
    spec = {k: v for k, v in base.items() if k not in ("gyro", "accelerometer", "description")}
    spec["description"] = f"campaign run at {T} degC (scripts/campaign_simulation.py)"
    for triad in ("gyro", "accelerometer"):
        t = {k: v for k, v in base[triad].items() if k not in ("bias", "scale_factor_error", "installation")}
        for term in ("bias", "scale_factor_error"):
            entries = [model[f"{triad}.{term}[{i}]"] for i in range(3)]
            t[term] = {"value": [value_at(e, T) for e in entries], "sigma": [e[3] for e in entries]}
        C = [[0.0] * 3 for _ in range(3)]
        for i, j in OFF_DIAGONAL:
            C[i][j] = value_at(model[f"{triad}.installation[{i}][{j}]"], T)
        t["installation"] = C
        spec[triad] = t
    return spec


def run(cmd):
    result = subprocess.run([str(c) for c in cmd], capture_output=True, text=True)
    if result.returncode != 0:
        sys.stderr.write(result.stdout + result.stderr)
        raise SystemExit(f"failed ({result.returncode}): {' '.join(str(c) for c in cmd)}")
    return result.stdout


def simulate_and_calibrate(exe, sequence, base, model, T, seed, folder):
    os.makedirs(folder, exist_ok=True)
    spec_path = os.path.join(folder, "imu_spec.json")
    with open(spec_path, "w") as f:
        json.dump(imu_spec(base, model, T), f, indent=1)
    data = os.path.join(folder, "data")
    run([exe, "simulate", sequence, "--imu", spec_path, "--out", data, "--seed", seed])
    manifest_path = os.path.join(data, "run.json")
    manifest = json.load(open(manifest_path))
    manifest["temperature_c"] = T
    with open(manifest_path, "w") as f:
        json.dump(manifest, f, indent=1)
    result = os.path.join(folder, "result.json")
    run([exe, "calibrate", manifest_path, "--out", result])
    return result, os.path.join(data, "truth.json")


def result_parameters(result, states):
    r = json.load(open(result))
    names = r["covariance"]["states"]
    index = [names.index(s) for s in states]
    P = np.array(r["covariance"]["matrix"])[np.ix_(index, index)]
    x = np.array([r["state_estimate"][s] for s in states])
    return x, P


def truth_parameters(truth_path, states):
    t = json.load(open(truth_path))
    values = []
    for s in states:
        triad, rest = s.split(".")
        term, idx = rest.split("[", 1)
        ij = [int(v) for v in idx.replace("]", "").split("[")]
        v = t[triad][term]
        for k in ij:
            v = v[k]
        values.append(v)
    return np.array(values)


def prediction(model_json, states, T):
    """Value, covariance of the model and of one new turn-on at T, from MODEL.json."""
    N = model_json["degree"]
    basis = np.array([(T - model_json["reference_temperature_c"]) ** k for k in range(N + 1)])
    names = model_json["coefficient_covariance"]["coefficients"]
    C = np.array(model_json["coefficient_covariance"]["matrix"])
    A = np.zeros((len(states), len(names)))
    value = np.zeros(len(states))
    r2 = np.zeros(len(states))
    for i, s in enumerate(states):
        p = model_json["parameters"][s]
        value[i] = basis @ np.array(p["coefficients"])
        r2[i] = p["repeatability"] ** 2
        for k in range(N + 1):
            A[i, names.index(f"{s}.c{k}")] = basis[k]
    cov = A @ C @ A.T
    return value, cov, cov + np.diag(r2)


def main():
    ap = argparse.ArgumentParser(description=__doc__.split("\n\n")[0])
    ap.add_argument("--exe", default=os.path.join(REPO_ROOT, "build", "cli", "sinscal"))
    ap.add_argument("--sequence", default=os.path.join(REPO_ROOT, "data", "sequences", "short.json"))
    ap.add_argument("--imu", default=os.path.join(REPO_ROOT, "data", "imus", "navigation_grade.json"),
                    help="base IMU spec (noise, reference noise); its errors are replaced")
    ap.add_argument("--accel-dps2", type=float, default=60.0,
                    help="angular acceleration given to every rotation without one (ramped turns; 0: as given)")
    ap.add_argument("--seed", type=int, default=1, help="seed of the first run (run j uses seed + j)")
    ap.add_argument("--out", required=True)
    ap.add_argument("--check", action="store_true", help="exit 1 when a criterion fails")
    args = ap.parse_args()

    os.makedirs(args.out, exist_ok=True)
    sequence = json.load(open(args.sequence))
    if args.accel_dps2 > 0:
        for step in sequence["steps"]:
            if "rotate" in step and "accel_dps2" not in step["rotate"]:
                step["rotate"]["accel_dps2"] = args.accel_dps2
    sequence_path = os.path.join(args.out, "sequence.json")
    with open(sequence_path, "w") as f:
        json.dump(sequence, f, indent=1)
    base = json.load(open(args.imu))
    model = truth_model()

    results = []
    for j, T in enumerate(TEMPERATURES_C):
        result, _ = simulate_and_calibrate(args.exe, sequence_path, base, model, T, args.seed + j,
                                           os.path.join(args.out, f"run{j:02d}"))
        results.append(result)
    held_out, held_out_truth = simulate_and_calibrate(args.exe, sequence_path, base, model, HELD_OUT_C,
                                                      args.seed + len(TEMPERATURES_C),
                                                      os.path.join(args.out, "held_out"))
    model_path = os.path.join(args.out, "model.json")
    report = run([args.exe, "campaign", *results, "--out", model_path])
    fitted = json.load(open(model_path))
    states = list(fitted["parameters"].keys())

    z_coefficients = {}
    for s in states:
        c_true = model[s][:3]
        p = fitted["parameters"][s]
        z_coefficients[s] = [(p["coefficients"][k] - c_true[k]) / p["sigma"][k] for k in range(3)]
    z12 = np.array([z_coefficients[s][k] for s in states for k in (1, 2)])
    z0 = np.array([z_coefficients[s][0] for s in states])

    repeatability_ratio = {}
    for s in states:
        turn_on = model[s][3]
        if turn_on > 0:
            repeatability_ratio[s] = fitted["parameters"][s]["repeatability"] / turn_on
    ratios = np.array(list(repeatability_ratio.values()))

    x, P = result_parameters(held_out, states)
    value, cov, turn_on_cov = prediction(fitted, states, HELD_OUT_C)
    z_held_out = (x - value) / np.sqrt(np.diag(turn_on_cov) + np.diag(P))
    truth = truth_parameters(held_out_truth, states)
    z_held_out_truth = (truth - value) / np.sqrt(np.diag(turn_on_cov))

    summary = {
        "sequence": args.sequence,
        "accel_dps2": args.accel_dps2,
        "temperatures_c": TEMPERATURES_C,
        "held_out_c": HELD_OUT_C,
        "coefficients_linear_quadratic": {"count": int(z12.size), "mean_z2": float(np.mean(z12 ** 2)),
                                          "max_abs_z": float(np.max(np.abs(z12)))},
        "coefficients_constant": {"count": int(z0.size), "mean_z2": float(np.mean(z0 ** 2)),
                                  "max_abs_z": float(np.max(np.abs(z0)))},
        "z_coefficients": z_coefficients,
        "repeatability_ratio": repeatability_ratio,
        "repeatability_ratio_range": [float(ratios.min()), float(ratios.max())],
        "held_out": {"mean_z2": float(np.mean(z_held_out ** 2)), "max_abs_z": float(np.max(np.abs(z_held_out))),
                     "truth_mean_z2": float(np.mean(z_held_out_truth ** 2)),
                     "z": dict(zip(states, z_held_out.tolist()))},
        "degree_check": fitted["degree_check"],
    }
    with open(os.path.join(args.out, "summary.json"), "w") as f:
        json.dump(summary, f, indent=1)

    checks = [
        ("linear and quadratic coefficients: mean z^2", summary["coefficients_linear_quadratic"]["mean_z2"],
         MAX_MEAN_Z2_COEFFICIENTS, summary["coefficients_linear_quadratic"]["mean_z2"] <= MAX_MEAN_Z2_COEFFICIENTS),
        ("linear and quadratic coefficients: largest |z|", summary["coefficients_linear_quadratic"]["max_abs_z"],
         MAX_ABS_Z_COEFFICIENTS, summary["coefficients_linear_quadratic"]["max_abs_z"] <= MAX_ABS_Z_COEFFICIENTS),
        ("repeatability / turn-on sigma: smallest", ratios.min(), 1.0 / REPEATABILITY_FACTOR,
         ratios.min() >= 1.0 / REPEATABILITY_FACTOR),
        ("repeatability / turn-on sigma: largest", ratios.max(), REPEATABILITY_FACTOR,
         ratios.max() <= REPEATABILITY_FACTOR),
        ("held-out run at 33 degC: mean z^2", summary["held_out"]["mean_z2"], MAX_MEAN_Z2_HELD_OUT,
         summary["held_out"]["mean_z2"] <= MAX_MEAN_Z2_HELD_OUT),
    ]
    print(report)
    print(f"constant coefficients: mean z^2 {summary['coefficients_constant']['mean_z2']:.3f}, "
          f"largest |z| {summary['coefficients_constant']['max_abs_z']:.2f}; held-out against its truth: "
          f"mean z^2 {summary['held_out']['truth_mean_z2']:.3f}")
    failed = False
    for name, value_, bound, ok in checks:
        print(f"{'ok  ' if ok else 'FAIL'} {name}: {value_:.3f} (bound {bound:g})")
        failed = failed or not ok
    if args.check and failed:
        return 1
    return 0


if __name__ == "__main__":
    sys.exit(main())
