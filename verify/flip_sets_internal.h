// Bounds of a cell's Jacobian over the activation patterns its ambiguous units
// allow: each flip an exact rank-one change of its layer, over the compatible sets.
//
// Units whose exact sign the error bounds leave open may be on either side
// somewhere on the cell; a set of them can flip together only where their
// half-planes meet (pairs and triples tested, Helly). Each compatible set is
// screened cheaply against what the tile already proved and bounded
// precisely only when it could move an aggregate; beyond
// options.max_flip_sets sets the structural constants stand in.
#pragma once

#include <Eigen/Core>
#include <utility>
#include <vector>

#include <diffeocert/verify/jacobian_product_bounds_internal.h>
#include <diffeocert/verify/linear_region_internal.h>
#include <diffeocert/verify/region_image_internal.h>

namespace diffeocert::verify::regions {

// The layer Jacobian with the units of `flip` (ambiguous units of that layer,
// in creation order) flipped: J + sum_u s_u eps_u, eps_u = (1 - 2 d_u) p_u',
// p_u' = r_u + sum_{earlier v in flip} c_uv eps_v.
Approx2 FlippedLayer(const LayerJacobian& layer, const std::vector<Ambiguous>& amb,
                     const std::vector<Region::Cross>& cross, const std::vector<int>& flip);

// What a cell's flip sets add to its bounds.
struct FlipBounds {
  double sigma_max_upper = 0;                                // over the whole cell (the hull)
  double xp_sigma_min_lower = kInf, xp_sigma_max_upper = 0;  // flips possible in X' only
  double xp_velocity = 0;
};

// One object per batch of cells (its scratch is reused); `tile` holds what the
// tile proved so far (the screens read it) and counts the flip sets.
class FlipSets {
 public:
  FlipSets(const EnumerationContext& ctx, RegionTile* tile) : ctx_(ctx), out_(tile) {}

  // The flip sets of `g`'s `live` ambiguous units (indices into g.ambiguous);
  // M, eps: its layers' Jacobians and their errors; `base`: the baseline
  // pattern's bounds; `z`: the computed images of the cell's vertices.
  FlipBounds Bound(const Region& g, const std::vector<int>& live, const std::vector<const Eigen::Matrix2d*>& M,
                   const std::vector<double>& eps, const ProductBounds& base, const CellGeometry& geo,
                   const std::vector<Eigen::Vector2d>& z);

 private:
  template <typename Constraint>
  void Evaluate(const Region& g, const std::vector<int>& live, const std::vector<int>& set,
                const std::vector<const Eigen::Matrix2d*>& M, const std::vector<double>& eps, const ProductBounds& base,
                bool meets, double max_dist, const Constraint& constraint, FlipBounds* fb);
  // False when no point of the cell where every flip of `cs` (f <= t) is
  // possible maps into B(c, r): the cell is clipped by the constraints (each
  // shifted by its gradient times the cell's inflation, so that the clipped
  // polygon, inflated, still covers every such point: verify/convex_cell.h)
  // and the clipped part's image is tested against the ball exactly as a
  // whole cell's is. True (the flips count) whenever that is not proved.
  bool MayMeetBall(const Region& g, const std::vector<std::pair<AffineFunction2, double>>& cs) const;

  const EnumerationContext& ctx_;
  RegionTile* out_;
  std::vector<std::pair<AffineFunction2, double>> cs_;
  ProductBounds crude_;
  const CellGeometry* geo_now_ = nullptr;
  const std::vector<Eigen::Vector2d>* z_now_ = nullptr;
  std::vector<int> layers_, flip_;
  std::vector<char> ok_;  // pairwise compatibility of the live units
  std::vector<const Eigen::Matrix2d*> Mf_;
  std::vector<double> ef_, delta_;
  std::vector<Approx2> storage_;
  std::vector<size_t> changed_;
};

}  // namespace diffeocert::verify::regions
