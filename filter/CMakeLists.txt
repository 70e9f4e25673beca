# The calibration filter: error-state layout, error model (F, H), Kalman core, the replay. Pure maths.
sinscal_add_library(sinscal_filter PUBLIC_DEPS sinscal_mechanization)
# The calibrator reads its data sources ahead in worker threads (prefetching_source.hpp).
find_package(Threads REQUIRED)
target_link_libraries(sinscal_filter PUBLIC Threads::Threads)
