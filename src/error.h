// Errors that cross the library boundary, each tied to a documented exit code.
#pragma once

#include <sstream>
#include <stdexcept>
#include <string>

namespace diffeocert {

// Exit codes of the CLI (sysexits.h values for the error kinds).
enum class ExitCode : int {
  kSuccess = 0,       // certified / command succeeded
  kViolated = 1,      // a property is violated (witness reported)
  kInconclusive = 2,  // neither proved nor refuted within budget
  kUsage = 64,        // bad command line
  kDataError = 65,    // malformed input data (model, polygon, points)
  kNoInput = 66,      // an input file is missing or unreadable
  kInternal = 70,     // a bug or an unexpected failure
  kCantCreate = 73,   // an output file cannot be written (EX_CANTCREAT)
};

// An error with the exit code it maps to. `what()` is one line that names the
// file and the tensor, vertex or field at fault.
class Error : public std::runtime_error {
 public:
  Error(ExitCode code, const std::string& message) : std::runtime_error(message), code_(code) {}
  ExitCode code() const { return code_; }

 private:
  ExitCode code_;
};

[[noreturn]] inline void ThrowDataError(const std::string& message) { throw Error(ExitCode::kDataError, message); }
[[noreturn]] inline void ThrowUsageError(const std::string& message) { throw Error(ExitCode::kUsage, message); }
[[noreturn]] inline void ThrowNoInput(const std::string& message) { throw Error(ExitCode::kNoInput, message); }
[[noreturn]] inline void ThrowOutputError(const std::string& message) { throw Error(ExitCode::kCantCreate, message); }
[[noreturn]] inline void ThrowInternal(const std::string& message) { throw Error(ExitCode::kInternal, message); }

// Options say what is wrong with them one way, as Ceres'
// Solver::Options::IsValid: `bool IsValid(std::string* error) const`, false
// with a one-line message naming the field. A job (api/) checks its options
// once where it starts and reports InvalidOptions, a usage error (exit 64;
// ValueError in Python); an engine handed options nobody checked throws the
// same.
class InvalidOptions : public Error {
 public:
  explicit InvalidOptions(const std::string& message) : Error(ExitCode::kUsage, message) {}
};
// For IsValid: `if (bad) return Invalid(error, "lambda must be > 0");`.
inline bool Invalid(std::string* error, const std::string& why) {
  if (error) *error = why;
  return false;
}
template <class Options>
void ThrowUnlessValid(const Options& options) {
  std::string why;
  if (!options.IsValid(&why)) throw InvalidOptions(why);
}

// Text from an input (a name, a key) as it may appear in a one-line message:
// bytes outside printable ASCII as \xHH, at most `max_bytes` of them.
inline std::string Printable(const std::string& text, size_t max_bytes = 64) {
  static const char kHex[] = "0123456789abcdef";
  std::string out;
  for (size_t i = 0; i < text.size() && i < max_bytes; ++i) {
    const auto c = static_cast<unsigned char>(text[i]);
    if (c >= 0x20 && c < 0x7f) {
      out += static_cast<char>(c);
    } else {
      out += "\\x";
      out += kHex[c >> 4];
      out += kHex[c & 15];
    }
  }
  if (text.size() > max_bytes) out += "...";
  return out;
}

}  // namespace diffeocert

// Argument check in the style of DRAKE_THROW_UNLESS: a violated precondition is
// a programming error of the caller (std::invalid_argument), not bad user data.
#define DC_THROW_UNLESS(condition)                                                       \
  do {                                                                                   \
    if (!(condition)) {                                                                  \
      std::ostringstream dc_oss_;                                                        \
      dc_oss_ << __FILE__ << ":" << __LINE__ << ": precondition failed: " << #condition; \
      throw std::invalid_argument(dc_oss_.str());                                        \
    }                                                                                    \
  } while (0)
