// The docs/formats.md section 2 calibration in the conventions of other tools, and back (docs/conventions.md).
//
// Every convention below is an affine compensation map of the raw (nominally scaled) sensor output
// x_meas into a true rate / specific force, like SPEC's
//
//   x_b = N (x_meas - bias),   N = (I + dC)(I + K)^-1                       (docs/formats.md section 2)
//
// so a conversion is a factorisation of the 3x3 matrix N of each triad (9 numbers) plus the bias
// (3 numbers): 12 numbers a triad in every convention, so each conversion is exact and invertible.
// Where a tool insists on a triangular matrix, N is factored as rotation x triangular (QR or QL with
// a positive triangular diagonal, unique for det N > 0, Golub & Van Loan 2013 sec. 5.2) and the
// rotation becomes the tool's frame change: the tool's "IMU frame" differs from the sinscal body
// frame b by that rotation (a few arcsec to arcmin for a calibrated IMU).
//
// Frames: b = sinscal body (the turntable fixture, docs/formats.md section 1); i = the tool's IMU frame.
// C_i_b maps b vectors into i (v_i = C_i_b v_b), as everywhere in sinscal.
// Pure maths: no I/O; errors are std::invalid_argument.
#pragma once

#include "sinscal/mechanization/triad_error_model.hpp"

