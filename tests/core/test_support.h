// Helpers shared by the test suites: where the reference material lives, and
// loading the test vectors' JSON.
#pragma once

#include <nlohmann/json.hpp>
#include <string>

#include "src/map.h"

namespace diffeocert::testing {

// $DIFFEOCERT_SHARED_DIR, else the configured ../shared.
std::string SharedDir();
std::string TestVector(const std::string& name);  // .../testvectors/<name>
nlohmann::json ReadJson(const std::string& path);
PointBatch JsonPoints(const nlohmann::json& list);  // [[x, y], ...] -> 2 x N
// A scratch directory unique to the running test.
std::string TempDir();

}  // namespace diffeocert::testing
