// Statements S1/S2 of docs/proofs.md: the boundary of X_safe stays outside
// the ball B(c, r) in z-space, and the preimage of the centre lies inside.
//
//   r* = min over every boundary point x of X_safe of |g(x) - c|.
//
// BoundaryClearance returns rigorous bounds lower_bound <= r* <= upper_bound
// (exact arithmetic on the users' parameters, rounding included) and a
// witness boundary point attaining upper_bound. It asks the registry
// (verify/methods.h) for the method's engine (verify/clearance_engine.h),
// which refuses a map it cannot handle with the reason, and runs it: relu
// BiLipNets are restricted exactly to every edge; other maps go through
// branch-and-bound with Taylor enclosures; the NLopt/Ipopt search only
// falsifies. The algorithms themselves: verify/clearance_engines.h.
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>

#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/map.h>
#include <diffeocert/src/normalization.h>
#include <diffeocert/verify/clearance_engines.h>
#include <diffeocert/verify/map_enclosure.h>
#include <diffeocert/verify/methods.h>
#include <diffeocert/verify/weight_error.h>
#include <diffeocert/verify/worst_case_search.h>

namespace diffeocert::verify {

struct ClearanceOptions {
  ClearanceMethod method = ClearanceMethod::kAuto;
  ExactSweepOptions exact;
  BranchAndBoundOptions branch_and_bound;
  // Run the NLopt/Ipopt search beside a proof, only as much as it can matter:
  // when the proof closes its gap the search cannot change the bounds and runs
  // as a cheap cross-check (SearchRole::kCrossCheck: sparse batched samples
  // and points on the proof's witness piece, both checked against the proved
  // lower bound; see SearchOptions);
  // when the gap stays open, the full search, whose point may lower the upper
  // bound (kGapSearch).
  bool run_search = true;
  // The full search (NLopt DIRECT-L, Ipopt from the best samples) beside the
  // proof even when it closes its gap (SearchRole::kFull): the old default,
  // for a cross-check by an independent method; costs more than the proof.
  bool full_search = false;
  SearchOptions search;
  ProgressCallback progress;               // optional: passed to the engines unless they have their own
  bool IsValid(std::string* error) const;  // false with a one-line message naming the field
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
  ClearanceMethod method = ClearanceMethod::kExact;  // the method that ran (never kAuto)
  bool proved = false;                               // lower_bound is a proof (false for kSearch)
  bool gap_closed = false;                           // the bounds met the tolerance (exact sweep: always)
  // Which method found the reported witness, and whether the proof found the
  // same worst case (to 1e-9) after a search had.
  WorstCaseSource worst_case_by = WorstCaseSource::kExactSweep;
  bool worst_case_confirmed = false;
  int64_t edges = 0;
  int64_t evaluations = 0;     // point evaluations of g (search)
  double max_piece_error = 0;  // largest rounding bound of the pieces that decide the bounds
  double seconds = 0;
  std::optional<ExactSweepDetails> exact_sweep;           // method kExact
  std::optional<BranchAndBoundDetails> branch_and_bound;  // method kBranchAndBound
  std::optional<SearchResult> search;                     // when the search ran
  // "ipopt (confirmed by exact-relu-sweep)", "exact-relu-sweep", ...
  std::string WorstCaseDescription() const;
};

ClearanceResult BoundaryClearance(const MapEnclosure& enclosure, const geometry::SafeSet& safe_set,
                                  const Normalization& normalization, const Eigen::Vector2d& center,
                                  const ClearanceOptions& options = {});

// One shard of BoundaryClearance (exact method only: its work splits by edge;
// `certify --shard`). MergeClearanceParts of every shard of a split gives
// exactly BoundaryClearance's result (BoundaryClearance itself is the merge of
// one whole shard), timings apart.
struct ClearancePart {
  EdgeShard shard;
  int64_t edges = 0;  // all edges of the safe set
  ExactSweepOptions exact;
  ExactSweepPart sweep;
  // Where the merged witness can come from: the shard's pass-1 best and its
  // own final best, with |g - c| evaluated there.
  BoundaryWitness pass1_witness, final_witness;
  // The cross-check over the shard's edges (when options.run_search).
  bool cross_check = false;
  EdgeSampling samples;
  Eigen::Vector2d sample_world = Eigen::Vector2d::Zero();
  EdgeRefinement refinement;  // Ipopt from final_witness
  Eigen::Vector2d refinement_world = Eigen::Vector2d::Zero();
  double seconds = 0, search_seconds = 0;
};
ClearancePart BoundaryClearancePart(const MapEnclosure& enclosure, const geometry::SafeSet& safe_set,
                                    const Normalization& normalization, const Eigen::Vector2d& center,
                                    const ClearanceOptions& options, const EdgeShard& shard);
// The parts must be the shards 1..N of one split of the same request (the
// caller checks). Throws Error(kInternal) if they cannot have come from one.
ClearanceResult MergeClearanceParts(const std::vector<ClearancePart>& parts);
// Convenience: builds the map's enclosure (throws Error(kUsage) when it has none).
ClearanceResult BoundaryClearance(const DiffeoMap& map, const geometry::SafeSet& safe_set,
                                  const Normalization& normalization, const Eigen::Vector2d& center,
                                  const ClearanceOptions& options = {});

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
CenterCheck CheckCenterPreimage(const MapEnclosure& enclosure, const geometry::SafeSet& safe_set,
                                const Normalization& normalization, const Eigen::Vector2d& center,
                                const std::optional<Eigen::Vector2d>& center_point_world);

// Rigorous |g_exact(x) - value| <= error at one model point (any supported
// map). `weights`: a BiLipNet's weight bounds when the caller has them.
PointBound SoundPointValue(const DiffeoMap& map, const Eigen::Vector2d& x_model, double input_error = 0,
                           const WeightErrorBounds* weights = nullptr);

}  // namespace diffeocert::verify
