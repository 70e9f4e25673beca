// StateLayout: the SPEC layouts and the optional state groups appended after the triads.
#include <catch2/catch.hpp>

#include "sinscal/io/option_names.hpp"
#include "sinscal/filter/calibrator.hpp"
#include "sinscal/filter/state_layout.hpp"
#include "sinscal/mechanization/polar_decomposition.hpp"

#include <cmath>

using namespace sinscal;

TEST_CASE("state layout: the SPEC layouts have no optional groups", "[state_layout]") {
  const StateLayout full(InstallationModel::full);
  CHECK(full.size() == kSpecFullModelStates);
  CHECK(full.groups().empty());
  CHECK(full.groups_offset() == full.size());
  CHECK(full.groups_size() == 0);
  CHECK(full.names().back() == "accelerometer.installation[2][1]");
  CHECK(StateLayout(InstallationModel::misalignment).size() == 24);
  CHECK(StateLayout(InstallationModel::lower_triangular).size() == 24);
  // The default calibration layout is the SPEC one.
  CalibrationConfig config;
  config.model = InstallationModel::misalignment;
  CHECK(calibration_layout(config).names() == StateLayout(InstallationModel::misalignment).names());
}

TEST_CASE("state layout: groups are appended with names, offsets and priors", "[state_layout]") {
  StateLayout layout(InstallationModel::misalignment);
  const int first = layout.add_group("a", Quantity::lever_arm, {"a[0]", "a[1]"}, Eigen::Vector2d(1.0, 2.0));
  const int second = layout.add_group("b", Quantity::time_offset, {"b"}, Eigen::VectorXd::Constant(1, 3.0),
                                      Eigen::VectorXd::Constant(1, 0.5));
  CHECK(first == 24);
  CHECK(second == 26);
  CHECK(layout.size() == 27);
  CHECK(layout.parameter_size() == 21);
  CHECK(layout.groups_offset() == 24);
  CHECK(layout.groups_size() == 3);
  CHECK(layout.names()[25] == "a[1]");
  CHECK(layout.names()[26] == "b");
  REQUIRE(layout.find_group("b") != nullptr);
  CHECK(layout.find_group("b")->offset == 26);
  CHECK(layout.find_group("b")->initial(0) == 0.5);
  CHECK(layout.find_group("a")->initial == Eigen::Vector2d::Zero());
  CHECK(layout.find_group("c") == nullptr);
  // The triads are where they were.
  CHECK(layout.gyro().offset == NavIdx::size);
  CHECK(layout.accelerometer().offset == NavIdx::size + 9);

  const Eigen::MatrixXd P0 = prior_covariance(layout, CalibrationConfig{});
  CHECK(P0(25, 25) == 4.0);
  CHECK(P0(26, 26) == 9.0);
}

TEST_CASE("state layout: bad groups are rejected", "[state_layout]") {
  StateLayout layout(InstallationModel::full);
  layout.add_group("a", Quantity::lever_arm, {"a"}, Eigen::VectorXd::Ones(1));
  CHECK_THROWS_AS(layout.add_group("a", Quantity::lever_arm, {"x"}, Eigen::VectorXd::Ones(1)), std::invalid_argument);
  CHECK_THROWS_AS(layout.add_group("", Quantity::lever_arm, {"x"}, Eigen::VectorXd::Ones(1)), std::invalid_argument);
  CHECK_THROWS_AS(layout.add_group("c", Quantity::lever_arm, {"gyro.bias[0]"}, Eigen::VectorXd::Ones(1)), std::invalid_argument);
  CHECK_THROWS_AS(layout.add_group("d", Quantity::lever_arm, {"d0", "d1"}, Eigen::VectorXd::Ones(1)), std::invalid_argument);
  CHECK_THROWS_AS(layout.add_group("e", Quantity::lever_arm, {"e"}, Eigen::VectorXd::Zero(1)), std::invalid_argument);
  CHECK_THROWS_AS(layout.add_group("f", Quantity::lever_arm, {}, Eigen::VectorXd()), std::invalid_argument);
  std::vector<std::string> many;
  for (int i = 0; i < kMaxStates; ++i) many.push_back("m" + std::to_string(i));
  CHECK_THROWS_AS(layout.add_group("m", Quantity::lever_arm, many, Eigen::VectorXd::Ones(kMaxStates)), std::invalid_argument);
  CHECK(layout.size() == kSpecFullModelStates + 1);  // the failed additions left no trace
  CHECK(layout.quantities().size() == layout.names().size());
}

