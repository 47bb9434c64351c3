// Membership in the certified set X' = g^{-1}(B(c, r)), decided with the
// rounding of the evaluation bounded: x is proved inside when
// |g_exact(x) - c| < r for the exact map the users' parameters define at the
// exact normalised point, proved outside when it is > r, else undecided.
// This is what the planner needs before it may say "safe by the certificate"
// (Thm 1: a start and a goal in X' give a trajectory inside X' ⊂ X_safe).
#pragma once

#include <Eigen/Core>

#include <diffeocert/src/map.h>
#include <diffeocert/src/normalization.h>
#include <diffeocert/verify/map_enclosure.h>

namespace diffeocert::verify {

struct Membership {
  enum class Status { kInside, kOutside, kUndecided } status = Status::kUndecided;
  double distance = 0;  // |g(x) - c| evaluated in double
  double lower = 0;     // rigorous: lower <= |g_exact(x) - c| <= upper
  double upper = 0;
  bool inside() const { return status == Status::kInside; }
};

// `enclosure` (MapEnclosure::For(map)) keeps a BiLipNet's weight bounds
// between calls; the second form builds one per call.
Membership CheckInCertifiedSet(const MapEnclosure& enclosure, const Normalization& normalization,
                               const Eigen::Vector2d& center, double radius, const Eigen::Vector2d& x_world);
Membership CheckInCertifiedSet(const DiffeoMap& map, const Normalization& normalization, const Eigen::Vector2d& center,
                               double radius, const Eigen::Vector2d& x_world);

// The rounding bound of x_model = scale .* x_world + offset (two roundings per coordinate).
double NormalizationRoundingBound(const Normalization& normalization, const Eigen::Vector2d& x_world);

}  // namespace diffeocert::verify
