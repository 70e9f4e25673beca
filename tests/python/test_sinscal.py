"""Tests of the Python module sinscal against the sinscal executable (run with python3 -m pytest).

Environment: SINSCAL_EXE, the executable to compare with (the build's or the installed one);
PYTHONPATH pointing at the module to test; SINSCAL_EXPECT_MODULE_UNDER, if set, a folder the
imported module must come from (the installed prefix).
"""

import _thread
import concurrent.futures
import json
import math
import os
import subprocess
import threading
import time

import numpy as np
import pytest

import sinscal

EXE = os.environ["SINSCAL_EXE"]
# The GIL test: while a calibration runs in a thread, the main thread's longest wait for the
# interpreter must stay well below the calibration's duration (held for the whole replay, the wait
# would be all of it); half leaves room for a busy machine's scheduling delays.
GIL_WAIT_FRACTION = 0.5
# Both cores: CPU time over wall time of 8 calibrations from a pool of 8 threads (1.0: one core).
PARALLEL_RATIO = 1.5


def run_cli(*args, cwd):
    return subprocess.run([EXE, *args], cwd=cwd, capture_output=True, text=True, check=False)


@pytest.fixture(scope="module")
def runs(tmp_path_factory):
    """Two short simulated runs (seeds 1 and 2) made by the module."""
    folder = tmp_path_factory.mktemp("runs")
    made = {}
    for seed in (1, 2):
        files = sinscal.simulate("short", "navigation_grade", folder / f"seed{seed}", seed=seed)
        made[seed] = files["run"]
    return folder, made


def test_module_location():
    expected = os.environ.get("SINSCAL_EXPECT_MODULE_UNDER")
    if expected:
        assert os.path.realpath(sinscal.__file__).startswith(os.path.realpath(expected)), sinscal.__file__


