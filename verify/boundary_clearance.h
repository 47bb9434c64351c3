// Statements S1/S2 of certificates.md: the boundary of X_safe stays outside
// the ball B(c, r) in z-space, and the preimage of the centre lies inside.
//
//   r* = min over every boundary point x of X_safe of |g(x) - c|.
//
// BoundaryClearance returns rigorous bounds lower_bound <= r* <= upper_bound
// (exact arithmetic on the users' parameters, rounding included) and a
// witness boundary point attaining upper_bound. Relu BiLipNets are restricted
// exactly to every edge (verify/relu_sweep.h); other maps go through
// branch-and-bound with Taylor enclosures.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>

#include "geometry/safe_set.h"
#include "src/map.h"
#include "src/normalization.h"
#include "verify/progress.h"
#include "verify/weight_error.h"
#include "verify/worst_case_search.h"

namespace diffeocert::verify {

enum class ClearanceMethod {
  kAuto,            // exact sweep for piecewise-affine maps, else branch-and-bound
  kExact,           // exact relu restriction (piecewise-affine maps only)
  kBranchAndBound,  // enclosures + refinement, any supported map
  kSearch,          // NLopt + Ipopt falsification only: upper bound, never a proof
};
const char* MethodName(ClearanceMethod m);

struct ClearanceOptions {
  ClearanceMethod method = ClearanceMethod::kAuto;
  double tolerance = 1e-6;        // branch-and-bound: stop at relative gap (upper-lower)/upper
  int64_t max_boxes = 4'000'000;  // branch-and-bound budget
  double time_limit_seconds = 600;
  bool run_search = true;         // seed with NLopt + Ipopt and report what they found
  SearchOptions search;
  ProgressCallback progress;      // optional: stages, chunks done, current bounds
};

struct BoundaryWitness {
  Eigen::Vector2d x_world = Eigen::Vector2d::Zero();
  Eigen::Vector2d x_model = Eigen::Vector2d::Zero();
  double value = 0;  // |g(x_model) - c| evaluated in double at the reported point
  int edge = -1;     // index into SafeSet::BoundaryEdges()
  double t = 0;      // x = a + t (b - a) on that edge
};

struct ClearanceResult {
  double lower_bound = 0;  // rigorous: r* >= lower_bound
  double upper_bound = 0;  // rigorous: r* <= upper_bound (attained at the witness)
  BoundaryWitness witness;
  std::string method;          // "exact-relu-sweep", "branch-and-bound", "search"
  std::string worst_case_by;   // which method found the reported witness
  bool proved = false;         // lower_bound is a proof (false for kSearch)
  bool gap_closed = false;     // the bounds met the tolerance (exact sweep: always)
  int64_t edges = 0;
  int64_t pieces = 0;          // exact sweep: linear pieces
  int64_t boxes = 0;           // branch-and-bound: enclosures evaluated
  int64_t evaluations = 0;     // point evaluations of g (search)
  int64_t splits = 0, relaxed_units = 0;
  double max_piece_error = 0;  // largest rounding bound of the pieces that decide the bounds
  int64_t refined_pieces = 0;  // exact sweep: pieces re-bounded with Jacobian products (pass 2)
  int64_t stable_layers = 0, unstable_layers = 0;  // pass 2: piece-layers with a fixed / varying pattern
  double seconds = 0;
  std::optional<SearchResult> search;
};

// `weights`: the rounding bounds of a BiLipNet's effective weights, when the
// caller already has them (they depend on the model only); computed if null.
ClearanceResult BoundaryClearance(const DiffeoMap& map, const geometry::SafeSet& safe_set,
                                  const Normalization& normalization, const Eigen::Vector2d& center,
                                  const ClearanceOptions& options = {},
                                  const WeightErrorBounds* weights = nullptr);

// Condition (ii): the preimage g^{-1}(c) lies in the interior of X_safe.
struct CenterCheck {
  enum class Status { kInside, kOutside, kUndecided } status = Status::kUndecided;
  Eigen::Vector2d preimage_world = Eigen::Vector2d::Zero();
  Eigen::Vector2d preimage_model = Eigen::Vector2d::Zero();
  double radius_world = 0;  // the exact preimage lies within this distance of preimage_world
  std::string detail;
};

// `center_point_world`, when given, is the point whose image defines c (so it
// is its own preimage up to the rounding of g).
CenterCheck CheckCenterPreimage(const DiffeoMap& map, const geometry::SafeSet& safe_set,
                                const Normalization& normalization, const Eigen::Vector2d& center,
                                const std::optional<Eigen::Vector2d>& center_point_world,
                                const WeightErrorBounds* weights = nullptr);

// Rigorous distance |g_exact(x) - c| bounds at one model point (any supported map).
struct PointBound {
  Eigen::Vector2d value;
  double error = 0;
};
PointBound SoundPointValue(const DiffeoMap& map, const Eigen::Vector2d& x_model, double input_error = 0,
                           const WeightErrorBounds* weights = nullptr);

// The weight bounds a map needs (empty for maps without effective weights).
WeightErrorBounds WeightBoundsFor(const DiffeoMap& map);

}  // namespace diffeocert::verify
