// PSINS's 19-position demo without a reference attitude (psins19_scenario.hpp, no noise): with the
// terms the data hold, every group's largest error in the accelerometer frame is no larger than
// PSINS sysclbt's on the same data; with a term left out, or with an alignment over data that take
// in the first turn, the run fails and names the cause.
#include <catch2/catch.hpp>

#include <string>

#include "psins19_scenario.hpp"
#include "sinscal/io/misfit_text.hpp"
#include "sinscal/filter/no_reference.hpp"
#include "sinscal/io/term_names.hpp"

using namespace sinscal;
using namespace sinscal::test;

namespace {

constexpr double kThreeSigma = 3.0;
constexpr std::uint64_t kSeed = 19;  // the spec is fixed and noise-free: the seed changes nothing

// PSINS sysclbt's largest error per group on the demo's data (the numbers of the PSINS comparison
// in docs/reference_formats.md), SI: ppm and arcsec-as-ppm of Kg/Ka entries [-], eb [rad/s],
// db [m/s^2], Ka2 [1/(m/s^2)], inner lever arms [m], tGA [s].
constexpr double kPsinsKgDiagonal = 0.19 * kPpm;
constexpr double kPsinsKgOffDiagonal = 0.40 * kPpm;
constexpr double kPsinsEb = 0.0031 * kDegPerHour;
constexpr double kPsinsKaDiagonal = 0.27 * kPpm;
constexpr double kPsinsKaLower = 0.40 * kPpm;
constexpr double kPsinsDb = 0.26 * kMicroG;
constexpr double kPsinsKa2 = 0.34 * kMicroG / (9.80665 * 9.80665);
constexpr double kPsinsLeverArm = 0.29e-3;
constexpr double kPsinsTga = 0.13e-6;

CalibrationConfig demo_config(const std::string& terms) {
  CalibrationConfig config;
  config.site = psins19_sequence().site;
  config.extra_terms = io::parse_imu_extra_terms(terms);
  return config;
}

double largest(const Eigen::VectorXd& v) { return v.cwiseAbs().maxCoeff(); }

// The off-diagonal entries of dC in kInstallationEntries order.
Eigen::VectorXd off_diagonal(const Matrix3& dC) {
  Eigen::VectorXd v(static_cast<Eigen::Index>(kInstallationEntries.size()));
  for (std::size_t n = 0; n < kInstallationEntries.size(); ++n) {
    v(static_cast<Eigen::Index>(n)) = dC(kInstallationEntries[n].first, kInstallationEntries[n].second);
  }
  return v;
}

// The message and cause of the CalibrationMisfit of a run (empty message: the run succeeded).
std::pair<std::string, MisfitCause> misfit_of(const CalibrationConfig& config, const SimulatedRun& run) {
  VectorImuSource imu(run.imu);
  try {
    (void)calibrate_without_reference(config, imu);
  } catch (const CalibrationMisfit& e) {
    return {io::misfit_message(e.diagnosis()), e.cause()};
  }
  return {"", MisfitCause::data_jump};
}

}  // namespace

TEST_CASE("no reference, PSINS's 19-position demo: converged, within 3 sigma, every group at least as good as PSINS",
          "[calibrator][no_reference][psins]") {
  const ImuSpec spec = psins_demo_spec();
  const SimulatedRun run = simulate_run(psins19_sequence(), spec, kSeed, false);
  VectorImuSource imu(run.imu);
  const CalibrationResult result =
      calibrate_without_reference(demo_config("size-effect,quadratic-scale-factor,time-offset"), imu);
  CHECK(result.converged);
  CHECK_FALSE(result.misfit.has_value());

  const AccelerometerFrameComparison frame = in_accelerometer_frame(result, run.truth);
  REQUIRE(frame.truth.has_value());
  const auto error = [&](const TriadErrors& e, const TriadErrors& t) {
    return TriadParamVector(pack(e) - pack(t));
  };
  const TriadParamVector g = error(frame.estimate.gyro, frame.truth->gyro);
  const TriadParamVector a = error(frame.estimate.accelerometer, frame.truth->accelerometer);
  const TriadParamVector g_sigma = pack(frame.sigma.gyro);
  const TriadParamVector a_sigma = pack(frame.sigma.accelerometer);
  for (int i = 0; i < TriadParam::size; ++i) {
    INFO("parameter " << i << ": gyro error/sigma " << g(i) / g_sigma(i) << ", accelerometer " << a(i) / a_sigma(i));
    CHECK(std::abs(g(i)) < kThreeSigma * g_sigma(i));
    // The accelerometer's upper entries are zero by the frame's definition (sigma 0).
    if (a_sigma(i) > 0.0) CHECK(std::abs(a(i)) < kThreeSigma * a_sigma(i));
  }
  CHECK(largest(g.segment<3>(TriadParam::scale_factor_error)) <= kPsinsKgDiagonal);
  CHECK(largest(g.segment<6>(TriadParam::installation)) <= kPsinsKgOffDiagonal);
  CHECK(largest(g.segment<3>(TriadParam::bias)) <= kPsinsEb);
  CHECK(largest(a.segment<3>(TriadParam::scale_factor_error)) <= kPsinsKaDiagonal);
  CHECK(largest(a.segment<6>(TriadParam::installation)) <= kPsinsKaLower);
  CHECK(largest(a.segment<3>(TriadParam::bias)) <= kPsinsDb);

  const ImuExtraErrors& e = result.extra_estimate;
  const ImuExtraErrors& truth = spec.extra;
  CHECK(largest(e.accel_quadratic_scale_factor - truth.accel_quadratic_scale_factor) <= kPsinsKa2);
  CHECK(largest(off_diagonal(e.accel_lever_arm - truth.accel_lever_arm)) <= kPsinsLeverArm);
  CHECK(std::abs(e.time_offset - truth.time_offset) <= kPsinsTga);
}

