# The other tools' formats: the calibration exported in the conventions of Kalibr, OpenVINS, imu_tk,
# PSINS and as JSON or text (export_formats), and PSINS's data files imported as a run (psins_import).
# On io (the readers, writers and number formats) and the mechanization's conventions.
sinscal_add_library(sinscal_interop PUBLIC_DEPS sinscal_io sinscal_mechanization)
