#include <diffeocert/verify/region_tiling_internal.h>

#include <algorithm>
#include <cmath>
#include <string>

#include <diffeocert/src/error.h>
#include <diffeocert/verify/map_enclosure.h>

namespace diffeocert::verify::regions {

ModelDomain DomainInModel(const std::vector<Eigen::Vector2d>& domain_world, const Normalization& normalization) {
  ConvexCell domain;
  double rho0 = 0;
  std::vector<Eigen::Vector2d> model;
  Eigen::Vector2d wlo = domain_world[0], whi = domain_world[0];
  for (const auto& v : domain_world) {
    model.push_back(normalization.ToModel(Eigen::VectorXd(v)));
    rho0 = std::max(rho0, NormalizationError(normalization, v));
    wlo = wlo.cwiseMin(v);
    whi = whi.cwiseMax(v);
  }
  domain.vertices = ConvexPosition(model);
  domain.inflation = Up(rho0);
  return {domain, wlo, whi};
}

std::vector<ConvexCell> CutIntoTiles(const ConvexCell& domain, int tiles_per_axis) {
  Eigen::Vector2d lo = domain.vertices[0], hi = domain.vertices[0];
  for (const auto& v : domain.vertices) {
    lo = lo.cwiseMin(v);
    hi = hi.cwiseMax(v);
  }
  const int T = tiles_per_axis;
  std::vector<ConvexCell> tiles{domain};
  for (int axis = 0; axis < 2; ++axis)
    for (int t = 1; t < T; ++t) {
      const double at = lo(axis) + (hi(axis) - lo(axis)) * t / T;
      AffineFunction2 f;
      f.value = -at;
      f.gradient(axis) = 1.0;
      std::vector<ConvexCell> next;
      for (auto& c : tiles) {
        CellSplit s = SplitCell(c, f);
        if (s.nonnegative) next.push_back(std::move(*s.nonnegative));
        if (s.nonpositive) next.push_back(std::move(*s.nonpositive));
      }
      tiles.swap(next);
    }
  return tiles;
}

Eigen::Vector2d TileCentre(const ConvexCell& tile) {
  Eigen::Vector2d sum = Eigen::Vector2d::Zero();
  for (const auto& v : tile.vertices) sum += v;
  return sum / static_cast<double>(tile.vertices.size());
}

void CheckPrecomputedTile(const RegionTile& p, const std::vector<ConvexCell>& tiles, size_t raster_pixels,
                          const std::vector<char>& given) {
  if (p.index < 0 || p.index >= static_cast<int>(tiles.size()) || given[p.index])
    ThrowDataError("region enumeration: precomputed tile " + std::to_string(p.index) + " is not one of the " +
                   std::to_string(static_cast<int>(tiles.size())) + " tiles, or given twice");
  for (const auto& px : p.raster)
    if (px.first < 0 || static_cast<size_t>(px.first) >= raster_pixels)
      ThrowDataError("region enumeration: precomputed tile " + std::to_string(p.index) + " has raster pixel " +
                     std::to_string(px.first) + " outside the " + std::to_string(raster_pixels) + "-pixel raster");
  // Its records' cells lie in this tile (a tile relabelled with another's
  // index would stand for a tile it is not; the cells are computed, so
  // the margin is a thousandth of the tile, far above their rounding).
  const ConvexCell& cell = tiles[static_cast<size_t>(p.index)];
  const size_t nv = cell.vertices.size();
  double diameter = 0;
  for (const auto& a : cell.vertices)
    for (const auto& b : cell.vertices) diameter = std::max(diameter, (a - b).norm());
  const double margin = cell.inflation + 1e-3 * diameter + 1e-12;
  for (const auto* list : {&p.min_sigma_min, &p.max_sigma_max, &p.max_sigma_max_hull, &p.max_velocity})
    for (const RegionRecord& r : *list)
      for (const Eigen::Vector2d& v : r.polygon) {
        bool inside = true;
        for (size_t k = 0; nv >= 3 && k < nv && inside; ++k) {
          const Eigen::Vector2d a = cell.vertices[k], e = cell.vertices[(k + 1) % nv] - a;
          const double cross = e.x() * (v.y() - a.y()) - e.y() * (v.x() - a.x());
          inside = !(cross < -margin * e.norm());
        }
        if (!inside)
          ThrowDataError("region enumeration: precomputed tile " + std::to_string(p.index) +
                         ": a record's cell lies outside this tile (a relabelled or edited tile)");
      }
}

void MergeTiles(const std::vector<RegionTile>& parts, int candidates, RegionEnumerationResult* result) {
  result->complete = true;
  result->sigma_min_lower = kInf;
  const int n = candidates;
  for (const RegionTile& p : parts) {
    result->complete &= p.complete;
    result->regions += p.regions;
    result->regions_x_prime += p.regions_x_prime;
    result->ambiguous_units += p.ambiguous;
    result->flip_sets += p.flip_sets;
    result->flip_sets_precise += p.flip_sets_precise;
    result->fallback_regions += p.fallback;
    result->max_jacobian_error = std::max(result->max_jacobian_error, p.max_jacobian_error);
    result->sigma_min_lower = std::min(result->sigma_min_lower, p.sigma_min_lower);
    result->sigma_max_upper = std::max(result->sigma_max_upper, p.sigma_max_upper);
    result->sigma_max_hull_upper = std::max(result->sigma_max_hull_upper, p.sigma_max_hull_upper);
    result->velocity_factor_upper = std::max(result->velocity_factor_upper, p.velocity_upper);
    result->kappa_region_upper = std::max(result->kappa_region_upper, p.kappa_upper);
    result->x_prime_area_upper = Up(result->x_prime_area_upper + p.x_prime_area_upper, 1);
    result->outside_area_upper = Up(result->outside_area_upper + p.outside_area_upper, 1);
    for (const auto& r : p.min_sigma_min)
      KeepBest(&result->min_sigma_min, r, n, [](const auto& a) { return -a.sigma_min; });
    for (const auto& r : p.max_sigma_max)
      KeepBest(&result->max_sigma_max, r, n, [](const auto& a) { return a.sigma_max; });
    for (const auto& r : p.max_sigma_max_hull)
      KeepBest(&result->max_sigma_max_hull, r, n, [](const auto& a) { return a.sigma_max; });
    for (const auto& r : p.max_velocity)
      KeepBest(&result->max_velocity, r, n, [](const auto& a) { return a.velocity_bound; });
    for (const auto& [pixel, value] : p.raster) {
      double& cell = result->raster.sigma_min[pixel];
      cell = std::isnan(cell) ? value : std::min(cell, value);
    }
  }
  if (!result->complete) {
    // Incomplete: nothing is proved about cells never reached.
    result->sigma_min_lower = 0;
    result->sigma_max_upper = kInf;
    result->sigma_max_hull_upper = kInf;
    result->velocity_factor_upper = kInf;
    result->kappa_region_upper = kInf;
    result->x_prime_area_upper = kInf;
    result->outside_area_upper = kInf;
  }
}

}  // namespace diffeocert::verify::regions
