#!/usr/bin/env python3
"""Independent reference calibrations of hand-held MEMS sessions, and the scoring of any calibration on them
(docs/reference_formats.md, "MEMS hand sessions").

Two published methods, written here from their papers (the tools' sources were read for understanding only):

- imu_tk's multi-position method (Tedaldi, Pretto, Menegatti, ICRA 2014): rests found by the variance of the
  accelerometer over a window against the level of the first T_init seconds (several multiples tried, the one
  with the smallest accelerometer cost kept); accelerometer  a = T_a K_a (raw - b_a), T_a upper triangular with
  a unit diagonal (3 angles), fitted so that |a| = g at every static sample (paper eq. 10); gyro bias the mean of
  the initial rest, gyro  w = T_g K_g (raw - b_g) (6 angles, 3 scales) fitted so that the rotation integrated
  between two rests takes the gravity direction of the first rest onto that of the next (paper eq. 17-18).
- the Ferraris method as imucal implements it (Ferraris et al. 1995): accelerometer from the means of the six
  faces (bias the half-sum, scale and rotation from the half-differences over 2 g); gyro bias the mean of the six
  faces, its g-sensitivity from their half-differences, scale and rotation from the three integrated full turns.

Scores of a calibration on a session (the same rests for every method, found on the raw accelerometer):
  (a) RMS over the static positions of |mean a| - g,
  (b) RMS over the motions between consecutive rests of the angle between the gravity direction measured at the
      rest after the motion and the one predicted from the rest before it by the integrated gyros.

    python3 scripts/hand_session_reference.py imutk --acc xsens_acc.mat --gyro xsens_gyro.mat [--split 278]
    python3 scripts/hand_session_reference.py ferraris --csv example_ferraris_session.csv \
        --sections example_ferraris_session_list.json
    python3 scripts/hand_session_reference.py score-imutk --acc ... --gyro ... --imu RUN/imu.csv \
        --result RESULT.json [--split 278]
    python3 scripts/hand_session_reference.py score-ferraris --csv ... --sections ... --imu RUN/imu.csv \
        --result RESULT.json

The data files are the decompressed ones of ../shared/data/real (xz -dc into /tmp). --json FILE writes the
numbers. score-* read the run sinscal calibrated (its imu.csv: increments over each row's own interval, so
the nominal scale factor and zero are whatever the import applied) and sinscal's RESULT.json (the sensor
model of docs/formats.md section 2).
"""
import argparse
import json
import math
import sys

import numpy as np
from scipy.optimize import least_squares

IMUTK_GRAVITY = 9.81744  # imu_tk's demo (its README)
FERRARIS_GRAVITY = 9.81  # imucal's default
IMUTK_INIT_REST_S = 50.0  # imu_tk's demo: T_init
IMUTK_WINDOW = 101  # imu_tk's default window of the variance (samples)
IMUTK_MIN_REST_SAMPLES = 100  # imu_tk's default shortest static interval (samples)
IMUTK_GYRO_NOMINAL = 1.0 / 6258.0  # rad/s per count, imu_tk's demo start
COUNT_ZERO = 32768.0
FERRARIS_REST_MULTIPLE = 4.0  # rests of the Ferraris session: 4 x the quietest face's variance norm


# ---------------------------------------------------------------- rotations
def skew(v):
    return np.array([[0.0, -v[2], v[1]], [v[2], 0.0, -v[0]], [-v[1], v[0], 0.0]])


def rotation_from_vector(phi):
    """Rodrigues' formula (Titterton & Weston 2004, eq. 11.25)."""
    angle = np.linalg.norm(phi)
    if angle < 1e-12:
        return np.eye(3) + skew(phi)
    k = skew(phi / angle)
    return np.eye(3) + math.sin(angle) * k + (1.0 - math.cos(angle)) * (k @ k)


def integrate_rotation(omega, dt):
    """C_b0_bN of rates omega[k] held over their own intervals dt[k] (rotation-vector steps)."""
    c = np.eye(3)
    for w, h in zip(omega, dt):
        c = c @ rotation_from_vector(w * h)
    return c


def angle_between(u, v):
    return math.atan2(np.linalg.norm(np.cross(u, v)), float(np.dot(u, v)))


