#include "sinscal/filter/calibrator.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <sstream>
#include <stdexcept>
#include <variant>

#include "sinscal/filter/no_reference.hpp"
#include "sinscal/filter/replay.hpp"
#include "sinscal/filter/replay_errors.hpp"
#include "sinscal/filter/rest_detection.hpp"
#include "sinscal/filter/table_lever_arm.hpp"
#include "sinscal/mechanization/strapdown.hpp"
#include "sinscal/mechanization/units.hpp"

namespace sinscal {

namespace {
using units::kArcsec;
using units::kDegPerHour;
using units::kDegPerSqrtHour;
using units::kMicroG;
using units::kPpm;
// Consistency of the pass a result comes from (NIS / dof of a consistent filter ~ 1). The mean of
// the accepted updates: gated ones cannot exceed chi2_3(0.99999) / 3 = 8.6, so a mean above 10
// needs updates forced through after a lock-out with innovations far outside the gate. One
// forced update: kMaxForcedNisPerDof (calibrator.hpp).
constexpr double kMaxMeanNisPerDof = 10.0;
// A converged result's innovations fit its covariance: the mean NIS per dof of every velocity
// innovation at still epochs (accepted or gated out, so that no gate setting hides a misfit) and of
// the accepted updates stays below this. 3 allows a noise model off by sqrt(3) in sigma (a real
// recording's coloured noise); a mean of 1 +- a few per cent is a consistent filter.
constexpr double kMaxConvergedNisPerDof = 3.0;
// The divergence message points at the table lever arm when the velocity NIS of turning epochs
// exceeds this times that of still epochs (or the consistency limit, whichever is larger): a
// lever-arm velocity |omega x r| is there only while the table turns (measured: 7.7 on the short
// ramped run with r = 0.16 m, where the forced updates corrupt the still epochs too; a jump in the
// data persists into the still epochs, ratio ~1).
constexpr double kLeverArmHintRatio = 3.0;
// An estimate this many prior sigma from its initial value: the odds under a true prior are below
// 1e-6 per parameter (Gaussian tail), so the prior, not the data, is at fault.
constexpr double kPriorTooTightSigma = 5.0;
// A last pass whose gate rejected more than this fraction of the innovations does not fit the data:
// a consistent filter rejects 1 - gate_probability = 1e-5 of them (default gate), this is 100 times that.
constexpr double kMaxRejectedFraction = 1e-3;
// A visitor of std::variant from one lambda per alternative.
template <class... F>
struct Overloaded : F... {
  using F::operator()...;
};
template <class... F>
Overloaded(F...) -> Overloaded<F...>;
}  // namespace

double largest_prior_excursion(const ImuParameters& change, const TriadSigma& gyro_prior, const TriadSigma& accel_prior) {
  double largest = 0.0;
  for (int k = 0; k < 2; ++k) {
    const TriadParamVector p = pack(k == 0 ? change.gyro : change.accelerometer);
    const TriadSigma& s = k == 0 ? gyro_prior : accel_prior;
    for (int i = 0; i < TriadParam::size; ++i) {
      const double sigma = i < TriadParam::scale_factor_error ? s.bias
                           : i < TriadParam::installation       ? s.scale_factor_error
                                                                : s.installation;
      if (sigma > 0.0) largest = std::max(largest, std::abs(p(i)) / sigma);
    }
  }
  return largest;
}

StateLayout calibration_layout(const CalibrationConfig& config) {
  StateLayout layout(config.model);
  add_imu_extra_groups(layout, config.extra_terms, config.prior.extra, config.initial.extra);
  if (config.extra_terms.table_lever_arm) {
    add_table_lever_arm_group(layout, config.prior.extra.table_lever_arm, config.table_lever_arm);
  }
  if (config.extra_terms.temperature) add_temperature_groups(layout, config.temperature);
  return layout;
}

Eigen::VectorXd group_sigma(const CalibrationResult& result, const std::string& name) {
  const StateGroup* group = result.layout.find_group(name);
  if (group == nullptr) throw std::invalid_argument("no state group " + name + " in the calibration result");
  return result.covariance.diagonal().segment(group->offset, group->size).cwiseMax(0.0).cwiseSqrt();
}

Eigen::MatrixXd prior_covariance(const StateLayout& layout, const CalibrationConfig& config) {
  Eigen::VectorXd sigma = Eigen::VectorXd::Zero(layout.size());
  sigma.segment<3>(NavIdx::att).setConstant(config.prior.attitude_sigma);
  if (config.prior.attitude_sigma_n) sigma.segment<3>(NavIdx::att) = *config.prior.attitude_sigma_n;
  sigma.segment<3>(NavIdx::dv).setConstant(config.prior.velocity_sigma);
  const auto fill = [&](const TriadStateBlock& block, const TriadSigma& prior) {
    // Every state of a block maps onto one kind of SPEC parameter (a column of J_param_state
    // touches only bias, only scale factor or only installation entries).
    for (int c = 0; c < block.size; ++c) {
      const TriadParamVector column = block.J_param_state.col(c);
      double s = prior.installation;
      if (column.segment<3>(TriadParam::bias).cwiseAbs().maxCoeff() > 0.0) s = prior.bias;
      if (column.segment<3>(TriadParam::scale_factor_error).cwiseAbs().maxCoeff() > 0.0) {
        s = prior.scale_factor_error;
      }
      sigma(block.offset + c) = s;
    }
  };
  fill(layout.gyro(), config.prior.gyro);
  fill(layout.accelerometer(), config.prior.accel);
  for (const StateGroup& group : layout.groups()) sigma.segment(group.offset, group.size) = group.prior_sigma;
  return sigma.cwiseProduct(sigma).asDiagonal();
}

namespace {

// A number for messages: 12 significant digits, no trailing zeros (5.99, not 5.990000).
std::string number_text(double x) {
  std::ostringstream text;
  text.precision(12);
  text << x;
  return text.str();
}

// Reference attitude at time t from a forward-only stream (slerp between the bracketing samples).
class ReferenceInterpolator {
 public:
  explicit ReferenceInterpolator(ReferenceSource& source) : source_(source) {}

