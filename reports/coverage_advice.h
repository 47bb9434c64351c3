// How much of the map X' covers, in words for the robot's owner: the
// certificate speaks only for starts and goals inside X', so a certified X'
// that covers a sliver of the map is a true but nearly useless statement.
// Below a threshold (the property's min_coverage gate, else 80%) the words say
// what that means and what to do. Reads the certificate JSON only; the
// verdict and the exit code are not changed here (a gate does that).
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>

namespace diffeocert::reports {

// 80%: below it more than a fifth of the map is out of the certified planner's reach (the
// shipped corridor model covers 95% of the corridor and 61% of examples/room_with_pillar.geojson).
inline constexpr double kDefaultMinCoverage = 0.8;

struct CoverageAdvice {
  double share = 0;     // the proved lower bound of area(X') / area(X_safe), else the measured value
  bool proved = false;  // share is a proved lower bound
  double threshold = kDefaultMinCoverage;
  std::string threshold_source;  // "the min_coverage gate" or "the default 80%"
  bool low = false;              // share < threshold
  std::string text;              // one or two sentences, no trailing newline
};

// Empty when the certificate has no coverage (not measured, not certified).
std::optional<CoverageAdvice> AdviseCoverage(const nlohmann::json& certificate);

// share as a percentage rounded towards zero to `decimals` digits ("4.6%"):
// "covers at least" stays true.
std::string PercentRoundedDown(double share, int decimals = 1);

}  // namespace diffeocert::reports
