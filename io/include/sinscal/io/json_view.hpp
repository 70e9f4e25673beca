// Validating read access to a parsed JSON document: every accessor knows the file and the JSON path
// it reads, so that an error says e.g. "params.json: gyro.installation: expected 3x3 array, got 2x3".
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "sinscal/mechanization/so3.hpp"

namespace sinscal::io {

/// Reads and parses a JSON file; parse errors name the file, line and column.
nlohmann::json load_json_file(const std::string& path);

/// Parses JSON text read from `path` (named in the errors) like load_json_file; a member name
/// repeated in one object is an error naming its JSON path.
nlohmann::json parse_json_text(const std::string& text, const std::string& path);

/// A JSON value together with where it came from.
class JsonView {
 public:
  JsonView(const nlohmann::json& value, std::string file, std::string path = "");

  const nlohmann::json& raw() const { return *value_; }
  const std::string& file() const { return file_; }
  /// JSON path of this value, "" for the document root.
  const std::string& path() const { return path_; }

  bool is_object() const { return value_->is_object(); }
  bool is_array() const { return value_->is_array(); }
  bool is_string() const { return value_->is_string(); }
  bool is_number() const { return value_->is_number(); }

  /// Member `key` (error if this is not an object or the key is missing).
  JsonView at(const std::string& key) const;
  /// Member `key` if present and not null.
  std::optional<JsonView> find(const std::string& key) const;
  /// Element `index` of an array (error if not an array or out of range).
  JsonView at(std::size_t index) const;
  /// Array size (error if not an array).
  std::size_t size() const;

  /// A finite number.
  double number() const;
  /// A finite number in [lo, hi].
  double number_in(double lo, double hi) const;
  /// A whole non-negative number.
  std::uint64_t unsigned_integer() const;
  std::string string() const;
  bool boolean() const;
  /// An array of exactly three finite numbers.
  Vector3 vector3() const;
  /// A 3x3 array of finite numbers.
  Matrix3 matrix3() const;

  /// Throws InputError "file: path: expected <expected>, got <what this value is>".
  [[noreturn]] void fail_expected(const std::string& expected) const;
  /// Throws InputError "file: path: <message>".
  [[noreturn]] void fail(const std::string& message) const;

  /// Short description of a JSON value's type/shape for messages ("a string", "2x3 array", ...).
  static std::string describe(const nlohmann::json& value);

 private:
  std::string child_path(const std::string& key) const;
  std::string child_path(std::size_t index) const;

  const nlohmann::json* value_;
  std::string file_;
  std::string path_;
};

/// How an unknown-member error lists the known members: quoted in the order given
/// ("expected one of \"a\", \"b\""), or sorted and unquoted ("expected one of: a, b"; the
/// calibration config).
enum class MemberList { quoted, sorted };

/// Throws InputError naming the member if `object` (an error if not an object) has a member not
/// in `allowed`.
void reject_unknown_members(const JsonView& object, const std::vector<std::string>& allowed,
                            MemberList list = MemberList::quoted);

}  // namespace sinscal::io
