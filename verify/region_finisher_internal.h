// What a tile's final cells contribute: each cell's proved bounds (baseline
// pattern, then its flip sets), coverage shares, witness candidates and raster.
//
// The steps, per batch of cells: Baseline (image against the ball:
// verify/region_image_internal.h; the layers' product: verify/jacobian_product_bounds_internal.h),
// then Flip (verify/flip_sets_internal.h), the records and the raster. Baselines come
// first: they set the thresholds the flip sets must beat to matter.
#pragma once

#include <Eigen/Core>
#include <vector>

#include <diffeocert/src/normalization.h>
#include <diffeocert/verify/flip_sets_internal.h>
#include <diffeocert/verify/jacobian_product_bounds_internal.h>
#include <diffeocert/verify/linear_region_internal.h>
#include <diffeocert/verify/region_enumeration.h>
#include <diffeocert/verify/region_image_internal.h>

namespace diffeocert::verify::regions {

// Adds a batch of final cells to `out` (the tile's result); the raster's
// pixels are in `raster`'s grid (world coordinates; none when raster.nx is 0).
class Finisher {
 public:
  Finisher(const EnumerationContext& ctx, const Normalization& normalization,
           const RegionEnumerationResult::Raster& raster, RegionTile* out)
      : ctx_(ctx), normalization_(normalization), raster_(raster), out_(out), flip_sets_(ctx, out) {}

  // Every final region of a batch: baselines first (they set the thresholds
  // the flip sets must beat to matter), then the flips.
  void FinishAll(const std::vector<Region>& regions);

 private:
  void Baseline(const Region& g, ProductBounds* base, CellGeometry* geo);
  void Flip(const Region& g, const ProductBounds& base, const CellGeometry& geo);
  void Rasterize(const Region& g, double sigma_min_lower);

  const EnumerationContext& ctx_;
  const Normalization& normalization_;
  const RegionEnumerationResult::Raster& raster_;
  RegionTile* out_;
  FlipSets flip_sets_;
  std::vector<ProductBounds> base_;
  std::vector<CellGeometry> geo_;
  std::vector<int> live_;           // Flip: the cell's ambiguous units not pruned
  std::vector<Eigen::Vector2d> z_;  // the current cell's vertex images
  std::vector<const Eigen::Matrix2d*> M_;
  std::vector<double> eps_;
};

}  // namespace diffeocert::verify::regions