# ---------------------------------------------------------------- rest detection
def window_variance_norm(acc, window):
    """Norm of the per-axis variance over a centred window (Tedaldi et al. 2014, sec. IV-A)."""
    half = window // 2
    n = len(acc)
    c1 = np.vstack([np.zeros(3), np.cumsum(acc, axis=0)])
    c2 = np.vstack([np.zeros(3), np.cumsum(acc * acc, axis=0)])
    lo = np.clip(np.arange(n) - half, 0, n)
    hi = np.clip(np.arange(n) + half + 1, 0, n)
    count = (hi - lo)[:, None]
    mean = (c1[hi] - c1[lo]) / count
    var = (c2[hi] - c2[lo]) / count - mean * mean
    return np.linalg.norm(np.maximum(var, 0.0), axis=1)


def static_intervals(acc, threshold, window, min_samples):
    """Index ranges [start, end) whose window variance stays below threshold, at least min_samples long."""
    still = window_variance_norm(acc, window) < threshold
    intervals = []
    k = 0
    n = len(still)
    while k < n:
        if not still[k]:
            k += 1
            continue
        start = k
        while k < n and still[k]:
            k += 1
        if k - start >= min_samples:
            intervals.append((start, k))
    return intervals


# ---------------------------------------------------------------- triad models
def upper_unit(angles):
    """imu_tk's accelerometer misalignment: unit diagonal, three entries above it."""
    return np.array([[1.0, -angles[0], angles[1]], [0.0, 1.0, -angles[2]], [0.0, 0.0, 1.0]])


def full_unit(angles):
    """imu_tk's gyro misalignment: unit diagonal, six off-diagonal entries."""
    return np.array([[1.0, -angles[0], angles[1]], [angles[2], 1.0, -angles[3]], [-angles[4], angles[5], 1.0]])


class LinearTriad:
    """x = M (raw - b): every reference method's calibration is of this form."""

    def __init__(self, matrix, bias):
        self.matrix = np.asarray(matrix, dtype=float)
        self.bias = np.asarray(bias, dtype=float)

    def apply(self, raw):
        return (np.asarray(raw) - self.bias) @ self.matrix.T


class FerrarisGyro:
    """imucal's gyro: w = (K_g R_g)^-1 (raw - K_ga a - b_g), a the calibrated specific force."""

    def __init__(self, matrix, bias, k_ga):
        self.matrix, self.bias, self.k_ga = matrix, bias, k_ga

    def apply(self, raw, acc_cal):
        return (np.asarray(raw) - acc_cal @ self.k_ga.T - self.bias) @ self.matrix.T


# ---------------------------------------------------------------- scoring
def score(t, acc_cal, gyro_cal, rests, gravity):
    """(a) RMS over the rests of |mean a| - g; (b) RMS over consecutive rests of the gravity-direction angle.

    gyro_cal[k] is the rate over (t[k-1], t[k]] (the sample's own interval)."""
    dt = np.diff(t, prepend=t[0] - (t[1] - t[0]))
    means = [acc_cal[s:e].mean(axis=0) for s, e in rests]
    norm_errors = np.array([np.linalg.norm(m) - gravity for m in means])
    angles = []
    for (s0, e0), (s1, e1), m0, m1 in zip(rests[:-1], rests[1:], means[:-1], means[1:]):
        c_b0_b1 = integrate_rotation(gyro_cal[e0:s1 + 1], dt[e0:s1 + 1])
        predicted = c_b0_b1.T @ (m0 / np.linalg.norm(m0))
        angles.append(angle_between(predicted, m1 / np.linalg.norm(m1)))
    angles = np.array(angles)
    return {
        "rests": len(rests),
        "motions": len(angles),
        "a_rms_norm_error_mps2": float(np.sqrt(np.mean(norm_errors ** 2))),
        "a_rms_norm_error_mg": float(np.sqrt(np.mean(norm_errors ** 2)) / 9.80665e-3),
        "b_rms_gravity_angle_deg": float(np.degrees(np.sqrt(np.mean(angles ** 2)))) if len(angles) else None,
    }


# ---------------------------------------------------------------- imu_tk's method
def fit_imutk_accelerometer(static_samples, gravity, start):
    """min sum (g^2 - |T K (raw - b)|^2)^2 over the static samples (Tedaldi et al. eq. 10)."""

    def residual(p):
        a = (static_samples - p[6:9]) @ (upper_unit(p[0:3]) @ np.diag(p[3:6])).T
        return gravity ** 2 - np.sum(a * a, axis=1)

    x0 = np.concatenate([np.zeros(3), start[0], start[1]])
    sol = least_squares(residual, x0, method="lm", x_scale="jac")
    return sol.x, float(np.mean(sol.fun ** 2))


