#!/usr/bin/env python3
"""The calibration report opened in a real browser (headless Chromium from Debian).

    python3 tests/report/test_report_browser.py SINSCAL SOURCE_DIR [--keep DIR] [--screenshot PNG]

Makes three reports (docs/report.md): the quick start (imupos19, navigation-grade IMU, with history,
noise terms, Allan curves and a file of limits), a run without a reference (short sequence,
--no-reference) and a run with glitches (scripts/glitch_demo.py on the short sequence). Each must be
under 5 MB, and in Chromium: the page's script ran to its end, every figure drew plotted colour, no
script error, no console message (Chromium logs every console message and every refused load), no
load refused by the page's Content-Security-Policy and no resource loaded. Exit 77 (CTest's skip)
with a message when chromium is absent. --screenshot writes the first page of the quick start's
report (A4 width) as PNG.
"""
import argparse
import json
import os
import re
import shutil
import subprocess
import sys
import tempfile

MAX_REPORT_BYTES = 5 * 1024 * 1024  # the limit per report
MIN_INK_PIXELS = 200  # plotted-colour pixels of a drawn figure (a line over a 6 cm canvas has thousands)
SKIP = 77
CHROMIUM_FLAGS = ["--headless", "--no-sandbox", "--disable-gpu", "--disable-quic", "--no-first-run",
                  "--disable-background-networking", "--disable-component-update", "--disable-sync",
                  "--disable-extensions", "--mute-audio", "--hide-scrollbars"]
CHROMIUM_TIMEOUT_S = 180


def run(argv, **kw):
    p = subprocess.run(argv, capture_output=True, text=True, **kw)
    if p.returncode != 0:
        sys.exit(f"FAILED ({p.returncode}): {' '.join(argv)}\n{p.stdout}\n{p.stderr}")
    return p


def chromium(profile, *args):
    argv = ["chromium"] + CHROMIUM_FLAGS + [f"--user-data-dir={profile}", "--enable-logging=stderr", "--v=0"] + list(args)
    return subprocess.run(argv, capture_output=True, text=True, timeout=CHROMIUM_TIMEOUT_S)


def check_page(html, work, name):
    """Opens the page, returns a list of failures."""
    failures = []
    size = os.path.getsize(html)
    print(f"{name}: {size / 1024:.0f} KiB")
    if size >= MAX_REPORT_BYTES:
        failures.append(f"{name}: {size} bytes, not under 5 MB")
    profile = tempfile.mkdtemp(prefix="profile_", dir=work)  # a new empty profile for every page
    p = chromium(profile, "--virtual-time-budget=20000", "--window-size=1240,1754", "--dump-dom",
                 "file://" + os.path.abspath(html))
    dom = p.stdout
    body = re.search(r"<body([^>]*)>", dom)
    if p.returncode != 0 or body is None:
        return failures + [f"{name}: chromium exit {p.returncode}, no body in the DOM\n{p.stderr[-3000:]}"]
    attributes = dict(re.findall(r'([a-z-]+)="([^"]*)"', body.group(1)))
    if attributes.get("data-report-status") != "done":
        failures.append(f"{name}: the page's script did not finish (body attributes {attributes})")
        return failures
    figures = int(attributes["data-figures"])
    drawn = int(attributes["data-drawn"])
    inks = [int(v) for v in re.findall(r'<canvas[^>]*data-ink="(\d+)"', dom)]
    print(f"  figures {figures}, drawn {drawn}, ink per figure min {min(inks) if inks else 0}, "
          f"errors {attributes['data-errors']}, CSP violations {attributes['data-csp-violations']}, "
          f"resources {attributes['data-resources']}")
    if figures == 0 or len(inks) != figures or drawn != figures or min(inks) < MIN_INK_PIXELS:
        failures.append(f"{name}: {drawn} of {figures} figures drawn, ink {inks}")
    for key in ("data-errors", "data-csp-violations", "data-resources"):
        if attributes.get(key) != "0":
            failures.append(f"{name}: {key} = {attributes.get(key)}")
    console = [line for line in p.stderr.splitlines() if ":CONSOLE" in line]
    if console:
        failures.append(f"{name}: console messages:\n" + "\n".join(console))
    return failures


