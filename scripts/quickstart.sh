#!/usr/bin/env bash
# Quick start: install the Debian packages, build sinscal, and run the main job on the shipped
# defaults. Usage (from the repository root): bash scripts/quickstart.sh
set -euo pipefail
cd "$(dirname "$0")/.."

PACKAGES=(cmake g++ make libeigen3-dev libboost-dev nlohmann-json3-dev catch2 libcli11-dev libfast-float-dev libbenchmark-dev)
# The Debian package (cpack -G DEB; tests/install): dpkg-shlibdeps and file find its dependencies.
PACKAGES+=(dpkg-dev file)
# The Python module (python/, pybind11) and its tests (tests/python, pytest).
PACKAGES+=(python3-dev python3-numpy pybind11-dev python3-pytest)
# The report (sinscal report): OpenSSL's SHA-256 of the inputs, and headless Chromium with its driver
# for the test that opens the reports in a real browser (tests/report).
PACKAGES+=(libssl-dev chromium chromium-driver)
# The reference calibrations of the real hand sessions (scripts/hand_session_reference.py: least squares).
PACKAGES+=(python3-scipy)
# The function-size check of the production code (tests/lint: clang-tidy readability-function-size).
PACKAGES+=(clang-tidy)
# Python 3 for the notebooks (notebooks/, run by the test suite with jupyter nbconvert --execute).
PACKAGES+=(jupyter-nbconvert python3-nbformat python3-ipykernel python3-matplotlib python3-numpy python3-pandas)
# The target tools' own readers of the exports, used by the tests: OpenCV's FileStorage (OpenVINS)
# and PyYAML (Kalibr); ROS's own rosbag writes the bags `sinscal import rosbag` is tested on.
# Installed without their recommendations (OpenCV's pull in a desktop stack).
READER_PACKAGES=(libopencv-core-dev python3-yaml python3-rosbag python3-sensor-msgs)
SUDO=""
if [ "$(id -u)" -ne 0 ]; then SUDO="sudo"; fi
missing() {
  for p in "$@"; do
    dpkg-query -W -f='${Status}' "$p" 2>/dev/null | grep -q "install ok installed" || echo "$p"
  done
}
missing_packages=($(missing "${PACKAGES[@]}"))
missing_readers=($(missing "${READER_PACKAGES[@]}"))
if [ "${#missing_packages[@]}" -gt 0 ] || [ "${#missing_readers[@]}" -gt 0 ]; then
  $SUDO apt-get update -q
fi
if [ "${#missing_packages[@]}" -gt 0 ]; then
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q "${missing_packages[@]}"
fi
if [ "${#missing_readers[@]}" -gt 0 ]; then
  DEBIAN_FRONTEND=noninteractive $SUDO apt-get install -y -q --no-install-recommends "${missing_readers[@]}"
fi

cmake -S . -B build -DCMAKE_BUILD_TYPE=Release
cmake --build build -j"$(nproc)"

# The main job: simulate the shipped 19-position sequence with the shipped navigation-grade IMU,
# calibrate it (velocity + attitude observations, full installation model), print the result
# table with the errors against the simulator's truth, write the JSON result and the history.
mkdir -p out
./build/cli/sinscal simulate data/sequences/imupos19.json --imu data/imus/navigation_grade.json \
  --out out/imupos19 --seed 1 --quiet
./build/cli/sinscal calibrate out/imupos19/run.json --out out/result.json \
  --history out/history.csv --truth out/imupos19/truth.json
