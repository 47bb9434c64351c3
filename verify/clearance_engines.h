// The proof engines of the boundary clearance (S1/S2), one per method, each
// with an options struct that validates itself and typed details:
//
//   RunExactSweep       relu maps: every edge restricted exactly (all linear pieces),
//                       a second pass re-bounds the pieces that decide the minimum.
//   RunBranchAndBound   any map with an enclosure: refine the sub-segment with the
//                       smallest lower bound until the gap closes or the budget ends.
//   (search)            verify/worst_case_search.h: NLopt + Ipopt, upper bounds only.
//
// All return ClearanceBounds: lower <= r* = min over the edges of |g_exact - c| <= upper,
// the upper bound attained (up to the rounding bound) at (edge, t).
#pragma once

#include <string>

#include <Eigen/Core>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include <diffeocert/verify/edge_shard.h>
#include <diffeocert/verify/map_enclosure.h>
#include <diffeocert/verify/progress.h>

namespace diffeocert::verify {

struct ClearanceBounds {
  double lower = std::numeric_limits<double>::infinity();
  double upper = std::numeric_limits<double>::infinity();
  int edge = -1;  // where `upper` is attained
  double t = 0;
  double piece_lo = 0, piece_hi = 0;  // the t-range of the piece that attains it
  double max_error = 0;               // largest rounding bound among the pieces that decide the bounds
  // Folds one enclosure piece of `edge` in.
  void Add(const SegmentPiece& piece, int edge, const Eigen::Vector2d& center);
  void Merge(const ClearanceBounds& other);
};

struct ExactSweepOptions {
  // Pass 2: re-bound the pieces whose pass-1 lower bound is below the best
  // upper bound with Jacobian products and error-free split products
  // (SweepOptions::jacobian_products, accurate_products); skipped when more
  // than `max_refined_pieces` pieces qualify (then pass 1's bounds stand).
  bool refine = true;
  int max_refined_pieces = 1024;
  // Sub-segments per unit of relative perimeter, for load balance.
  int chunks = 64;
  // Pass 1 stops following pieces that cannot hold the minimum (SweepCutoff,
  // verify/relu_sweep.h): those whose lower bound, at some layer, exceeds
  // (1 + 1e-4) times the least distance among `cutoff_samples` points spread
  // over the whole boundary by arc length (the same in every shard). The
  // bounds are unchanged: a cut piece's lower bound lies above the upper one.
  bool cutoff = true;
  int cutoff_samples = 128;
  // A computed preimage of the centre, in model coordinates (the centre
  // point, when the centre is its image); without it the map's inverse.
  std::optional<Eigen::Vector2d> anchor_model;
  ProgressCallback progress;               // optional: edge chunks done, the best upper bound so far
  bool IsValid(std::string* error) const;  // false with a one-line message naming the field
};

struct ExactSweepDetails {
  int64_t pieces = 0;                              // linear pieces over all edges
  int64_t splits = 0;                              // sub-intervals created by sign changes
  int64_t relaxed_units = 0;                       // sign changes bounded instead of split
  int64_t refined_pieces = 0;                      // pass-2 pieces
  int64_t stable_layers = 0, unstable_layers = 0;  // pass 2: piece-layers with a fixed / varying pattern
  int64_t cut_pieces = 0;  // pass 1: pieces not followed to the output (ExactSweepOptions::cutoff)
};

ClearanceBounds RunExactSweep(const MapEnclosure& enclosure, const std::vector<ModelSegment>& edges,
                              const Eigen::Vector2d& center, const ExactSweepOptions& options,
                              ExactSweepDetails* details);

// What one shard of the exact sweep hands to MergeExactSweep: enough to give
// exactly RunExactSweep's result over all edges, however they were split.
// Chunks are cut from the whole boundary's perimeter, so every shard sees the
// same pieces a single run does; pass 2 re-bounds the shard's pieces below its
// own best upper bound (a superset of the pieces below the global one, which
// the merge selects).
struct ExactSweepPart {
  struct RefinedPiece {
    double pass1_lower = 0;
    ClearanceBounds bounds;  // pass 2 on the piece
    int64_t stable_layers = 0, unstable_layers = 0;
  };
  EdgeShard shard;
  ClearanceBounds pass1;  // pass 1 over the shard's pieces
  int64_t pieces = 0, splits = 0, relaxed_units = 0, cut_pieces = 0;
  // Pieces with pass-1 lower bound below pass1.upper, smallest first, at most
  // max_refined_pieces of them; `unrefined_lower` is the smallest pass-1 lower
  // bound of the ones beyond (infinity if none), `others_lower` that of the
  // pieces at or above pass1.upper.
  std::vector<RefinedPiece> refined;
  double unrefined_lower = std::numeric_limits<double>::infinity();
  double others_lower = std::numeric_limits<double>::infinity();
  // Pass 1's lower bound of each of the shard's edges, by position among
  // them (edges index - 1, index - 1 + count, ...): a merge that takes the
  // sweep from files checks that the parts together account for every edge
  // exactly once (a dropped shard relabelled to stand for more edges lacks
  // theirs), each value against |g - c| at its edge's start and their
  // minimum against pass1.lower (verify/claim_checks.h).
  std::vector<double> edge_lower;
};

ExactSweepPart RunExactSweepPart(const MapEnclosure& enclosure, const std::vector<ModelSegment>& edges,
                                 const Eigen::Vector2d& center, const ExactSweepOptions& options,
                                 const EdgeShard& shard);
// The parts must be every shard of one split (the caller checks that).
ClearanceBounds MergeExactSweep(const std::vector<ExactSweepPart>& parts, const ExactSweepOptions& options,
                                ExactSweepDetails* details);

struct BranchAndBoundOptions {
  double tolerance = 1e-6;        // stop at relative gap (upper - lower) / upper
  int64_t max_boxes = 4'000'000;  // budget
  double time_limit_seconds = 600;
  int initial_boxes_per_edge = 16;
  ProgressCallback progress;               // optional: boxes evaluated, current bounds
  bool IsValid(std::string* error) const;  // false with a one-line message naming the field
};

struct BranchAndBoundDetails {
  int64_t boxes = 0;        // enclosures evaluated
  bool gap_closed = false;  // the tolerance was met (else the budget stopped it; lower is still sound)
};

ClearanceBounds RunBranchAndBound(const MapEnclosure& enclosure, const std::vector<ModelSegment>& edges,
                                  const Eigen::Vector2d& center, const BranchAndBoundOptions& options,
                                  BranchAndBoundDetails* details);

}  // namespace diffeocert::verify
