#include <diffeocert/verify/certificate_parts.h>

#include <algorithm>
#include <cmath>
#include <iomanip>
#include <memory>
#include <sstream>
#include <string>

#include <diffeocert/src/error.h>
#include <diffeocert/verify/clearance_engine.h>
#include <diffeocert/verify/local_constants.h>

namespace diffeocert::verify {

namespace {
std::string Exact(double v) {
  std::ostringstream s;
  s << std::setprecision(17) << v;
  return s.str();
}
}  // namespace

CertificatePart CertifyPart(const CertifyRequest& q, const EdgeShard& shard) {
  if (q.sphere_world)
    ThrowUsageError("--shard does not split a sphere-world certificate (" + q.sphere_world->source +
                    "): certify it in one process, or give --sphere-world none");
  DC_THROW_UNLESS(q.map != nullptr && q.safe_set != nullptr);
  if (q.map->dim() != 2)
    ThrowUsageError("certify needs a planar map (dim 2), model has dim " + std::to_string(q.map->dim()));
  if (q.clearance.method != ClearanceMethod::kAuto &&
      !ClearanceMethodEntryOf(q.clearance.method).make()->attributes().splits_by_edge)
    ThrowUsageError(std::string("--shard needs the exact method (got --method ") + MethodName(q.clearance.method) +
                    ")");
  if (q.clearance.full_search)
    ThrowUsageError("--shard runs the cross-check; the full search does not split by edge (drop --full-search)");
  CertificatePart part;
  part.center = CenterOf(q);
  const ClearanceOptions clearance_options = ClearanceOptionsOf(q);
  const std::unique_ptr<MapEnclosure> enclosure = MapEnclosure::For(*q.map);
  part.clearance =
      BoundaryClearancePart(*enclosure, *q.safe_set, q.normalization, part.center, clearance_options, shard);
  part.center_check = CheckCenterPreimage(*enclosure, *q.safe_set, q.normalization, part.center, q.center_point_world);
  if (!q.certify_local_constants || !LocalConstantsSplitByTile(*enclosure) ||
      part.center_check.status != CenterCheck::Status::kInside)
    return part;
  // The radius the merge will conclude: given, or the whole boundary's lower
  // bound, from every shard's share computed exactly as that shard does. That
  // pays where the enumeration outweighs the boundary (few edges); on a long
  // boundary the merge enumerates the tiles instead (the result is the same).
  double radius = q.radius ? *q.radius : 0.0;
  if (!q.radius && part.clearance.edges > kMaxEdgesForWholeBoundaryInEveryShard) return part;
  if (!q.radius) {
    std::vector<ClearancePart> all;
    for (int k = 1; k <= shard.count; ++k)
      all.push_back(k == shard.index ? part.clearance
                                     : BoundaryClearancePart(*enclosure, *q.safe_set, q.normalization, part.center,
                                                             clearance_options, EdgeShard{k, shard.count}));
    const ClearanceResult whole = MergeClearanceParts(all);
    if (!(whole.proved && whole.lower_bound > 0)) return part;  // not certified: no local constants
    radius = whole.lower_bound;
  }
  if (!(radius > 0 && std::isfinite(radius))) return part;
  LocalConstantsOptions local = q.local_constants;
  if (!local.regions.progress) local.regions.progress = q.progress;
  LocalConstantTiles tiles;
  tiles.radius = radius;
  tiles.tiles = EnumerateLocalConstantTiles(*enclosure, *q.safe_set, q.normalization, part.center, radius, local, shard,
                                            &tiles.tiles_total);
  part.local_constants = std::move(tiles);
  return part;
}

Certificate MergeCertificateParts(const CertifyRequest& q, const std::vector<CertificatePart>& parts,
                                  const MapEnclosure* enclosure) {
  DC_THROW_UNLESS(!parts.empty());
  std::vector<ClearancePart> clearance;
  clearance.reserve(parts.size());
  for (const CertificatePart& p : parts) clearance.push_back(p.clearance);
  ClearanceResult merged = MergeClearanceParts(clearance);
  // The shards' tiles, where they made them, stand for the merge's own
  // enumeration of those tiles (it enumerates the rest): all made for the
  // radius the merge concludes, each in its own shard's share.
  const double radius = q.radius ? *q.radius : merged.lower_bound;
  auto tiles = std::make_shared<std::vector<RegionTile>>();
  int total = -1;
  for (size_t k = 0; k < parts.size(); ++k) {
    const auto& lc = parts[k].local_constants;
    if (!lc) continue;
    const EdgeShard& own = parts[k].clearance.shard;
    const std::string shard = "shard " + std::to_string(own.index) + "/" + std::to_string(own.count);
    if (total < 0) total = lc->tiles_total;
    if (lc->radius != radius || lc->tiles_total != total)
      ThrowDataError(shard + ": local-constant tiles made for radius " + Exact(lc->radius) + " (" +
                     std::to_string(lc->tiles_total) + " tiles), the merge concludes radius " + Exact(radius) +
                     "; the parts are not one split");
    for (const RegionTile& t : lc->tiles) {
      if (t.index < 0 || t.index >= total || !own.Contains(t.index))
        ThrowDataError(shard + ": local-constant tile " + std::to_string(t.index) + " is not this shard's");
      tiles->push_back(t);
    }
  }
  if (tiles->empty()) return Conclude(q, enclosure, parts[0].center, std::move(merged), parts[0].center_check);
  CertifyRequest with_tiles = q;
  with_tiles.local_constants.regions.precomputed_tiles = std::move(tiles);
  return Conclude(with_tiles, enclosure, parts[0].center, std::move(merged), parts[0].center_check);
}

}  // namespace diffeocert::verify
