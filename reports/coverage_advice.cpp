#include <diffeocert/reports/coverage_advice.h>

#include <cmath>
#include <cstdio>

namespace diffeocert::reports {

namespace {

std::optional<double> Number(const nlohmann::json& j, const char* key) {
  if (!j.is_object() || !j.contains(key) || !j[key].is_number()) return std::nullopt;
  return j[key].get<double>();
}

}  // namespace

namespace {

// The percentage of `share` rounded down to `decimals` digits, as a number.
double PercentDown(double share, int decimals) {
  const double unit = std::pow(10.0, decimals);
  double p = std::floor(share * 100 * unit) / unit;
  // The product and the division round: step down until p <= the share's percentage.
  while (p / 100 > share) p -= 1 / unit;
  return std::max(p, 0.0);
}

std::string PercentText(double percent, int decimals) {
  char buf[32];
  std::snprintf(buf, sizeof buf, "%.*f%%", decimals, percent);
  return buf;
}

}  // namespace

std::string PercentRoundedDown(double share, int decimals) {
  return PercentText(PercentDown(share, decimals), decimals);
}

std::optional<CoverageAdvice> AdviseCoverage(const nlohmann::json& c) {
  if (!c.is_object() || !c.contains("properties") || !c["properties"].is_object()) return std::nullopt;
  const nlohmann::json& props = c["properties"];
  if (!props.contains("coverage")) return std::nullopt;
  const nlohmann::json& cov = props["coverage"];
  if (!cov.is_object() || cov.value("status", "") == "skipped") return std::nullopt;
  CoverageAdvice a;
  const auto lo = cov.contains("proved") ? Number(cov["proved"], "lower") : std::nullopt;
  const auto v = Number(cov, "value");
  if (!lo && !v) return std::nullopt;
  a.proved = lo.has_value();
  a.share = lo ? *lo : *v;
  a.threshold_source = "the default " + PercentRoundedDown(kDefaultMinCoverage, 0);
  if (props.contains("gate_min_coverage"))
    if (const auto m = Number(props["gate_min_coverage"], "limit")) {
      a.threshold = *m;
      a.threshold_source = "the min_coverage gate";
    }
  a.low = a.share < a.threshold;
  const std::string share = PercentRoundedDown(a.share);
  a.text = std::string("X' covers ") + (a.proved ? "at least " : "about ") + share + " of the safe set";
  if (a.low)
    a.text += ", below " + PercentRoundedDown(a.threshold) + " (" + a.threshold_source +
              "): the robot is certified only for starts and goals inside X', and up to " +
              PercentText(100 - PercentDown(a.share, 1), 1) +
              " of this map lies outside it. "
              "Retrain on this map with its goal (diffeocert train --safe-set MAP --goal X,Y), use a sphere-world "
              "model where the map has holes, or a larger model (depth, units in train --write-config)";
  return a;
}

}  // namespace diffeocert::reports
