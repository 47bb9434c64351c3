// How much of the safe set the certified set X' = g^{-1}(B(c, r)) covers:
// area(X') / area(X_safe), X' approximated by the polygon through points of its
// boundary curve g^{-1}(c + r (cos th, sin th)), area by CGAL. Refinement is
// adaptive in the angle: wherever two consecutive boundary points are further
// apart than `max_chord` (world units) a point is inserted between them, so a
// strongly distorting g (which maps a tiny arc onto a long stretch of wall)
// cannot leave chords that cut across obstacles. A measurement, not a proof:
// the certificate of X' ⊂ X_safe is the boundary clearance.
#pragma once

#include <optional>
#include <vector>

#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/map.h>
#include <diffeocert/src/normalization.h>
#include <diffeocert/verify/area_bounds.h>

namespace diffeocert::verify {

struct CoverageOptions {
  int initial_points = 1024;
  int max_points = 400000;
  // Longest chord allowed, as a share of sqrt(area(X_safe)) (0.16 mm per metre).
  double max_chord_relative = 1e-3;
  // Certify: measure the polygon even when the local constants prove the
  // coverage (the figures draw it); false: the proof alone, when it comes.
  bool polygon_when_proved = true;
};

struct CoverageResult {
  // area(X') / area(X_safe) and area(X') (world units): the polygon's, or with
  // `proved` the middle of the proved bracket (the polygon's stay below).
  double value = 0;
  double area = 0;
  double polygon_value = 0, polygon_area = 0;  // the polygon's own
  bool polygon = true;                         // the polygon was measured (false: the proof alone, fields below unset)
  double safe_area = 0;
  int points = 0;          // polygon vertices used
  double max_chord = 0;    // longest polygon edge (world units)
  bool converged = false;  // every chord below the limit within max_points
  double max_inverse_residual = 0;
  bool simple = true;                           // the polygon is simple (it should be: g is a homeomorphism)
  std::vector<Eigen::Vector2d> boundary_world;  // the polygon, for figures
  // Proved bounds of the same ratio and area, when the local constants ran
  // (LocalConstantsResult::coverage); `polygon_value` lies within them up to
  // the polygon's own error (chords cut inside a convex arc).
  std::optional<ProvedCoverage> proved;
  double seconds = 0;
};

// Preimages g^{-1}(c + r (cos a_k, sin a_k)) of n evenly spaced points of a
// circle, a_k = 2 pi (k + phase) / n, in model coordinates: a ring of at
// least 64 of them (n halved while even) is inverted cold, then every halving
// back to n starts Newton from the mean of the two neighbours' preimages (a
// step or two where the cold inverse runs its splitting iterations through
// every layer). Same tolerance as map.Inverse; `stats`: the worst residual.
// `at_points` (optional): g and G at the preimages, the same bits as
// EvaluateWithJacobian of them, mostly by-products of the warm Newton
// (DiffeoMap::InverseFrom's at_solution).
PointBatch PreimagesOfCircle(const DiffeoMap& map, const Eigen::Vector2d& center, double radius, int n,
                             double phase = 0, InverseStats* stats = nullptr, PointEvaluation* at_points = nullptr);

// Attaches a proof: `proved`, and value and area the bracket's middles
// (within half its width of the truth).
void AttachProof(const ProvedCoverage& proved, CoverageResult* coverage);
// The coverage from its proof alone (no polygon).
CoverageResult CoverageFromProof(const ProvedCoverage& proved, double safe_area);

CoverageResult MeasureCoverage(const DiffeoMap& map, const geometry::SafeSet& safe_set,
                               const Normalization& normalization, const Eigen::Vector2d& center, double radius,
                               const CoverageOptions& options = {});

}  // namespace diffeocert::verify
