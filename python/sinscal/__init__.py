"""sinscal: system-level calibration of strapdown inertial navigation systems, from Python.

A thin layer over the sinscal libraries (the same functions the ``sinscal`` command line calls, no
subprocess). Every file format is described in docs/formats.md (installed in share/doc/sinscal).

    import sinscal
    sinscal.simulate("imupos19", "navigation_grade", "run")       # shipped files by short name
    r = sinscal.calibrate("run/run.json", out="result.json")      # the same bytes as sinscal calibrate
    print(r["sigma"]["gyro"]["bias"], r["covariance"]["matrix"].shape)

Errors in the inputs raise sinscal.InputError (a ValueError) with the command line's message: the
file, the line or JSON path, and what was expected. The calculations release the interpreter lock,
so calibrations of several runs run in parallel from a thread pool.

Functions: simulate, calibrate, decompose, observability, noise, design (the commands of the same
names), shipped_file (the file a short name stands for). observe= and model= take the enums
sinscal.Observation and sinscal.InstallationModel (bound from the C++ enums) or the command line's
names ("velocity+attitude", "lower-triangular"), converted by the command line's tables.
"""

import json as _json
import os as _os
import warnings as _warnings

import numpy as _np

from ._sinscal import InputError, InstallationModel, Observation, __version__
from . import _sinscal

__all__ = ["InputError", "Observation", "InstallationModel", "simulate", "calibrate", "decompose", "observability", "noise", "design", "navigate", "report",
           "shipped_file",
           "__version__"]


def _path(value, what):
    if isinstance(value, _os.PathLike):
        return _os.fspath(value)
    if not isinstance(value, str):
        raise TypeError(f"{what}: expected a path (str or os.PathLike), got {type(value).__name__}")
    return value


def _quantity(value):
    """A quantity option as the command line takes it: "0.5 deg/s" as given, a number as its SI value, None: ""."""
    if value is None:
        return ""
    if isinstance(value, bool):
        raise TypeError(f'expected a quantity such as "2 s" or a number, got {value!r}')
    if isinstance(value, (int, float)):
        return repr(float(value))
    return str(value)


def _observe(value):
    """observe= as an Observation: the enum itself, a name ("velocity+attitude") read by the
    command line's table, or None (the command's default)."""
    if value is None or isinstance(value, Observation):
        return value
    if isinstance(value, str):
        return _sinscal.parse_observe(value)
    raise TypeError(f"observe: expected a sinscal.Observation or a name, got {type(value).__name__}")


def _model(value):
    """model= as an InstallationModel: the enum itself, a name ("lower-triangular", "psins"), or None."""
    if value is None or isinstance(value, InstallationModel):
        return value
    if isinstance(value, str):
        return _sinscal.parse_model(value)
    raise TypeError(f"model: expected a sinscal.InstallationModel or a name, got {type(value).__name__}")


def shipped_file(name, kind):
    """The file a short name stands for: `name` itself if it exists, else the shipped
    share/sinscal/<kind>/<name>.json (kind: sequences, imus, configs, params), else `name`."""
    return _sinscal.resolve_shipped_file(_path(name, "name"), kind)


def simulate(sequence, imu, out_dir, seed=1, noise=True, gimbal_angles=None, reference=True):
    """Simulate a turntable run, as ``sinscal simulate SEQUENCE --imu IMU --out OUT_DIR --seed SEED``.

    sequence, imu: files or short names of shipped ones ("imupos19", "navigation_grade").
    noise=False is --no-noise; gimbal_angles=CAL is --gimbal-angles CAL; reference=False is
    --no-reference. Writes OUT_DIR/imu.csv, reference.csv, truth.json, run.json and returns
    {"imu", "reference", "truth", "run": paths, "samples", "duration_s"}.
    """
    return _sinscal.simulate(_path(sequence, "sequence"), _path(imu, "imu"), _path(out_dir, "out_dir"),
                             int(seed), bool(noise), "" if gimbal_angles is None else _path(gimbal_angles, "gimbal_angles"),
                             bool(reference))


