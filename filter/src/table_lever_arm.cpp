#include "sinscal/filter/table_lever_arm.hpp"

#include <string>
#include <vector>

namespace sinscal {

void add_table_lever_arm_group(StateLayout& layout, double sigma, const Vector3& initial) {
  std::vector<std::string> names;
  for (int i = 0; i < 3; ++i) names.push_back(std::string(kTableLeverArmGroup) + "[" + std::to_string(i) + "]");
  layout.add_group(kTableLeverArmGroup, Quantity::lever_arm, names, Eigen::VectorXd::Constant(3, sigma), initial);
}

Vector3 table_lever_arm_velocity(const Matrix3& C_n_b, const Vector3& omega_nb_b, const Vector3& r) {
  return C_n_b * omega_nb_b.cross(r);  // lever-arm velocity, Groves 2013 sec. 2.5
}

Matrix3 table_lever_arm_jacobian(const Matrix3& C_n_b, const Vector3& omega_nb_b) {
  return C_n_b * skew(omega_nb_b);  // omega x r = [omega x] r
}

}  // namespace sinscal
