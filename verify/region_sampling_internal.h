// The sampling pre-pass of the region enumeration: attained values of a grid
// of the domain that the flip screens compare against (hints, not bounds).
#pragma once

#include <diffeocert/src/bilipnet.h>
#include <diffeocert/src/normalization.h>
#include <diffeocert/verify/convex_cell.h>
#include <diffeocert/verify/linear_region_internal.h>
#include <diffeocert/verify/region_enumeration.h>

namespace diffeocert::verify::regions {

// A 64 x 64 grid of the bounding box of `domain` (model coordinates), the
// points inside it through the forward engine: sets ctx's sigma_*_hint and
// velocity_hint (for X', the points whose image lies in B(ctx->center,
// ctx->radius)) and fills `sampled`. Each hint is attained (the velocity's
// scaled down by 1e-9), so that no screen skips a set that could matter.
// The grid itself (points, images, Jacobians) is kept in `grid` when given:
// the tiles another process enumerated are checked against it.
struct SampleGrid {
  PointBatch x, y;
  Eigen::MatrixXd jacobians;
};
void SampleHints(const BiLipNet& net, const ConvexCell& domain, const Normalization& normalization,
                 EnumerationContext* ctx, RegionEnumerationResult::Sampled* sampled, SampleGrid* grid = nullptr);

}  // namespace diffeocert::verify::regions
