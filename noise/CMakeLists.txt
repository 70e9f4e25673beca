# IMU noise identification: dwell detection, overlapping Allan variance, IEEE Std 952 term fits.
# Pure maths, no I/O.
sinscal_add_library(sinscal_noise PUBLIC_DEPS sinscal_mechanization)