  void rewind() {
    source_.rewind();
    have_a_ = source_.next(a_);
    have_b_ = have_a_ && source_.next(b_);
    first_t_ = a_.t;
  }

  /// The time span read so far: the first sample's time, and the last one's (for messages).
  double first_time() const { return first_t_; }
  double last_time() const { return have_b_ ? b_.t : a_.t; }

  // Attitude at t; empty if the reference does not cover t.
  std::optional<Quaternion> at(double t) {
    if (!have_a_) return std::nullopt;
    while (have_b_ && b_.t < t) {
      a_ = b_;
      have_b_ = source_.next(b_);
    }
    if (!have_b_) {
      // Past the last sample: usable only at (within round-off of) the last time stamp.
      if (std::abs(t - a_.t) <= 1e-9 * std::max(1.0, std::abs(t))) return a_.q_n_b;
      return std::nullopt;
    }
    if (t < a_.t) {
      if (std::abs(t - a_.t) <= 1e-9 * std::max(1.0, std::abs(t))) return a_.q_n_b;
      return std::nullopt;
    }
    const double span = b_.t - a_.t;
    const double w = span > 0.0 ? (t - a_.t) / span : 0.0;
    return a_.q_n_b.slerp(w, b_.q_n_b).normalized();
  }

 private:
  ReferenceSource& source_;
  ReferenceSample a_;
  ReferenceSample b_;
  bool have_a_ = false;
  bool have_b_ = false;
  double first_t_ = 0.0;
};

// The replay's front-end for the data: reads the IMU stream, compensates each sample with the
// current estimate (docs/formats.md section 2; with the real-data terms the sample and its neighbours,
// imu_extra_errors.hpp: the stream is then read one sample ahead) and runs the strapdown
// mechanization (position held at the site).
class DataFrontEnd {
 public:
  DataFrontEnd(const CalibrationConfig& config, ImuSource& imu, bool windows)
      : imu_(imu), windows_(windows), temperature_(config.extra_terms.temperature),
        reference_temperature_c_(config.temperature.reference_c) {
    strapdown_config_.gravity = config.gravity;
    strapdown_config_.position_mode = PositionMode::fixed;
    site_ = config.site;
  }

  /// Rewinds and reads the first sample (the start epoch).
  const ImuSample& begin_pass() {
    imu_.rewind();
    if (!imu_.next(sample_)) throw std::invalid_argument("the IMU data hold no samples");
    t_prev_ = sample_.t;
    return sample_;
  }

  /// The navigation solution at the first sample, attitude q0.
  void start(const Quaternion& q0) {
    NavState nav;
    nav.q_n_b = q0;
    nav.position = site_;
    strapdown_.emplace(strapdown_config_, nav);
    previous_ = sample_;
    have_ahead_ = windows_ && imu_.next(ahead_);
  }

