#pragma once
// The one exception type the library throws for misuse: bad sizes, non-finite parameters,
// variances <= 0, out-of-range arguments. The library never prints and never exits; callers
// (the CLI) turn an Error into a message and exit status 2.
#include <stdexcept>
#include <string>

namespace ploss {

class Error : public std::invalid_argument {
 public:
  explicit Error(const std::string& what) : std::invalid_argument(what) {}
};

// Thrown by long computations when their cancel flag is raised (an interrupt, not misuse): what
// was finished is kept by the caller.
class Cancelled : public std::runtime_error {
 public:
  Cancelled() : std::runtime_error("cancelled") {}
};

namespace detail {
// Throws Error("<where>: <what>") when `ok` is false. `where` names the function or parameter.
inline void require(bool ok, const char* where, const std::string& what) {
  if (!ok) throw Error(std::string(where) + ": " + what);
}
// The same for a literal message: no std::string is built unless it throws (hot paths).
inline void require(bool ok, const char* where, const char* what) {
  if (!ok) throw Error(std::string(where) + ": " + what);
}
}  // namespace detail

}  // namespace ploss
