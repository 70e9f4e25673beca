#include "sinscal/io/misfit_text.hpp"

#include <sstream>

namespace sinscal::io {

namespace {

constexpr const char* kAlignmentHint =
    "without a reference attitude the likely cause is the initial attitude: the coarse alignment over the first "
    "rest interval, or rest intervals that take in motion (check reference.rest_intervals of a result, give "
    "config \"rest_detection\" thresholds)";

// A number for messages to `digits` significant digits, no trailing zeros (5.99, not 5.990000).
std::string number_text(double x, int digits = 12) {
  std::ostringstream text;
  text.precision(digits);
  text << x;
  return text.str();
}

// The --terms that fit velocity errors appearing with each turn, among those not yet estimated,
// largest effect first on a turntable: inner lever arms (|omega|^2 r while turning), a time offset
// between the triads (omega x f while turning), the quadratic scale factor (a new bias in each
// orientation).
std::string motion_terms_hint(const ImuExtraTerms& terms) {
  std::string missing;
  const auto add = [&missing](bool on, const char* name) {
    if (!on) missing += std::string(missing.empty() ? "" : ",") + name;
  };
  add(terms.size_effect, "size-effect");
  add(terms.time_offset, "time-offset");
  add(terms.quadratic_scale_factor, "quadratic-scale-factor");
  if (missing.empty()) {
    return ": the IMU terms are estimated already - a table lever arm (term table-lever-arm) or a table that "
           "does not stop where the rest detection says";
  }
  return " (inner lever arms of the accelerometers, a time offset between the triads, a quadratic scale "
         "factor): estimate them with --terms " + missing;
}

std::string gate_rejections_text(const MisfitDiagnosis& d) {
  return "the gate rejected " + number_text(d.rejected) + " of " + number_text(d.innovations) +
         " innovations (a model that fits the data rejects a fraction 1 - gate_probability = " +
         number_text(1.0 - d.gate_probability, 3) + " of them)";
}

// No signature of a cause (a jump in the data, or an alignment without motion in the rest intervals).
bool without_signature(const MisfitDiagnosis& d) {
  return d.cause == MisfitCause::data_jump || (d.cause == MisfitCause::alignment && d.turning_epochs == 0);
}

}  // namespace

std::string misfit_cause_text(const MisfitDiagnosis& d) {
  switch (d.cause) {
    case MisfitCause::alignment:
      if (d.turning_epochs == 0) return kAlignmentHint;
      return std::to_string(d.turning_epochs) +
             " zero-velocity epochs inside the rest intervals have the table turning (rate above 0.1 deg/s); " +
             kAlignmentHint;
    case MisfitCause::table_lever_arm:
      return "a jump in the data or a diverged filter; the velocity innovations are largest while the table turns "
             "(NIS per dof " +
             number_text(d.nis_turning) + " turning, " + number_text(d.nis_still) +
             " still): the IMU point moves with the table" +
             (d.table_lever_arm_given ? ", more than the table lever arm given explains"
                                      : " - if it is off the table's rotation centre, give its lever arm (config "
                                        "\"table_lever_arm\": {\"value_m\": [x, y, z]}) or estimate it (term "
                                        "table-lever-arm)");
    case MisfitCause::prior_too_tight:
      return "an estimate ended " + number_text(d.prior_excursion) +
             " prior sigma from its initial value: the priors are too tight for this IMU (config \"prior\"; "
             "the defaults are for a navigation-grade IMU)" +
             (d.self_aligned ? std::string(", or ") + kAlignmentHint : std::string());
    case MisfitCause::motion_term:
      return "the velocity innovations are largest right after the turns (NIS per dof " +
             number_text(d.nis_after_motion) + " in the first " + number_text(kAfterMotionWindow) +
             " s after motion, " + number_text(d.nis_still) +
             " at rest): a term acting while the table turns is not modelled" + motion_terms_hint(d.estimated_terms);
    case MisfitCause::passes_exhausted:
      return "the estimates were still moving when the " + std::to_string(d.passes_allowed) +
             " passes allowed ran out: allow more (config \"passes\": {\"max\": N})";
    case MisfitCause::data_jump:
      break;
  }
  return "a jump in the data or a diverged filter";
}

std::string misfit_message(const MisfitDiagnosis& d) {
  std::string finding;
  switch (d.finding) {
    case MisfitDiagnosis::Finding::gate_rejections:
      finding = gate_rejections_text(d);
      break;
    case MisfitDiagnosis::Finding::diverged:
      finding = d.divergence;
      break;
    default:
      finding = "the innovations are inconsistent with the covariance (NIS per dof: velocity " +
                number_text(d.velocity_nis) + ", attitude " + number_text(d.attitude_nis) +
                ", largest forced update " + number_text(d.largest_forced_nis) + "; expected about 1)";
      break;
  }
  return "pass " + std::to_string(d.pass) + ": " + finding + ": " + misfit_cause_text(d);
}

std::string not_converged_explanation(const MisfitDiagnosis& d) {
  switch (d.finding) {
    case MisfitDiagnosis::Finding::gate_rejections:
      return gate_rejections_text(d) + ": " +
             (d.cause != MisfitCause::data_jump
                  ? misfit_cause_text(d)
                  : std::string("outliers in the data, or a model that does not fit: a real-data term left out (--terms)") +
                        (d.full_model ? std::string()
                                      : ", or an installation model that cannot represent the installation (--model full)"));
    case MisfitDiagnosis::Finding::not_fitting:
      return "the innovations do not fit the covariance (NIS per dof " + number_text(d.fit_nis) +
             ", a consistent filter about 1; above " + number_text(d.converged_nis_bound) +
             " the result is not called converged): " +
             (without_signature(d) ? std::string("the noise settings are too small for these data, or a "
                                                 "term is left out (--terms)")
                                   : misfit_cause_text(d));
    case MisfitDiagnosis::Finding::still_moving:
      return "the innovations fit the data, " + misfit_cause_text(d);
    default:
      return misfit_cause_text(d);
  }
}

}  // namespace sinscal::io
