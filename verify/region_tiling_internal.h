// The region enumeration's work units: the domain in model coordinates cut
// into tiles (enumerated independently, in any process), checked and merged in order.
#pragma once

#include <Eigen/Core>
#include <vector>

#include <diffeocert/src/normalization.h>
#include <diffeocert/verify/convex_cell.h>
#include <diffeocert/verify/linear_region_internal.h>
#include <diffeocert/verify/region_enumeration.h>

namespace diffeocert::verify::regions {

// The domain (a convex polygon, world coordinates) in model coordinates,
// inflated by the normalisation's error bound so that it holds the exact
// image of every world point; and the world bounding box (the raster's).
struct ModelDomain {
  ConvexCell cell;
  Eigen::Vector2d world_lo = Eigen::Vector2d::Zero(), world_hi = Eigen::Vector2d::Zero();
};
ModelDomain DomainInModel(const std::vector<Eigen::Vector2d>& domain_world, const Normalization& normalization);

// `domain` cut by tiles_per_axis - 1 axis-parallel lines per axis, evenly
// over its bounding box: the tiles in order (empty ones dropped).
std::vector<ConvexCell> CutIntoTiles(const ConvexCell& domain, int tiles_per_axis);

// The mean of the tile's vertices: forms are written about it (small
// |x - x0| keeps the bounds small).
Eigen::Vector2d TileCentre(const ConvexCell& tile);

// A tile another process enumerated must be one of `tiles`, not yet `given`,
// with its raster pixels among `raster_pixels` and its records' cells inside
// its own tile; otherwise Error(kDataError) naming what is wrong.
void CheckPrecomputedTile(const RegionTile& p, const std::vector<ConvexCell>& tiles, size_t raster_pixels,
                          const std::vector<char>& given);

// A complete tile another process enumerated against the sampling pre-pass's
// grid (x, its images y and Jacobians J) inside it and against its own area:
// Error(kDataError) naming the bound that a sample contradicts (an edited or
// stale tile, also where none of its records names the cell).
void CheckPrecomputedTileAgainstSamples(const RegionTile& p, const ConvexCell& cell, const ConvexCell& domain,
                                        const PointBatch& x, const PointBatch& y, const Eigen::MatrixXd& J,
                                        const Eigen::Vector2d& center, double radius);

// Adds the tiles (in order: the result does not depend on thread timing) to
// `result`, whose raster must be allocated; an incomplete tile leaves every
// bound at its trivial value (nothing is proved about cells never reached).
void MergeTiles(const std::vector<RegionTile>& parts, int candidates, RegionEnumerationResult* result);

}  // namespace diffeocert::verify::regions
