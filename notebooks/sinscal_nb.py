"""Helpers shared by the sinscal notebooks (docs/notebooks.md).

Every notebook generates its own data, so a fresh clone works once the project is built: with the
Python module sinscal (the libraries, no subprocess) where it offers the command, with the sinscal
executable otherwise.

  SINSCAL_PYTHON       the folder holding the module's package sinscal/ (default: the module already
                       importable, installed or on PYTHONPATH, else build/python under the repository root)
  SINSCAL_EXE          the executable (default: build/cli/sinscal under the repository root)
  SINSCAL_NOTEBOOK_OUT the folder for generated data and figures (default: out/notebooks under the
                       repository root); each notebook writes into its own sub-folder

The test suite (tests/notebooks) sets all three and checks the PNG files a notebook reports.
"""

import importlib
import json
import math
import os
import subprocess
import sys
import time
from pathlib import Path

REPO_ROOT = Path(__file__).resolve().parent.parent

# Engineering units for plots (docs/formats.md section 1: SI in every file, engineering units for people).
ARCSEC = math.pi / 180.0 / 3600.0          # [rad]
ARCMIN = math.pi / 180.0 / 60.0            # [rad]
DEG_PER_HOUR = math.pi / 180.0 / 3600.0    # [rad/s]
MICRO_G = 9.80665e-6                       # [m/s^2]
PPM = 1e-6                                 # [-]
NAUTICAL_MILE = 1852.0                     # [m]


def sinscal_exe():
    """The sinscal executable: $SINSCAL_EXE or build/cli/sinscal; an error saying how to build it."""
    exe = Path(os.environ.get("SINSCAL_EXE", REPO_ROOT / "build" / "cli" / "sinscal"))
    if not exe.is_file() or not os.access(exe, os.X_OK):
        raise FileNotFoundError(
            f"sinscal executable not found at {exe}: build it (bash scripts/quickstart.sh, or "
            f"cmake -S . -B build && cmake --build build) or set SINSCAL_EXE")
    return exe


def sinscal_module():
    """The Python module sinscal: from $SINSCAL_PYTHON if set, else the one importable, else build/python;
    an ImportError saying how to build it."""
    folder = os.environ.get("SINSCAL_PYTHON")
    if folder:
        sys.path.insert(0, str(folder))
    try:
        return importlib.import_module("sinscal")
    except ImportError:
        if folder:
            raise
    build = REPO_ROOT / "build" / "python"
    sys.path.insert(0, str(build))
    try:
        return importlib.import_module("sinscal")
    except ImportError as error:
        raise ImportError(
            f"the Python module sinscal is not importable (nor from {build}): build it (bash scripts/quickstart.sh, "
            f"or cmake -S . -B build && cmake --build build; it needs python3-dev, python3-numpy, pybind11-dev) "
            f"or set SINSCAL_PYTHON") from error


def output_folder(name):
    """A fresh-enough folder for one notebook's data and figures."""
    base = Path(os.environ.get("SINSCAL_NOTEBOOK_OUT", REPO_ROOT / "out" / "notebooks"))
    folder = base / name
    folder.mkdir(parents=True, exist_ok=True)
    return folder


def data_file(relative):
    """A file shipped with the repository, e.g. data_file('sequences/short.json')."""
    return REPO_ROOT / "data" / relative


def run(*args):
    """Runs `sinscal ARGS...`, echoes its output, raises with its stderr on failure."""
    command = [str(sinscal_exe())] + [str(a) for a in args]
    started = time.monotonic()
    result = subprocess.run(command, capture_output=True, text=True)
    elapsed = time.monotonic() - started
    print("$ sinscal " + " ".join(str(a) for a in args) + f"   ({elapsed:.1f} s)")
    if result.stdout:
        print(result.stdout.rstrip())
    if result.returncode != 0:
        raise RuntimeError(f"sinscal {args[0]} failed with exit status {result.returncode}:\n{result.stderr}")
    return result.stdout


def call(function, *args, **kwargs):
    """Calls a function of the module sinscal, echoes the call with its run time, returns its result."""
    started = time.monotonic()
    result = function(*args, **kwargs)
    shown = [repr(str(a)) if isinstance(a, Path) else repr(a) for a in args]
    shown += [f"{k}={str(v)!r}" if isinstance(v, Path) else f"{k}={v!r}" for k, v in kwargs.items()]
    print(f"sinscal.{function.__name__}({', '.join(shown)})   ({time.monotonic() - started:.1f} s)")
    return result


def load_json(path):
    with open(path, encoding="utf-8") as f:
        return json.load(f)


def save_figure(figure, folder, name):
    """Saves a PNG and prints its path (the notebook test looks for the files); with the inline
    backend (%matplotlib inline) the figure is also shown below the cell."""
    path = Path(folder) / name
    figure.savefig(path, dpi=110, bbox_inches="tight")
    print(f"figure: {path}")
    return path


# docs/formats.md section 5 state names: attitude_error[i], velocity_error[i], gyro.bias[i],
# gyro.scale_factor_error[i], gyro.installation[i][j], the same for accelerometer.
GROUPS = [
    ("attitude_error", "attitude error", "arcsec", ARCSEC),
    ("velocity_error", "velocity error", "mm/s", 1e-3),
    ("gyro.bias", "gyro bias", "deg/h", DEG_PER_HOUR),
    ("gyro.scale_factor_error", "gyro scale factor", "ppm", PPM),
    ("gyro.installation", "gyro installation dC", "arcsec", ARCSEC),
    ("accelerometer.bias", "accelerometer bias", "ug", MICRO_G),
    ("accelerometer.scale_factor_error", "accelerometer scale factor", "ppm", PPM),
    ("accelerometer.installation", "accelerometer installation dC", "arcsec", ARCSEC),
]


def group_of(state):
    """(prefix, title, unit, SI per unit) of a state name."""
    for group in GROUPS:
        if state.startswith(group[0] + "["):
            return group
    return (state, state, "SI", 1.0)


def truth_value(truth, state):
    """The value of a parameter state in a parameter file (None for navigation states)."""
    sensor, _, rest = state.partition(".")
    if sensor not in ("gyro", "accelerometer"):
        return None
    member, _, index = rest.partition("[")
    indices = [int(i) for i in index.replace("]", " ").replace("[", " ").split()]
    value = truth[sensor][member]
    for i in indices:
        value = value[i]
    return value


def environment_report(module=None, executable=True):
    """One line: the Python version, the sinscal module used (if given) and the executable (if used)."""
    parts = [f"python {sys.version.split()[0]}"]
    if module is not None:
        parts.append(f"module sinscal {module.__version__} from {Path(module.__file__).parent}")
    if executable:
        parts.append(f"executable {sinscal_exe()}")
    print(", ".join(parts))