// [slow]: four calibrations of the 40-min demo, beyond the 600 s test timeout under the sanitizers.
TEST_CASE("no reference, PSINS's demo with a term left out: the run fails and names the --terms that fit",
          "[calibrator][no_reference][psins][slow]") {
  const SimulatedRun run = simulate_run(psins19_sequence(), psins_demo_spec(), kSeed, false);
  struct Case {
    const char* terms;
    const char* suggested;
  };
  for (const Case& c : {Case{"none", "--terms size-effect,time-offset,quadratic-scale-factor"},
                        Case{"size-effect,quadratic-scale-factor", "--terms time-offset"},
                        Case{"quadratic-scale-factor,time-offset", "--terms size-effect"},
                        Case{"size-effect,time-offset", "--terms quadratic-scale-factor"}}) {
    const auto [message, cause] = misfit_of(demo_config(c.terms), run);
    INFO("terms " << c.terms << ": " << message);
    REQUIRE_FALSE(message.empty());
    CHECK(cause == MisfitCause::motion_term);
    CHECK_THAT(message, Catch::Contains("largest right after the turns"));
    CHECK_THAT(message, Catch::EndsWith(c.suggested));
  }
}

TEST_CASE("no reference, PSINS's demo aligned over data that run into the first turn: the run fails and names the alignment",
          "[calibrator][no_reference][psins]") {
  // The first turn starts 0.41 s after the trimmed end of the first rest interval (69.34 s; the
  // ramp reaches 10 deg/s in 0.5 s). Aligning up to 0.6 s or 1.5 s later takes in part of it, as a
  // rest detection with a threshold far above the table's motion did (heading 2.2 deg off on
  // error-free data). The shorter one leaves estimates hundreds of prior sigma off (the message
  // names the priors and the alignment), the longer one breaks the covariance down (the alignment).
  const SimulatedRun run = simulate_run(psins19_sequence(), psins_demo_spec(), kSeed, false);
  const CalibrationConfig config = demo_config("size-effect,quadratic-scale-factor,time-offset");
  for (const double into_turn : {0.6, 1.5}) {  // [s]
    VectorImuSource imu(run.imu);
    NoReferenceAlignment aligned = align_without_reference(config, imu);
    const double t_end = aligned.alignment_interval.t_end + into_turn;
    aligned.alignment_interval.t_end = t_end;
    aligned.rest.front().t_end = t_end;
    aligned.dtheta_sum.setZero();
    aligned.dv_sum.setZero();
    for (std::size_t k = 1; k < run.imu.size() && run.imu[k].t <= t_end; ++k) {
      aligned.dtheta_sum += run.imu[k].dtheta;
      aligned.dv_sum += run.imu[k].dv;
    }
    aligned.span = t_end - run.imu.front().t;
    aligned.q_n_b0 = align_at(config, aligned, config.initial.gyro, config.initial.accel).q_n_b;
    ImuSourceFrom filter_imu(imu, t_end);
    filter_imu.rewind();
    std::string message;
    MisfitCause cause = MisfitCause::data_jump;
    try {
      (void)calibrate(no_reference_filter_config(config, aligned), filter_imu, SelfAlignmentAtRest{aligned});
    } catch (const CalibrationMisfit& e) {
      message = io::misfit_message(e.diagnosis());
      cause = e.cause();
    }
    INFO("aligned " << into_turn << " s into the turn: " << message);
    REQUIRE_FALSE(message.empty());
    CHECK((cause == MisfitCause::alignment || cause == MisfitCause::prior_too_tight));
    if (into_turn > 1.0) CHECK(cause == MisfitCause::alignment);
    CHECK_THAT(message, Catch::Contains("the coarse alignment over the first rest interval"));
  }
}
