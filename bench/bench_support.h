#pragma once

#include <cstdlib>
#include <string>

#include <diffeocert/version.h>

namespace diffeocert::bench {

inline std::string TestVector(const std::string& name) {
  const char* env = std::getenv("DIFFEOCERT_SHARED_DIR");
  return std::string(env ? env : DIFFEOCERT_SHARED_DIR) + "/testvectors/" + name;
}

}  // namespace diffeocert::bench
