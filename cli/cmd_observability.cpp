// sinscal observability SEQUENCE.json [--observe velocity|velocity+attitude]
//   [--model full|lower-triangular|misalignment] [--config CAL.json] [--json OUT.json]
//   [--rank-safety X] [--information-floor F] [--terms LIST]
//
// --terms (as calibrate: size-effect,quadratic-scale-factor,g-sensitivity,time-offset,table-lever-arm, all, none;
// replaces the config's "terms") adds the real-data terms' states to the analysis.
//
// The observability analysis of a turntable sequence for the calibration filter (docs/observability.md):
// the rank of the normalised information matrix over the whole trajectory and of the PWCS stripped
// observability matrix, the unobservable directions interpreted against the common-misalignment
// coupling, and the predicted 1-sigma of every state from a covariance analysis (no data needed).
// The report is in engineering units; --json writes docs/formats.md section 5's shape in SI units.
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <memory>
#include <optional>
#include <sstream>
#include <string>
#include <vector>

#include "calibration_options.hpp"
#include "commands.hpp"
#include "shipped_files.hpp"
#include "engineering_units.hpp"
#include "sinscal/filter/calibrator.hpp"
#include "sinscal/io/atomic_file.hpp"
#include "sinscal/io/calibration_config.hpp"
#include "sinscal/io/errors.hpp"
#include "sinscal/io/format.hpp"
#include "sinscal/io/params_json.hpp"
#include "sinscal/io/sequence_json.hpp"
#include "sinscal/io/option_names.hpp"
#include "sinscal/io/term_names.hpp"
#include "sinscal/observability/observability.hpp"
#include "sinscal/runs/observability_run.hpp"

