// The error-state layout of the calibration filter (docs/formats.md section 5 names).
//
//   [ attitude_error(3) | velocity_error(3) | gyro states | accelerometer states | optional groups ]
//
// The navigation block sits at fixed offsets (NavIdx). The parameter states of each triad depend on
// the installation model and are described by one TriadStateBlock per triad, which also carries
// J_param_state: the map from the triad's estimated states to its 12 SPEC parameters
// (bias, scale_factor_error, installation entries; see TriadParam). Optional state groups (the
// real-data terms, e.g. accelerometer.lever_arm, table_lever_arm) are appended after the
// triads with add_group(): each has a name, its state names, offset and prior 1-sigma. The SPEC
// layouts (no group) are unchanged. Everything that needs an offset gets it from here.
//
// How a group takes part in the filter: the calibrator keeps its estimate (closed loop, like the
// triads; initial value StateGroup::initial), the prior comes from StateGroup::prior_sigma, and
// the code that models the group adds its columns to the error dynamics (F_np, e.g.
// add_imu_extra_columns in error_model.hpp) or to an observation matrix. A group with no
// columns anywhere stays at its prior.
//
// Sign convention: every error is estimate minus truth; the attitude error phi is defined by
// C_n_b_est = (I - [phi x]) C_n_b_true.
#pragma once

#include <Eigen/Core>
#include <Eigen/QR>
#include <string>
#include <vector>

#include "sinscal/mechanization/polar_decomposition.hpp"
#include "sinscal/mechanization/triad_error_model.hpp"

namespace sinscal {

// The installation model (docs/formats.md section 6 --model) is sinscal::InstallationModel of
// polar_decomposition.hpp: the filter estimates, per triad,
//   full:             all six off-diagonal entries of dC;
//   lower_triangular: dC(1,0), dC(2,0), dC(2,1) (the upper entries held at zero);
//   misalignment:     the three misalignment angles eta, dC = [eta x];
//   gyro_full_accel_lower: the gyro's six entries and the accelerometer's lower three (PSINS's
//                     model: the state names are the SPEC names of the entries estimated).

/// Observations used by the filter (docs/formats.md section 6 --observe).
/// Their names: io/option_names.hpp.
enum class Observation { velocity, velocity_attitude };

/// What a state is: the physical quantity, which fixes its SI unit and the unit it is shown in.
enum class Quantity {
  attitude,                // attitude_error [rad]
  velocity,                // velocity_error [m/s]
  gyro_bias,               // [rad/s]
  accelerometer_bias,      // [m/s^2]
  scale_factor,            // scale_factor_error [-]
  installation,            // installation entries and misalignment angles [rad]
  lever_arm,               // [m]
  quadratic_scale_factor,  // [1/(m/s^2)]
  g_sensitivity,           // [rad/s per m/s^2]
  time_offset,             // [s]
  rate_scale_factor,       // [1/(rad/s)] (gyro rate-dependent scale factor)
  cubic_scale_factor,      // [1/(m/s^2)^2] (accelerometer cubic term)
  gyro_bias_per_degc,            // gyro bias temperature coefficient [rad/s / degC]
  accelerometer_bias_per_degc,   // accelerometer bias temperature coefficient [m/s^2 / degC]
  scale_factor_per_degc,         // scale-factor temperature coefficient [1 / degC]
};

/// Fixed offsets of the navigation error states.
struct NavIdx {
  static constexpr int att = 0;  // attitude_error[0..2]
  static constexpr int dv = 3;   // velocity_error[0..2]
  static constexpr int size = 6;
};

using TriadStateMap = Eigen::Matrix<double, TriadParam::size, Eigen::Dynamic>;

/// The states of one triad, in the order bias[0..2], scale_factor_error[0..2], then the states of
/// the installation model.
struct TriadStateBlock {
  int offset = 0;                    // index of the first state of this triad in the full state
  int size = 0;                      // number of states of this triad
  int bias_offset() const { return offset; }  // index of bias[0] in the full state (the biases lead)
  TriadStateMap J_param_state;       // 12 x size: dp (SPEC parameters) = J_param_state * dx
  std::vector<std::string> names;    // full state names, e.g. "gyro.bias[0]"
  std::vector<Quantity> quantities;  // per state, parallel to names
};

/// An optional group of parameter states appended after the triads (random constants).
struct StateGroup {
  std::string name;                  // group name, e.g. "accelerometer.lever_arm"
  Quantity quantity = Quantity::lever_arm;  // of every state of the group
  int offset = 0;                    // index of its first state in the full state
  int size = 0;                      // number of states
  std::vector<std::string> names;    // full state names, e.g. "accelerometer.lever_arm[1][0]"
  Eigen::VectorXd prior_sigma;       // prior 1-sigma per state (SI)
  Eigen::VectorXd initial;           // initial estimate per state (SI; zero unless set)
};

class StateLayout {
 public:
  explicit StateLayout(InstallationModel model);

