#include "sinscal/io/json_view.hpp"

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <optional>
#include <set>
#include <sstream>
#include <vector>

#include "sinscal/io/errors.hpp"

namespace sinscal::io {

namespace {

// "line L column C" of a byte offset into `text` (1-based).
std::string text_location(const std::string& text, std::size_t offset) {
  offset = std::min(offset, text.size());
  std::size_t line = 1;
  std::size_t column = 1;
  for (std::size_t i = 0; i < offset; ++i) {
    if (text[i] == '\n') {
      ++line;
      column = 1;
    } else {
      ++column;
    }
  }
  return "line " + std::to_string(line) + " column " + std::to_string(column);
}

// Where a parse stops: the DOM parser's out_of_range error (a number beyond the double range)
// carries no position, so the text is parsed again with a SAX handler that records it.
class ErrorLocator : public nlohmann::json_sax<nlohmann::json> {
 public:
  std::optional<std::size_t> offset;  // first byte of the token where the parse failed

  bool null() override { return true; }
  bool boolean(bool) override { return true; }
  bool number_integer(number_integer_t) override { return true; }
  bool number_unsigned(number_unsigned_t) override { return true; }
  bool number_float(number_float_t, const string_t&) override { return true; }
  bool string(string_t&) override { return true; }
  bool binary(binary_t&) override { return true; }
  bool start_object(std::size_t) override { return true; }
  bool key(string_t&) override { return true; }
  bool end_object() override { return true; }
  bool start_array(std::size_t) override { return true; }
  bool end_array() override { return true; }
  bool parse_error(std::size_t position, const std::string& last_token, const nlohmann::json::exception&) override {
    offset = position >= last_token.size() ? position - last_token.size() : 0;
    return false;
  }
};

// A member name that occurs twice in one object: the DOM parser keeps the last value silently
// (RFC 8259 section 4 leaves it to the reader), so a second parse records the first repeated name
// and the JSON path of its object, in JsonView's spelling ("a.b[2].c").
class DuplicateFinder : public nlohmann::json_sax<nlohmann::json> {
 public:
  std::optional<std::string> path;  // path of the repeated member
  std::string name;                 // its name

  bool null() override { return value(); }
  bool boolean(bool) override { return value(); }
  bool number_integer(number_integer_t) override { return value(); }
  bool number_unsigned(number_unsigned_t) override { return value(); }
  bool number_float(number_float_t, const string_t&) override { return value(); }
  bool string(string_t&) override { return value(); }
  bool binary(binary_t&) override { return value(); }
  bool start_object(std::size_t) override {
    value();
    frames_.push_back(Frame{true, {}, 0, {}});
    return true;
  }
  bool key(string_t& k) override {
    Frame& frame = frames_.back();
    if (!frame.keys.insert(k).second) {
      std::string p;
      for (std::size_t i = 0; i + 1 < frames_.size(); ++i) p += segment(frames_[i], p.empty());
      path = p + (p.empty() ? "" : ".") + k;
      name = k;
      return false;
    }
    frame.key = k;
    return true;
  }
  bool end_object() override { return pop(); }
  bool start_array(std::size_t) override {
    value();
    frames_.push_back(Frame{false, {}, 0, {}});
    return true;
  }
  bool end_array() override { return pop(); }
  bool parse_error(std::size_t, const std::string&, const nlohmann::json::exception&) override { return false; }

 private:
  struct Frame {
    bool object;
    std::string key;        // an object's member being read
    std::size_t count;      // an array's elements started so far
    std::set<std::string> keys;
  };
  std::vector<Frame> frames_;