  /// The next interval compensated with `estimate` and mechanized; false at the end of the data.
  bool next(const ClosedLoopEstimate& estimate, ReplayInterval& interval) {
    if (!read_next()) return false;
    const double dt = sample_.t - t_prev_;
    if (!(dt > 0.0)) throw std::invalid_argument("IMU time stamps are not increasing");
    Vector3 dtheta_b;
    Vector3 dv_b;
    // With the temperature coefficients: the triads' errors at the sample's temperature
    // (temperature_states.hpp); otherwise the estimates themselves.
    std::optional<ImuParameters> at_temperature;
    interval.temperature_offset.reset();
    if (temperature_) {
      if (!std::isfinite(sample_.temperature_c)) {
        throw std::invalid_argument("the IMU sample at t = " + number_text(sample_.t) +
                                    " s has no temperature: the temperature coefficients need the IMU file's temp_c column");
      }
      const double dT = sample_.temperature_c - reference_temperature_c_;
      interval.temperature_offset = dT;
      at_temperature = ImuParameters{estimate.gyro_at(dT), estimate.accelerometer_at(dT)};
    }
    const TriadErrors& gyro = at_temperature ? at_temperature->gyro : estimate.gyro();
    const TriadErrors& accelerometer = at_temperature ? at_temperature->accelerometer : estimate.accelerometer();
    if (windows_) {
      interval.compensated = compensate_sample(gyro, accelerometer, estimate.extra(), window(dt));
      dtheta_b = interval.compensated->dtheta_b;
      dv_b = interval.compensated->dv_b;
    } else {
      interval.compensated.reset();
      dtheta_b = compensate_increment(gyro, sample_.dtheta, dt);
      dv_b = compensate_increment(accelerometer, sample_.dv, dt);
    }
    const Matrix3 C_prev = strapdown_->state().q_n_b.toRotationMatrix();
    const Vector3 v_prev = strapdown_->state().v_n;
    strapdown_->step(dtheta_b, dv_b, dt);
    const NavState& s = strapdown_->state();
    ErrorModelPoint& point = interval.point;
    // Mid-interval attitude: C_prev exp(dtheta/2) to second order.
    point.C_n_b = C_prev * exp_so3(0.5 * dtheta_b);
    point.f_ib_n = strapdown_->f_ib_n();
    point.v_n = s.v_n;
    point.earth = strapdown_->earth();
    point.dtheta_meas = sample_.dtheta;
    point.dv_meas = sample_.dv;
    point.dt = dt;
    interval.dtheta_b = dtheta_b;
    interval.v_mid_n = 0.5 * (v_prev + s.v_n);
    interval.t = sample_.t;
    t_prev_ = sample_.t;
    return true;
  }

  void correct(const Vector6& x_nav) { strapdown_->correct(x_nav.head<3>(), x_nav.tail<3>()); }
  /// The navigation solution restarted at rest with attitude C_n_b (position held at the site).
  void reinitialise(const Matrix3& C_n_b) {
    NavState nav = strapdown_->state();
    nav.q_n_b = Quaternion(C_n_b).normalized();
    nav.v_n.setZero();
    strapdown_->set_state(nav);
  }
  const NavState& state() const { return strapdown_->state(); }
  /// Time of the last sample read [s].
  double t() const { return t_prev_; }

 private:
  bool read_next() {
    if (!windows_) return imu_.next(sample_);
    if (!have_ahead_) return false;
    previous_ = sample_;
    sample_ = ahead_;
    have_ahead_ = imu_.next(ahead_);
    return true;
  }

  // Central differences about the sample; one-sided at the end of the data.
  SampleWindow window(double dt) const {
    SampleWindow w;
    w.dtheta = sample_.dtheta;
    w.dv = sample_.dv;
    w.dt = dt;
    w.dtheta_prev = previous_.dtheta;
    w.dv_prev = previous_.dv;
    w.dtheta_next = have_ahead_ ? ahead_.dtheta : sample_.dtheta;
    w.dv_next = have_ahead_ ? ahead_.dv : sample_.dv;
    w.span = dt + (have_ahead_ ? ahead_.t - sample_.t : 0.0);
    return w;
  }

  ImuSource& imu_;
  bool windows_;
  bool temperature_;               // the temperature coefficients are estimated
  double reference_temperature_c_; // T0 [degC]
  StrapdownConfig strapdown_config_;
  Geodetic site_;
  std::optional<Strapdown> strapdown_;
  ImuSample sample_;
  ImuSample previous_;  // the sample before sample_ (the start epoch's at first)
  ImuSample ahead_;     // the sample after sample_ (windows only)
  bool have_ahead_ = false;
  double t_prev_ = 0.0;
};

// History records every history_interval (CalibrationConfig), at the start and the end of each pass.
class HistoryWriter {
 public:
  // `states`: the leading states recorded (the result's layout; the program's clone follows them).
  HistoryWriter(const std::function<void(const HistoryRecord&)>& sink, double interval, int states)
      : sink_(sink), interval_(interval), states_(states) {}