  /// Appends a group; returns its offset. Throws std::invalid_argument if the name is empty or
  /// already used, a state name repeats an existing one, the sizes differ, a prior is not
  /// positive and finite, or the layout would exceed kMaxStates. `initial` empty: zero.
  int add_group(const std::string& name, Quantity quantity, const std::vector<std::string>& state_names,
                const Eigen::VectorXd& prior_sigma, const Eigen::VectorXd& initial = Eigen::VectorXd());
  /// The appended groups in order (empty for the SPEC layouts).
  const std::vector<StateGroup>& groups() const { return groups_; }
  /// The group of that name, or nullptr.
  const StateGroup* find_group(const std::string& name) const;
  /// Index of the first state after the triads (= offset of the first group, = size() without groups).
  int groups_offset() const { return accelerometer_.offset + accelerometer_.size; }
  int groups_size() const { return size_ - groups_offset(); }

  InstallationModel model() const { return model_; }
  int size() const { return size_; }
  int parameter_offset() const { return NavIdx::size; }
  int parameter_size() const { return size_ - NavIdx::size; }
  const TriadStateBlock& gyro() const { return gyro_; }
  const TriadStateBlock& accelerometer() const { return accelerometer_; }
  /// All state names in order.
  const std::vector<std::string>& names() const { return names_; }
  /// The quantity of every state in order (parallel to names()).
  const std::vector<Quantity>& quantities() const { return quantities_; }

 private:
  InstallationModel model_;
  TriadStateBlock gyro_;
  TriadStateBlock accelerometer_;
  std::vector<StateGroup> groups_;
  std::vector<std::string> names_;
  std::vector<Quantity> quantities_;
  int size_ = 0;
};

/// The two combinations of the triads' first-order misalignment angles eta = vee((dC - dC^T) / 2)
/// (polar_decomposition.hpp): common zeta = (eta_gyro + eta_accelerometer) / 2 (with velocity-only
/// observations indistinguishable from an attitude error, docs/observability.md) and differential
/// delta = eta_gyro - eta_accelerometer.
enum class MisalignmentCombination { common, differential };

/// The linear functional c of the state with c . dx = zeta_axis (or delta_axis) to first order, in
/// SI state coordinates (rad per unit state); sigma of the combination = sqrt(c^T P c).
Eigen::VectorXd misalignment_functional(const StateLayout& layout, MisalignmentCombination combination,
                                        int axis);

/// The directions of the common rotation zeta of both installations (dC_g + [zeta x], dC_a + [zeta x],
/// attitude error C_n_b(t0) zeta): what no zero-velocity observation sees (derivation in
/// observability/coupling.hpp and docs/observability.md).
struct CouplingSubspace {
  /// False when the installation model cannot represent [zeta x] in both triads (lower-triangular:
  /// the upper entries are held at zero); then `directions` has no columns.
  bool representable = false;
  /// n x 3 in SI state coordinates (per unit zeta [rad]); column k is zeta = e_k.
  Eigen::MatrixXd directions;
};

/// The common-misalignment directions of one layout at any attitude and sensor errors, with the two
/// triads' factorisations of J_param_state computed once (a run without a reference needs the
/// directions at the estimate at every feedback; common_misalignment_directions below is one call).
class CommonMisalignmentBasis {
 public:
  explicit CommonMisalignmentBasis(const StateLayout& layout);
  /// The directions at the attitude C_n_b0 and the sensor errors `at` (see below).
  CouplingSubspace at(const Matrix3& C_n_b0, const ImuParameters& at) const;

 private:
  const StateLayout* layout_;
  Eigen::ColPivHouseholderQR<TriadStateMap> gyro_qr_;
  Eigen::ColPivHouseholderQR<TriadStateMap> accel_qr_;
};

/// The analytic coupling directions of a layout at the attitude C_n_b(t0), at zero sensor errors.
CouplingSubspace common_misalignment_directions(const StateLayout& layout, const Matrix3& C_n_b0);
/// The same at the sensor errors `at`: a rotation zeta of the body frame is (I + [zeta x]) M for
/// both triads' compensation M = (I + dC)(I + K)^-1, which at nonzero dC is not dC + [zeta x] but
/// also moves the other installation entries and the scale factors by ~|zeta| |dC|
/// (body_rotation_derivative). At errors of 1e-2 rad that is 1e-4 of a scale factor per 1e-2 rad
/// of zeta, ten times what a tactical IMU's hand session resolves.
CouplingSubspace common_misalignment_directions(const StateLayout& layout, const Matrix3& C_n_b0,
                                                const ImuParameters& at);
/// The errors of the same triad in the body frame b' = C_bnew_b b (exact; the bias is in the
/// sensor's axes and stays).
TriadErrors rotate_body_frame(const TriadErrors& e, const Matrix3& C_bnew_b);
/// d(parameters)/d(zeta) of a triad with errors e whose body frame is rotated by the small zeta
/// (first order in zeta, exact in e).
TriadParamVector body_rotation_derivative(const TriadErrors& e, const Vector3& zeta);

/// Number of states of the SPEC's full model (docs/formats.md section 5: 30 states for --model full).
inline constexpr int kSpecFullModelStates = NavIdx::size + 2 * TriadParam::size;
static_assert(kSpecFullModelStates == 30, "SPEC: 30 states for --model full");
/// Maximum number of states of any layout: the full model (30) plus the optional groups (19 IMU
/// real-data states, 3 of the table lever arm, 15 of the nonlinear model terms, 12 temperature
/// coefficients): not all of them fit together, and StateLayout::add_group says so.
inline constexpr int kMaxStates = 64;
static_assert(kMaxStates >= kSpecFullModelStates, "the full model must fit");

}  // namespace sinscal
