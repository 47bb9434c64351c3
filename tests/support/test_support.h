// The test-support library every suite links (tests/support/): where the
// reference material lives, scratch folders, the test vectors' JSON, and
// expectations on diffeocert::Error.
#pragma once

#include <functional>
#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include <diffeocert/src/error.h>
#include <diffeocert/src/map.h>

namespace diffeocert::testing {

// $DIFFEOCERT_SHARED_DIR, else the configured ../shared beside the repository.
std::string SharedDir();
std::string TestVector(const std::string& name);  // .../testvectors/<name>
// The repository itself (models/, examples/, fuzz/corpus/).
std::string SourceDir();
nlohmann::json ReadJson(const std::string& path);
PointBatch JsonPoints(const nlohmann::json& list);  // [[x, y], ...] -> 2 x N
// A certificate without its timings ("seconds" at any depth, "created_utc"):
// what `certify --reproducible` writes.
nlohmann::json WithoutTimings(nlohmann::json j);
// A scratch directory unique to the running test.
std::string TempDir();

// Expects `f` to throw diffeocert::Error with `code` and a one-line message
// that contains every string of `parts`; returns the message ("" if none).
std::string ExpectError(const std::function<void()>& f, ExitCode code, const std::vector<std::string>& parts = {});

}  // namespace diffeocert::testing

// EXPECT_DC_ERROR(ParseWkt(text, "f.wkt"), ExitCode::kDataError, "f.wkt", "ring 0")
#define EXPECT_DC_ERROR(statement, code, ...)                                    \
  do {                                                                           \
    SCOPED_TRACE(#statement);                                                    \
    ::diffeocert::testing::ExpectError([&] { statement; }, code, {__VA_ARGS__}); \
  } while (0)
