// The image of one cell under its affine form, against the ball B(center, radius)
// whose preimage is X': distance, exclusion, the velocity bound, the coverage shares.
#pragma once

#include <Eigen/Core>
#include <vector>

#include <diffeocert/verify/jacobian_product_bounds_internal.h>
#include <diffeocert/verify/linear_region_internal.h>

namespace diffeocert::verify::regions {

// What the finisher knows of a cell's image (baseline pattern) before its flips.
struct CellGeometry {
  double spread = 0, max_dist = 0;
  double velocity = kInf;  // proved sup of (r + ...) factor for the baseline pattern (see Baseline)
  bool meets = false;      // the image may meet B(c, r)
  bool inside = false;     // ... and lies inside it: the whole cell is in X'
};

// Bound on the distance between the exact image of a cell of `g` (inflated
// by `inflation`, |x - x0| <= R on it) and the convex hull of its computed
// vertex images c + A (v - x0): the form's error, the inflation through A,
// the rounding of the images.
double ImageSpread(const EnumerationContext& ctx, const Region& g, double inflation, double R);

// True when the convex hull of z, inflated by `spread`, provably misses the
// open ball B(center, radius): a separating direction n with
// n . (z_v - center) >= radius + spread for every vertex (|n| = 1 rounded up).
bool ProvablyMissesBall(const EnumerationContext& ctx, const std::vector<Eigen::Vector2d>& z, double spread);

// Proved sup over z in the cell's image (and the ball) and |z* - c| < r of
// |G^{-1}(z* - z)| for the pattern bounded by `pb`: the smaller of
// (r + max |z - c|) / sigma_min and r / sigma_min + max over the image's vertices
// of |G^{-1}(c - z_v)| (convex in z), with G^{-1} = adj(G) / det(G) in long double,
// the image's spread and |G_ex^{-1} - G^{-1}| <= E / (sigma_min_lo sigma_min). `z`: the
// computed images of the cell's vertices.
double VelocityBound(const EnumerationContext& ctx, const ProductBounds& pb, const CellGeometry& geo,
                     const std::vector<Eigen::Vector2d>& z);

// The cell's share of the coverage sums (RegionEnumerationResult::x_prime_area_upper):
// its part E of the domain's partition lies in C = cell ⊕ B(inflation), and |g - form| <= error on C. A cell whose
// image misses the ball adds area(C) outside X'; one inside it adds area(C)
// to X'; one across its boundary adds, to X', area(cell ∩ {|form - c| <= r + error})
// + area(C) - area(cell), and outside X', area(C) - area(cell ∩ {|form - c| <= r - error})
// (that ellipse lies in X' and in C).
struct AreaShares {
  double in_ball = 0, outside = 0;  // model units, rounded up
};
AreaShares CellAreaShares(const EnumerationContext& ctx, const Region& g, const CellGeometry& geo);

}  // namespace diffeocert::verify::regions
