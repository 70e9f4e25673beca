// Error types of the io layer and the command line. Every message names the file, the line or JSON
// path, and what was expected (docs/formats.md section 7); the CLI prints it and exits with status 1
// (2 for a UsageError).
#pragma once

#include <stdexcept>
#include <string>

namespace sinscal::io {

/// Bad input: a file that cannot be read or does not hold what it should.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// "FILE: WHERE: WHAT" (WHERE a JSON path like gyro.installation[1] or "line 17"; may be empty).
std::string located_message(const std::string& file, const std::string& where, const std::string& what);

[[noreturn]] void throw_input_error(const std::string& file, const std::string& where,
                                    const std::string& what);

/// Bad usage: an option's value or a combination of options that the command cannot accept, found
/// after the command line was parsed. The CLI prints it and exits with status 2 (docs/formats.md
/// section 7); it is an InputError for everything else (the Python module's sinscal.InputError).
class UsageError : public InputError {
 public:
  using InputError::InputError;
};

}  // namespace sinscal::io
