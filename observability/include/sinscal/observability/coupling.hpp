// The common-misalignment coupling: the error-state directions that no velocity observation can see
// (derivation in docs/observability.md).
//
// Rotating both installation matrices by the same small rotation zeta (dC_g -> dC_g + [zeta x],
// dC_a -> dC_a + [zeta x]) makes the compensated rate and specific force (I + [zeta x]) omega_ib_b
// and (I + [zeta x]) f_ib_b: the true quantities expressed in a body frame b' with
// C_b'_b = I + [zeta x]. The solution C_n_b' = C_n_b (I - [zeta x]) then gives exactly the same
// velocity. With the filter's convention C_est = (I - [phi x]) C_true that is phi = C_n_b zeta, so
// at the start t0 of the analysis the unobservable direction of zeta is
//   attitude_error = C_n_b(t0) zeta,  velocity_error = 0,
//   gyro.installation = accelerometer.installation = the off-diagonal entries of [zeta x]
//     ((0,1) = -zeta_z, (0,2) = zeta_y, (1,0) = zeta_z, (1,2) = -zeta_x, (2,0) = -zeta_y, (2,1) = zeta_x),
//   (misalignment model: gyro.misalignment = accelerometer.misalignment = zeta),
//   biases and scale factors 0 (to first order),
// three directions, zeta = e_x, e_y, e_z.
#pragma once

#include <Eigen/Core>

#include "sinscal/filter/state_layout.hpp"
#include "sinscal/mechanization/so3.hpp"

//
// CouplingSubspace and common_misalignment_directions, which compute these directions, are
// declared in filter/state_layout.hpp: the calibrator holds the same direction in runs without a
// reference (SelfAlignmentAtRest::hold_common_misalignment, filter/attitude_input.hpp).
