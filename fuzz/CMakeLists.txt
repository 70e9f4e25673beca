# libFuzzer targets of the file readers (docs/trust.md "Fuzzing"): one executable fuzz_<reader> per
# entry of fuzz/fuzz_readers.hpp, built with clang's -fsanitize=fuzzer,address,undefined.
#
#   cmake -S . -B build-fuzz -DCMAKE_CXX_COMPILER=clang++ -DSINSCAL_FUZZ=ON \
#         -DSINSCAL_BUILD_TESTS=OFF -DSINSCAL_BUILD_BENCH=OFF
#   cmake --build build-fuzz -j2 --target sinscal_fuzzers
#   bash scripts/fuzz_smoke.sh            (the CI run; FUZZ_SECONDS=600 for a longer campaign)
if(NOT CMAKE_CXX_COMPILER_ID MATCHES "Clang")
  message(FATAL_ERROR "SINSCAL_FUZZ=ON needs clang++ (libFuzzer): configure with -DCMAKE_CXX_COMPILER=clang++")
endif()

# Every sinscal target links sinscal_options: the libraries get libFuzzer's coverage
# instrumentation and both sanitizers; only the fuzz executables link the libFuzzer main.
target_compile_options(sinscal_options INTERFACE -fsanitize=fuzzer-no-link,address,undefined
  -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
target_link_options(sinscal_options INTERFACE -fsanitize=address,undefined)

set(SINSCAL_FUZZ_READERS imu_csv reference_csv params_json sequence_json imu_spec_json run_manifest
  calibration_config)
add_custom_target(sinscal_fuzzers)
foreach(reader IN LISTS SINSCAL_FUZZ_READERS)
  add_executable(fuzz_${reader} fuzz_target.cpp)
  target_compile_definitions(fuzz_${reader} PRIVATE SINSCAL_FUZZ_READER=${reader})
  target_link_libraries(fuzz_${reader} PRIVATE sinscal_io sinscal_options)
  target_link_options(fuzz_${reader} PRIVATE -fsanitize=fuzzer)
  add_dependencies(sinscal_fuzzers fuzz_${reader})
endforeach()

# The number conversion of the CSV readers against std::from_chars (a differential target, no file).
# Header-only: it needs the io headers and fast_float, not the io library.
add_executable(fuzz_decimal fuzz_decimal.cpp)
target_include_directories(fuzz_decimal PRIVATE ${PROJECT_SOURCE_DIR}/io/include)
target_link_libraries(fuzz_decimal PRIVATE FastFloat::fast_float sinscal_options)
target_link_options(fuzz_decimal PRIVATE -fsanitize=fuzzer)
add_dependencies(sinscal_fuzzers fuzz_decimal)