_CALIBRATE_OPTIONS = {"out", "history", "innovations", "observe", "model", "config", "terms", "allow_gaps"}


def calibrate(run, **options):
    """Calibrate a run, as ``sinscal calibrate RUN --out ...``; returns the result as a dict.

    Options (the command's, by the same names): out=RESULT.json (written, byte for byte what the
    command writes), history=HISTORY.csv (written) or history=True (returned), innovations=INNOVATIONS.csv
    (written: the running NIS, docs/formats.md), observe="velocity" or
    "velocity+attitude" (or sinscal.Observation.velocity, .velocity_attitude), model="full",
    "lower-triangular" or "misalignment" (or sinscal.InstallationModel.full, ...), config=CAL.json (or a
    shipped config's short name), terms="size-effect,...", allow_gaps=False.

    The dict has the keys of the result JSON (docs/formats.md "Calibration result"), with
    r["covariance"]["matrix"] a NumPy array (states x states); with history=True also
    r["history"] = {"states": names, "t", "pass": arrays (records), "estimate", "sigma": arrays
    (records x states)}.
    """
    unknown = set(options) - _CALIBRATE_OPTIONS
    if unknown:
        raise TypeError(f"calibrate: unknown option(s) {', '.join(sorted(unknown))} "
                        f"(expected {', '.join(sorted(_CALIBRATE_OPTIONS))})")
    history = options.get("history")
    collect = history is True
    history_csv = "" if history in (None, False, True) else _path(history, "history")
    text, records = _sinscal.calibrate(
        _path(run, "run"), "" if options.get("out") is None else _path(options["out"], "out"), history_csv,
        _observe(options.get("observe") or None), _model(options.get("model") or None),
        "" if options.get("config") is None else _path(options["config"], "config"),
        options.get("terms") or "", bool(options.get("allow_gaps", False)), collect,
        "" if options.get("innovations") is None else _path(options["innovations"], "innovations"))
    result = _json.loads(text)
    result["covariance"]["matrix"] = _np.array(result["covariance"]["matrix"], dtype=float)
    if collect:
        result["history"] = records
    return result


def decompose(params):
    """Polar decomposition of both installation matrices, as ``sinscal decompose PARAMS --json``.

    params: a parameter file (a calibration result, a truth.json, a shipped example by short name)
    or a dict of the same shape. Returns {"gyro": {"exact": D, "first_order": D}, "accelerometer": ...}
    with D = {"mu", "eta", "mu_inf", "mu_l2", "eta_inf", "eta_l2"} in rad.
    """
    if isinstance(params, dict):
        text = _json.dumps(params, default=lambda v: v.tolist() if isinstance(v, _np.ndarray) else str(v))
        return _json.loads(_sinscal.decompose_text(text, "<dict>"))
    return _json.loads(_sinscal.decompose_file(_path(params, "params")))


_OBSERVABILITY_OPTIONS = {"observe", "model", "config", "terms", "rank_safety", "information_floor"}


def observability(sequence, **options):
    """Observability analysis of a sequence, as ``sinscal observability SEQUENCE --json OUT``.

    sequence: a file or a shipped sequence's short name. Options (the command's): observe=
    "velocity+attitude" (default) or "velocity", model="full", config=CAL.json (or a short name),
    terms="size-effect,...", rank_safety=1000, information_floor=0.01. Returns the --json content as a
    dict (docs/formats.md, observability.md), with predicted_covariance["matrix"] a NumPy array.
    """
    unknown = set(options) - _OBSERVABILITY_OPTIONS
    if unknown:
        raise TypeError(f"observability: unknown option(s) {', '.join(sorted(unknown))} "
                        f"(expected {', '.join(sorted(_OBSERVABILITY_OPTIONS))})")
    text = _sinscal.observability(
        _path(sequence, "sequence"), _observe(options.get("observe") or None), _model(options.get("model") or None),
        "" if options.get("config") is None else _path(options["config"], "config"), options.get("terms") or "",
        options.get("rank_safety"), options.get("information_floor"))
    result = _json.loads(text)
    result["predicted_covariance"]["matrix"] = _np.array(result["predicted_covariance"]["matrix"], dtype=float)
    return result


