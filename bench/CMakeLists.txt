# Benchmarks (Google Benchmark). Speed targets are checked here, never in unit tests.

add_executable(bench_mechanization bench_mechanization.cpp)
target_link_libraries(bench_mechanization PRIVATE sinscal_mechanization benchmark::benchmark sinscal_options)

add_executable(bench_navigate bench_navigate.cpp)
target_link_libraries(bench_navigate PRIVATE sinscal_simulator benchmark::benchmark sinscal_options)

add_executable(bench_simulator bench_simulator.cpp)
target_link_libraries(bench_simulator PRIVATE sinscal_simulator benchmark::benchmark sinscal_options)

add_executable(bench_csv bench_csv.cpp)
target_link_libraries(bench_csv PRIVATE sinscal_io benchmark::benchmark sinscal_options)

add_executable(bench_calibrate bench_calibrate.cpp)
target_link_libraries(bench_calibrate PRIVATE sinscal_runs benchmark::benchmark sinscal_options)
target_compile_definitions(bench_calibrate PRIVATE SINSCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(bench_observability bench_observability.cpp)
target_link_libraries(bench_observability PRIVATE sinscal_observability sinscal_io benchmark::benchmark sinscal_options)
target_compile_definitions(bench_observability PRIVATE SINSCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")

add_executable(bench_design bench_design.cpp)
target_link_libraries(bench_design PRIVATE sinscal_design sinscal_io sinscal_runs benchmark::benchmark sinscal_options)
target_compile_definitions(bench_design PRIVATE SINSCAL_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