namespace sinscal::cli {

namespace {

// The command's options: the run's request, filled directly by the parser, and where the JSON goes.
struct ObservabilityOptionsCli {
  runs::ObservabilityRequest request;
  std::string json_path;  // OUT.json, empty: no JSON
};

// Components of a direction shown in words: at most this many, those above this fraction of the
// largest, both in units of the prior sigma (SI unit vectors mix rad, rad/s and m/s^2).
constexpr std::size_t kComponentsShown = 8;
constexpr double kComponentFraction = 1e-3;
constexpr double kTieFraction = 1e-6;  // components closer than this (relative) are shown in state order
// Directions listed one by one (all: at most the number of states).
constexpr Eigen::Index kDirectionsListed = kMaxStates;  // all of them
// Participation (squared norm of a state's row of the orthonormal null basis, normalised
// coordinates): at least this is "unobservable", above the lower bound "partly unobservable".
constexpr double kUnobservableParticipation = 0.99;
constexpr double kPartlyParticipation = 0.01;
constexpr std::size_t kNameWidth = 37;
constexpr int kSingularShown = 3;  // smallest kept and largest dropped singular values shown

std::string scientific(double x, int digits = 2) {
  std::ostringstream s;
  s << std::scientific << std::setprecision(digits) << x;
  return s.str();
}

std::string signed_scientific(double x) { return (x >= 0.0 ? "+" : "") + scientific(x, 3); }

using io::pad_left;
using io::pad_right;

std::string join_angles(const Eigen::VectorXd& angles) {
  std::string text;
  for (Eigen::Index i = 0; i < angles.size(); ++i) text += (i ? " " : "") + scientific(angles(i));
  return text;
}

// The significant components of a unit direction over the states (SI), largest first in units of
// the prior sigma (`scale`), which is what makes a rad/s next to a rad comparable.
std::string direction_in_words(const Eigen::VectorXd& d, const Eigen::VectorXd& scale,
                               const std::vector<std::string>& names) {
  const Eigen::VectorXd d_n = d.cwiseQuotient(scale);
  std::vector<Eigen::Index> order(static_cast<std::size_t>(d.size()));
  for (Eigen::Index i = 0; i < d.size(); ++i) order[static_cast<std::size_t>(i)] = i;
  // Largest first; entries equal to kTieFraction (e.g. the +-1/sqrt(5) of a coupling direction)
  // keep the state order.
  const double largest = d_n.cwiseAbs().maxCoeff();
  const auto key = [&](Eigen::Index i) { return std::round(std::abs(d_n(i)) / largest / kTieFraction); };
  std::stable_sort(order.begin(), order.end(), [&](Eigen::Index a, Eigen::Index b) { return key(a) > key(b); });
  std::string text;
  std::size_t shown = 0;
  std::size_t hidden = 0;
  for (const Eigen::Index i : order) {
    if (std::abs(d_n(i)) < kComponentFraction * largest) break;
    if (shown == kComponentsShown) {
      ++hidden;
      continue;
    }
    text += (shown ? ", " : "") + signed_scientific(d(i)) + " " + names[static_cast<std::size_t>(i)];
    ++shown;
  }
  if (hidden > 0) text += ", ... (" + std::to_string(hidden) + " more)";
  return text;
}

// "attitude_error[0..2], gyro.installation[1][2], ..." for the states of a participation class.
std::string states_with_participation(const Eigen::VectorXd& participation, const std::vector<std::string>& names,
                                      double lo, double hi) {
  std::string text;
  for (Eigen::Index i = 0; i < participation.size(); ++i) {
    if (participation(i) >= lo && participation(i) < hi) {
      text += (text.empty() ? "" : ", ") + names[static_cast<std::size_t>(i)];
    }
  }
  return text.empty() ? "none" : text;
}

void print_singular_values(std::ostream& out, const SubspaceAnalysis& a, double information_floor) {
  const Eigen::Index n = a.singular_values.size();
  const Eigen::Index first = std::max<Eigen::Index>(0, a.rank - kSingularShown);
  const Eigen::Index last = std::min<Eigen::Index>(n, a.rank + kSingularShown);
  out << "    smallest singular values:";
  for (Eigen::Index i = first; i < last; ++i) {
    if (i == a.rank) out << "  |";
    out << " " << scientific(a.singular_values(i));
  }
  if (a.rank == n) out << "  | (none dropped)";
  out << "\n";
  // The decision is taken on the square root; the report shows the information values (squares).
  const double round_off = a.decision.round_off_floor * a.decision.round_off_floor;
  out << "    threshold " << scientific(a.decision.threshold * a.decision.threshold) << " = max(round-off floor "
      << scientific(round_off) << ", information floor " << scientific(information_floor) << ")";
  if (a.rank < n) {
    out << "; gap at the rank " << scientific(a.decision.gap * a.decision.gap);
  }
  out << "\n";
}

void print_subspace(std::ostream& out, const SubspaceAnalysis& a, const ObservabilityReport& r,
                    double information_floor) {
  const std::vector<std::string>& names = r.layout.names();
  const Eigen::Index n = r.layout.size();
  out << "    rank " << a.rank << " of " << n << "\n";
  print_singular_values(out, a, information_floor);
  const Eigen::Index d = n - a.rank;
  if (d == 0) {
    out << "    every state is observable\n";
    return;
  }
  out << "    unobservable directions (" << d << "), unit vectors over the states in SI units; [the coupling\n"
         "    rotation, or the state the direction is built on: 1 there, 0 in the other bracketed states]:\n";
  static const char* const kAxes[3] = {"x", "y", "z"};
  for (Eigen::Index c = 0; c < std::min(d, kDirectionsListed); ++c) {
    out << "      " << (c + 1) << ". ";
    const int pivot = a.pivot_states[static_cast<std::size_t>(c)];
    if (pivot < 0) {
      out << "[zeta about body " << kAxes[c] << "] ";
    } else {
      out << "[" << names[static_cast<std::size_t>(pivot)] << "] ";
    }
    out << direction_in_words(a.unobservable.col(c), r.scale, names) << "\n";
  }
  if (d > kDirectionsListed) out << "      ... " << (d - kDirectionsListed) << " more (see --json)\n";
  out << "    share of each state's prior in the unobservable subspace (participation, normalised):\n"
      << "      unobservable (>= " << kUnobservableParticipation << "): "
      << states_with_participation(a.participation, names, kUnobservableParticipation, 2.0) << "\n"
      << "      partly (" << kPartlyParticipation << " .. " << kUnobservableParticipation
      << "): " << states_with_participation(a.participation, names, kPartlyParticipation, kUnobservableParticipation)
      << "\n";
  if (a.coupling_angles_normalised.size() > 0) {
    out << "    principal angles to the common-misalignment subspace [rad]: normalised "
        << join_angles(a.coupling_angles_normalised) << ", SI " << join_angles(a.coupling_angles_si) << "\n";
    if (a.matches_coupling) {
      out << "    => the unobservable subspace IS the common-misalignment coupling: a common small rotation zeta\n"
             "       of both installation matrices with the attitude error C_n_b(t0) zeta (zeta = e_x, e_y, e_z);\n"
             "       states involved: attitude_error[0..2], the installation (or misalignment) states of the gyro\n"
             "       and of the accelerometer; add attitude observations to remove it\n";
    } else if (a.aligned_to_coupling) {
      out << "    => the unobservable subspace contains the common-misalignment coupling (directions 1-3)\n";
    } else {
      out << "    => the unobservable subspace is not the common-misalignment coupling\n";
    }
  }
}

std::string rank_summary(const std::vector<SegmentObservability>& segments) {
  std::vector<int> ranks;
  for (const SegmentObservability& s : segments) ranks.push_back(s.rank);
  const bool same = std::all_of(ranks.begin(), ranks.end(), [&](int r) { return r == ranks.front(); });
  if (same) return std::to_string(ranks.front()) + " in every dwell";
  std::string text;
  for (const SegmentObservability& s : segments) {
    text += (text.empty() ? "" : ", ") + std::string("step ") + std::to_string(s.step_index) + ": " +
            std::to_string(s.rank);
  }
  return text;
}

// Section 2: the PWCS analysis over the dwells (not run for a program reference).
void print_pwcs(std::ostream& out, const ObservabilityOptionsCli& o, const ObservabilityReport& r, std::size_t dwells) {
  if (o.request.program_sigma_deg) {
    out << "\n2. PWCS analysis: not run for the program reference (its observations lie between the dwells)\n";
    return;
  }
  out << "\n2. PWCS analysis over the " << dwells << " dwells (Goshen-Meskin & Bar-Itzhack 1992)\n";
  if (r.pwcs.segments.empty()) {
    out << "    the sequence has no dwell\n";
  } else {
    double worst = 0.0;
    for (const SegmentObservability& s : r.pwcs.segments) worst = std::max(worst, s.condition_residual);
    out << "    rank of each dwell's observability matrix: " << rank_summary(r.pwcs.segments) << "\n"
        << "    condition N(O_j) in N(F_j): " << (r.pwcs.condition_holds ? "holds in every dwell" : "VIOLATED")
        << " (largest |F_j N_j| / |F_j| " << scientific(worst) << ")\n"
        << "  stripped observability matrix (the dwells stacked, the rotations left out):\n";
    print_subspace(out, r.pwcs.som, r, o.request.information_floor);
    out << "  the dwells with their transitions from t0 (rotations included, total observability matrix):\n";
    print_subspace(out, r.pwcs.tom, r, o.request.information_floor);
    if (r.pwcs.som.rank != r.pwcs.tom.rank) {
      out << "    note: the SOM rank differs from the total: the SOM takes the state to be the same in every\n"
             "    dwell, but the rotations between the dwells move the unobservable directions (the attitude\n"
             "    part C_n_b zeta turns with the body), so the SOM theorem does not apply across them; the\n"
             "    information matrix (1.) is the reference\n";
    }
  }
}

void print_report(std::ostream& out, const ObservabilityOptionsCli& o, const ObservabilityReport& r,
                  const CalibrationConfig& config, const TurntableTrajectory& trajectory) {
  const std::string& path = o.request.sequence_path;
  const std::size_t dwells = r.static_segments;
  const std::size_t rotations = trajectory.segments().size() - dwells;
  const int n = r.layout.size();
  out << "sinscal observability: " << path << "\n"
      << "  " << io::format_fixed(r.duration, 1) << " s at " << io::format_fixed(trajectory.rate_hz(), 0) << " Hz ("
      << r.samples << " IMU intervals), " << trajectory.segments().size() << " steps: " << dwells << " dwells, "
      << rotations << " rotations\n"
      << "  filter " << io::format_fixed(r.filter_rate_hz, 1) << " Hz (" << r.epochs << " epochs), observe "
      << io::observation_name(r.observe) << ", model " << io::installation_model_name(r.layout.model()) << " (" << n
      << " states)\n";
  if (o.request.program_sigma_deg) {
    out << "  reference: the program (the sequence's commanded motions between the dwells), each angle known to "
        << io::format_significant(*o.request.program_sigma_deg, 6) << " deg\n";
  }
  if (config.extra_terms.any()) out << "  real-data terms: " << io::to_string(config.extra_terms) << "\n";
  const bool zero_nominal = pack(config.initial.gyro).isZero(0.0) && pack(config.initial.accel).isZero(0.0);
  out << "  linearised on the nominal trajectory with "
      << (zero_nominal ? "zero sensor errors" : "the config's initial estimate as the sensor errors") << "\n\n";

  out << "1. Information matrix over the whole trajectory, rotations included\n"
         "   (normalised by the prior and the measurement noise; deterministic: no process noise)\n";
  print_subspace(out, r.information, r, o.request.information_floor);

  print_pwcs(out, o, r, dwells);

  const CovarianceAnalysis& c = r.covariance;
  out << "\n3. Predicted 1-sigma at the end of the sequence (the filter's covariance recursion, one pass)\n"
      << "   degree of observability = prior sigma / predicted sigma (1: nothing learned)\n";
  out << "    " << pad_right("state", kNameWidth) << pad_right("unit", 8) << pad_left("prior", 12)
      << pad_left("predicted", 14) << pad_left("prior/pred.", 13) << "\n";
  for (int i = 0; i < n; ++i) {
    const std::string& name = r.layout.names()[static_cast<std::size_t>(i)];
    const EngineeringUnit unit = engineering_unit(r.layout.quantities()[static_cast<std::size_t>(i)]);
    const double k = 1.0 / unit.si_per_unit;
    out << "    " << pad_right(name, kNameWidth) << pad_right(unit.name, 8)
        << pad_left(io::format_fixed(c.prior_sigma(i) * k, 4), 12)
        << pad_left(io::format_fixed(c.predicted_sigma(i) * k, 6), 14)
        << pad_left(io::format_fixed(c.degree_of_observability(i), 2), 13) << "\n";
  }
}

int run_observability(const ObservabilityOptionsCli& o) {
  const runs::ObservabilityOutcome outcome = runs::observability_run(o.request);
  const TurntableTrajectory& trajectory = outcome.trajectory;
  const CalibrationConfig& config = outcome.config;
  const ObservabilityReport& report = outcome.report;

  // Everything is computed before anything is written: an error leaves no output behind.
  std::ostringstream text;
  print_report(text, o, report, config, trajectory);
  if (!o.json_path.empty()) {
    io::write_file_atomically(o.json_path, io::dump_json(outcome.json));
    text << "\nanalysis written to " << o.json_path << "\n";
  }
  std::cout << text.str() << std::flush;
  return 0;
}

}  // namespace

void add_observability_command(CLI::App& app, CommandList& commands) {
  auto options = std::make_shared<ObservabilityOptionsCli>();
  CLI::App* sub = app.add_subcommand(
      "observability",
      "Observability of a turntable sequence for the calibration filter: rank and unobservable directions "
      "of the normalised information matrix (whole trajectory) and of the PWCS stripped observability "
      "matrix (dwells), their interpretation as the common-misalignment coupling, and the predicted "
      "1-sigma of every state from a covariance analysis (no data needed)");
  sub->add_option("sequence", options->request.sequence_path, "turntable sequence (docs/formats.md section 4)")
      ->required()
      ->type_name("SEQUENCE.json")
      ->transform(shipped_file("sequences"));
  add_observe_option(*sub, options->request.observe, "observations (default velocity+attitude)");
  add_model_option(*sub, options->request.model, "installation model (default full)");
  sub->add_option("--config", options->request.config_path, "calibration config: noise, priors, filter rate (as calibrate)")
      ->type_name("CAL.json")
      ->transform(shipped_file("configs"));
  sub->add_option("--json", options->json_path,
                  "also write {\"states\", \"rank\", \"singular_values\", \"unobservable\", ...} (SI units) to "
                  "this file, atomically")
      ->type_name("OUT.json")
      ->check([](const std::string& path) { return path.empty() ? std::string("empty file name") : std::string(); });
  sub->add_option("--program-sigma-deg", options->request.program_sigma_deg,
                  "analyse the sequence as the program reference (reference_kind \"program\"): the zero velocity "
                  "inside the dwells, each commanded motion as an attitude change with this 1-sigma per angle [deg]; "
                  "with --observe velocity")
      ->check(positive_number());
  sub->add_option("--rank-safety", options->request.rank_safety,
                  "multiplier of the round-off floor of the rank threshold (default 1000)")
      ->check(positive_number());
  sub->add_option("--information-floor", options->request.information_floor,
                  "normalised information (fraction of the prior information) below which a direction is "
                  "unobservable (default 0.01)")
      ->check(non_negative_number());
  add_terms_option(*sub, options->request.terms,
                   "Real-data and model terms in the analysis, as calibrate's --terms: " + io::imu_extra_term_names());
  commands.push_back({sub, [options] { return run_observability(*options); }});
}

}  // namespace sinscal::cli
