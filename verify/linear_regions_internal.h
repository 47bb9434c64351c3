// The enumeration of a tile's linear regions: the tile is pushed through the
// network layer by layer and split along every hidden unit's zero line
// (SyReNN's 2-D idea), each cell carrying its affine form and proved errors.
#pragma once

#include <atomic>
#include <chrono>
#include <cstdint>
#include <functional>
#include <vector>

#include <diffeocert/verify/convex_cell.h>
#include <diffeocert/verify/linear_region_internal.h>

namespace diffeocert::verify::regions {

// Receives the final cells (one linear region each), a batch at a time.
using FinalCells = std::function<void(const std::vector<Region>& cells)>;

// Every linear region of `tile` (convex, model coordinates), handed to
// `finish` in batches of at most 1,024 cells; forms are written about
// ctx.x0. False when the region budget or the deadline stopped it (some
// cells were never finished).
bool EnumerateLinearRegions(const EnumerationContext& ctx, const ConvexCell& tile, std::atomic<int64_t>* budget,
                            std::chrono::steady_clock::time_point deadline, const FinalCells& finish);

}  // namespace diffeocert::verify::regions