def fit_imutk_gyro(t, gyro_raw, acc_cal, rests, bias, nominal):
    """Gyro T K fitted on the gravity directions of consecutive rests (Tedaldi et al. eq. 17-18)."""
    dt = np.diff(t, prepend=t[0] - (t[1] - t[0]))
    dirs = [acc_cal[s:e].mean(axis=0) for s, e in rests]
    dirs = [d / np.linalg.norm(d) for d in dirs]
    motions = [(rests[i][1], rests[i + 1][0] + 1) for i in range(len(rests) - 1)]

    def residual(p):
        m = full_unit(p[0:6]) @ np.diag(p[6:9])
        out = []
        for (s, e), u0, u1 in zip(motions, dirs[:-1], dirs[1:]):
            w = (gyro_raw[s:e] - bias) @ m.T
            c = integrate_rotation(w, dt[s:e])
            out.append(c.T @ u0 - u1)
        return np.concatenate(out)

    x0 = np.concatenate([np.zeros(6), np.full(3, nominal)])
    sol = least_squares(residual, x0, method="lm", x_scale="jac")
    return sol.x


def load_imutk(acc_file, gyro_file):
    acc = np.loadtxt(acc_file)
    gyro = np.loadtxt(gyro_file)
    if acc.shape != gyro.shape or not np.array_equal(acc[:, 0], gyro[:, 0]):
        sys.exit("imu_tk files: the accelerometer and gyro time stamps differ")
    return acc[:, 0], acc[:, 1:4], gyro[:, 1:4]


def imutk_rests(t, acc_raw, multiplier):
    init = t < t[0] + IMUTK_INIT_REST_S
    # imu_tk: the threshold is a multiple of the variance norm of the whole initial rest
    base = np.linalg.norm(np.var(acc_raw[init], axis=0))
    return static_intervals(acc_raw, multiplier * base, IMUTK_WINDOW, IMUTK_MIN_REST_SAMPLES)


def calibrate_imutk(t, acc_raw, gyro_raw, gravity):
    """imu_tk's method on the given samples: returns (acc LinearTriad, gyro LinearTriad, multiplier, rests)."""
    best = None
    for multiplier in range(2, 11):
        rests = imutk_rests(t, acc_raw, multiplier)
        if len(rests) < 9:
            continue
        samples = np.vstack([acc_raw[s:e] for s, e in rests])
        p, cost = fit_imutk_accelerometer(samples, gravity, (np.ones(3), np.full(3, COUNT_ZERO)))
        if best is None or cost < best[1]:
            best = (p, cost, multiplier, rests)
    if best is None:
        sys.exit("imu_tk method: fewer than 9 static positions at every threshold")
    p, _, multiplier, rests = best
    acc = LinearTriad(upper_unit(p[0:3]) @ np.diag(p[3:6]), p[6:9])
    init = t < t[0] + IMUTK_INIT_REST_S
    bias_g = gyro_raw[init].mean(axis=0)
    q = fit_imutk_gyro(t, gyro_raw, acc.apply(acc_raw), rests, bias_g, IMUTK_GYRO_NOMINAL)
    gyro = LinearTriad(full_unit(q[0:6]) @ np.diag(q[6:9]), bias_g)
    return acc, gyro, multiplier, rests


# ---------------------------------------------------------------- Ferraris (imucal)
def load_ferraris(csv_file, sections_file, rate_hz=102.4):
    data = np.genfromtxt(csv_file, delimiter=",", names=True)
    t = data["n_samples"] / rate_hz
    acc = np.column_stack([data["acc_x"], data["acc_y"], data["acc_z"]])
    gyro = np.radians(np.column_stack([data["gyr_x"], data["gyr_y"], data["gyr_z"]]))
    with open(sections_file) as f:
        sections = {k: (v["start"], v["end"]) for k, v in json.load(f).items()}
    return t, acc, gyro, sections


