// The real-data terms' names (io/term_names.hpp): the list form read and written back.
#include <catch2/catch.hpp>
#include <stdexcept>

#include "sinscal/io/term_names.hpp"

using namespace sinscal;

TEST_CASE("term names: a list read and written back, all, none, an unknown term", "[io][terms]") {
  const ImuExtraTerms terms = io::parse_imu_extra_terms("size-effect,quadratic-scale-factor,g-sensitivity,time-offset");
  CHECK(terms.size_effect);
  CHECK(terms.quadratic_scale_factor);
  CHECK(terms.g_sensitivity);
  CHECK(terms.time_offset);
  CHECK_FALSE(terms.table_lever_arm);
  CHECK(io::to_string(terms) == "size-effect,quadratic-scale-factor,g-sensitivity,time-offset");
  CHECK(io::to_string(io::parse_imu_extra_terms("all")) == io::to_string(terms));  // "all": the IMU's four
  CHECK(io::to_string(io::parse_imu_extra_terms("table-lever-arm,time-offset")) == "time-offset,table-lever-arm");
  CHECK(io::to_string(io::parse_imu_extra_terms("none")) == "none");
  CHECK_THROWS_WITH(io::parse_imu_extra_terms("size-efect"), Catch::Contains("unknown term 'size-efect'"));
  CHECK_THROWS_AS(io::parse_imu_extra_terms("size-efect"), std::invalid_argument);
}
