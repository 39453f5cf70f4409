// vild/error.h: the error type and checks of the vild framework (torch-free).
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace vild {

/// every error vild throws for bad input or failed operations; what() says what was wrong, the
/// value received, what was expected and how to fix it
class Error : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

namespace detail {
template <typename... Args>
std::string concat(const Args&... args) {
  std::ostringstream os;
  (os << ... << args);
  return os.str();
}
}  // namespace detail

}  // namespace vild

/// VILD_CHECK(cond, parts...): throws vild::Error with the concatenated message if cond is false
#define VILD_CHECK(cond, ...)                                  \
  do {                                                         \
    if (!(cond)) throw ::vild::Error(::vild::detail::concat(__VA_ARGS__)); \
  } while (0)
