// Error types shared by every module. The single try/catch in app/projmark.cpp
// maps them to exit codes: InputError (and LimitError) -> 2, anything else -> 1.
#pragma once

#include <stdexcept>
#include <string>
#include <string_view>

namespace projmark {

inline constexpr int kExitOk = 0;
inline constexpr int kExitFailure = 1;
inline constexpr int kExitBadInput = 2;

// Bad user input: a file that cannot be read or parsed, a field with the wrong
// type or unit, an unknown key. The message names the file, the field (JSON
// path) and what was expected.
class InputError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};

// A request beyond a configured resource limit (image size, samples, counts).
// The message says which limit was hit and how to raise it.
class LimitError : public InputError {
 public:
  using InputError::InputError;
};

// Builds "FILE: PATH: WHAT" (omitting empty parts) and throws InputError.
[[noreturn]] void throwInputError(std::string_view file, std::string_view path,
                                  std::string_view what);

}  // namespace projmark
