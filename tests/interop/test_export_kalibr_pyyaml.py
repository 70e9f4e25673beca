"""The Kalibr export read by Kalibr's own parser, PyYAML's yaml.safe_load, as Kalibr uses it.

    python3 test_export_kalibr_pyyaml.py SINSCAL_EXE

imu.yaml is Kalibr's IMU input (kalibr_common/ConfigReader.py, class ImuParameters): the checks
of its accessors are applied to what yaml.safe_load returns (rostopic a str, update_rate > 0, the
four noise terms > 0, and the arithmetic getAccelerometerStatistics / getGyroStatistics do on
them, which fails on a number PyYAML read as a string). results-imu.yaml is Kalibr's result
layout of the "scale-misalignment" model (IccSensors.py, IccScaledMisalignedImu): its matrices,
read by yaml.safe_load, are put into Kalibr's measurement equation
    a_meas = M_accel C_i_b f_b + b_a,  w_meas = M_gyro C_gyro_i C_i_b w_b + A C_gyro_i C_i_b a_b + b_g
and must reproduce the raw outputs of the SPEC sensor model (written here independently of
sinscal's code) for known parameters: x_meas = (I + diag(k)) (I + dC)^-1 x_b + bias, the gyros
sensing w_b + G f_b. Exit status 0 if every check passes, 1 otherwise.
"""
import json
import math
import os
import random
import subprocess
import sys
import tempfile

import numpy as np
import yaml

# Shortest round-trip decimals read by PyYAML (exact) through a few products of O(1) matrices with
# O(10) inputs: a few ulps of 10.
MEASUREMENT_ROUND_OFF = 1e-12
ARCSEC = math.pi / 180.0 / 3600.0
DEG_PER_HOUR = math.pi / 180.0 / 3600.0
MICRO_G = 9.80665e-6


def installation(rng, angle):
    """dC of docs/formats.md section 2: zero diagonal, six small angles."""
    d = np.zeros((3, 3))
    for i in range(3):
        for j in range(3):
            if i != j:
                d[i, j] = rng.gauss(0.0, angle)
    return d


def triad(rng, bias, scale, angle):
    return {"bias": [rng.gauss(0.0, bias) for _ in range(3)],
            "scale_factor_error": [rng.gauss(0.0, scale) for _ in range(3)],
            "installation": installation(rng, angle).tolist()}


def spec_measure(t, x_b):
    """docs/formats.md section 2: x_meas = (I + diag(k)) (I + dC)^-1 x_b + bias."""
    scale = np.eye(3) + np.diag(t["scale_factor_error"])
    return scale @ np.linalg.solve(np.eye(3) + np.array(t["installation"]), x_b) + np.array(t["bias"])


def check_imu_yaml(data, failures):
    """Kalibr ConfigReader.ImuParameters: getRosTopic, getUpdateRate, get*Statistics."""
    if not isinstance(data.get("rostopic"), str):
        failures.append("imu.yaml: rostopic has to be a string")
    try:
        rate = data["update_rate"]
        if not rate > 0.0:
            failures.append("imu.yaml: invalid update_rate")
        for sensor in ("accelerometer", "gyroscope"):
            density = data[sensor + "_noise_density"]
            walk = data[sensor + "_random_walk"]
            if not (density > 0.0 and walk > 0.0):
                failures.append("imu.yaml: invalid %s statistics" % sensor)
            density / math.sqrt(1.0 / rate)  # Kalibr's discrete noise; a str here raises TypeError
    except (KeyError, TypeError) as e:
        failures.append("imu.yaml: %s: %r" % (type(e).__name__, e))


def main():
    exe = sys.argv[1]
    rng = random.Random(20261224)
    failures = []
    for size in (1.0, 1000.0):  # navigation grade, and errors 1000 times larger (MEMS-like)
        g_sensitivity = installation(rng, 1e-5 * size) + np.diag([rng.gauss(0.0, 1e-5 * size) for _ in range(3)])
        params = {
            "gyro": triad(rng, 0.01 * DEG_PER_HOUR * size, 30e-6 * size, 20 * ARCSEC * size),
            "accelerometer": triad(rng, 50 * MICRO_G * size, 30e-6 * size, 20 * ARCSEC * size),
            "settings": {"imu_rate_hz": 200.0,
                         "noise": {"gyro_arw_rad_per_sqrt_s": [1.7e-4] * 3, "accel_vrw_mps_per_sqrt_s": [2.0e-3] * 3},
                         "bias_random_walk": {"gyro": [1.9e-5] * 3, "accelerometer": [3.0e-3] * 3}},
            "real_data_terms": {"gyro.g_sensitivity": g_sensitivity.tolist()},
        }
        with tempfile.TemporaryDirectory() as work:
            path = os.path.join(work, "params.json")
            with open(path, "w") as f:
                json.dump(params, f)
            out = os.path.join(work, "kalibr")
            run = subprocess.run([exe, "export", path, "--format", "kalibr", "--out", out],
                                 capture_output=True, text=True)
            if run.returncode != 0:
                failures.append("export failed (%d): %s" % (run.returncode, run.stderr))
                continue
            with open(os.path.join(out, "imu.yaml")) as f:
                check_imu_yaml(yaml.safe_load(f), failures)
            with open(os.path.join(out, "results-imu.yaml")) as f:
                imu0 = yaml.safe_load(f)["imu0"]
        C_i_b = np.array(imu0["T_i_b"], dtype=float)[:3, :3]
        M_accel = np.array(imu0["accelerometers"]["M"], dtype=float)
        M_gyro = np.array(imu0["gyroscopes"]["M"], dtype=float)
        A = np.array(imu0["gyroscopes"]["A"], dtype=float)
        C_gyro_i = np.array(imu0["gyroscopes"]["C_gyro_i"], dtype=float)
        b_a = np.array(imu0["sinscal_accelerometer_bias"], dtype=float)
        b_g = np.array(imu0["sinscal_gyroscope_bias"], dtype=float)
        if imu0["model"] != "scale-misalignment":
            failures.append("results-imu.yaml: model %r" % imu0["model"])
        if np.any(np.triu(M_accel, 1) != 0.0) or np.any(np.triu(M_gyro, 1) != 0.0):
            failures.append("results-imu.yaml: M not lower triangular")
        for _ in range(10):
            w_b = np.array([rng.gauss(0.0, 100.0 * math.pi / 180.0) for _ in range(3)])
            f_b = np.array([rng.gauss(0.0, 10.0) for _ in range(3)])
            a_meas = M_accel @ C_i_b @ f_b + b_a
            w_meas = M_gyro @ C_gyro_i @ C_i_b @ w_b + A @ C_gyro_i @ C_i_b @ f_b + b_g
            a_spec = spec_measure(params["accelerometer"], f_b)
            w_spec = spec_measure(params["gyro"], w_b + g_sensitivity @ f_b)
            if np.linalg.norm(a_meas - a_spec) > MEASUREMENT_ROUND_OFF * np.linalg.norm(f_b):
                failures.append("size x%g: a_meas off by %.3g" % (size, np.linalg.norm(a_meas - a_spec)))
            if np.linalg.norm(w_meas - w_spec) > MEASUREMENT_ROUND_OFF * np.linalg.norm(w_b):
                failures.append("size x%g: w_meas off by %.3g" % (size, np.linalg.norm(w_meas - w_spec)))
    for failure in failures:
        print("FAIL:", failure)
    print("%d failure(s)" % len(failures))
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
