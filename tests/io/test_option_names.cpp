// The names of --observe and --model (io/option_names.hpp): each table read and written back, the
// other spellings refused, and the edge's parsers naming the option.
#include <catch2/catch.hpp>

#include "sinscal/io/errors.hpp"
#include "sinscal/io/option_names.hpp"

using namespace sinscal;

TEST_CASE("option names: observations and installation models round trip", "[io][option_names]") {
  for (const Observation observation : {Observation::velocity, Observation::velocity_attitude}) {
    CHECK(io::observation_from_name(io::observation_name(observation)) == observation);
  }
  CHECK(io::observation_name(Observation::velocity_attitude) == "velocity+attitude");
  CHECK(io::observation_names() == std::vector<std::string>{"velocity", "velocity+attitude"});
  CHECK_FALSE(io::observation_from_name("attitude").has_value());

  for (const InstallationModel model : kInstallationModels) {
    CHECK(io::installation_model_from_name(io::installation_model_name(model)) == model);
  }
  CHECK(io::installation_model_name(InstallationModel::lower_triangular) == "lower-triangular");
  CHECK(io::installation_model_name(InstallationModel::gyro_full_accel_lower) == "gyro-full-accel-lower");
  CHECK(io::installation_model_from_name("psins") == InstallationModel::gyro_full_accel_lower);
  CHECK(io::installation_model_from_name("gyro-full-accel-lower") == InstallationModel::gyro_full_accel_lower);
  CHECK(io::installation_model_names() ==
        std::vector<std::string>{"full", "lower-triangular", "misalignment", "gyro-full-accel-lower", "psins"});
  CHECK_FALSE(io::installation_model_from_name("lower_triangular").has_value());
  CHECK_FALSE(io::installation_model_from_name("PSINS").has_value());
  CHECK_FALSE(io::installation_model_from_name("").has_value());
}

TEST_CASE("option names: an unknown name at the edge is an InputError naming the option", "[io][option_names]") {
  CHECK(io::parse_observe_option("velocity") == Observation::velocity);
  CHECK(io::parse_model_option("psins") == InstallationModel::gyro_full_accel_lower);
  CHECK(io::parse_terms_option("time-offset").time_offset);
  CHECK_THROWS_WITH(io::parse_observe_option("attitude"),
                    "observe: expected velocity or velocity+attitude, got 'attitude'");
  CHECK_THROWS_WITH(io::parse_model_option("upper-triangular"),
                    "model: expected full, lower-triangular, misalignment or gyro-full-accel-lower (psins), got "
                    "'upper-triangular'");
  CHECK_THROWS_WITH(io::parse_terms_option("no-such-term"), Catch::StartsWith("terms: unknown term 'no-such-term'"));
  CHECK_THROWS_AS(io::parse_model_option(""), io::InputError);
}