def calibrate_ferraris(t, acc, gyro, sections, gravity, expected_angle):
    """Ferraris et al. 1995 as imucal computes it (its eq. numbers in the comments)."""
    def mean(x, name):
        s, e = sections[name]
        return x[s:e].mean(axis=0)

    u_p = np.column_stack([mean(acc, a + "_p") for a in "xyz"])
    u_n = np.column_stack([mean(acc, a + "_a") for a in "xyz"])
    b_a = np.diag((u_p + u_n) / 2.0)  # eq. 19-20
    u_d = u_p - u_n  # eq. 21
    k_a = np.diag(np.sqrt(np.diag(u_d @ u_d.T) / (4.0 * gravity ** 2)))  # eq. 23
    r_a = np.linalg.solve(k_a, u_d) / (2.0 * gravity)  # eq. 22
    acc_cal = LinearTriad(np.linalg.inv(k_a @ r_a), b_a)

    faces = [sections[a + s] for a in "xyz" for s in ("_p", "_a")]
    b_g = np.vstack([gyro[s:e] for s, e in faces]).mean(axis=0)
    g_p = np.column_stack([mean(gyro, a + "_p") for a in "xyz"])
    g_n = np.column_stack([mean(gyro, a + "_a") for a in "xyz"])
    k_ga = (g_p - g_n) / (2.0 * gravity)  # eq. 9
    dt = np.diff(t, prepend=t[0] - (t[1] - t[0]))
    w_s = np.zeros((3, 3))
    for j, a in enumerate("xyz"):  # eq. 13-14
        s, e = sections[a + "_rot"]
        a_cal = acc_cal.apply(acc[s:e])
        w = gyro[s:e] - a_cal @ k_ga.T - b_g
        w_s[:, j] = np.sum(w * dt[s:e, None], axis=0)
    multiplied = w_s / expected_angle  # eq. 15
    k_g = np.diag(np.sqrt(np.diag(multiplied @ multiplied.T)))  # eq. 12
    r_g = np.linalg.solve(k_g, multiplied)
    return acc_cal, FerrarisGyro(np.linalg.inv(k_g @ r_g), b_g, k_ga)


def ferraris_rests(t, acc, sections):
    """Rests of the whole session: the variance level of the quietest face times the multiple imu_tk's
    detector settles on (4), at least 1 s."""
    rate = 1.0 / np.median(np.diff(t))
    window = int(round(rate)) | 1
    quiet = min(np.linalg.norm(np.var(acc[s:e], axis=0)) for s, e in
                (sections[a + s] for a in "xyz" for s in ("_p", "_a")))
    return static_intervals(acc, FERRARIS_REST_MULTIPLE * quiet, window, int(rate))



# ---------------------------------------------------------------- sinscal's calibration
def triad_compensation(params):
    """x_b = (I + dC) (I + diag k)^-1 (x_meas - bias) (docs/formats.md section 2)."""
    dc = np.asarray(params["installation"], dtype=float)
    k = np.asarray(params["scale_factor_error"], dtype=float)
    return (np.eye(3) + dc) @ np.diag(1.0 / (1.0 + k)), np.asarray(params["bias"], dtype=float)


def sinscal_calibrated(imu_csv, result_json, t_session, start=False):
    data = np.genfromtxt(imu_csv, delimiter=",", names=True)
    t = data["t"]
    if len(t) != len(t_session) or np.max(np.abs(t - t_session)) > 1e-6:
        sys.exit(f"{imu_csv}: time stamps differ from the session's")
    dt = np.diff(t, prepend=t[0] - (t[1] - t[0]))
    dtheta = np.column_stack([data["dtheta_x"], data["dtheta_y"], data["dtheta_z"]])
    dv = np.column_stack([data["dv_x"], data["dv_y"], data["dv_z"]])
    with open(result_json) as f:
        result = json.load(f)
    if start:  # the filter's start: the multi-position fit
        result = result["reference"]["multi_position_fit"]
    mg, bg = triad_compensation(result["gyro"])
    ma, ba = triad_compensation(result["accelerometer"])
    gyro = (dtheta / dt[:, None] - bg) @ mg.T
    acc = (dv / dt[:, None] - ba) @ ma.T
    return acc, gyro


# ---------------------------------------------------------------- commands
def imutk_split(t, acc_raw, split):
    """Score rests: the whole session's rests at imu_tk's threshold (multiple fitted on the first part),
    those starting after the split."""
    return [r for r in imutk_rests(t, acc_raw, split[1]) if t[r[0]] >= split[0]]


