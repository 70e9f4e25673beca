// The sentences of a misfit (filter/result.hpp MisfitDiagnosis): what the last pass showed, its
// likely cause and the remedy in the words of the command line and the calibration config. Written
// here once, for `sinscal calibrate`'s messages, the result file's "not_converged" and Python alike.
#pragma once

#include <string>

#include "sinscal/filter/result.hpp"

namespace sinscal::io {

/// The likely cause and its remedy ("the priors are too tight for this IMU (config \"prior\"; ...").
std::string misfit_cause_text(const MisfitDiagnosis& diagnosis);

/// The message of a CalibrationMisfit: "pass N: FINDING: CAUSE".
std::string misfit_message(const MisfitDiagnosis& diagnosis);

/// Why a returned result is not converged (the result file's not_converged.explanation).
std::string not_converged_explanation(const MisfitDiagnosis& diagnosis);

}  // namespace sinscal::io