namespace sinscal {

/// x_b = N (x_meas - bias): the compensation of one triad as an affine map.
struct CompensationMap {
  Matrix3 N = Matrix3::Identity();  // (I + dC)(I + K)^-1 [-]
  Vector3 bias = Vector3::Zero();   // in sensor output units (rad/s or m/s^2)
};

/// The map of a SPEC triad.
CompensationMap compensation_map(const TriadErrors& errors);

/// The SPEC triad of a map: 1 + k_j = 1 / N_jj, I + dC = N (I + K) (the column scaling that makes
/// the diagonal one). Exact inverse of compensation_map up to round-off. Throws
/// std::invalid_argument if N is not finite or a diagonal entry is not positive.
TriadErrors triad_errors_from_map(const CompensationMap& map);

/// M = Q R with Q a proper rotation and R upper triangular with a positive diagonal (Householder QR,
/// signs fixed). Unique for det M > 0; throws std::invalid_argument otherwise.
struct QrFactors {
  Matrix3 Q = Matrix3::Identity();
  Matrix3 R = Matrix3::Identity();  // upper triangular, strictly lower part exactly zero
};
QrFactors qr_positive(const Matrix3& M);

/// M = Q L with Q a proper rotation and L lower triangular with a positive diagonal, from the QR of
/// the row- and column-reversed matrix: J M J = Q' R'  =>  M = (J Q' J)(J R' J), J the exchange
/// matrix. Unique for det M > 0; throws std::invalid_argument otherwise.
struct QlFactors {
  Matrix3 Q = Matrix3::Identity();
  Matrix3 L = Matrix3::Identity();  // lower triangular, strictly upper part exactly zero
};
QlFactors ql_positive(const Matrix3& M);

// ---------------------------------------------------------------------------------------------
// Kalibr "scale-misalignment" IMU model (Rehder et al. 2016; kalibr IccSensors.py,
// IccScaledMisalignedImu), the measurement direction:
//   a_meas = M_accel C_i_b f_b + b_a                       M_accel lower triangular
//   w_meas = M_gyro C_gyro_i C_i_b w_b + A a_b + b_g       M_gyro lower triangular, A = 0 here
// Conversion: N_a = Q_a L_a (QL)  =>  C_i_b = Q_a^T, M_accel = L_a^-1;
//             C_i_b N_g = Q_g L_g  =>  C_gyro_i = Q_g^T, M_gyro = L_g^-1.  Biases unchanged.
struct KalibrScaleMisalignment {
  Matrix3 C_i_b = Matrix3::Identity();     // body b -> Kalibr IMU frame i (rotation part of T_i_b)
  Matrix3 M_accel = Matrix3::Identity();   // lower triangular [-]
  Matrix3 M_gyro = Matrix3::Identity();    // lower triangular [-]
  Matrix3 C_gyro_i = Matrix3::Identity();  // i -> gyro frame (rotation)
  Vector3 accel_bias = Vector3::Zero();    // [m/s^2]
  Vector3 gyro_bias = Vector3::Zero();     // [rad/s]
};
KalibrScaleMisalignment to_kalibr(const ImuParameters& parameters);
ImuParameters from_kalibr(const KalibrScaleMisalignment& kalibr);

// ---------------------------------------------------------------------------------------------
// OpenVINS IMU intrinsics (ov_msckf Propagator, State::Dm; docs.openvins.com propagation_analytical),
// the compensation direction, with Dw = Tw^-1 and Da = Ta^-1 (the files hold Tw and Ta):
//   a_I = R_ACCtoIMU Da (a_m - b_a)
//   w_I = R_GYROtoIMU Dw (w_m - b_g - Tg a_I)          Tg = 0 here
// "kalibr" model: Dw, Da lower triangular, R_ACCtoIMU = I (the IMU frame is the accelerometer's);
// "rpng" model:   Dw, Da upper triangular, R_GYROtoIMU = I (the IMU frame is the gyro's).
// kalibr: N_a = Q_a L_a (QL), C_I_b = Q_a^T, Da = L_a; C_I_b N_g = Q_g L_g, R_GYROtoIMU = Q_g, Dw = L_g.
// rpng:   N_g = Q_g U_g (QR), C_I_b = Q_g^T, Dw = U_g; C_I_b N_a = Q_a U_a, R_ACCtoIMU = Q_a, Da = U_a.
enum class OpenVinsModel { kalibr, rpng };

struct OpenVinsIntrinsics {
  OpenVinsModel model = OpenVinsModel::kalibr;
  Matrix3 Tw = Matrix3::Identity();           // Dw^-1, triangular [-]
  Matrix3 Ta = Matrix3::Identity();           // Da^-1, triangular [-]
  Matrix3 R_IMUtoGYRO = Matrix3::Identity();  // transpose of R_GYROtoIMU
  Matrix3 R_IMUtoACC = Matrix3::Identity();   // transpose of R_ACCtoIMU
  Matrix3 Tg = Matrix3::Zero();               // gravity sensitivity [rad/s per m/s^2], not modelled: 0
  Matrix3 C_I_b = Matrix3::Identity();        // body b -> OpenVINS IMU frame I
  Vector3 gyro_bias = Vector3::Zero();        // b_g [rad/s]
  Vector3 accel_bias = Vector3::Zero();       // b_a [m/s^2]
};
OpenVinsIntrinsics to_openvins(const ImuParameters& parameters, OpenVinsModel model);
ImuParameters from_openvins(const OpenVinsIntrinsics& openvins);

// ---------------------------------------------------------------------------------------------
// imu_tk (Tedaldi et al. 2014; imu_tk calibration.h CalibratedTriad_): X' = T K (X - B), T with a
// unit diagonal, K diagonal. The accelerometer T is upper triangular (imu_tk's "body" frame is the
// accelerometer frame); the gyro T is general, in that frame.
//   N_a = Q_a U_a (QR) => C_t_b = Q_a^T, K_a = diag(U_a), T_a = U_a K_a^-1;
//   C_t_b N_g = T_g K_g with K_g = diag(C_t_b N_g), T_g = (C_t_b N_g) K_g^-1.  B = bias.
struct ImuTkTriad {
  Matrix3 T = Matrix3::Identity();      // misalignment, unit diagonal
  Vector3 scale = Vector3::Ones();      // diagonal of K
  Vector3 bias = Vector3::Zero();       // B, in raw sensor units (rad/s or m/s^2)
};
struct ImuTkCalibration {
  ImuTkTriad accelerometer;             // T upper triangular
  ImuTkTriad gyro;                      // T general
  Matrix3 C_t_b = Matrix3::Identity();  // body b -> imu_tk frame t
};
ImuTkCalibration to_imu_tk(const ImuParameters& parameters);
ImuParameters from_imu_tk(const ImuTkCalibration& imu_tk);

// ---------------------------------------------------------------------------------------------
// PSINS (Yan Gongmin's toolbox; imuclbt.m): on increments,
//   wm_b = Kg wm - eb ts,   vm_b = Ka vm - db ts
// so Kg = N_g, eb = N_g b_g (the bias in body axes), Ka = N_a, db = N_a b_a. No triangular form is
// imposed by imuclbt, so the body frame stays the sinscal body frame.
struct PsinsCalibration {
  Matrix3 Kg = Matrix3::Identity();  // [-]
  Vector3 eb = Vector3::Zero();      // gyro bias in body axes [rad/s]
  Matrix3 Ka = Matrix3::Identity();  // [-]
  Vector3 db = Vector3::Zero();      // accelerometer bias in body axes [m/s^2]
};
PsinsCalibration to_psins(const ImuParameters& parameters);
ImuParameters from_psins(const PsinsCalibration& psins);

}  // namespace sinscal
