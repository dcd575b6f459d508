#pragma once
// The one exception type of Tendril's public API. Every function of include/tendril/ reports a
// failure by throwing tendril::api::Error; its message names the input at fault (the file and
// line, the scene field, the argument), and kind() says whose fault it was.
#include <stdexcept>
#include <string>

namespace tendril::api {

class Error : public std::runtime_error {
 public:
  enum class Kind {
    Input,     ///< bad input: a malformed file, an invalid scene field, a wrong argument or array shape
    Solve,     ///< a numerical failure not the input's alone (a singular tangent in a static task)
    Usage,     ///< the API used out of order: a State with another Model, a name that does not exist
    Internal,  ///< a broken invariant of the engine (a bug: please report it)
  };
  Error(Kind kind, const std::string& message) : std::runtime_error(message), kind_(kind) {}
  Kind kind() const noexcept { return kind_; }

 private:
  Kind kind_;
};

}  // namespace tendril::api