  bool value() {
    if (!frames_.empty() && !frames_.back().object) ++frames_.back().count;
    return true;
  }
  bool pop() {
    frames_.pop_back();
    return true;
  }
  static std::string segment(const Frame& frame, bool first) {
    if (frame.object) return (first ? "" : ".") + frame.key;
    return "[" + std::to_string(frame.count - 1) + "]";
  }
};

}  // namespace

nlohmann::json load_json_file(const std::string& path) {
  std::error_code ec;
  if (std::filesystem::is_directory(path, ec)) {
    throw_input_error(path, "", "expected a JSON file, got a directory");
  }
  std::ifstream in(path, std::ios::binary);
  if (!in) {
    throw_input_error(path, "", "cannot open file for reading");
  }
  std::ostringstream buffer;
  buffer << in.rdbuf();
  return parse_json_text(buffer.str(), path);
}

nlohmann::json parse_json_text(const std::string& text, const std::string& path) {
  if (text.empty()) {
    throw_input_error(path, "", "expected a JSON document, got an empty file");
  }
  // NUL bytes never occur in JSON text (nlohmann would report the first one as the end of input).
  const std::size_t nul = text.find('\0');
  if (nul != std::string::npos) {
    throw_input_error(path, text_location(text, nul), "binary data (a NUL byte): expected a JSON text file");
  }
  nlohmann::json document;
  try {
    document = nlohmann::json::parse(text);
  } catch (const nlohmann::json::parse_error& e) {
    // Translate the byte offset into line and column.
    std::string what = e.what();
    const std::size_t pos = what.find("syntax error");
    if (pos != std::string::npos) {
      what = what.substr(pos);
    }
    // The parser quotes the bytes it read last: keep the message printable (binary files).
    for (char& c : what) {
      const auto u = static_cast<unsigned char>(c);
      if (u < 0x20 || u >= 0x7f) c = '?';
    }
    throw_input_error(path, text_location(text, e.byte == 0 ? 0 : e.byte - 1), "malformed JSON (" + what + ")");
  } catch (const nlohmann::json::out_of_range& e) {
    // A number beyond the double range (e.g. 1e400, the only way to spell infinity in JSON).
    std::string what = e.what();
    const std::size_t pos = what.find("number overflow");
    if (pos != std::string::npos) {
      what = what.substr(pos);
    }
    ErrorLocator locator;
    nlohmann::json::sax_parse(text, &locator);
    throw_input_error(path, locator.offset ? text_location(text, *locator.offset) : "",
                      "expected finite numbers (" + what + ")");
  }
  DuplicateFinder duplicates;
  nlohmann::json::sax_parse(text, &duplicates);
  if (duplicates.path) {
    throw_input_error(path, *duplicates.path,
                      "expected each member name once in an object, got \"" + duplicates.name + "\" twice");
  }
  return document;
}

JsonView::JsonView(const nlohmann::json& value, std::string file, std::string path)
    : value_(&value), file_(std::move(file)), path_(std::move(path)) {}

std::string JsonView::child_path(const std::string& key) const {
  return path_.empty() ? key : path_ + "." + key;
}

std::string JsonView::child_path(std::size_t index) const {
  return path_ + "[" + std::to_string(index) + "]";
}

std::string JsonView::describe(const nlohmann::json& value) {
  if (value.is_null()) return "null";
  if (value.is_boolean()) return "a boolean";
  if (value.is_number()) return "a number";
  if (value.is_string()) return "a string";
  if (value.is_object()) return "an object";
  if (value.is_array()) {
    if (value.empty()) return "an empty array";
    bool all_arrays = true;
    std::size_t inner = value.front().is_array() ? value.front().size() : 0;
    for (const auto& element : value) {
      if (!element.is_array() || element.size() != inner) {
        all_arrays = false;
        break;
      }
    }
    if (all_arrays) return std::to_string(value.size()) + "x" + std::to_string(inner) + " array";
    const std::string text = "an array of " + std::to_string(value.size());
    if (!value.front().is_array()) return text;
    // Rows of a matrix: say which row breaks the shape ("got an array of 3" alone reads as right).
    std::string lengths;
    for (std::size_t i = 0; i < value.size(); ++i) {
      if (!value[i].is_array()) return text + " (element [" + std::to_string(i) + "] is " + describe(value[i]) + ")";
      lengths += (i == 0 ? "" : ", ") + std::to_string(value[i].size());
    }
    return text + " (rows of " + lengths + " elements)";
  }
  return "an unsupported value";
}

void JsonView::fail_expected(const std::string& expected) const {
  throw_input_error(file_, path_.empty() ? "(document root)" : path_,
                    "expected " + expected + ", got " + describe(*value_));
}

void JsonView::fail(const std::string& message) const {
  throw_input_error(file_, path_.empty() ? "(document root)" : path_, message);
}

void reject_unknown_members(const JsonView& object, const std::vector<std::string>& allowed, MemberList list) {
  if (!object.is_object()) object.fail_expected("an object");
  for (const auto& item : object.raw().items()) {
    if (std::find(allowed.begin(), allowed.end(), item.key()) != allowed.end()) continue;
    std::vector<std::string> names = allowed;
    if (list == MemberList::sorted) std::sort(names.begin(), names.end());
    std::string text;
    for (const std::string& name : names) {
      text += (text.empty() ? "" : ", ") + (list == MemberList::quoted ? "\"" + name + "\"" : name);
    }
    throw_input_error(object.file(), object.path().empty() ? item.key() : object.path() + "." + item.key(),
                      std::string("unknown member (expected one of") + (list == MemberList::sorted ? ": " : " ") +
                          text + ")");
  }
}

JsonView JsonView::at(const std::string& key) const {
  if (!value_->is_object()) {
    fail_expected("an object with member \"" + key + "\"");
  }
  const auto it = value_->find(key);
  if (it == value_->end()) {
    throw_input_error(file_, child_path(key), "missing required member");
  }
  return JsonView(*it, file_, child_path(key));
}

std::optional<JsonView> JsonView::find(const std::string& key) const {
  if (!value_->is_object()) {
    fail_expected("an object");
  }
  const auto it = value_->find(key);
  if (it == value_->end() || it->is_null()) {
    return std::nullopt;
  }
  return JsonView(*it, file_, child_path(key));
}

JsonView JsonView::at(std::size_t index) const {
  if (!value_->is_array()) {
    fail_expected("an array");
  }
  if (index >= value_->size()) {
    fail_expected("an array with at least " + std::to_string(index + 1) + " elements");
  }
  return JsonView((*value_)[index], file_, child_path(index));
}

std::size_t JsonView::size() const {
  if (!value_->is_array()) {
    fail_expected("an array");
  }
  return value_->size();
}

double JsonView::number() const {
  if (!value_->is_number()) {
    fail_expected("a number");
  }
  const double x = value_->get<double>();
  if (!std::isfinite(x)) {
    fail_expected("a finite number");
  }
  return x;
}

double JsonView::number_in(double lo, double hi) const {
  const double x = number();
  if (x < lo || x > hi) {
    std::ostringstream what;
    what << "expected a number in [" << lo << ", " << hi << "], got " << x;
    fail(what.str());
  }
  return x;
}

std::uint64_t JsonView::unsigned_integer() const {
  if (value_->is_number_unsigned()) {
    return value_->get<std::uint64_t>();
  }
  if (value_->is_number_integer() && value_->get<std::int64_t>() >= 0) {
    return static_cast<std::uint64_t>(value_->get<std::int64_t>());
  }
  if (value_->is_number_float()) {
    const double x = value_->get<double>();
    if (std::isfinite(x) && x >= 0.0 && x == std::floor(x) && x < 9.0e15) {
      return static_cast<std::uint64_t>(x);
    }
  }
  if (value_->is_number()) fail("expected a non-negative whole number, got " + value_->dump());
  fail_expected("a non-negative whole number");
}

std::string JsonView::string() const {
  if (!value_->is_string()) {
    fail_expected("a string");
  }
  return value_->get<std::string>();
}

bool JsonView::boolean() const {
  if (!value_->is_boolean()) {
    fail_expected("true or false");
  }
  return value_->get<bool>();
}

Vector3 JsonView::vector3() const {
  if (!value_->is_array() || value_->size() != 3) {
    fail_expected("an array of 3 numbers");
  }
  Vector3 v;
  for (std::size_t i = 0; i < 3; ++i) {
    v(static_cast<Eigen::Index>(i)) = at(i).number();
  }
  return v;
}

Matrix3 JsonView::matrix3() const {
  bool ok = value_->is_array() && value_->size() == 3;
  if (ok) {
    for (const auto& row : *value_) {
      ok = ok && row.is_array() && row.size() == 3;
    }
  }
  if (!ok) {
    fail_expected("3x3 array");
  }
  Matrix3 M;
  for (std::size_t i = 0; i < 3; ++i) {
    const JsonView row = at(i);
    for (std::size_t j = 0; j < 3; ++j) {
      M(static_cast<Eigen::Index>(i), static_cast<Eigen::Index>(j)) = row.at(j).number();
    }
  }
  return M;
}

}  // namespace sinscal::io
