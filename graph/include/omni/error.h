// The one exception type of the project: every rejected input (a malformed model file, a
// bad attribute, an out-of-range index) becomes an omni::Error whose message names what is
// wrong. Tools catch it at main() and exit non-zero.
#pragma once

#include <stdexcept>
#include <string>

namespace omni {

class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// Throws omni::Error(message) unless `condition` holds.
inline void check(bool condition, const std::string& message) {
  if (!condition) throw Error(message);
}

}  // namespace omni
