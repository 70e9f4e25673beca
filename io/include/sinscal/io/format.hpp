// Number formatting shared by every writer: round-trip decimal strings for files (CSV, JSON),
// fixed-point and significant-digit strings for messages and human-readable tables, and one
// deterministic JSON text form.
#pragma once

#include <Eigen/Core>
#include <cstddef>
#include <nlohmann/json.hpp>
#include <string>
#include <string_view>

namespace sinscal::io {

/// The shortest decimal string that parses back to exactly x (std::to_chars, C++17 [utility.to.chars]),
/// e.g. 0.1 -> "0.1", 1e23 -> "1e+23", 3.0 -> "3", -0.0 -> "-0". Non-finite values give "nan",
/// "inf", "-inf" (callers that must not write them check first).
std::string format_double(double x);

/// Appends format_double(x) to `out` without a temporary string (CSV rows).
void append_double(std::string& out, double x);

/// Fixed-point with `decimals` digits after the point for human-readable tables, e.g.
/// format_fixed(12.3456, 2) = "12.35". A result that rounds to zero is printed without a minus sign.
std::string format_fixed(double x, int decimals);

/// x with at most `digits` significant digits, as printf's %.*g (std::ostream's default float
/// format), for messages and tables: format_significant(0.1 + 0.2, 12) = "0.3",
/// format_significant(1234567.0, 4) = "1.235e+06".
std::string format_significant(double x, int digits);

/// `text` padded with spaces to `width` on the left (right-aligned) or on the right; text at least
/// as wide gets one space of separation instead.
std::string pad_left(const std::string& text, std::size_t width);
std::string pad_right(const std::string& text, std::size_t width);

/// A field of an input file for a message: quoted, its first 40 characters, control bytes other
/// than tab, CR and LF and bytes from 0x7f up shown as '?', "..." after a longer field.
std::string quoted_field(std::string_view field);

/// A vector as a JSON array of its entries; a matrix as an array of its rows.
nlohmann::json vector_json(const Eigen::VectorXd& v);
nlohmann::json matrix_json(const Eigen::MatrixXd& M);

/// The JSON text of a document, always the same for the same value: 2-space indentation, object
/// keys in sorted order (nlohmann::json keeps members in a std::map), a trailing newline, and
/// doubles in round-trip precision. nlohmann's serializer (Grisu2, Loitsch 2010) guarantees that
/// each double parses back to the same bits, though not always in the shortest form (1e23 is written
/// 9.999999999999999e+22); tests/io/test_params_json.cpp checks the round trip. Throws
/// std::invalid_argument naming the JSON path of a NaN or infinity (nlohmann would write null).
std::string dump_json(const nlohmann::json& value);

}  // namespace sinscal::io