def main():
    ap = argparse.ArgumentParser()
    ap.add_argument("sinscal")
    ap.add_argument("source")
    ap.add_argument("--keep", help="make the reports in this folder and keep them")
    ap.add_argument("--screenshot", help="PNG of the quick start report's first page")
    a = ap.parse_args()
    if shutil.which("chromium") is None:
        print("SKIPPED: chromium is not installed (Debian packages chromium, chromium-driver; scripts/quickstart.sh)")
        return SKIP
    work = a.keep or tempfile.mkdtemp(prefix="sinscal_report_")
    os.makedirs(work, exist_ok=True)
    exe, src = os.path.abspath(a.sinscal), os.path.abspath(a.source)
    seq = lambda name: os.path.join(src, "data", "sequences", name)
    imu = os.path.join(src, "data", "imus", "navigation_grade.json")
    pages = []

    # 1. The quick start, with everything the report can take.
    qs = os.path.join(work, "quickstart")
    run([exe, "simulate", seq("imupos19.json"), "--imu", imu, "--out", qs, "--seed", "1", "--quiet"])
    run([exe, "calibrate", os.path.join(qs, "run.json"), "--out", os.path.join(work, "result.json"),
         "--history", os.path.join(work, "history.csv"), "--innovations", os.path.join(work, "innovations.csv"),
         "--quiet"], cwd=work)
    run([exe, "noise", os.path.join(qs, "run.json"), "--json", os.path.join(work, "noise.json"),
         "--csv", os.path.join(work, "allan.csv")])
    spec = {"description": "Acceptance of a navigation-grade IMU (example limits, docs/report.md)",
            "unit": {"model": "navigation_grade (simulated)", "serial": "quick start, seed 1"},
            "limits": [{"name": "gyro.bias", "max_expanded": "0.005 deg/h"},
                       {"name": "accelerometer.bias", "max_expanded": "20 ug"},
                       {"name": "gyro.installation", "max_abs": "300 arcsec", "max_sigma": "2 arcsec"},
                       {"name": "gyro.eta_inf", "max_abs": "120 arcsec"},
                       {"name": "navigation.position", "at": "1 h", "max_sigma": "1000 m"}]}
    with open(os.path.join(work, "limits.json"), "w") as f:
        json.dump(spec, f, indent=1)
    report = os.path.join(work, "quickstart.html")
    out = run([exe, "report", "result.json", "--out", report, "--history", "history.csv", "--noise", "noise.json",
               "--allan", "allan.csv", "--spec", "limits.json", "--innovations", "innovations.csv",
               "--trajectory", seq("imupos19.json")], cwd=work).stdout
    print(out.strip())
    pages.append(("quick start", report))

    # 2. A run without a reference attitude.
    nr = os.path.join(work, "no_reference")
    run([exe, "simulate", seq("short.json"), "--imu", imu, "--out", nr, "--seed", "2", "--no-reference", "--quiet"])
    run([exe, "calibrate", os.path.join(nr, "run.json"), "--out", os.path.join(nr, "result.json"),
         "--history", os.path.join(nr, "history.csv"), "--innovations", os.path.join(nr, "innovations.csv"), "--quiet"])
    report = os.path.join(work, "no_reference.html")
    run([exe, "report", os.path.join(nr, "result.json"), "--out", report, "--history", os.path.join(nr, "history.csv"),
         "--innovations", os.path.join(nr, "innovations.csv")])
    pages.append(("no reference", report))

    # 3. A run with glitches (scripts/glitch_demo.py: spikes in imu.csv, bad rows in reference.csv).
    gl = os.path.join(work, "glitches")
    subprocess.run([sys.executable, os.path.join(src, "scripts", "glitch_demo.py"), exe, "--sequence", seq("short.json"),
                    "--imu", imu, "--work", gl], capture_output=True, text=True)
    result = os.path.join(gl, "corrupted", "result.json")
    if not os.path.exists(result):
        sys.exit("FAILED: scripts/glitch_demo.py wrote no result for the corrupted run")
    glitches = json.load(open(result))["glitches"]
    print(f"glitch run: {len(glitches)} glitches in the result")
    if not glitches:
        sys.exit("FAILED: the glitch run has no glitch to show")
    report = os.path.join(work, "glitches.html")
    run([exe, "report", result, "--out", report])
    pages.append(("glitches", report))

    failures = []
    for name, html in pages:
        failures += check_page(html, work, name)
    text = open(pages[0][1]).read()
    # The running NIS of both channels (calibrate --innovations) and the budget along the sequence are
    # on the quick start's page (check_page holds every figure to its ink).
    for figure_id in ("figure-running-nis-velocity", "figure-running-nis-attitude"):
        if f'id="{figure_id}"' not in text:
            failures.append(f"quick start: no figure {figure_id}")
    if "along imupos19.json" not in text:
        failures.append("quick start: no budget along the trajectory")
    if 'id="figure-running-nis-velocity"' not in open(pages[1][1]).read():
        failures.append("no reference: no running NIS figure")
    if re.search(r'<(script|link|img|iframe)[^>]+(src|href)=', text):
        failures.append("quick start: an element that loads a file")
    if a.screenshot:
        profile = tempfile.mkdtemp(prefix="profile_", dir=work)
        p = chromium(profile, "--virtual-time-budget=20000", "--window-size=1240,1754",
                     "--screenshot=" + os.path.abspath(a.screenshot), "file://" + os.path.abspath(pages[0][1]))
        if p.returncode != 0 or not os.path.exists(a.screenshot):
            failures.append(f"screenshot failed: {p.stderr[-2000:]}")
    if not a.keep:
        shutil.rmtree(work, ignore_errors=True)
    for f in failures:
        print("FAILED:", f)
    failed = len({name for name, _ in pages if any(f.startswith(name + ":") for f in failures)})
    print(f"{len(pages) - failed} passed, {failed} failed")
    return 1 if failures else 0


if __name__ == "__main__":
    sys.exit(main())
