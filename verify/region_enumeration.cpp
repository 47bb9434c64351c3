// The region enumeration's driver: the domain in model coordinates, the
// sampling pre-pass, the tiles (in parallel, or taken from other shards) and
// their merge. The steps live in their own files (verify/*_internal.h).
#include <diffeocert/verify/region_enumeration.h>

#include <tbb/parallel_for.h>

#include <Eigen/Core>
#include <atomic>
#include <chrono>
#include <cmath>
#include <limits>
#include <mutex>
#include <stdexcept>

#include <diffeocert/src/error.h>
#include <diffeocert/verify/linear_region_internal.h>
#include <diffeocert/verify/linear_regions_internal.h>
#include <diffeocert/verify/region_finisher_internal.h>
#include <diffeocert/verify/region_sampling_internal.h>
#include <diffeocert/verify/region_tiling_internal.h>

namespace diffeocert::verify {

bool RegionEnumerationOptions::IsValid(std::string* error) const {
  if (!(tiles_per_axis >= 1 && tiles_per_axis <= 1024))
    return Invalid(error, "RegionEnumerationOptions::tiles_per_axis must be in [1, 1024]");
  if (!(max_regions >= 1)) return Invalid(error, "RegionEnumerationOptions::max_regions must be >= 1");
  if (!(time_limit_seconds > 0)) return Invalid(error, "RegionEnumerationOptions::time_limit_seconds must be > 0");
  if (!(max_flip_sets >= 0)) return Invalid(error, "RegionEnumerationOptions::max_flip_sets must be >= 0");
  if (!(candidates >= 1)) return Invalid(error, "RegionEnumerationOptions::candidates must be >= 1");
  if (!(raster >= 0 && raster <= 4096)) return Invalid(error, "RegionEnumerationOptions::raster must be in [0, 4096]");
  if (!(tile_shard.count >= 1 && tile_shard.index >= 1 && tile_shard.index <= tile_shard.count))
    return Invalid(error, "RegionEnumerationOptions::tile_shard needs 1 <= index <= count");
  return true;
}

RegionEnumerationResult EnumerateRegions(const ReluBiLipNetEnclosure& enclosure,
                                         const std::vector<Eigen::Vector2d>& domain_world,
                                         const Normalization& normalization, const Eigen::Vector2d& center,
                                         double radius, const RegionEnumerationOptions& options) {
  ThrowUnlessValid(options);
  DC_THROW_UNLESS(enclosure.net().dim() == 2);
  DC_THROW_UNLESS(!domain_world.empty());
  DC_THROW_UNLESS(radius > 0);
  const auto start = std::chrono::steady_clock::now();
  const BiLipNet& net = enclosure.net();
  RegionEnumerationResult result;

  const regions::ModelDomain model = regions::DomainInModel(domain_world, normalization);
  const ConvexCell& domain = model.cell;

  // Sampling pre-pass: attained values the flip screens compare against.
  regions::EnumerationContext ctx;
  ctx.net = &net;
  ctx.w = &enclosure.weights();
  ctx.center = center;
  ctx.radius = radius;
  ctx.options = options;
  // (Its grid is kept: the tiles another process enumerated are checked against it.)
  regions::SampleGrid grid;
  regions::SampleHints(net, domain, normalization, &ctx, &result.sampled, &grid);

  const std::vector<ConvexCell> tiles = regions::CutIntoTiles(domain, options.tiles_per_axis);
  if (options.raster > 0) {
    result.raster.lo = model.world_lo;
    result.raster.hi = model.world_hi;
    result.raster.nx = result.raster.ny = options.raster;
    result.raster.sigma_min.assign(static_cast<size_t>(options.raster) * options.raster,
                                   std::numeric_limits<double>::quiet_NaN());
  }
  std::vector<RegionTile> parts(tiles.size());
  result.tiles_total = static_cast<int>(tiles.size());
  // Tiles another process enumerated (the shards of a split run) are taken as
  // they are; they must be this domain's tiles, each once.
  std::vector<char> given(tiles.size(), 0);
  if (options.precomputed_tiles)
    for (const RegionTile& p : *options.precomputed_tiles) {
      regions::CheckPrecomputedTile(p, tiles, result.raster.sigma_min.size(), given);
      regions::CheckPrecomputedTileAgainstSamples(p, tiles[p.index], domain, grid.x, grid.y, grid.jacobians, center,
                                                  radius);
      given[p.index] = 1;
      parts[p.index] = p;
    }
  std::atomic<int64_t> budget{options.max_regions};
  const auto deadline = start + std::chrono::duration_cast<std::chrono::steady_clock::duration>(
                                    std::chrono::duration<double>(options.time_limit_seconds));
  std::mutex progress_mutex;  // the progress display only: results do not depend on it
  int64_t tiles_done = 0, regions_done = 0;
  tbb::parallel_for(size_t{0}, tiles.size(), [&](size_t t) {
    parts[t].index = static_cast<int>(t);
    if (given[t]) return;
    if (!options.tile_shard.Contains(static_cast<int>(t))) {
      parts[t].complete = false;  // another shard's: nothing is known of it here
      return;
    }
    regions::EnumerationContext local = ctx;
    // Forms are written about the tile's centre: small |x - x0| keeps the
    // bounds small.
    local.x0 = regions::TileCentre(tiles[t]);
    RegionTile* out = &parts[t];
    const bool complete = regions::EnumerateLinearRegions(
        local, tiles[t], &budget, deadline, [&](const std::vector<regions::Region>& cells) {
          regions::Finisher(local, normalization, result.raster, out).FinishAll(cells);
        });
    if (!complete) out->complete = false;
    if (options.progress) {
      std::lock_guard<std::mutex> lock(progress_mutex);
      regions_done += parts[t].regions;
      ProgressUpdate u{"local constants (tiles)", ++tiles_done, static_cast<int64_t>(tiles.size()), NAN, NAN};
      u.count = regions_done;
      u.count_name = "regions";
      options.progress(u);
    }
  });

  // Merge in tile order: the result does not depend on thread timing.
  regions::MergeTiles(parts, options.candidates, &result);
  if (options.keep_tiles)
    for (size_t t = 0; t < parts.size(); ++t)
      if (!given[t] && options.tile_shard.Contains(static_cast<int>(t))) result.tiles.push_back(parts[t]);
  result.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return result;
}

}  // namespace diffeocert::verify
