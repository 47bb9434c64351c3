// Worst-case search over the boundary: where is |g(x) - c| smallest?
// NLopt's global DIRECT-L over the boundary's arc length finds the basin,
// Ipopt refines it on the edge (a bound-constrained smooth problem). This
// falsifies fast and seeds the proofs; it never proves anything.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "geometry/safe_set.h"
#include "src/map.h"
#include "src/normalization.h"
#include "verify/methods.h"

namespace diffeocert::verify {

struct SearchOptions {
  int global_evaluations = 4000;  // NLopt DIRECT-L budget
  int starts = 8;                 // Ipopt local refinements from the best global samples
  int samples_per_edge = 64;      // dense seeding before the global method
};

struct SearchResult {
  double value = 0;  // best |g(x) - c| found (double evaluation)
  int edge = -1;
  double t = 0;
  Eigen::Vector2d x_world = Eigen::Vector2d::Zero();
  WorstCaseSource found_by = WorstCaseSource::kSampling;  // sampling, NLopt or Ipopt
  int64_t evaluations = 0;
  double seconds = 0;
};

SearchResult SearchBoundaryMinimum(const DiffeoMap& map, const std::vector<geometry::BoundaryEdge>& edges,
                                   const Normalization& normalization, const Eigen::Vector2d& center,
                                   const SearchOptions& options = {});

}  // namespace diffeocert::verify
