#include "sinscal/io/format.hpp"

#include <array>
#include <charconv>
#include <cmath>
#include <sstream>
#include <stdexcept>
#include <system_error>

namespace sinscal::io {

namespace {
// Longest shortest-round-trip double: sign, 17 digits, point, "e-308" -> 24 characters.
constexpr std::size_t kShortestBufferSize = 32;
// Fixed-point of the largest double (309 integer digits) plus sign, point and decimals.
constexpr std::size_t kFixedBufferSize = 400;
constexpr int kMaxFixedDecimals = 30;
// Characters of a bad field quoted in messages.
constexpr std::size_t kMaxQuotedField = 40;

void throw_if_not_finite(const nlohmann::json& value, const std::string& path) {
  if (value.is_number_float()) {
    if (!std::isfinite(value.get<double>())) {
      throw std::invalid_argument("dump_json: non-finite number at " + (path.empty() ? "(document root)" : path) +
                                  " cannot be written to JSON");
    }
  } else if (value.is_object()) {
    for (auto it = value.begin(); it != value.end(); ++it) {
      throw_if_not_finite(it.value(), path.empty() ? it.key() : path + "." + it.key());
    }
  } else if (value.is_array()) {
    for (std::size_t i = 0; i < value.size(); ++i) {
      throw_if_not_finite(value[i], path + "[" + std::to_string(i) + "]");
    }
  }
}
}  // namespace

void append_double(std::string& out, double x) {
  std::array<char, kShortestBufferSize> buffer{};
  const std::to_chars_result result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), x);
  if (result.ec != std::errc()) {
    throw std::logic_error("append_double: buffer too small");  // impossible for a double
  }
  out.append(buffer.data(), result.ptr);
}

std::string format_double(double x) {
  std::string out;
  append_double(out, x);
  return out;
}

std::string format_fixed(double x, int decimals) {
  if (decimals < 0 || decimals > kMaxFixedDecimals) {
    throw std::invalid_argument("format_fixed: decimals must be in [0, 30]");
  }
  if (!std::isfinite(x)) {
    return format_double(x);
  }
  std::array<char, kFixedBufferSize> buffer{};
  const std::to_chars_result result = std::to_chars(buffer.data(), buffer.data() + buffer.size(), x,
                                                    std::chars_format::fixed, decimals);
  if (result.ec != std::errc()) {
    throw std::logic_error("format_fixed: buffer too small");
  }
  std::string text(buffer.data(), result.ptr);
  // "-0.000" for a tiny negative value: print it as the zero it rounds to.
  if (text.front() == '-' && text.find_first_not_of("-0.") == std::string::npos) {
    text.erase(0, 1);
  }
  return text;
}

std::string format_significant(double x, int digits) {
  std::ostringstream out;
  out.precision(digits);
  out << x;
  return out.str();
}

std::string pad_left(const std::string& text, std::size_t width) {
  return text.size() >= width ? " " + text : std::string(width - text.size(), ' ') + text;
}

std::string pad_right(const std::string& text, std::size_t width) {
  return text.size() >= width ? text + " " : text + std::string(width - text.size(), ' ');
}

std::string quoted_field(std::string_view field) {
  std::string text;
  for (const char c : field.substr(0, kMaxQuotedField)) {
    const auto u = static_cast<unsigned char>(c);
    const bool control = u < 0x20 && c != '\t' && c != '\r' && c != '\n';
    text += control || u >= 0x7f ? '?' : c;
  }
  if (field.size() > kMaxQuotedField) text += "...";
  return "\"" + text + "\"";
}

nlohmann::json vector_json(const Eigen::VectorXd& v) {
  nlohmann::json j = nlohmann::json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) j.push_back(v(i));
  return j;
}

nlohmann::json matrix_json(const Eigen::MatrixXd& M) {
  nlohmann::json j = nlohmann::json::array();
  for (Eigen::Index r = 0; r < M.rows(); ++r) j.push_back(vector_json(M.row(r).transpose()));
  return j;
}

std::string dump_json(const nlohmann::json& value) {
  throw_if_not_finite(value, "");
  return value.dump(2) + "\n";
}

}  // namespace sinscal::io
