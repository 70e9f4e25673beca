// Typed errors of the replay's data, so that the caller can name the file at fault without reading
// the message.
#pragma once

#include <stdexcept>

namespace sinscal {

/// The reference attitude cannot be used (it does not cover the IMU data): the reference's fault.
class ReferenceCoverageError : public std::invalid_argument {
 public:
  using std::invalid_argument::invalid_argument;
};

}  // namespace sinscal
