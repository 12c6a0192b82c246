#pragma once
// Failure channels (see STYLE.md): bad user input throws InputError naming the file, the element and the
// rule it broke; a broken internal invariant is an assertion; a solve or grasp that fails is a result.

#include <stdexcept>
#include <string>

namespace dexsynth {

/// Thrown for bad input: a file, a field or an option that breaks a stated rule.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

/// Throws InputError(message) unless `condition` holds.
inline void require_input(bool condition, const std::string& message) {
  if (!condition) throw InputError(message);
}

}  // namespace dexsynth