TEST_CASE("state layout: every state has the quantity its name says", "[state_layout]") {
  for (const InstallationModel model :
       {InstallationModel::full, InstallationModel::lower_triangular, InstallationModel::misalignment}) {
    StateLayout layout(model);
    layout.add_group("table_lever_arm", Quantity::lever_arm, {"t[0]", "t[1]"}, Eigen::Vector2d(1.0, 1.0));
    layout.add_group("time_offset", Quantity::time_offset, {"time_offset"}, Eigen::VectorXd::Ones(1));
    REQUIRE(layout.quantities().size() == layout.names().size());
    CHECK(layout.find_group("time_offset")->quantity == Quantity::time_offset);
    for (std::size_t i = 0; i < layout.names().size(); ++i) {
      const std::string& name = layout.names()[i];
      const auto starts = [&](const char* prefix) { return name.rfind(prefix, 0) == 0; };
      Quantity expected = Quantity::installation;  // installation entries, misalignment angles
      if (starts("attitude_error")) expected = Quantity::attitude;
      if (starts("velocity_error")) expected = Quantity::velocity;
      if (starts("gyro.bias")) expected = Quantity::gyro_bias;
      if (starts("accelerometer.bias")) expected = Quantity::accelerometer_bias;
      if (name.find(".scale_factor_error") != std::string::npos) expected = Quantity::scale_factor;
      if (starts("t[")) expected = Quantity::lever_arm;
      if (starts("time_offset")) expected = Quantity::time_offset;
      INFO(name);
      CHECK(layout.quantities()[i] == expected);
    }
  }
}

namespace {
// The functional is linear in dx and the first-order angles are linear in dC: equal to round-off.
constexpr double kFunctionalRoundOff = 1e-15;
}  // namespace

TEST_CASE("misalignment functionals: c . dx equals the first-order misalignment angles of the states",
          "[state_layout][misalignment]") {
  for (const InstallationModel model : {InstallationModel::full, InstallationModel::lower_triangular,
                                       InstallationModel::misalignment, InstallationModel::gyro_full_accel_lower}) {
    const StateLayout layout(model);
    // A state vector with distinct entries of the order of installation errors (1e-4 rad).
    Eigen::VectorXd dx(layout.size());
    for (int i = 0; i < layout.size(); ++i) dx(i) = 1e-4 * std::sin(1.0 + 0.7 * i);
    const TriadErrors gyro = unpack(layout.gyro().J_param_state *
                                    dx.segment(layout.gyro().offset, layout.gyro().size));
    const TriadErrors accel = unpack(layout.accelerometer().J_param_state *
                                     dx.segment(layout.accelerometer().offset, layout.accelerometer().size));
    const Vector3 eta_g = first_order_angles(gyro.installation).eta;
    const Vector3 eta_a = first_order_angles(accel.installation).eta;
    for (int k = 0; k < 3; ++k) {
      INFO("model " << io::installation_model_name(model) << " axis " << k);
      const double common = misalignment_functional(layout, MisalignmentCombination::common, k).dot(dx);
      const double differential =
          misalignment_functional(layout, MisalignmentCombination::differential, k).dot(dx);
      CHECK(std::abs(common - 0.5 * (eta_g(k) + eta_a(k))) < kFunctionalRoundOff);
      CHECK(std::abs(differential - (eta_g(k) - eta_a(k))) < kFunctionalRoundOff);
    }
  }
}

