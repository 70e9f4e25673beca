# The Python module `sinscal` (python/sinscal/__init__.py over the pybind11 extension _sinscal): a thin
# layer over the libraries. Built by default when the Python 3 development headers, NumPy and pybind11
# (Debian python3-dev, python3-numpy, pybind11-dev) are found; skipped with a message otherwise.
# Importable from the build tree (PYTHONPATH=build/python) and installed to SINSCAL_PYTHON_INSTALL_DIR.
if(NOT DEFINED Python3_EXECUTABLE AND EXISTS /usr/bin/python3)
  # The Debian interpreter, the one pybind11-dev and python3-numpy are packaged for (an interpreter
  # earlier on PATH, e.g. pyenv's, may lack NumPy); -DPython3_EXECUTABLE=... chooses another.
  set(Python3_EXECUTABLE /usr/bin/python3)
endif()
find_package(Python3 COMPONENTS Interpreter Development.Module NumPy)
if(NOT Python3_FOUND OR NOT Python3_NumPy_FOUND)
  message(STATUS "Python 3 development headers or NumPy not found: the Python module is skipped")
  return()
endif()
set(PYBIND11_FINDPYTHON ON)
find_package(pybind11 2.6 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(STATUS "pybind11 not found (Debian pybind11-dev): the Python module is skipped")
  return()
endif()
message(STATUS "Python module sinscal for ${Python3_EXECUTABLE} (${Python3_VERSION})")
set(SINSCAL_PYTHON_MODULE ON PARENT_SCOPE)
set(SINSCAL_PYTHON_EXECUTABLE ${Python3_EXECUTABLE} PARENT_SCOPE)
set(SINSCAL_PYTHON_VERSION "${Python3_VERSION_MAJOR}.${Python3_VERSION_MINOR}" PARENT_SCOPE)
math(EXPR next_minor "${Python3_VERSION_MINOR} + 1")
set(SINSCAL_PYTHON_NEXT_VERSION "${Python3_VERSION_MAJOR}.${next_minor}" PARENT_SCOPE)
set(SINSCAL_PYTHON_INSTALL_DIR lib/python3/dist-packages CACHE STRING
  "Where the Python module is installed, relative to the prefix")

# The extension links the static libraries: they are compiled position-independent (with
# -fno-semantic-interposition, GCC keeps the inlining a PIE build has).
foreach(library sinscal_mechanization sinscal_simulator sinscal_filter sinscal_observability sinscal_design
    sinscal_noise sinscal_io sinscal_runs sinscal_report)
  set_target_properties(${library} PROPERTIES POSITION_INDEPENDENT_CODE ON)
  target_compile_options(${library} PRIVATE $<$<CXX_COMPILER_ID:GNU>:-fno-semantic-interposition>)
endforeach()

set(package_dir ${CMAKE_CURRENT_BINARY_DIR}/sinscal)
# NO_EXTRAS: no link-time optimisation of the module (the libraries are built without it too).
pybind11_add_module(sinscal_python MODULE NO_EXTRAS sinscal_module.cpp ${PROJECT_SOURCE_DIR}/cli/shipped_files.cpp)
set_target_properties(sinscal_python PROPERTIES OUTPUT_NAME _sinscal LIBRARY_OUTPUT_DIRECTORY ${package_dir})
target_include_directories(sinscal_python PRIVATE ${PROJECT_SOURCE_DIR}/cli)
target_compile_definitions(sinscal_python PRIVATE SINSCAL_VERSION="${PROJECT_VERSION}"
  SINSCAL_BUILD_BINARY_DIR="${package_dir}" SINSCAL_SOURCE_DATA_DIR="${PROJECT_SOURCE_DIR}/data")
target_link_libraries(sinscal_python PRIVATE sinscal_runs sinscal_report CLI11::CLI11 sinscal_options ${CMAKE_DL_LIBS})
# The pure-Python part next to the extension, so that build/python is importable as it is installed
# (configure_file: an edit of __init__.py re-runs the copy at the next build).
configure_file(${CMAKE_CURRENT_SOURCE_DIR}/sinscal/__init__.py ${package_dir}/__init__.py COPYONLY)
install(TARGETS sinscal_python LIBRARY DESTINATION ${SINSCAL_PYTHON_INSTALL_DIR}/sinscal)
install(FILES ${CMAKE_CURRENT_SOURCE_DIR}/sinscal/__init__.py DESTINATION ${SINSCAL_PYTHON_INSTALL_DIR}/sinscal)
