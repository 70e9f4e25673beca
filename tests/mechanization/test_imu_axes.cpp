// The map of the sensor-model parameters between the IMU's own axes and b, checked against the
// docs/formats.md section 2 model itself: measurements made in the IMU's axes with the IMU-axis parameters,
// rotated into b, are what the b-axis model with the mapped parameters measures.
#include <catch2/catch.hpp>
#include <random>
#include <vector>

#include "sinscal/mechanization/imu_axes.hpp"

using namespace sinscal;

namespace {
// Products and sums of O(1) quantities with entries 0 and +-1: a few ulp.
constexpr double kRoundOff = 1e-15;

// All 48 signed permutation matrices (24 with determinant +1).
std::vector<Matrix3> signed_permutations() {
  std::vector<Matrix3> all;
  const int perms[6][3] = {{0, 1, 2}, {0, 2, 1}, {1, 0, 2}, {1, 2, 0}, {2, 0, 1}, {2, 1, 0}};
  for (const auto& p : perms) {
    for (int signs = 0; signs < 8; ++signs) {
      Matrix3 T = Matrix3::Zero();
      for (int i = 0; i < 3; ++i) T(p[i], i) = (signs >> i) & 1 ? -1.0 : 1.0;
      all.push_back(T);
    }
  }
  return all;
}

TriadErrors random_errors(std::mt19937_64& rng, double size) {
  std::normal_distribution<double> n(0.0, size);
  TriadErrors e;
  e.bias = Vector3(n(rng), n(rng), n(rng));
  e.scale_factor_error = Vector3(n(rng), n(rng), n(rng));
  for (const auto& [i, j] : kInstallationEntries) e.installation(i, j) = n(rng);
  return e;
}
}  // namespace

TEST_CASE("imu axes: 24 of the 48 signed permutations are proper", "[imu_axes]") {
  int proper = 0;
  for (const Matrix3& T : signed_permutations()) {
    const bool expected = T.determinant() > 0.0;
    CHECK(is_proper_signed_permutation(T) == expected);
    proper += expected ? 1 : 0;
  }
  CHECK(proper == 24);
  Matrix3 not_a_permutation = Matrix3::Identity();
  not_a_permutation(0, 1) = 1.0;
  CHECK_FALSE(is_proper_signed_permutation(not_a_permutation));
  CHECK_FALSE(is_proper_signed_permutation(2.0 * Matrix3::Identity()));
  CHECK_FALSE(is_proper_signed_permutation(Matrix3::Zero()));
}

TEST_CASE("imu axes: the b-axis model with mapped parameters reproduces IMU-axis measurements", "[imu_axes]") {
  std::mt19937_64 rng(5);
  std::normal_distribution<double> n(0.0, 1.0);
  for (const Matrix3& T : signed_permutations()) {
    if (!is_proper_signed_permutation(T)) continue;
    for (const double size : {1e-5, 1e-2}) {
      const TriadErrors e_imu = random_errors(rng, size);
      const TriadErrors e_b = triad_errors_in_body_axes(e_imu, T);
      CHECK(e_b.installation.diagonal().isZero(0.0));
      const Vector3 x_b(n(rng), n(rng), 9.8 * n(rng));
      // The IMU measures its own axes' components with its own-axis parameters (docs/formats.md section 2).
      const Vector3 meas_imu = measure(e_imu, T.transpose() * x_b);
      const Vector3 meas_b = measure(e_b, x_b);
      CHECK((T * meas_imu - meas_b).norm() < kRoundOff * (1.0 + x_b.norm()) * 10.0);
      // Increments over dt and the compensation too.
      const double dt = 0.01;
      const Vector3 inc_imu = measure_increment(e_imu, T.transpose() * x_b * dt, dt);
      CHECK((compensate_increment(e_b, T * inc_imu, dt) - x_b * dt).norm() < kRoundOff * (1.0 + x_b.norm()) * 10.0 * dt);
      // Back to the IMU's axes exactly (entries are only moved and negated).
      const TriadErrors back = triad_errors_in_imu_axes(e_b, T);
      CHECK(back.bias == e_imu.bias);
      CHECK(back.scale_factor_error == e_imu.scale_factor_error);
      CHECK(back.installation == e_imu.installation);
    }
  }
}

