// Shared by the libFuzzer targets: a parser may accept its input or reject it
// with diffeocert::Error (a one-line message, a documented exit code); any
// other exception would surface as exit 70 ("internal error") and is a bug,
// reported as a crash so that libFuzzer keeps the input.
#pragma once

#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <string>

#include <diffeocert/src/error.h>

namespace diffeocert::fuzz {

template <typename F>
void ExpectAcceptedOrDataError(F&& parse) {
  try {
    parse();
  } catch (const Error& e) {
    const std::string message = e.what();
    if (message.find('\n') != std::string::npos || message.empty()) {
      std::fprintf(stderr, "fuzz: error message is not one line: %s\n", message.c_str());
      std::abort();
    }
    if (e.code() != ExitCode::kDataError && e.code() != ExitCode::kUsage && e.code() != ExitCode::kNoInput) {
      std::fprintf(stderr, "fuzz: unexpected exit code %d: %s\n", static_cast<int>(e.code()), message.c_str());
      std::abort();
    }
  } catch (const std::exception& e) {
    std::fprintf(stderr, "fuzz: exception other than diffeocert::Error (exit 70): %s\n", e.what());
    std::abort();
  }
}

inline std::string AsString(const uint8_t* data, size_t size) {
  return std::string(reinterpret_cast<const char*>(data), size);
}

}  // namespace diffeocert::fuzz
