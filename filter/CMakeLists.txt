# The calibration filter: error-state layout, error model (F, H), Kalman core, the replay. Pure maths.
sinscal_add_library(sinscal_filter PUBLIC_DEPS sinscal_mechanization)
