// Exact fingerprints (hex floats) of region-enumeration results, to compare
// the split code's numbers with the unsplit code's.
#pragma once

#include <cmath>
#include <cstdio>
#include <string>

#include <diffeocert/verify/region_enumeration.h>

namespace diffeocert::testing {

inline std::string HexFloat(double x) {
  char buffer[64];
  std::snprintf(buffer, sizeof buffer, "%a", x);
  return buffer;
}

inline std::string RecordsFingerprint(const char* name, const std::vector<verify::RegionRecord>& list) {
  std::string s = std::string(name) + " " + std::to_string(list.size());
  for (const auto& r : list) {
    s += " [" + HexFloat(r.sigma_min) + " " + HexFloat(r.sigma_max) + " " + HexFloat(r.velocity_bound) + " " +
         HexFloat(r.sigma_min_lower) + " " + HexFloat(r.sigma_max_upper) + " " + std::to_string(r.polygon.size()) +
         " " + std::to_string(r.undecided.size());
    if (!r.polygon.empty()) s += " " + HexFloat(r.polygon[0].x()) + " " + HexFloat(r.polygon[0].y());
    s += "]";
  }
  return s + "\n";
}

inline std::string TileFingerprint(const verify::RegionTile& t) {
  std::string s;
  s += "regions " + std::to_string(t.regions) + " x_prime " + std::to_string(t.regions_x_prime) + " ambiguous " +
       std::to_string(t.ambiguous) + " flip_sets " + std::to_string(t.flip_sets) + " precise " +
       std::to_string(t.flip_sets_precise) + " fallback " + std::to_string(t.fallback) + "\n";
  s += "sigma_min_lower " + HexFloat(t.sigma_min_lower) + " sigma_max_upper " + HexFloat(t.sigma_max_upper) + " hull " +
       HexFloat(t.sigma_max_hull_upper) + "\n";
  s += "velocity " + HexFloat(t.velocity_upper) + " kappa " + HexFloat(t.kappa_upper) + " jacobian_error " +
       HexFloat(t.max_jacobian_error) + "\n";
  s += "areas " + HexFloat(t.x_prime_area_upper) + " " + HexFloat(t.outside_area_upper) + "\n";
  s += RecordsFingerprint("min_sigma_min", t.min_sigma_min) + RecordsFingerprint("max_sigma_max", t.max_sigma_max) +
       RecordsFingerprint("max_sigma_max_hull", t.max_sigma_max_hull) +
       RecordsFingerprint("max_velocity", t.max_velocity);
  double sum = 0;
  for (const auto& [pixel, value] : t.raster) sum += value * (pixel + 1);
  s += "raster " + std::to_string(t.raster.size()) + " " + HexFloat(sum) + "\n";
  return s;
}

inline std::string ResultFingerprint(const verify::RegionEnumerationResult& r) {
  std::string s;
  s += "complete " + std::to_string(r.complete) + " regions " + std::to_string(r.regions) + " x_prime " +
       std::to_string(r.regions_x_prime) + " ambiguous " + std::to_string(r.ambiguous_units) + " flip_sets " +
       std::to_string(r.flip_sets) + " precise " + std::to_string(r.flip_sets_precise) + " fallback " +
       std::to_string(r.fallback_regions) + " tiles " + std::to_string(r.tiles_total) + "\n";
  s += "sigma_min_lower " + HexFloat(r.sigma_min_lower) + " sigma_max_upper " + HexFloat(r.sigma_max_upper) + " hull " +
       HexFloat(r.sigma_max_hull_upper) + "\n";
  s += "velocity " + HexFloat(r.velocity_factor_upper) + " kappa " + HexFloat(r.kappa_region_upper) +
       " jacobian_error " + HexFloat(r.max_jacobian_error) + "\n";
  s += "areas " + HexFloat(r.x_prime_area_upper) + " " + HexFloat(r.outside_area_upper) + "\n";
  s += "sampled " + std::to_string(r.sampled.points) + " " + std::to_string(r.sampled.points_x_prime) + " " +
       HexFloat(r.sampled.sigma_min) + " " + HexFloat(r.sampled.sigma_max) + " " + HexFloat(r.sampled.sigma_max_hull) +
       " " + HexFloat(r.sampled.velocity) + " " + HexFloat(r.sampled.velocity_world) + "\n";
  s += RecordsFingerprint("min_sigma_min", r.min_sigma_min) + RecordsFingerprint("max_sigma_max", r.max_sigma_max) +
       RecordsFingerprint("max_sigma_max_hull", r.max_sigma_max_hull) +
       RecordsFingerprint("max_velocity", r.max_velocity);
  double sum = 0;
  int count = 0;
  for (size_t i = 0; i < r.raster.sigma_min.size(); ++i)
    if (!std::isnan(r.raster.sigma_min[i])) {
      sum += r.raster.sigma_min[i] * static_cast<double>(i + 1);
      ++count;
    }
  s += "raster " + std::to_string(count) + " " + HexFloat(sum) + "\n";
  return s;
}

}  // namespace diffeocert::testing
