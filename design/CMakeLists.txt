# Rotation-program design: a fast covariance scorer of turntable sequences and a search over them.
# Pure maths (no I/O); the table file and the command line live in io/ and cli/.
sinscal_add_library(sinscal_design PUBLIC_DEPS sinscal_filter sinscal_observability)
