// Worst-case search over the boundary: where is |g(x) - c| smallest?
// NLopt's global DIRECT-L over the boundary's arc length finds the basin,
// Ipopt refines it on the edge (a bound-constrained smooth problem). This
// falsifies fast and seeds the proofs; it never proves anything.
#pragma once

#include <Eigen/Core>
#include <limits>
#include <string>
#include <vector>

#include "geometry/safe_set.h"
#include "src/map.h"
#include "src/normalization.h"
#include "verify/edge_shard.h"
#include "verify/methods.h"

namespace diffeocert::verify {

struct SearchOptions {
  int global_evaluations = 4000;  // NLopt DIRECT-L budget
  int starts = 8;                 // Ipopt local refinements from the best global samples
  int samples_per_edge = 64;      // dense seeding before the global method
  // The cross-check of a proof that closed its gap (SearchRole::kCrossCheck):
  // about this many samples per edge on average, by length (2 + floor(c E len / P)
  // on an edge of length len, E edges of perimeter P: c = average - 2), and
  // Ipopt from the proof's witness for at most this many iterations.
  double cross_check_samples_per_edge = 4;
  int cross_check_iterations = 20;
};

// Why the search ran (the certificate reports it).
enum class SearchRole {
  kEngine,      // --method search: the search is the method (an upper bound only)
  kGapSearch,   // the proof's gap stayed open: the full search, which may lower the upper bound
  kCrossCheck,  // the proof closed the gap: sparse sampling + Ipopt from the proof's witness
};
const char* SearchRoleName(SearchRole r);  // "engine", "gap-search", "cross-check"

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

// The cross-check's sampling of the edges in `shard` (edge count and
// perimeter from all of them, so a split samples exactly what one run does),
// in one batched evaluation per chunk.
struct EdgeSampling {
  int64_t samples = 0;
  double value = std::numeric_limits<double>::infinity();  // smallest |g - c| in double
  int edge = -1;
  double t = 0;
};
EdgeSampling SampleEdges(const DiffeoMap& map, const std::vector<geometry::BoundaryEdge>& edges,
                         const Normalization& normalization, const Eigen::Vector2d& center,
                         const SearchOptions& options, const EdgeShard& shard);

// Ipopt on one edge, t in [t_lo, t_hi] (a piece on which g is smooth: the
// proof's witness piece), from t0, at most `max_iterations` iterations.
struct EdgeRefinement {
  double t = 0;
  double value = std::numeric_limits<double>::infinity();  // |g - c| in double at t
  int64_t evaluations = 0;
};
EdgeRefinement RefineOnEdge(const DiffeoMap& map, const std::vector<geometry::BoundaryEdge>& edges,
                            const Normalization& normalization, const Eigen::Vector2d& center, int edge, double t_lo,
                            double t_hi, double t0, int max_iterations);

}  // namespace diffeocert::verify
