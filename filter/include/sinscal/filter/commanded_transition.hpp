// The commanded rotations of a program as attitude observations (docs/reference_formats.md, the
// program reference): the table (or a hand) turned the body between the end of one rest and the
// start of the next by a known rotation, and n is Earth-fixed, so the true attitudes obey
//   C_n_b(t_after) = L_n C_n_b(t_before) R_b,
// with R_b the product of the body-axis rotations in order (each C <- C exp(theta [u_b x])) and L_n
// that of the navigation-axis rotations, the later ones on the left (each C <- exp(theta [u_n x]) C;
// turntable.hpp's kinematics). The filter keeps a copy (a clone, Roumeliotis & Burdick 2002,
// "Stochastic cloning: a generalized framework for processing relative state measurements", ICRA)
// of the attitude error phi0 at the end of each rest; with C_est = (I - [phi x]) C_true and the
// prediction C_pred = L_n C_est(t_before) R_b,
//   C_pred C_est(t_after)^T = L_n (I - [phi0 x]) L_n^T (I + [phi1 x]) = I - [(L_n phi0 - phi1) x] + O(phi^2),
// so r = vee(log(C_pred C_est(t_after)^T)) = phi1 - L_n phi0: H = [I_3 at the attitude, -L_n at the
// clone]. The noise: each commanded angle theta_i has the 1-sigma angle_sigma about its axis, which
// the later rotations carry to the direction d_i in n at t_after (a body axis: C_n_b(t_after)
// (body rotations after i)^T u_b; a navigation axis: (navigation rotations after i) u_n); the axes
// themselves are known to axis_sigma per n axis: R = angle_sigma^2 sum_i d_i d_i^T + axis_sigma^2 I.
// A full turn (R_b = I or L_n = I) observes phi1 = phi0: the 360 degrees closing.
#pragma once

#include <cstddef>
#include <vector>

#include "sinscal/filter/observation_models.hpp"
#include "sinscal/mechanization/so3.hpp"

namespace sinscal {

/// The state group of the clone (attitude error at the end of the last rest), appended after the
/// layout's groups while a program is observed; calibrate() removes it from the result.
inline constexpr const char* kProgramCloneGroup = "program.attitude_at_rest_end";

/// One commanded motion between two rests: C_n_b(t_after) = L_n C_n_b(t_before) R_b.
struct CommandedTransition {
  double t_before = 0.0;           // the last sample of the rest before [s]
  double t_after = 0.0;            // the first sample of the rest after [s]
  Matrix3 L_n = Matrix3::Identity();  // navigation-axis rotations [-]
  Matrix3 R_b = Matrix3::Identity();  // body-axis rotations [-]
  std::vector<Vector3> angle_axes_n;  // d_i of the navigation-axis angles, in n [-]
  std::vector<Vector3> angle_axes_b;  // of the body-axis angles, in b at t_after (C_n_b(t_after) maps them) [-]
  std::size_t step = 0;            // index of its first step in the program (for messages)
};

/// What a run with a program reference observes besides the zero velocity at rest.
struct CommandedProgramSettings {
  std::vector<CommandedTransition> transitions;  // in time order, disjoint
  double angle_sigma = 0.0;  // 1-sigma per commanded angle [rad]
  double axis_sigma = 0.0;   // 1-sigma of the axes per n axis (the noise floor) [rad]
};

/// True if a transition of `program` observes the rotation common to both triads' installations
/// (the common misalignment delta): its null direction in the error state (state_layout.hpp
/// common_misalignment_directions) shifts the attitude error by C_n_b delta, so r = phi1 - L_n phi0
/// changes by L_n C_n_b(t_before) (R_b delta - delta), zero for every delta when R_b = I. A program
/// whose observed motions turn about navigation axes only (a hand's full turns about the vertical,
/// repositions observing nothing) leaves the common misalignment unobservable, as a run without a
/// reference does, and calibrate() then keeps the covariance consistent with that null direction
/// (attitude_input.hpp, SelfAlignmentAtRest).
bool observes_common_misalignment(const CommandedProgramSettings& program);

/// The observation of `transition` at its t_after: C_n_b_clone the attitude at t_before (after
/// its corrections), C_n_b_estimate now; `clone` the clone's group.
Observation3 commanded_rotation_observation(const CommandedTransition& transition, const Matrix3& C_n_b_clone,
                                            const Matrix3& C_n_b_estimate, const StateGroup& clone,
                                            double angle_sigma, double axis_sigma);

}  // namespace sinscal
