#pragma once
// The one exception type of the io stage: a file that cannot be read, parsed or written.
// The message always names the file and the problem (and the key, point index or line).
#include <stdexcept>
#include <string>

namespace needle {

class IoError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

}  // namespace needle