TEST_CASE("state layout: the PSINS model, gyro full and accelerometer lower-triangular", "[state_layout]") {
  const StateLayout layout(InstallationModel::gyro_full_accel_lower);
  const StateLayout full(InstallationModel::full);
  const StateLayout lower(InstallationModel::lower_triangular);
  CHECK(layout.model() == InstallationModel::gyro_full_accel_lower);
  CHECK(layout.size() == NavIdx::size + TriadParam::size + 9);  // 27: 12 gyro states, 9 accelerometer states
  // Each triad is the block of its own model, with the SPEC state names.
  CHECK(layout.gyro().names == full.gyro().names);
  CHECK(layout.gyro().J_param_state == full.gyro().J_param_state);
  CHECK(layout.accelerometer().offset == NavIdx::size + TriadParam::size);
  CHECK(layout.accelerometer().J_param_state == lower.accelerometer().J_param_state);
  CHECK(layout.accelerometer().names == lower.accelerometer().names);
  CHECK(layout.names().back() == "accelerometer.installation[2][1]");
  for (const std::string& name : layout.accelerometer().names) {
    INFO(name);
    CHECK(name.find("installation[0][") == std::string::npos);  // nothing above the diagonal
    CHECK(name.find("installation[1][2]") == std::string::npos);
  }
  // The accelerometer block maps onto the lower entries of dC only: the upper rows of J are zero.
  const TriadStateMap& J = layout.accelerometer().J_param_state;
  for (std::size_t n = 0; n < kInstallationEntries.size(); ++n) {
    const auto [i, j] = kInstallationEntries[n];
    const double column_sum = J.row(TriadParam::installation + static_cast<int>(n)).cwiseAbs().sum();
    INFO("dC(" << i << "," << j << ")");
    CHECK(column_sum == (i > j ? 1.0 : 0.0));
  }
  // Groups still append after the triads.
  StateLayout with_group(InstallationModel::gyro_full_accel_lower);
  CHECK(with_group.add_group("g", Quantity::lever_arm, {"g[0]"}, Eigen::VectorXd::Ones(1)) == 27);
}

TEST_CASE("installation models: the per-triad resolution and the SPEC compensation models (names: tests/io)",
          "[state_layout]") {
  CHECK(triad_installation_model(InstallationModel::gyro_full_accel_lower, false) == InstallationModel::full);
  CHECK(triad_installation_model(InstallationModel::gyro_full_accel_lower, true) == InstallationModel::lower_triangular);
  for (const InstallationModel model : kInstallationModels) {
    CHECK(triad_installation_model(model, false) == model);
    CHECK(triad_installation_model(model, true) == model);
  }
  // A model per triad is not a compensation model of one matrix.
  CHECK_THROWS_AS(installation_model_matrix(Matrix3::Zero(), InstallationModel::gyro_full_accel_lower),
                  std::invalid_argument);
  // The docs/formats.md section 3 models stay the three.
  CHECK(kInstallationModels.size() == 3);
}

TEST_CASE("body rotation: rotate_body_frame rotates the compensation exactly, body_rotation_derivative is its slope",
          "[state_layout]") {
  // Hand-session-sized errors (the tactical spec draws installation errors of 1e-2 rad, 0.03 seen).
  TriadErrors e;
  e.bias = Vector3(0.01, -0.02, 0.03);
  e.scale_factor_error = Vector3(2e-3, -5e-3, 1e-2);
  e.installation << 0.0, 0.02, -0.03, 0.01, 0.0, 0.025, -0.015, 0.03, 0.0;
  const Matrix3 C_bnew_b = exp_so3(Vector3(0.01, -0.02, 0.015));
  const TriadErrors rotated = rotate_body_frame(e, C_bnew_b);
  CHECK(rotated.installation.diagonal().cwiseAbs().maxCoeff() == 0.0);
  constexpr double kRoundOff = 1e-14;  // [-] a few operations on O(1) numbers
  for (const Vector3& x : {Vector3(1.0, 0.0, 0.0), Vector3(0.3, -9.8, 0.5), Vector3(-2.0, 1.0, 4.0)}) {
    CHECK((compensate(rotated, x) - C_bnew_b * compensate(e, x)).norm() <= kRoundOff * x.norm());
  }
  // The slope against central differences of the exact rotation; the additive [zeta x] only at zero errors.
  const double h = 1e-6;  // [rad] O(h^2) = 1e-12 error, far above round-off over h (1e-10)
  constexpr double kDifferenceTolerance = 1e-8;  // [-] per unit zeta
  for (int k = 0; k < 3; ++k) {
    const Vector3 zeta = Vector3::Unit(k);
    const TriadParamVector numeric =
        (pack(rotate_body_frame(e, exp_so3(h * zeta))) - pack(rotate_body_frame(e, exp_so3(-h * zeta)))) / (2.0 * h);
    CHECK((body_rotation_derivative(e, zeta) - numeric).cwiseAbs().maxCoeff() <= kDifferenceTolerance);
    TriadErrors additive;
    additive.installation = skew(zeta);
    CHECK((body_rotation_derivative(TriadErrors{}, zeta) - pack(additive)).cwiseAbs().maxCoeff() == 0.0);
    CHECK((body_rotation_derivative(e, zeta) - pack(additive)).cwiseAbs().maxCoeff() > 1e-3);
  }
}
