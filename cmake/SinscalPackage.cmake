# The Debian package: `cpack -G DEB` in the build folder writes sinscal_<version>_<arch>.deb with
# everything `cmake --install` puts under /usr. Runtime dependencies: the shared libraries the
# executable links (found by dpkg-shlibdeps: libc6, libstdc++6, libgcc-s1; Eigen, Boost.Odeint,
# nlohmann_json, CLI11 and fast_float are header-only and compiled in) and, with the Python module,
# python3 and python3-numpy.
set(CPACK_PACKAGE_NAME sinscal)
set(CPACK_PACKAGE_VENDOR "sinscal")
set(CPACK_PACKAGE_DESCRIPTION_SUMMARY "system-level calibration of strapdown inertial navigation systems")
set(CPACK_PACKAGE_DESCRIPTION "sinscal replays turntable runs of a strapdown IMU (recorded or simulated) \
through an error-state Kalman filter and estimates the biases, scale factors and full installation \
matrices of both triads; it decomposes the installation matrices, analyses the observability of a \
rotation sequence and exports calibrations in the conventions of other tools. The package holds the \
sinscal executable and its man page, the shipped sequences and IMU specs, the documentation, the \
static libraries with their headers and CMake package, and (when built with it) the Python module.")
set(CPACK_PACKAGE_CONTACT "sinscal maintainers <sinscal@localhost>")
set(CPACK_PACKAGING_INSTALL_PREFIX /usr)
set(CPACK_GENERATOR DEB)
set(CPACK_DEBIAN_FILE_NAME DEB-DEFAULT)
set(CPACK_DEBIAN_PACKAGE_SECTION science)
set(CPACK_DEBIAN_PACKAGE_SHLIBDEPS ON)
# The C++ package's headers include these header-only libraries (find_package(sinscal) finds them).
set(CPACK_DEBIAN_PACKAGE_SUGGESTS "libeigen3-dev, libboost-dev, nlohmann-json3-dev")
set(CPACK_STRIP_FILES ON)
if(SINSCAL_PYTHON_MODULE)
  # The extension is built for one Python minor version (its ABI): python3 of that version.
  set(CPACK_DEBIAN_PACKAGE_DEPENDS
    "python3 (>= ${SINSCAL_PYTHON_VERSION}), python3 (<< ${SINSCAL_PYTHON_NEXT_VERSION}), python3-numpy")
endif()
include(CPack)
