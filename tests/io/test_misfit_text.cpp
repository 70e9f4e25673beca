// The sentences of a misfit (io/misfit_text.hpp): each written from the diagnosis's numbers and
// settings, the remedy in the command line's and the config's words.
#include <catch2/catch.hpp>

#include "sinscal/io/misfit_text.hpp"

using namespace sinscal;

TEST_CASE("misfit text: the remedy follows the evidence", "[io][misfit]") {
  MisfitDiagnosis d;
  d.pass = 3;
  d.cause = MisfitCause::motion_term;
  d.nis_after_motion = 40.0;
  d.nis_still = 2.0;
  // The motion terms not yet estimated are named, largest effect first; none left: another cause.
  d.estimated_terms.time_offset = true;
  CHECK_THAT(io::misfit_cause_text(d), Catch::EndsWith("estimate them with --terms size-effect,quadratic-scale-factor"));
  d.estimated_terms.size_effect = d.estimated_terms.quadratic_scale_factor = true;
  CHECK_THAT(io::misfit_cause_text(d), Catch::Contains("the IMU terms are estimated already"));

  d.cause = MisfitCause::table_lever_arm;
  CHECK_THAT(io::misfit_cause_text(d), Catch::Contains("config \"table_lever_arm\""));
  d.table_lever_arm_given = true;
  CHECK_THAT(io::misfit_cause_text(d), Catch::EndsWith("more than the table lever arm given explains"));

  d.cause = MisfitCause::prior_too_tight;
  d.prior_excursion = 7.5;
  CHECK_THAT(io::misfit_cause_text(d), Catch::StartsWith("an estimate ended 7.5 prior sigma"));
  CHECK_THAT(io::misfit_cause_text(d), !Catch::Contains("without a reference"));
  d.self_aligned = true;
  CHECK_THAT(io::misfit_cause_text(d), Catch::Contains(", or without a reference attitude"));
}

TEST_CASE("misfit text: the message of a CalibrationMisfit and of a result not converged", "[io][misfit]") {
  MisfitDiagnosis d;
  d.pass = 2;
  d.finding = MisfitDiagnosis::Finding::gate_rejections;
  d.rejected = 50.0;
  d.innovations = 1000.0;
  d.gate_probability = 0.99999;
  d.cause = MisfitCause::data_jump;
  CHECK(io::misfit_message(d) ==
        "pass 2: the gate rejected 50 of 1000 innovations (a model that fits the data rejects a fraction "
        "1 - gate_probability = 1e-05 of them): a jump in the data or a diverged filter");
  // A result: without a signature the remedies are the terms, and the model when it is not full.
  CHECK_THAT(io::not_converged_explanation(d), Catch::EndsWith("a real-data term left out (--terms)"));
  d.full_model = false;
  CHECK_THAT(io::not_converged_explanation(d), Catch::EndsWith("(--model full)"));

  d.finding = MisfitDiagnosis::Finding::still_moving;
  d.cause = MisfitCause::passes_exhausted;
  d.passes_allowed = 4;
  CHECK_THAT(io::not_converged_explanation(d),
             Catch::Contains("when the 4 passes allowed ran out: allow more (config \"passes\": {\"max\": N})"));

  d.finding = MisfitDiagnosis::Finding::diverged;
  d.cause = MisfitCause::alignment;
  d.divergence = "the covariance is not positive definite";
  CHECK_THAT(io::misfit_message(d), Catch::StartsWith("pass 2: the covariance is not positive definite: without a "
                                                      "reference attitude the likely cause is the initial attitude"));
}
