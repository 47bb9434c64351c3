// How long the planner's paths take at a certificate's lambda, in seconds, so
// that a report speaks the robot's units (issue 27): the planner's z-line
//   z(t) = z* + e^{-lambda t} (z0 - z*)
// has covered 99% of its way after ln(100) / lambda, whatever the pair; the
// finite-time flow (S8) moves at |zdot| = lambda and arrives at exactly
// |z0 - z*| / lambda, given for a typical pair: the median distance of two
// points drawn uniformly from the ball B(c, r) = g(X'), 0.8913 r; with a
// certified kappa, |x(t) - x*| <= kappa e^{-lambda t} |x0 - x*| on X'
// (Thm 1(3)), so every path is within 1% of its start distance from the goal
// after ln(100 kappa) / lambda (rounded up).
#pragma once

#include <nlohmann/json.hpp>

namespace diffeocert::reports {

// P(|p - q| <= s) for p, q uniform in the unit disk, s in [0, 2] (disk line
// picking): 1 + (2/pi)(s^2 - 1) acos(s/2) - (s/pi)(1 + s^2/2) sqrt(1 - s^2/4).
double DiskPairDistanceCdf(double s);
// The median of that distance (bisection on the CDF): 0.89129077502526...
double MedianDiskPairDistance();

// The certificate's "typical_path" object (docs/certificate-schema.md), from
// its radius, lambda, properties.stability.kappa and properties.velocity;
// null unless the safety verdict is certified with radius > 0 and lambda > 0.
nlohmann::json TypicalPathJson(const nlohmann::json& certificate);

}  // namespace diffeocert::reports