TEST_CASE("imu axes: forward-right-down by hand", "[imu_axes]") {
  // IMU x forward (b y), IMU y right (b x), IMU z down (-b z).
  Matrix3 T;
  T << 0, 1, 0, 1, 0, 0, 0, 0, -1;
  REQUIRE(is_proper_signed_permutation(T));
  TriadErrors e_b;
  e_b.bias = Vector3(1, 2, 3);
  e_b.scale_factor_error = Vector3(10, 20, 30);
  e_b.installation(0, 1) = 4;   // b x-y
  e_b.installation(2, 0) = 5;   // b z-x
  const TriadErrors e_imu = triad_errors_in_imu_axes(e_b, T);
  CHECK(e_imu.bias == Vector3(2, 1, -3));
  CHECK(e_imu.scale_factor_error == Vector3(20, 10, 30));
  // dC_imu(i, j) = s_i s_j dC_b(p(i), p(j)) with p = (y, x, z) = (1, 0, 2), s = (+1, +1, -1).
  CHECK(e_imu.installation(1, 0) == 4);   // = dC_b(0, 1)
  CHECK(e_imu.installation(2, 1) == -5);  // = -dC_b(2, 0)
  CHECK(e_imu.installation(1, 2) == 0);   // = -dC_b(0, 2)
  CHECK(e_imu.installation.diagonal().isZero(0.0));
}

TEST_CASE("imu axes: the real-data terms map with the physics", "[imu_axes]") {
  std::mt19937_64 rng(9);
  std::normal_distribution<double> n(0.0, 1.0);
  for (const Matrix3& T : signed_permutations()) {
    if (!is_proper_signed_permutation(T)) continue;
    ImuExtraErrors b;
    for (int i = 0; i < 3; ++i) {
      b.accel_quadratic_scale_factor(i) = 1e-5 * n(rng);
      for (int j = 0; j < 3; ++j) {
        b.gyro_g_sensitivity(i, j) = 1e-6 * n(rng);
        b.accel_lever_arm(i, j) = j == 0 ? 0.0 : 0.01 * n(rng);
      }
    }
    b.time_offset = 1e-3;
    const ImuExtraErrors imu = imu_extra_in_imu_axes(b, T);
    const Vector3 omega_b(n(rng), n(rng), n(rng));
    const Vector3 omega_dot_b(n(rng), n(rng), n(rng));
    const Vector3 f_b(n(rng), n(rng), 9.8 + n(rng));
    // Size effect: what each accelerometer senses, computed in either axes.
    const Vector3 s_b = size_effect(b.accel_lever_arm, omega_b, omega_dot_b);
    const Vector3 s_imu = size_effect(imu.accel_lever_arm, T.transpose() * omega_b, T.transpose() * omega_dot_b);
    CHECK((T * s_imu - s_b).norm() < 10 * kRoundOff * (1.0 + s_b.norm()));
    // g-sensitivity: the rate the gyros sense.
    CHECK((T * (imu.gyro_g_sensitivity * (T.transpose() * f_b)) - b.gyro_g_sensitivity * f_b).norm() <
          10 * kRoundOff * 1e-5);
    // Quadratic scale factor: q_i u_i^2 per sensor axis, odd in the axis' sign.
    const Vector3 u_imu = T.transpose() * f_b;
    const Vector3 quad_imu = imu.accel_quadratic_scale_factor.cwiseProduct(u_imu.cwiseProduct(u_imu));
    const Vector3 quad_b = b.accel_quadratic_scale_factor.cwiseProduct(f_b.cwiseProduct(f_b));
    CHECK((T * quad_imu - quad_b).norm() < 10 * kRoundOff * 1e-3);
    CHECK(imu.time_offset == b.time_offset);
    const ImuExtraErrors back = imu_extra_in_body_axes(imu, T);
    CHECK(back.accel_lever_arm == b.accel_lever_arm);
    CHECK(back.gyro_g_sensitivity == b.gyro_g_sensitivity);
    CHECK(back.accel_quadratic_scale_factor == b.accel_quadratic_scale_factor);
  }
}