def noise(recording, json=None, csv=None, allan=False, still_level=None, accel_still_level=None, min_dwell=None):
    """Allan deviation and noise terms of a recording, as ``sinscal noise RECORDING --json ... --csv ...``.

    recording: an imu.csv (increments in rad and m/s) or a run.json (its imu.csv in the manifest's
    units; terms per IMU axis). json=OUT.json and csv=ALLAN.csv are written, byte for byte what the
    command writes. Returns the --json content as a dict (docs/formats.md section 6, docs/noise.md):
    per triad gyro.angle_random_walk [rad/sqrt(s)], bias_instability [rad/s], rate_random_walk
    [rad/s^1.5], accelerometer.velocity_random_walk [m/s^1.5], bias_instability [m/s^2],
    acceleration_random_walk [m/s^2.5] (lists of 3), their "sigma" and "region", "not_identified",
    "dwells", "source". With allan=True also r["allan"] = {"tau_s", "independent_clusters",
    "relative_sigma": arrays (points), "gyro" [rad/s], "accelerometer" [m/s^2]: arrays (points x 3)},
    the curves the --csv file holds.

    still_level, accel_still_level and min_dwell are the command's --still-level, --accel-still-level
    and --min-dwell: a quantity with its unit ("0.5 deg/s", "0.01 m/s^2", "2 s") or a number in SI
    units (rad/s, m/s^2, s); None: the default (the data's own still levels; dwells of 10 s, else 2 s).
    A value that is not positive or not of the option's dimension raises sinscal.InputError.
    """
    text, curves = _sinscal.noise(_path(recording, "recording"), "" if json is None else _path(json, "json"),
                                  "" if csv is None else _path(csv, "csv"), bool(allan),
                                  _quantity(still_level), _quantity(accel_still_level), _quantity(min_dwell))
    result = _json.loads(text)
    if allan:
        result["allan"] = curves
    return result


def navigate(result, budget=False, hours=48.0, latitude=None, json=None, monte_carlo=0, seed=1, trajectory=None):
    """The navigation budget of a calibration, as ``sinscal navigate RESULT --budget [--hours H] [--json OUT]``.

    result: a calibration result (RESULT.json). Only budget=True is provided here (the comparison of the
    simplified installation models is the command ``sinscal navigate PARAMS``). latitude [deg] replaces
    the result's site; trajectory=SEQ.json (or a shipped sequence's short name) gives the budget along that
    sequence at its site (``--trajectory``); monte_carlo=N adds N parameter draws (seed). json=OUT.json is written, byte for
    byte what the command writes. Returns the --json content with the series as NumPy arrays:
    r["budget"] = {"t_s", "position_sigma_m", "velocity_sigma_mps", "heading_sigma_rad", ...}.
    """
    if not budget:
        raise ValueError("sinscal.navigate: only budget=True (the installation-model comparison is the "
                         "command `sinscal navigate PARAMS.json`)")
    text = _sinscal.budget(_path(result, "result"), float(hours), None if latitude is None else float(latitude),
                           int(monte_carlo), int(seed), "" if json is None else _path(json, "json"),
                           "" if trajectory is None else _path(trajectory, "trajectory"))
    r = _json.loads(text)
    for block in [r["budget"]] + ([r["monte_carlo"]["budget"]] if "monte_carlo" in r else []):
        for key in list(block):
            block[key] = _np.array(block[key], dtype=float)
    return r


