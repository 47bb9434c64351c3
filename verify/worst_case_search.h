// Worst-case search over the boundary: where is |g(x) - c| smallest?
// NLopt's global DIRECT-L over the boundary's arc length finds the basin,
// Ipopt refines it on the edge (a bound-constrained smooth problem). This
// falsifies fast and seeds the proofs; it never proves anything.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/map.h>
#include <diffeocert/src/normalization.h>
#include <diffeocert/verify/edge_shard.h>
#include <diffeocert/verify/methods.h>

namespace diffeocert::verify {

struct SearchOptions {
  int global_evaluations = 4000;  // NLopt DIRECT-L budget
  int starts = 8;                 // Ipopt local refinements from the best global samples
  int samples_per_edge = 64;      // dense seeding before the global method
  // The cross-check of a proof that closed its gap (SearchRole::kCrossCheck),
  // meant to cost a small fraction of the proof: max(cross_check_min_samples,
  // cross_check_samples_per_edge * edges) samples spread evenly by arc length
  // (batched), and cross_check_piece_points points on the proof's witness piece
  // (batched; seeded from the sweep). Ipopt from the witness only with
  // cross_check_ipopt: loading it alone costs more than the whole proof of a
  // small model, and from the witness it cannot change the bounds.
  int cross_check_min_samples = 64;
  double cross_check_samples_per_edge = 0.25;
  int cross_check_piece_points = 16;
  bool cross_check_ipopt = false;
  int cross_check_iterations = 20;  // Ipopt's, with cross_check_ipopt
};

// Why the search ran (the certificate reports it).
enum class SearchRole {
  kEngine,      // --method search: the search is the method (an upper bound only)
  kGapSearch,   // the proof's gap stayed open: the full search, which may lower the upper bound
  kCrossCheck,  // the proof closed the gap: sparse sampling + points on the proof's witness piece
  kFull,        // the full search beside a proof, on request (ClearanceOptions::full_search)
};
const char* SearchRoleName(SearchRole r);  // "engine", "gap-search", "cross-check", "full"

struct SearchResult {
  double value = 0;  // best |g(x) - c| found (double evaluation)
  int edge = -1;
  double t = 0;
  Eigen::Vector2d x_world = Eigen::Vector2d::Zero();
  WorstCaseSource found_by = WorstCaseSource::kSampling;  // sampling, NLopt or Ipopt
  int64_t evaluations = 0;
  double seconds = 0;
  SearchRole role = SearchRole::kEngine;
  int64_t samples = 0;  // of the evaluations, batched samples
};

// The full search: dense batched sampling (in chunks: memory stays linear in
// the edges), NLopt DIRECT-L over the arc length, Ipopt from the best
// distinct candidates.
SearchResult SearchBoundaryMinimum(const DiffeoMap& map, const std::vector<geometry::BoundaryEdge>& edges,
                                   const Normalization& normalization, const Eigen::Vector2d& center,
                                   const SearchOptions& options = {});

// The cross-check's samples that fall on the edges of `shard`: sample k of
// the whole boundary's B sits at arc length (k + 1/2) P / B (B from the edge
// count, P the perimeter, both of all edges), so a split samples exactly what
// one run does. Batched evaluations, in chunks.
struct EdgeSampling {
  int64_t samples = 0;
  double value = std::numeric_limits<double>::infinity();  // smallest |g - c| in double
  int edge = -1;
  double t = 0;
};
EdgeSampling SampleEdges(const DiffeoMap& map, const std::vector<geometry::BoundaryEdge>& edges,
                         const Normalization& normalization, const Eigen::Vector2d& center,
                         const SearchOptions& options, const EdgeShard& shard);

// The cross-check on the proof's witness piece (edge, t in [t_lo, t_hi],
// where g is affine): cross_check_piece_points points across it and the
// witness itself in one batch, then (cross_check_ipopt) Ipopt from the best.
struct EdgeRefinement {
  double t = 0;
  double value = std::numeric_limits<double>::infinity();  // |g - c| in double at t
  int64_t evaluations = 0;
  bool ipopt = false;  // Ipopt found `t`
};
EdgeRefinement CheckWitnessPiece(const DiffeoMap& map, const std::vector<geometry::BoundaryEdge>& edges,
                                 const Normalization& normalization, const Eigen::Vector2d& center, int edge,
                                 double t_lo, double t_hi, double t0, const SearchOptions& options);

}  // namespace diffeocert::verify