def report(name, numbers, out):
    print(f"{name}: rests {numbers['rests']}, motions {numbers['motions']}, "
          f"(a) RMS |a| - g = {numbers['a_rms_norm_error_mg']:.4f} mg, "
          f"(b) RMS gravity-direction angle = {numbers['b_rms_gravity_angle_deg']:.4f} deg")
    out[name] = numbers


def main():
    ap = argparse.ArgumentParser(description=__doc__, formatter_class=argparse.RawDescriptionHelpFormatter)
    ap.add_argument("command", choices=["imutk", "ferraris", "score-imutk", "score-ferraris"])
    ap.add_argument("--acc")
    ap.add_argument("--gyro")
    ap.add_argument("--csv")
    ap.add_argument("--sections")
    ap.add_argument("--split", type=float, default=278.0, help="imu_tk session: calibrate before, score after [s]")
    ap.add_argument("--imu", help="score-*: the run's imu.csv that sinscal calibrated")
    ap.add_argument("--result", help="score-*: sinscal's RESULT.json")
    ap.add_argument("--multiplier", type=int, default=None,
                    help="score-imutk: the rest threshold multiple (default: the one imu_tk's fit chooses)")
    ap.add_argument("--start", action="store_true",
                    help="score-*: score the filter's start (RESULT.json's reference.multi_position_fit)")
    ap.add_argument("--json", help="write the numbers to this file")
    args = ap.parse_args()
    out = {}
    if args.command in ("imutk", "score-imutk"):
        t, acc_raw, gyro_raw = load_imutk(args.acc, args.gyro)
        fit = t < args.split
        acc_cal, gyro_cal, multiplier, fit_rests = calibrate_imutk(t[fit], acc_raw[fit], gyro_raw[fit], IMUTK_GRAVITY)
        multiplier = args.multiplier or multiplier
        rests = imutk_split(t, acc_raw, (args.split, multiplier))
        out["threshold_multiple"] = multiplier
        out["fit_rests"] = len(fit_rests)
        if args.command == "imutk":
            a, w = acc_cal.apply(acc_raw), gyro_cal.apply(gyro_raw)
            out["acc_matrix"], out["acc_bias_counts"] = acc_cal.matrix.tolist(), acc_cal.bias.tolist()
            out["gyro_matrix"], out["gyro_bias_counts"] = gyro_cal.matrix.tolist(), gyro_cal.bias.tolist()
            scale = np.linalg.norm(gyro_cal.matrix, axis=1)
            print(f"imu_tk method on t < {args.split} s: {len(fit_rests)} rests (threshold {multiplier} x the "
                  f"initial rest's variance); gyro scale {scale * 6258.0} x 1/6258 rad/s per count")
            report(f"imu_tk method, fit t < {args.split} s", score(t[fit], a[fit], w[fit], fit_rests, IMUTK_GRAVITY),
                   out)
            report(f"imu_tk method, scored t >= {args.split} s", score(t, a, w, rests, IMUTK_GRAVITY), out)
        else:
            a, w = sinscal_calibrated(args.imu, args.result, t, args.start)
            report(f"sinscal{' start' if args.start else ''}, scored t >= {args.split} s", score(t, a, w, rests, IMUTK_GRAVITY), out)
    else:
        t, acc, gyro, sections = load_ferraris(args.csv, args.sections)
        rests = ferraris_rests(t, acc, sections)
        if args.command == "ferraris":
            # imucal's default expected angle, -360 deg: the session's turns are clockwise (the raw gyros
            # integrate to -372, -355, -359 deg over x_rot, y_rot, z_rot)
            acc_cal, gyro_cal = calibrate_ferraris(t, acc, gyro, sections, FERRARIS_GRAVITY, -2.0 * math.pi)
            a = acc_cal.apply(acc)
            w = gyro_cal.apply(gyro, a)
            report("Ferraris method (imucal's)", score(t, a, w, rests, FERRARIS_GRAVITY), out)
            report("uncalibrated", score(t, acc, gyro, rests, FERRARIS_GRAVITY), out)
        else:
            a, w = sinscal_calibrated(args.imu, args.result, t, args.start)
            report("sinscal start" if args.start else "sinscal", score(t, a, w, rests, FERRARIS_GRAVITY), out)
    if args.json:
        with open(args.json, "w") as f:
            json.dump(out, f, indent=1)
            f.write("\n")


if __name__ == "__main__":
    main()