def test_simulate_writes_the_executables_bytes(runs, tmp_path):
    folder, _ = runs
    result = run_cli("simulate", "short", "--imu", "navigation_grade", "--out", "cli", "--seed", "1", "--quiet",
                     cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    for name in ("imu.csv", "reference.csv", "truth.json", "run.json"):
        assert (tmp_path / "cli" / name).read_bytes() == (folder / "seed1" / name).read_bytes(), name


def test_calibrate_equals_the_executable_byte_for_byte(runs, tmp_path):
    _, made = runs
    result = run_cli("calibrate", made[1], "--config", "navigation_grade", "--out", "cli.json", "--quiet", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    r = sinscal.calibrate(made[1], config="navigation_grade", out=tmp_path / "py.json")
    assert (tmp_path / "py.json").read_bytes() == (tmp_path / "cli.json").read_bytes()
    # The dict holds the file's content: the same keys and values, the covariance as an array.
    written = json.loads((tmp_path / "cli.json").read_text())
    assert set(r) == set(written)
    assert isinstance(r["covariance"]["matrix"], np.ndarray)
    n = len(written["covariance"]["states"])
    assert r["covariance"]["matrix"].shape == (n, n)
    assert np.array_equal(r["covariance"]["matrix"], np.array(written["covariance"]["matrix"]))
    for key in set(written) - {"covariance"}:
        assert r[key] == written[key], key
    assert r["sigma"]["gyro"]["bias"] == written["sigma"]["gyro"]["bias"]


def test_calibrate_options_and_history(runs, tmp_path):
    _, made = runs
    result = run_cli("calibrate", made[2], "--observe", "velocity", "--model", "lower-triangular", "--out", "cli.json",
                     "--history", "cli.csv", "--quiet", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    r = sinscal.calibrate(made[2], observe="velocity", model="lower-triangular", out=tmp_path / "py.json",
                          history=True)
    assert (tmp_path / "py.json").read_bytes() == (tmp_path / "cli.json").read_bytes()
    csv = np.genfromtxt(tmp_path / "cli.csv", delimiter=",", names=True)
    h = r["history"]
    assert h["states"] == r["covariance"]["states"]
    assert h["t"].shape == (len(csv),)
    assert h["estimate"].shape == h["sigma"].shape == (len(csv), len(h["states"]))
    # The CSV holds the same records (printed with round-trip precision).
    assert np.array_equal(h["t"], csv["t"])
    assert np.array_equal(h["pass"], csv["pass"].astype(int))
    first = h["states"][6].replace(".", "").replace("[", "").replace("]", "")
    assert np.array_equal(h["sigma"][:, 6], csv[first + "sigma"])
    # The bound enums are the same options: the same bytes as the names.
    sinscal.calibrate(made[2], observe=sinscal.Observation.velocity,
                      model=sinscal.InstallationModel.lower_triangular, out=tmp_path / "enum.json")
    assert (tmp_path / "enum.json").read_bytes() == (tmp_path / "cli.json").read_bytes()


def test_option_enums_are_the_command_lines_names():
    # One value per canonical name of the command line's tables; option_name gives it back.
    assert sinscal.Observation.velocity_attitude.option_name == "velocity+attitude"
    assert {o.option_name for o in sinscal.Observation.__members__.values()} == {"velocity", "velocity+attitude"}
    assert {m.option_name for m in sinscal.InstallationModel.__members__.values()} == {
        "full", "misalignment", "lower-triangular", "gyro-full-accel-lower"}
    assert sinscal._model("psins") == sinscal.InstallationModel.gyro_full_accel_lower  # the alias, by the parser
    with pytest.raises(TypeError, match="observe"):
        sinscal.observability("short", observe=3)


def test_decompose_equals_the_executable(tmp_path):
    result = run_cli("decompose", "navigation_grade_example", "--json", "cli.json", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    written = json.loads((tmp_path / "cli.json").read_text())
    assert sinscal.decompose("navigation_grade_example") == written
    params = json.loads(open(sinscal.shipped_file("navigation_grade_example", "params")).read())
    assert sinscal.decompose(params) == written


def test_observability_equals_the_executable(tmp_path):
    result = run_cli("observability", "short", "--observe", "velocity", "--config", "navigation_grade", "--json",
                     "cli.json", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    written = json.loads((tmp_path / "cli.json").read_text())
    r = sinscal.observability("short", observe="velocity", config="navigation_grade")
    assert set(r) == set(written)
    assert np.array_equal(r["predicted_covariance"]["matrix"], np.array(written["predicted_covariance"]["matrix"]))
    for key in set(written) - {"predicted_covariance"}:
        assert r[key] == written[key], key
    # Velocity only, full model: the three directions of the common misalignment are unobservable.
    assert r["rank"] == len(r["states"]) - 3
    # The table lever arm is analysed like every state calibrate can estimate.
    arm = sinscal.observability("short", terms="table-lever-arm")
    assert "table_lever_arm[0]" in arm["states"]
    with pytest.raises(sinscal.InputError, match="terms"):
        sinscal.observability("short", terms="no-such-term")


def test_errors_name_the_file_and_json_path(runs, tmp_path):
    _, made = runs
    bad = tmp_path / "run.json"
    manifest = json.loads(open(made[1]).read())
    manifest["imu"] = 5
    bad.write_text(json.dumps(manifest))
    with pytest.raises(sinscal.InputError) as error:
        sinscal.calibrate(bad)
    cli = run_cli("calibrate", str(bad), "--out", "x.json", cwd=tmp_path)
    assert cli.returncode == 1
    assert str(error.value) in cli.stderr
    assert str(bad) in str(error.value) and "imu" in str(error.value)
    assert isinstance(error.value, ValueError)

    with pytest.raises(sinscal.InputError, match=r"<dict>: gyro\.installation"):
        sinscal.decompose({"gyro": {"bias": [0, 0, 0], "scale_factor_error": [0, 0, 0], "installation": [[1]]},
                           "accelerometer": {"bias": [0, 0, 0], "scale_factor_error": [0, 0, 0],
                                             "installation": [[0, 0, 0], [0, 0, 0], [0, 0, 0]]}})
    with pytest.raises(sinscal.InputError, match="no_such_file.json"):
        sinscal.calibrate(tmp_path / "no_such_file.json")
    with pytest.raises(sinscal.InputError, match="model"):
        sinscal.calibrate(made[1], model="upper-triangular")
    with pytest.raises(TypeError, match="unknown option"):
        sinscal.calibrate(made[1], modle="full")


def test_the_replay_releases_the_interpreter_lock(runs):
    _, made = runs
    done = threading.Event()
    span = {}

    def work():
        start = time.perf_counter()
        sinscal.calibrate(made[1])
        span["calibration"] = time.perf_counter() - start
        done.set()

    worker = threading.Thread(target=work)
    last = time.perf_counter()
    longest_wait = 0.0
    worker.start()
    while not done.is_set():
        now = time.perf_counter()
        longest_wait = max(longest_wait, now - last)
        last = now
    worker.join()
    print(f"calibration {span['calibration']:.3f} s, longest wait of the main thread {longest_wait:.4f} s")
    assert longest_wait < GIL_WAIT_FRACTION * span["calibration"]


def test_a_thread_pool_of_calibrations(runs):
    _, made = runs
    serial = {seed: sinscal.calibrate(path) for seed, path in made.items()}
    jobs = [made[1 + k % 2] for k in range(8)]
    wall_start, cpu_start = time.perf_counter(), time.process_time()
    with concurrent.futures.ThreadPoolExecutor(max_workers=8) as pool:
        results = list(pool.map(sinscal.calibrate, jobs))
    wall, cpu = time.perf_counter() - wall_start, time.process_time() - cpu_start
    ratio = cpu / wall
    print(f"8 calibrations: wall {wall:.3f} s, process CPU {cpu:.3f} s, CPU/wall {ratio:.2f} on {os.cpu_count()} cores")
    for k, r in enumerate(results):
        expected = serial[1 + k % 2]
        assert r["sigma"] == expected["sigma"] and r["gyro"] == expected["gyro"]
        assert np.array_equal(r["covariance"]["matrix"], expected["covariance"]["matrix"])
    # On a machine shared with other jobs the ratio shows the share of the cores this process got,
    # not what the module can do: asserted only when asked (SINSCAL_REQUIRE_PARALLEL=1).
    if os.environ.get("SINSCAL_REQUIRE_PARALLEL") == "1" and (os.cpu_count() or 1) >= 2:
        assert ratio > PARALLEL_RATIO


def test_noise_equals_the_executable_byte_for_byte(runs, tmp_path):
    _, made = runs
    result = run_cli("noise", made[1], "--json", "cli.json", "--csv", "cli.csv", cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    r = sinscal.noise(made[1], json=tmp_path / "py.json", csv=tmp_path / "py.csv", allan=True)
    assert (tmp_path / "py.json").read_bytes() == (tmp_path / "cli.json").read_bytes()
    assert (tmp_path / "py.csv").read_bytes() == (tmp_path / "cli.csv").read_bytes()
    written = json.loads((tmp_path / "cli.json").read_text())
    assert set(r) == set(written) | {"allan"}
    for key in written:
        assert r[key] == written[key], key
    # The curves are the CSV's columns (printed with round-trip precision).
    csv = np.genfromtxt(tmp_path / "cli.csv", delimiter=",", names=True)
    curves = r["allan"]
    for column in ("tau_s", "independent_clusters", "relative_sigma"):
        assert np.array_equal(curves[column], csv[column]), column
    for sensor in ("gyro", "accelerometer"):
        assert curves[sensor].shape == (len(csv), 3)
        for axis, name in enumerate("xyz"):
            assert np.array_equal(curves[sensor][:, axis], csv[f"{sensor}_{name}"]), (sensor, name)
    # Without allan=True the dict is the file's content alone; an imu.csv reads like its manifest.
    assert sinscal.noise(os.path.join(os.path.dirname(made[1]), "imu.csv")).keys() == written.keys()


def test_noise_errors_name_the_file_and_line(runs, tmp_path):
    _, made = runs
    reference = os.path.join(os.path.dirname(made[1]), "reference.csv")
    with pytest.raises(sinscal.InputError) as error:
        sinscal.noise(reference)
    cli = run_cli("noise", reference, cwd=tmp_path)
    assert cli.returncode == 1
    assert str(error.value) in cli.stderr
    assert str(error.value).startswith(f"{reference}: line 1: expected the header line")
    with pytest.raises(sinscal.InputError, match="no_such_run.json"):
        sinscal.noise(tmp_path / "no_such_run.json")


# The still levels and the shortest dwell of `sinscal noise`: the module passes them as the command's
# options; the --json file records the thresholds used (SI).
NOISE_LEVELS = {"still_level": "0.5 deg/s", "accel_still_level": "0.05 m/s^2", "min_dwell": "20 s"}


def test_noise_still_levels_and_min_dwell_as_the_executable(runs, tmp_path):
    _, made = runs
    result = run_cli("noise", made[1], "--json", "cli.json", "--still-level", NOISE_LEVELS["still_level"],
                     "--accel-still-level", NOISE_LEVELS["accel_still_level"], "--min-dwell",
                     NOISE_LEVELS["min_dwell"], cwd=tmp_path)
    assert result.returncode == 0, result.stderr
    r = sinscal.noise(made[1], json=tmp_path / "py.json", **NOISE_LEVELS)
    assert (tmp_path / "py.json").read_bytes() == (tmp_path / "cli.json").read_bytes()
    detection = r["dwell_detection"]
    assert detection["gyro_still_level_rad_s"] == 0.5 * math.pi / 180.0  # "0.5 deg/s": x * (pi / 180) / 1
    assert detection["accelerometer_still_level_mps2"] == 0.05
    assert detection["min_dwell_s"] == 20.0
    default = sinscal.noise(made[1])["dwell_detection"]
    assert default["gyro_still_level_rad_s"] != detection["gyro_still_level_rad_s"]
    assert default["min_dwell_s"] == 10.0
    # Numbers are SI values, as a bare number on the command line.
    assert sinscal.noise(made[1], min_dwell=20)["dwell_detection"]["min_dwell_s"] == 20.0
    # The short sequence's one dwell (29 s) is shorter than 40 s: no segment to analyse.
    with pytest.raises(sinscal.InputError, match="still"):
        sinscal.noise(made[1], min_dwell="40 s")


def test_noise_bad_levels_are_the_executables_usage_errors(runs, tmp_path):
    _, made = runs
    for option, value in (("min_dwell", "-2 s"), ("still_level", "1 deg"), ("accel_still_level", "fast")):
        with pytest.raises(sinscal.InputError) as error:
            sinscal.noise(made[1], **{option: value})
        cli = run_cli("noise", made[1], "--" + option.replace("_", "-"), value, cwd=tmp_path)
        assert cli.returncode == 2, cli.stderr
        assert str(error.value) in cli.stderr
        assert str(error.value).startswith("--" + option.replace("_", "-") + ": ")
    with pytest.raises(TypeError):
        sinscal.noise(made[1], min_dwell=True)


# A design budget that takes about a second: a 6-minute program, a dozen candidates, a 4-minute
# frontier point (its search gets the minimum of 20) and one too short for any program (skipped).
DESIGN_ARGS = {"duration": "6 min", "evaluations": 12, "frontier": "4 min,1 s", "seed": 3}


def test_design_equals_the_executable_byte_for_byte(tmp_path, monkeypatch):
    (tmp_path / "cli").mkdir()
    (tmp_path / "py").mkdir()
    result = run_cli("design", "--duration", DESIGN_ARGS["duration"], "--evaluations", str(DESIGN_ARGS["evaluations"]),
                     "--frontier", DESIGN_ARGS["frontier"], "--seed", str(DESIGN_ARGS["seed"]), "--out", "seq.json",
                     "--json", "report.json", cwd=tmp_path / "cli")
    assert result.returncode == 0, result.stderr
    monkeypatch.chdir(tmp_path / "py")  # the report names the sequence file as given
    with pytest.warns(RuntimeWarning, match=r"frontier 0\.0 min skipped") as warned:
        r = sinscal.design(out="seq.json", json="report.json", **DESIGN_ARGS)
    assert str(warned[0].message) in result.stderr
    for name in ("seq.json", "report.json"):
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    assert r == json.loads((tmp_path / "cli" / "report.json").read_text())
    assert [f["budget_s"] for f in r["frontier"]] == [240, 360]
    assert r["design"]["states"] == r["baseline"]["states"]
    assert r["design"]["worst_ratio"] == max(r["design"]["ratio"])
    # The designed program is a sequence the other functions accept.
    assert sinscal.observability("seq.json")["states"] == r["design"]["states"]
    # A list of durations (text with a unit, or seconds) is the same option as the comma-separated text.
    listed = sinscal.design(out="seq2.json", **{**DESIGN_ARGS, "frontier": [240]})
    assert listed["frontier"] == r["frontier"]
    # None is the command's default, as in calibrate and observability.
    defaults = sinscal.design(out="seq3.json", observe=None, model=None, table=None, baseline=None,
                              **{**DESIGN_ARGS, "frontier": "none"})
    assert {**defaults["design"], "sequence": "seq.json"} == r["design"]


def test_design_allow_worse_equals_the_executable_byte_for_byte(tmp_path, monkeypatch):
    (tmp_path / "cli").mkdir()
    (tmp_path / "py").mkdir()
    args = dict(DESIGN_ARGS, frontier="none")
    result = run_cli("design", "--duration", args["duration"], "--evaluations", str(args["evaluations"]),
                     "--frontier", "none", "--seed", str(args["seed"]), "--allow-worse", "1.5", "--out", "seq.json",
                     "--json", "report.json", cwd=tmp_path / "cli")
    assert result.returncode == 0, result.stderr
    monkeypatch.chdir(tmp_path / "py")
    sinscal.design(out="seq.json", json="report.json", allow_worse=1.5, **args)
    for name in ("seq.json", "report.json"):
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    with pytest.raises(sinscal.InputError, match=r"^--allow-worse: expected a percentage in \[0, 100\], got -1$"):
        sinscal.design("6 min", tmp_path / "x.json", allow_worse=-1)


def test_design_program_sigma_equals_the_executable_byte_for_byte(tmp_path, monkeypatch):
    # program_sigma_deg is the command's --program-sigma-deg (the program reference, velocity-only).
    (tmp_path / "cli").mkdir()
    (tmp_path / "py").mkdir()
    args = dict(DESIGN_ARGS, frontier="none")
    result = run_cli("design", "--duration", args["duration"], "--evaluations", str(args["evaluations"]),
                     "--frontier", "none", "--seed", str(args["seed"]), "--observe", "velocity",
                     "--program-sigma-deg", "0.01", "--out", "seq.json", "--json", "report.json", cwd=tmp_path / "cli")
    assert result.returncode == 0, result.stderr
    monkeypatch.chdir(tmp_path / "py")
    r = sinscal.design(out="seq.json", json="report.json", observe="velocity", program_sigma_deg=0.01, **args)
    for name in ("seq.json", "report.json"):
        assert (tmp_path / "py" / name).read_bytes() == (tmp_path / "cli" / name).read_bytes(), name
    assert r["search"]["program_sigma_deg"] == 0.01
    # Without it the scores are the velocity-only ones (the common misalignment removed): not the same.
    plain = sinscal.design(out="seq2.json", observe="velocity", **args)
    assert "program_sigma_deg" not in plain["search"]
    assert plain["baseline"]["predicted_sigma"] != r["baseline"]["predicted_sigma"]
    # The checks are design_run's, with the command's messages.
    cli = run_cli("design", "--duration", "6 min", "--out", "x.json", "--program-sigma-deg", "0.01", cwd=tmp_path)
    assert cli.returncode == 2  # options that do not go together: bad usage
    with pytest.raises(sinscal.InputError, match=r"^--program-sigma-deg: .*expected --observe velocity$") as error:
        sinscal.design("6 min", tmp_path / "x.json", program_sigma_deg=0.01, evaluations=1, frontier="none")
    assert str(error.value) in cli.stderr
    with pytest.raises(sinscal.InputError, match=r"^--program-sigma-deg: expected a positive 1-sigma"):
        sinscal.design("6 min", tmp_path / "x.json", observe="velocity", program_sigma_deg=-1, evaluations=1,
                       frontier="none")
    assert not (tmp_path / "x.json").exists()


def test_design_errors_name_the_option_or_file(tmp_path):
    out = tmp_path / "seq.json"
    with pytest.raises(sinscal.InputError, match=r'^--duration: cannot parse "6 parsecs"'):
        sinscal.design("6 parsecs", out)
    table = tmp_path / "table.json"
    table.write_text(json.dumps({"kind": "four-axis", "rotations": [{"axis": "x", "frame": "body"}]}))
    with pytest.raises(sinscal.InputError) as error:
        sinscal.design("6 min", out, table=table, evaluations=1, frontier="none")
    cli = run_cli("design", "--duration", "6 min", "--out", str(out), "--table", str(table), cwd=tmp_path)
    assert cli.returncode == 1
    assert str(error.value) in cli.stderr
    assert str(error.value).startswith(f"{table}: kind: expected")
    # What the command line's parser rejects is rejected here too.
    with pytest.raises(sinscal.InputError, match="observe"):
        sinscal.design("6 min", out, observe="attitude")
    with pytest.raises(sinscal.InputError, match="model"):
        sinscal.design("6 min", out, model="upper-triangular")
    with pytest.raises(sinscal.InputError, match="no-such-term"):
        sinscal.design("6 min", out, terms="no-such-term")
    with pytest.raises(sinscal.InputError, match="evaluations"):
        sinscal.design("6 min", out, evaluations=0)
    assert not out.exists()


def test_design_interrupted_keeps_the_best_so_far(tmp_path):
    """An interrupt (here _thread.interrupt_main, as Ctrl-C) stops the search: the best program so far
    is written and KeyboardInterrupt carries its report."""
    out = tmp_path / "seq.json"
    timer = threading.Timer(0.5, _thread.interrupt_main)
    started = time.perf_counter()
    timer.start()
    try:
        with pytest.raises(KeyboardInterrupt) as interrupt:
            sinscal.design("8 min", out, evaluations=1_000_000, frontier="none")
    finally:
        timer.cancel()
    elapsed = time.perf_counter() - started
    report = interrupt.value.result
    print(f"interrupted after {report['search']['evaluations']} candidates, {elapsed:.2f} s")
    assert report["search"]["interrupted"] is True
    assert 0 < report["search"]["evaluations"] < 1_000_000
    assert out.exists()
    assert sinscal.observability(out)["states"] == report["design"]["states"]


def test_navigate_budget_and_report_equal_the_executable(runs, tmp_path):
    _, made = runs
    sinscal.calibrate(made[1], out=tmp_path / "result.json", history=tmp_path / "history.csv",
                      innovations=tmp_path / "innovations.csv")
    header = (tmp_path / "innovations.csv").read_text().splitlines()[0]
    assert header == "t,pass,velocity_innovations,velocity_nis,attitude_innovations,attitude_nis"
    assert len((tmp_path / "innovations.csv").read_text().splitlines()) == \
        len((tmp_path / "history.csv").read_text().splitlines())
    cli = run_cli("navigate", "result.json", "--budget", "--hours", "2", "--json", "cli_budget.json", cwd=tmp_path)
    assert cli.returncode == 0, cli.stderr
    cwd = os.getcwd()
    try:
        os.chdir(tmp_path)  # the budget names its result as given
        b = sinscal.navigate("result.json", budget=True, hours=2, json="py_budget.json")
    finally:
        os.chdir(cwd)
    assert (tmp_path / "py_budget.json").read_bytes() == (tmp_path / "cli_budget.json").read_bytes()
    assert isinstance(b["budget"]["position_sigma_m"], np.ndarray)
    assert b["budget"]["t_s"].shape == (121,)
    cli = run_cli("navigate", "result.json", "--budget", "--hours", "2", "--trajectory", "short", "--json",
                  "cli_along.json", cwd=tmp_path)
    assert cli.returncode == 0, cli.stderr
    try:
        os.chdir(tmp_path)
        along = sinscal.navigate("result.json", budget=True, hours=2, trajectory="short", json="py_along.json")
    finally:
        os.chdir(cwd)
    assert (tmp_path / "py_along.json").read_bytes() == (tmp_path / "cli_along.json").read_bytes()
    assert along["settings"]["trajectory_file"].endswith("short.json")
    assert not np.array_equal(along["budget"]["position_sigma_m"], b["budget"]["position_sigma_m"])
    with pytest.raises(ValueError):
        sinscal.navigate(tmp_path / "result.json")
    spec = tmp_path / "limits.json"
    spec.write_text(json.dumps({"limits": [{"name": "gyro.bias", "max_sigma": "1 deg/h"},
                                           {"name": "accelerometer.bias[0]", "max_sigma": "1e-6 ug"}]}))
    cli = run_cli("report", "result.json", "--out", "cli.html", "--history", "history.csv", "--spec", "limits.json",
                  "--hours", "2", "--innovations", "innovations.csv", "--trajectory", "short", cwd=tmp_path)
    assert cli.returncode == 0, cli.stderr
    try:
        os.chdir(tmp_path)  # the page names the inputs as given
        r = sinscal.report("result.json", "py.html", history="history.csv", spec="limits.json", hours=2,
                           innovations="innovations.csv", trajectory="short")
    finally:
        os.chdir(cwd)
    assert (tmp_path / "py.html").read_bytes() == (tmp_path / "cli.html").read_bytes()
    assert b'id="figure-running-nis-velocity"' in (tmp_path / "py.html").read_bytes()
    assert r["pass"] is False and r["figures"] > 0 and len(r["checks"]) == 4
    assert [c["pass"] for c in r["checks"]] == [True, True, True, False]
    with pytest.raises(sinscal.InputError, match="limits.json"):
        spec.write_text("{")
        sinscal.report(tmp_path / "result.json", tmp_path / "bad.html", spec=spec)
