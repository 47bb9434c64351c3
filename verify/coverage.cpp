#include "verify/coverage.h"

#include <chrono>
#include <cmath>

#include "src/error.h"

namespace diffeocert::verify {

CoverageResult MeasureCoverage(const DiffeoMap& map, const geometry::SafeSet& safe_set,
                               const Normalization& normalization, const Eigen::Vector2d& center, double radius,
                               const CoverageOptions& options) {
  DC_THROW_UNLESS(radius >= 0);
  const auto start = std::chrono::steady_clock::now();
  CoverageResult r;
  r.safe_area = safe_set.Area();
  if (radius == 0) return r;
  // Doubling reuses every previous point: only the new angles are inverted.
  PointBatch x_model(2, 0);
  double previous = -1;
  for (int K = options.initial_points; K <= options.max_points; K *= 2) {
    const int first = x_model.cols() == 0 ? 0 : 1;  // odd multiples of the new step are new
    const int step = x_model.cols() == 0 ? 1 : 2;
    std::vector<int> angles;
    for (int k = first; k < K; k += step) angles.push_back(k);
    PointBatch z(2, static_cast<Eigen::Index>(angles.size()));
    for (size_t i = 0; i < angles.size(); ++i) {
      const double th = 2 * M_PI * angles[i] / K;
      z.col(i) = center + radius * Eigen::Vector2d(std::cos(th), std::sin(th));
    }
    InverseStats stats;
    const PointBatch x_new = map.Inverse(z, {}, &stats);
    r.max_inverse_residual = std::max(r.max_inverse_residual, stats.max_relative_residual);
    PointBatch merged(2, K);
    if (x_model.cols() == 0) {
      merged = x_new;
    } else {
      for (int k = 0; k < K; ++k) {
        if (k % 2 == 0) merged.col(k) = x_model.col(k / 2);
        else merged.col(k) = x_new.col(k / 2);
      }
    }
    x_model = merged;
    std::vector<Eigen::Vector2d> ring(K);
    const PointBatch w = normalization.ToWorld(x_model);
    for (int k = 0; k < K; ++k) ring[k] = w.col(k);
    r.area = std::abs(geometry::PolygonArea(ring));
    r.points = K;
    r.boundary_world = ring;
    if (previous > 0) {
      r.last_change = std::abs(r.area - previous) / r.area;
      if (r.last_change < options.relative_tolerance) break;
    }
    previous = r.area;
  }
  r.simple = geometry::IsSimplePolygon(r.boundary_world);
  r.value = r.area / r.safe_area;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace diffeocert::verify
