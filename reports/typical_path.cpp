#include <diffeocert/reports/typical_path.h>

#include <cmath>
#include <limits>
#include <optional>
#include <string>

namespace diffeocert::reports {

namespace {

const nlohmann::json* Member(const nlohmann::json& j, const char* key) {
  return j.is_object() && j.contains(key) ? &j[key] : nullptr;
}

std::optional<double> Positive(const nlohmann::json* j) {
  if (!j || !j->is_number()) return std::nullopt;
  const double v = j->get<double>();
  return v > 0 && std::isfinite(v) ? std::optional<double>(v) : std::nullopt;
}

bool Certified(const nlohmann::json* property) {
  const nlohmann::json* s = property ? Member(*property, "status") : nullptr;
  return s && s->is_string() && s->get<std::string>() == "certified";
}

// A few ulps above x: log and division are each within an ulp of the truth.
double Above(double x) {
  for (int i = 0; i < 4; ++i) x = std::nextafter(x, std::numeric_limits<double>::infinity());
  return x;
}

}  // namespace

double DiskPairDistanceCdf(double s) {
  if (!(s > 0)) return 0;
  if (s >= 2) return 1;
  const double pi = std::acos(-1.0);
  return 1 + (2 / pi) * (s * s - 1) * std::acos(s / 2) - (s / pi) * (1 + s * s / 2) * std::sqrt(1 - s * s / 4);
}

double MedianDiskPairDistance() {
  static const double median = [] {
    double lo = 0, hi = 2;
    for (int i = 0; i < 200 && hi - lo > 0; ++i) {
      const double mid = (lo + hi) / 2;
      if (mid <= lo || mid >= hi) break;
      (DiskPairDistanceCdf(mid) < 0.5 ? lo : hi) = mid;
    }
    return (lo + hi) / 2;
  }();
  return median;
}

nlohmann::json TypicalPathJson(const nlohmann::json& c) {
  const nlohmann::json* verdict = Member(c, "safety_verdict") ? Member(c, "safety_verdict") : Member(c, "verdict");
  if (!verdict || !verdict->is_string() || verdict->get<std::string>() != "certified") return nullptr;
  const std::optional<double> r = Positive(Member(c, "radius")), lambda = Positive(Member(c, "lambda"));
  if (!r || !lambda) return nullptr;
  const nlohmann::json* props = Member(c, "properties");
  const nlohmann::json* stability = props ? Member(*props, "stability") : nullptr;
  const nlohmann::json* velocity = props ? Member(*props, "velocity") : nullptr;
  const nlohmann::json* kappa = Certified(stability) ? Member(*stability, "kappa") : nullptr;
  const std::optional<double> k = kappa ? Positive(Member(*kappa, "upper_bound")) : std::nullopt;
  const std::optional<double> speed =
      Certified(velocity) ? Positive(Member(*velocity, "upper_bound_world")) : std::nullopt;
  const double d = MedianDiskPairDistance() * *r;
  nlohmann::json j;
  j["statement"] =
      "time in seconds at lambda: the planner's z-line z(t) = z* + e^{-lambda t} (z0 - z*) covers 99% of its way in "
      "ln(100) / lambda for every pair; the finite-time flow (S8) arrives at exactly |z0 - z*| / lambda, here for the "
      "median distance of two points uniform in the ball B(c, r) = g(X') (0.8913 r); with the certified kappa, "
      "|x(t) - x*| <= kappa e^{-lambda t} |x0 - x*| puts every path of X' within 1% of its start distance from the "
      "goal by ln(100 kappa) / lambda";
  j["lambda"] = *lambda;
  j["z_line_99_percent_time"] = std::log(100.0) / *lambda;
  j["median_pair_distance_z"] = d;
  j["finite_time_arrival_time_median_pair"] = d / *lambda;
  j["certified_1_percent_time"] = k ? nlohmann::json(Above(std::log(100.0 * *k) / *lambda)) : nlohmann::json(nullptr);
  j["speed_bound_world"] = speed ? nlohmann::json(*speed) : nlohmann::json(nullptr);
  const nlohmann::json* unit = Member(c, "world_unit");
  j["world_unit"] = unit && unit->is_string() ? *unit : nlohmann::json(nullptr);
  return j;
}

}  // namespace diffeocert::reports