  void begin_pass(int pass, double t, const Replay& replay) {
    pass_ = pass;
    recorded_ = Replay::InnovationTotals{};
    next_ = t;
    record(t, replay);
    next_ += interval_;
  }
  void at_epoch(double t, const Replay& replay) {
    if (t + 1e-9 < next_) return;
    record(t, replay);
    next_ += interval_;
  }
  void record(double t, const Replay& replay) {
    if (!sink_) return;
    HistoryRecord h;
    h.pass = pass_;
    h.t = t;
    h.estimate = replay.estimate().state().head(states_);
    h.sigma = replay.filter().P().diagonal().head(states_).cwiseMax(0.0).cwiseSqrt();
    const Replay::InnovationTotals& now = replay.innovation_totals();
    h.velocity_innovations = now.velocity - recorded_.velocity;
    h.velocity_nis = now.velocity_nis - recorded_.velocity_nis;
    h.attitude_innovations = now.attitude - recorded_.attitude;
    h.attitude_nis = now.attitude_nis - recorded_.attitude_nis;
    recorded_ = now;
    sink_(h);
  }

 private:
  const std::function<void(const HistoryRecord&)>& sink_;
  double interval_;
  int states_;
  int pass_ = 0;
  double next_ = 0.0;
  Replay::InnovationTotals recorded_;  // the replay's totals at the last record
};

// The common rotation of both installations (common_misalignment_directions): column k the
// parameter-state shift of zeta = e_k (both triads' dC + [e_k x]), zero outside the triads; empty
// if a triad's model cannot hold it (then the layout has no such unobservable direction).
std::optional<Eigen::MatrixXd> common_rotation_shift(const StateLayout& layout) {
  CouplingSubspace coupling = common_misalignment_directions(layout, Matrix3::Identity());
  if (!coupling.representable) return std::nullopt;
  coupling.directions.topRows<NavIdx::size>().setZero();
  return coupling.directions;
}

// The common misalignment zeta of a state vector (state_layout.hpp misalignment_functional).
Vector3 common_misalignment(const StateLayout& layout, const Eigen::VectorXd& state) {
  Vector3 zeta;
  for (int k = 0; k < 3; ++k) {
    zeta(k) = misalignment_functional(layout, MisalignmentCombination::common, k).dot(state);
  }
  return zeta;
}

// Everything one pass over the data uses.
struct PassContext {
  const CalibrationConfig& config;
  const AttitudeInput& attitude;
  DataFrontEnd& data;
  std::optional<ReferenceInterpolator>& reference;  // a RecordedReference's stream
  Replay& replay;
  HistoryWriter& history;
  CalibrationResult& result;
  std::optional<Eigen::MatrixXd> common_shift;  // common_rotation_shift, if held (hold_common_misalignment)
  std::optional<Vector3> held_common;            // zeta after the first pass
};

// Newton steps of the exact hold (hold_common_misalignment): each leaves |zeta - held| at
// ~|zeta - held|^2 (1e-6 rad -> 1e-12 rad), three reach round-off from any walk below 0.01 rad.
constexpr int kHoldSteps = 3;

// SelfAlignmentAtRest::hold_common_misalignment at the end of a pass: the first pass records zeta,
// later ones move the estimate back along the unobservable direction (the data fit it alike).
void hold_common_misalignment(PassContext& c) {
  if (!c.common_shift) return;
  ClosedLoopEstimate& estimate = c.replay.estimate();
  const Vector3 zeta = common_misalignment(c.result.layout, estimate.state());
  if (!c.held_common) {
    c.held_common = zeta;
    return;
  }
  const StateLayout& layout = c.result.layout;
  const bool full_triads = layout.gyro().size == TriadParam::size && layout.accelerometer().size == TriadParam::size;
  // A program of navigation-axis turns keeps the additive hold: with the exact one imucal's Ferraris
  // session with its program (tests/cli/test_real_ferraris_program_cli.cpp) still moved 0.6 sigma
  // after 8 passes (not examined further).
  if (!full_triads || !std::holds_alternative<SelfAlignmentAtRest>(c.attitude)) {
    const Eigen::VectorXd x = *c.common_shift * (zeta - *c.held_common);  // feed_back subtracts x
    estimate.feed_back(x);
    return;
  }
  // The full model holds any rotation of the body frame exactly: both triads are rotated by
  // exp(-[delta x]) (rotate_body_frame). The additive dC + [zeta x] of *c.common_shift is that
  // rotation only at zero errors and to first order: at installation errors of 1e-2 rad it moved
  // the scale factors by ~|delta| 1e-2 per pass, and the non-orthogonal I + [delta x] scales every
  // compensated vector by 1 + |delta|^2 / 2 (tactical hand sessions: NEES per dof 12.7, the
  // scale factors 1.4 sigma low on every axis). delta from the zeta functionals C along the
  // rotation's directions D at the estimate, delta = (C^T D)^-1 (zeta - held); Newton steps, as zeta
  // is the additive functional of the rotated estimate.
  for (int step = 0; step < kHoldSteps; ++step) {
    const Vector3 off = common_misalignment(layout, estimate.state()) - *c.held_common;
    if (!(off.cwiseAbs().maxCoeff() > 0.0)) break;
    const CouplingSubspace at =
        common_misalignment_directions(layout, Matrix3::Identity(), ImuParameters{estimate.gyro(), estimate.accelerometer()});
    Matrix3 CtD;
    for (int k = 0; k < 3; ++k) {
      CtD.row(k) = misalignment_functional(layout, MisalignmentCombination::common, k).transpose() * at.directions;
    }
    const Matrix3 C_bnew_b = exp_so3(-CtD.partialPivLu().solve(off));
    Eigen::VectorXd x = Eigen::VectorXd::Zero(layout.size());  // feed_back subtracts x
    for (const TriadStateBlock* block : {&layout.gyro(), &layout.accelerometer()}) {
      const TriadErrors& now = block == &layout.gyro() ? estimate.gyro() : estimate.accelerometer();
      const TriadParamVector rotated = pack(rotate_body_frame(now, C_bnew_b));
      x.segment(block->offset, block->size) = estimate.state().segment(block->offset, block->size) -
                                              Eigen::VectorXd(block->J_param_state.colPivHouseholderQr().solve(rotated));
    }
    estimate.feed_back(x);
  }
}

// The initial attitude of a pass (the reference at the first sample, or the alignment) and the
// replay's start covariance.
void start_pass(PassContext& c, int pass, const Eigen::MatrixXd& prior) {
  const ImuSample& first = c.data.begin_pass();
  const ClosedLoopEstimate& estimate = c.replay.estimate();
  std::visit(Overloaded{[&](const RecordedReference&) {
                          ReferenceInterpolator& reference = *c.reference;
                          reference.rewind();
                          const std::optional<Quaternion> q0 = reference.at(first.t);
                          if (!q0) {
                            throw ReferenceCoverageError(
                                "the reference attitude (from t = " + number_text(reference.first_time()) +
                                " s) does not cover the first IMU sample (t = " + number_text(first.t) +
                                " s): expected a reference row at or before the first IMU row");
                          }
                          c.result.t_start = first.t;
                          c.data.start(*q0);
                          c.replay.begin_pass(pass, prior);
                        },
                        [&](const SelfAlignmentAtRest& self) {
                          const AlignedAttitude aligned =
                              align_at(c.config, self.alignment, estimate.gyro(), estimate.accelerometer());
                          c.result.t_start = first.t;
                          c.data.start(aligned.q_n_b);
                          c.replay.begin_pass(pass, aligned_prior(c.replay.layout(), prior, aligned));
                        },
                        [&](const CommandedProgram& program) {
                          const AlignedAttitude aligned =
                              align_at(c.config, program.alignment, estimate.gyro(), estimate.accelerometer());
                          c.result.t_start = first.t;
                          c.data.start(aligned.q_n_b);
                          c.replay.begin_pass(pass, aligned_prior(c.replay.layout(), prior, aligned));
                          // The first commanded motion is observed against the attitude at the start.
                          c.replay.clone_attitude(aligned.q_n_b.toRotationMatrix());
                        }},
             c.attitude);
  c.history.begin_pass(pass, first.t, c.replay);
}

// True if t lies inside one of the sorted open spans; `hint` as in inside_rest.
bool inside_exclusion(const std::vector<TimeSpan>& spans, double t, std::size_t& hint) {
  hint = std::min(hint, spans.size());
  while (hint > 0 && spans[hint - 1].t_end > t) --hint;  // t went backwards (a new pass)
  while (hint < spans.size() && spans[hint].t_end <= t) ++hint;
  return hint < spans.size() && spans[hint].t_begin < t;
}

// What the data say at the epoch ending at t: at rest or not, the reference attitude.
EpochMeasurements epoch_measurements(PassContext& c, double t, std::size_t& rest_hint, std::size_t& exclusion_hint) {
  EpochMeasurements m;
  m.C_n_b_estimate = c.data.state().q_n_b.toRotationMatrix();
  std::visit(Overloaded{[&](const RecordedReference&) {
                          if (c.config.observe != Observation::velocity_attitude) return;
                          const std::optional<Quaternion> q_ref = c.reference->at(t);
                          if (!q_ref) {
                            throw ReferenceCoverageError(
                                "the reference attitude ends at t = " + number_text(c.reference->last_time()) +
                                " s, before the IMU data (filter epoch at t = " + number_text(t) +
                                " s): expected reference rows up to the last IMU row");
                          }
                          // Next to an excluded row the interpolated reference is no observation (nor a
                          // reset's attitude).
                          m.attitude_excluded = inside_exclusion(c.config.attitude_exclusions, t, exclusion_hint);
                          if (!m.attitude_excluded) m.C_n_b_reference = q_ref->toRotationMatrix();
                        },
                        [&](const SelfAlignmentAtRest& self) {
                          m.at_rest = inside_rest(self.alignment.rest, t, rest_hint);
                        },
                        [&](const CommandedProgram& program) {
                          m.at_rest = inside_rest(program.alignment.rest, t, rest_hint);
                        }},
             c.attitude);
  return m;
}

// One pass over the data; returns its summary (`previous`: the estimate at the end of the last pass).
PassSummary run_pass(PassContext& c, int pass, const Eigen::MatrixXd& prior, const Eigen::VectorXd& previous) {
  start_pass(c, pass, prior);
  std::size_t rest_hint = 0;  // search position in the rest intervals (SelfAlignmentAtRest)
  std::size_t exclusion_hint = 0;  // in attitude_exclusions
  ReplayInterval interval;
  while (c.data.next(c.replay.estimate(), interval)) {
    if (!c.replay.step(interval)) continue;
    c.replay.observe(epoch_measurements(c, interval.t, rest_hint, exclusion_hint));
    if (const std::optional<Matrix3> C_n_b = c.replay.take_reinitialisation()) c.data.reinitialise(*C_n_b);
    c.data.correct(c.replay.feed_back());
    c.replay.check_health(false);
    c.history.at_epoch(interval.t, c.replay);
  }
  if (c.replay.samples() < 2) throw std::invalid_argument("the IMU data hold too few samples to calibrate");
  if (c.config.self_alignment.gravity_magnitude_at_rest) {  // a rest that lasts to the end of the data
    c.replay.observe_rest_gravity();
    c.data.correct(c.replay.feed_back());
  }
  c.replay.check_health(true);
  c.result.t_end = c.data.t();
  hold_common_misalignment(c);
  c.history.record(c.data.t(), c.replay);
  return c.replay.end_pass(previous);
}

// The likely cause of an inconsistent last pass and its evidence (MisfitDiagnosis; the finding is
// the caller's). `held_while_turning`: a lock-out held while the table turned ended in an update
// (Replay::held_while_turning); `self_aligned`: a run without a reference (SelfAlignmentAtRest).
MisfitDiagnosis misfit_cause(const CalibrationConfig& config, const PassSummary& last, const ImuParameters& change,
                             bool table_arm, bool held_while_turning, bool self_aligned) {
  MisfitDiagnosis d;
  d.pass = last.pass;
  d.self_aligned = self_aligned;
  d.nis_turning = last.velocity.nis_turning;
  d.nis_still = last.velocity.nis_still;
  d.nis_after_motion = last.velocity.nis_after_motion;
  d.table_lever_arm_given = table_arm;
  d.estimated_terms = config.extra_terms;
  d.full_model = config.model == InstallationModel::full;
  // Without a reference the zero velocity is observed only inside the rest intervals: a turning
  // epoch there means the intervals (and the alignment over the first) take in motion.
  if (self_aligned && last.velocity.turning_epochs > 0) {
    d.cause = MisfitCause::alignment;
    d.turning_epochs = last.velocity.turning_epochs;
    return d;
  }
  const double consistent = std::max(last.velocity.nis_still, kMaxMeanNisPerDof);
  // Without a reference the rotation common to both triads is not in the data (no_reference.hpp): its
  // change says nothing of the priors, so the excursion is taken in the accelerometer frame.
  const bool common_free = self_aligned && config.model == InstallationModel::full;
  const double excursion = largest_prior_excursion(common_free ? to_accelerometer_frame(change) : change,
                                                   config.prior.gyro, config.prior.accel);
  d.prior_excursion = excursion;
  // The arm's signature: the turning epochs fit worse than the still ones (a lock-out held while
  // turning counts once they fit worse at all); without still epochs there is nothing to compare
  // with. An arm pulls the estimates far from their priors too (16 cm: 220 prior sigma), so its
  // signature comes first; an estimate far off under too tight priors (a MEMS run under
  // navigation-grade priors) leaves the still epochs as far off as the turning ones.
  const double turning_ratio = last.velocity.nis_turning / consistent;
  if (last.velocity.still_epochs > 0 &&
      ((held_while_turning && turning_ratio > 1.0) || turning_ratio > kLeverArmHintRatio)) {
    // As large a jump in the data at a turning epoch looks the same: both are named.
    d.cause = MisfitCause::table_lever_arm;
    return d;
  }
  const double after_motion_ratio = last.velocity.nis_after_motion / std::max(last.velocity.nis_still, 1.0);
  // Both signatures past their thresholds: an unmodelled motion term also pulls the estimates away
  // from their priors, and an estimate far off leaves residuals after the turns, so the cause named
  // is the one whose signature exceeds its threshold by the larger factor.
  const bool motion_signature = after_motion_ratio > kLeverArmHintRatio;
  const bool prior_signature = excursion > kPriorTooTightSigma;
  const bool motion_first = motion_signature && (!prior_signature || after_motion_ratio / kLeverArmHintRatio >
                                                                         excursion / kPriorTooTightSigma);
  if (prior_signature && !motion_first) {
    d.cause = MisfitCause::prior_too_tight;
  } else if (motion_signature) {
    d.cause = MisfitCause::motion_term;
  } else {
    d.cause = self_aligned ? MisfitCause::alignment : MisfitCause::data_jump;
  }
  return d;
}

// The gate's rejections in a pass; too many: more than kMaxRejectedFraction of the innovations.
struct Rejections {
  double rejected = 0.0;
  double innovations = 0.0;
  bool too_many() const { return rejected > kMaxRejectedFraction * innovations; }
  // The diagnosis's finding: the gate's rejections.
  void describe(const CalibrationConfig& config, MisfitDiagnosis& d) const {
    d.finding = MisfitDiagnosis::Finding::gate_rejections;
    d.rejected = rejected;
    d.innovations = innovations;
    d.gate_probability = config.gate.probability;
  }
};

Rejections rejections(const PassSummary& last) {
  return {static_cast<double>(last.velocity.rejected + last.attitude.rejected),
          static_cast<double>(last.velocity.updates + last.velocity.rejected + last.attitude.updates +
                              last.attitude.rejected)};
}

// The result comes from the last pass: returned only if that pass stayed consistent with the data,
// else a CalibrationMisfit naming the likely cause.
void require_consistent(const CalibrationConfig& config, const PassSummary& last, double max_forced_nis,
                        const ImuParameters& change, bool table_arm, bool held_while_turning, bool self_aligned) {
  // Without a reference (self_aligned) the rest intervals are all the data say: gated-out
  // innovations there are a model that does not fit, not outliers. (With a reference the result is
  // returned as not converged: calibrate().)
  const Rejections gated = rejections(last);
  const bool rejecting = self_aligned && gated.too_many();
  if (last.velocity.nis_mean <= kMaxMeanNisPerDof && last.attitude.nis_mean <= kMaxMeanNisPerDof &&
      max_forced_nis <= kMaxForcedNisPerDof && !rejecting) {
    return;
  }
  MisfitDiagnosis d = misfit_cause(config, last, change, table_arm, held_while_turning, self_aligned);
  if (rejecting) {
    gated.describe(config, d);
  } else {
    d.finding = MisfitDiagnosis::Finding::inconsistent;
    d.velocity_nis = last.velocity.nis_mean;
    d.attitude_nis = last.attitude.nis_mean;
    d.largest_forced_nis = max_forced_nis;
  }
  throw CalibrationMisfit(d, change);
}

// The estimate at the end minus the initial estimate (SI): what a prior must allow (CalibrationMisfit::change).
ImuParameters estimate_change(const ClosedLoopEstimate& estimate, const CalibrationConfig& config) {
  return {unpack(pack(estimate.gyro()) - pack(config.initial.gyro)),
          unpack(pack(estimate.accelerometer()) - pack(config.initial.accel))};
}

// After the last pass (calibrate()): whether the result is called converged, and why not.
void judge_convergence(const CalibrationConfig& config, const Replay& replay, const ImuParameters& change,
                       bool table_arm, bool aligned_at_rest, CalibrationResult& result) {
  // A run with a reference whose last pass rejected many innovations: the estimates are returned, but
  // as not converged, with the likely cause (a left-out table lever arm or term, an installation model
  // that cannot represent the installation, outliers).
  const Rejections gated = rejections(result.passes.back());
  if (gated.too_many()) result.converged = false;
  const PassSummary& last = result.passes.back();
  // With self_alignment.gravity_magnitude_at_rest the mean NIS of the last pass's |f| = g updates
  // (one dof each; Replay::observe_rest_gravity) counts too: an accelerometer that does not fit
  // gravity's magnitude at the rests is no converged calibration.
  const double fit_nis = std::max({last.velocity.nis_still, last.velocity.nis_mean, last.attitude.nis_mean,
                                   replay.gravity_nis_mean()});
  const bool misfit = fit_nis > kMaxConvergedNisPerDof;
  if (misfit) result.converged = false;
  if (!result.converged) {
    MisfitDiagnosis d =
        misfit_cause(config, result.passes.back(), change, table_arm, replay.held_while_turning(), aligned_at_rest);
    // The last pass fits the data and shows no signature: the passes ran out while still moving.
    const bool fallback = d.cause == MisfitCause::data_jump ||
                          (d.cause == MisfitCause::alignment && result.passes.back().velocity.turning_epochs == 0);
    if (gated.too_many()) {
      gated.describe(config, d);
    } else if (misfit) {
      d.finding = MisfitDiagnosis::Finding::not_fitting;
      d.fit_nis = fit_nis;
      d.converged_nis_bound = kMaxConvergedNisPerDof;
    } else if (fallback) {
      d.finding = MisfitDiagnosis::Finding::still_moving;
      d.cause = MisfitCause::passes_exhausted;
      d.passes_allowed = config.passes.max;
    }
    result.misfit = d;
  }
}

}  // namespace

CalibrationResult calibrate(const CalibrationConfig& config, ImuSource& imu, ReferenceSource& reference,
                            const std::function<void(const HistoryRecord&)>& on_history) {
  return calibrate(config, imu, RecordedReference{reference}, on_history);
}

CalibrationResult calibrate(const CalibrationConfig& config, ImuSource& imu, const AttitudeInput& attitude,
                            const std::function<void(const HistoryRecord&)>& on_history) {
  if (config.passes.max < 1) throw std::invalid_argument("at least one pass is needed");
  const SelfAlignmentAtRest* const self_aligned = std::get_if<SelfAlignmentAtRest>(&attitude);
  const bool aligned_at_rest = self_aligned || std::holds_alternative<CommandedProgram>(attitude);
  if (aligned_at_rest && config.observe != Observation::velocity) {
    throw std::invalid_argument("without a reference attitude only the velocity is observed (Observation::velocity)");
  }
  // A program reference observes against a clone of the attitude, a group of the replay only.
  const CommandedProgram* const program = std::get_if<CommandedProgram>(&attitude);
  FilterModelOptions model_options;
  if (program) model_options.program_angle_sigma = program->observations.angle_sigma;
  const FilterModel model = filter_model(config, model_options);
  CalibrationResult result;
  result.layout = model.layout;
  const StateLayout& layout = result.layout;
  if (!config.table_lever_arm.allFinite()) throw std::invalid_argument("the table lever arm is not finite");
  const bool table_arm = layout.find_group(kTableLeverArmGroup) != nullptr || !config.table_lever_arm.isZero(0.0);
  // The real-data terms need the neighbouring samples; without them the SPEC compensation.
  const bool windows = has_imu_extra_groups(layout) || config.initial.extra.any();

  // A program of navigation-axis turns only leaves the common misalignment unobservable: it is then
  // kept as without a reference (observes_common_misalignment, commanded_transition.hpp).
  const bool program_null = program != nullptr && !observes_common_misalignment(program->observations);
  Replay replay(config, model,
                (self_aligned && self_aligned->rotate_covariance_with_correction) || program_null,
                program ? &program->observations : nullptr);
  PassControl control(config, model.prior,
                      !(self_aligned && self_aligned->original_prior_every_pass &&
                        !config.self_alignment.heading_fixed_at_first_rest));
  std::optional<ReferenceInterpolator> interpolator;
  if (const RecordedReference* recorded = std::get_if<RecordedReference>(&attitude)) {
    interpolator.emplace(recorded->source.get());
  }
  DataFrontEnd data(config, imu, windows);
  HistoryWriter history(on_history, config.history_interval, layout.size());
  PassContext context{config, attitude, data, interpolator, replay, history, result, std::nullopt, std::nullopt};
  if ((self_aligned && self_aligned->hold_common_misalignment) || program_null) {
    context.common_shift = common_rotation_shift(layout);
  }
  Eigen::VectorXd previous = replay.estimate().parameters();
  for (int pass = 1; pass <= config.passes.max; ++pass) {
    try {
      result.passes.push_back(run_pass(context, pass, control.prior(), previous));
    } catch (const FilterDivergence& e) {
      // A covariance that breaks down in a run without a reference: the initial attitude is the
      // one input the data do not check before the filter runs.
      if (!aligned_at_rest) throw;
      MisfitDiagnosis d;
      d.finding = MisfitDiagnosis::Finding::diverged;
      d.cause = MisfitCause::alignment;
      d.pass = pass;
      d.divergence = e.what();
      d.self_aligned = true;
      throw CalibrationMisfit(d, estimate_change(replay.estimate(), config));
    }
    previous = replay.estimate().parameters();
    if (control.finish_pass(result.passes.back(), replay.filter().P())) {
      result.converged = true;
      break;
    }
  }
  const ImuParameters change = estimate_change(replay.estimate(), config);
  require_consistent(config, result.passes.back(), replay.max_forced_nis(), change, table_arm,
                     replay.held_while_turning(), aligned_at_rest);
  judge_convergence(config, replay, change, table_arm, aligned_at_rest, result);
  assemble_result(replay, result);
  result.commanded_program = program != nullptr && !program_null;
  if (model.replay_layout.size() > layout.size()) {
    // The clone is the last group: the result's states lead.
    result.covariance = result.covariance.topLeftCorner(layout.size(), layout.size()).eval();
    result.state_estimate = result.state_estimate.head(layout.size()).eval();
  }
  result.navigation_resets = replay.resets();
  return result;
}

}  // namespace sinscal
