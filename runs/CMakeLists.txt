# The commands' runs as library calls (calibrate, simulate, observability, noise, design, compensate),
# shared by the CLI and the Python module, and what only they use: the CSV files as the calibrator's
# sources, the glitch pre-scan, the design's table file. On top of io and the math libraries.
sinscal_add_library(sinscal_runs PUBLIC_DEPS sinscal_io sinscal_filter sinscal_simulator sinscal_observability
  sinscal_design sinscal_noise sinscal_campaign)
# The calibrate run reads its data sources ahead in worker threads (prefetching_source.hpp).
find_package(Threads REQUIRED)
target_link_libraries(sinscal_runs PUBLIC Threads::Threads)