def report(result, out, history=None, noise=None, allan=None, spec=None, hours=48.0, innovations=None,
           trajectory=None):
    """The calibration report, as ``sinscal report RESULT --out REPORT.html [--history ...] [--innovations ...]
    [--noise ...] [--allan ...] [--spec ...] [--hours H] [--trajectory SEQ.json]`` (docs/report.md); writes the
    same bytes as the command.

    Returns {"pass": bool (True without a spec), "figures": int, "bytes": int, "checks": [{"name",
    "criterion", "value", "limit", "unit", "pass"}]} (values in the engineering units named).
    """
    opt = lambda v, what: "" if v is None else _path(v, what)
    passed, figures, checks, size = _sinscal.report(_path(result, "result"), _path(out, "out"), opt(history, "history"),
                                                    opt(noise, "noise"), opt(allan, "allan"), opt(spec, "spec"),
                                                    float(hours), opt(innovations, "innovations"),
                                                    opt(trajectory, "trajectory"))
    keys = ("name", "criterion", "value", "limit", "unit", "pass")
    return {"pass": passed, "figures": figures, "bytes": size, "checks": [dict(zip(keys, c)) for c in checks]}


def _frontier_option(frontier):
    if frontier is None:
        return ""
    if isinstance(frontier, str):
        return frontier
    durations = [d if isinstance(d, str) else f"{float(d)!r} s" for d in frontier]
    return ",".join(durations) if durations else "none"


def design(duration, out, json=None, observe=None, model=None, terms=None, config=None,
           table=None, baseline=None, seed=1, evaluations=2000, frontier=None, allow_worse=0,
           program_sigma_deg=None):
    """Design a rotation program, as ``sinscal design --duration DURATION --out OUT --json ...``.

    duration: the time budget with a unit ("40 min"). out=SEQUENCE.json: the designed sequence,
    written (byte for byte what the command writes) and accepted by simulate, observability and
    calibrate. json=REPORT.json: the report, written. The options are the command's (None: the
    command's default): observe (default "velocity+attitude"), model (default "full"), terms, config
    (a file or a shipped config's short name), table (default the shipped three_axis), baseline
    (default imupos19), seed, evaluations (candidates of the main search), frontier
    (durations of the frontier: "20 min,60 min", a list such as ["20 min", 3600], "none" or [] for
    none; default 0.5, 0.75 and 1.5 times the budget), allow_worse (percent by which a group's largest
    sigma/target may exceed the baseline's, default 0: none), program_sigma_deg (score with the
    program reference, each commanded angle known to this 1-sigma [deg], with observe="velocity";
    default None: not).

    Returns the report as a dict (docs/formats.md section 6, docs/design.md): "design" and
    "baseline" with "states", "predicted_sigma", "target", "ratio" (lists over the states, SI),
    "worst_ratio", "worst_state", "duration_s", "sequence"; "frontier" (per budget "budget_s",
    "duration_s", "worst_ratio", "evaluations"); "search" (seed, evaluations, interrupted, table,
    calibration settings). A skipped frontier duration is reported as a warning. The search runs without the interpreter lock; an
    interrupt (Ctrl-C, a notebook's interrupt) stops it, writes the best program found so far (as the
    command does) and raises KeyboardInterrupt with that report as its ``result`` attribute.
    """
    text, notices, interrupt = _sinscal.design(
        str(duration), _path(out, "out"), "" if json is None else _path(json, "json"), _observe(observe or None),
        _model(model or None), terms or "", "" if config is None else _path(config, "config"),
        _path(table or "three_axis", "table"), _path(baseline or "imupos19", "baseline"),
        int(seed), int(evaluations), _frontier_option(frontier), float(allow_worse),
        None if program_sigma_deg is None else float(program_sigma_deg))
    report = _json.loads(text)
    if interrupt is not None:
        interrupt.result = report
        raise interrupt
    for notice in notices:
        _warnings.warn(notice, RuntimeWarning, stacklevel=2)
    return report
