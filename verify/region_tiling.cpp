#include <diffeocert/verify/region_tiling_internal.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <sstream>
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

// A tile another process enumerated (read from a file) against what the
// sampling pre-pass attained inside it: its proved bounds hold at every point
// of its cells, so a sampled sigma_min below its lower bound, a sigma_max, M / m
// or speed above its upper bound, is an edited or stale tile, even where no
// record of the tile names the cell (its records are checked apart,
// verify/claim_checks.h). So are area sums below the tile's own area (its
// cells cover it). A sample counts only strictly inside the tile and the
// domain, and in X' only with |g - c| below r by a margin; the comparison
// allows 1e-7 relative, far above the rounding of a computed Jacobian.
void CheckPrecomputedTileAgainstSamples(const RegionTile& p, const ConvexCell& cell, const ConvexCell& domain,
                                        const PointBatch& x, const PointBatch& y, const Eigen::MatrixXd& J,
                                        const Eigen::Vector2d& center, double radius) {
  const auto fail = [&](const std::string& what) {
    ThrowDataError("region enumeration: precomputed tile " + std::to_string(p.index) + ": " + what +
                   " (an edited or stale tile)");
  };
  const auto above = [](double a, double b) { return a > b + 1e-7 * (std::abs(a) + std::abs(b)) + 1e-300; };
  const auto str = [](double v) {
    std::ostringstream o;
    o << std::setprecision(17) << v;
    return o.str();
  };
  const auto strictly_inside = [](const ConvexCell& c, const Eigen::Vector2d& q) {
    const size_t n = c.vertices.size();
    if (n < 3) return false;
    double diameter = 0;
    for (const auto& v : c.vertices) diameter = std::max(diameter, (v - c.vertices[0]).norm());
    const double margin = c.inflation + 1e-9 * diameter + 1e-12;
    for (size_t k = 0; k < n; ++k) {
      const Eigen::Vector2d a = c.vertices[k], e = c.vertices[(k + 1) % n] - a;
      if (e.x() * (q.y() - a.y()) - e.y() * (q.x() - a.x()) < margin * e.norm()) return false;
    }
    return true;
  };
  if (!p.complete) return;  // its bounds cover only the cells it reached; nothing is claimed from it
  {
    double twice = 0;
    const size_t n = cell.vertices.size();
    for (size_t k = 0; k + 2 < n; ++k) {
      const Eigen::Vector2d a = cell.vertices[k + 1] - cell.vertices[0], b = cell.vertices[k + 2] - cell.vertices[0];
      twice += a.x() * b.y() - a.y() * b.x();
    }
    const double area = 0.5 * std::abs(twice);
    if (above(area, p.x_prime_area_upper + p.outside_area_upper))
      fail("its area sums " + str(p.x_prime_area_upper) + " + " + str(p.outside_area_upper) +
           " are below the tile's area " + str(area));
  }
  for (Eigen::Index q = 0; q < x.cols(); ++q) {
    const Eigen::Vector2d at = x.col(q);
    if (!strictly_inside(cell, at) || !strictly_inside(domain, at)) continue;
    const Eigen::Map<const Eigen::Matrix2d> G(J.col(q).data());
    const auto [smax, smin] = SingularValues2(G);
    const std::string where = " at the sampled point (" + str(at.x()) + ", " + str(at.y()) + ")";
    if (above(smax, p.sigma_max_hull_upper))
      fail("sigma_max_hull upper bound " + str(p.sigma_max_hull_upper) + " is below sigma_max = " + str(smax) + where);
    if (!((y.col(q) - center).norm() < radius * (1 - 1e-9))) continue;  // in X' (by a margin)
    if (above(p.sigma_min_lower, smin))
      fail("sigma_min lower bound " + str(p.sigma_min_lower) + " is above sigma_min = " + str(smin) + where);
    if (above(smax, p.sigma_max_upper))
      fail("sigma_max upper bound " + str(p.sigma_max_upper) + " is below sigma_max = " + str(smax) + where);
    if (smin > 0 && above(smax / smin, p.kappa_upper))
      fail("kappa upper bound " + str(p.kappa_upper) + " is below sigma_max / sigma_min = " + str(smax / smin) + where);
    if (smin > 0) {
      // The speed factor |G^{-1} (z* - g(x))| towards the goals c +- r u, u the
      // direction G^{-1} stretches most (the pre-pass's attained value).
      const Eigen::JacobiSVD<Eigen::Matrix2d> svd(G, Eigen::ComputeFullU);
      const Eigen::Matrix2d Gi = G.inverse();
      for (double sign : {1.0, -1.0}) {
        const double f = (Gi * (center + sign * radius * svd.matrixU().col(1) - y.col(q))).norm();
        if (above(f, p.velocity_upper))
          fail("velocity upper bound " + str(p.velocity_upper) + " is below |G^-1 (z* - g(x))| = " + str(f) + where);
      }
    }
  }
}

}  // namespace diffeocert::verify::regions
