#include <diffeocert/verify/coverage.h>

#include <chrono>
#include <cmath>

#include <diffeocert/src/error.h>

namespace diffeocert::verify {

PointBatch PreimagesOfCircle(const DiffeoMap& map, const Eigen::Vector2d& center, double radius, int n, double phase,
                             InverseStats* stats, PointEvaluation* at_points) {
  DC_THROW_UNLESS(n >= 1);
  auto on_circle = [&](double k, int of) {
    const double a = 2 * M_PI * (k + phase) / of;
    return Eigen::Vector2d(center + radius * Eigen::Vector2d(std::cos(a), std::sin(a)));
  };
  double worst = 0;
  int m = n;
  while (m % 2 == 0 && m > 64) m /= 2;
  PointBatch z(2, m);
  for (int k = 0; k < m; ++k) z.col(k) = on_circle(static_cast<double>(k) * (n / m), n);
  InverseStats s;
  PointBatch x = map.Inverse(z, {}, &s);
  worst = std::max(worst, s.max_relative_residual);
  PointEvaluation e;
  if (at_points) map.EvaluateWithJacobian(x, &e.value, &e.jacobian);
  // Halve: point k of the ring of m lies at index k * (n / m) of the ring of n.
  for (; m < n; m *= 2) {
    const int step = n / m;  // even: the new points sit halfway, at k * step + step / 2
    PointBatch zm(2, m), start(2, m);
    for (int k = 0; k < m; ++k) {
      zm.col(k) = on_circle(static_cast<double>(k) * step + step / 2, n);
      start.col(k) = 0.5 * (x.col(k) + x.col((k + 1) % m));
    }
    PointEvaluation em;
    const PointBatch xm = map.InverseFrom(zm, start, {}, &s, nullptr, at_points ? &em : nullptr);
    worst = std::max(worst, s.max_relative_residual);
    PointBatch next(x.rows(), 2 * m);
    for (int k = 0; k < m; ++k) {
      next.col(2 * k) = x.col(k);
      next.col(2 * k + 1) = xm.col(k);
    }
    x.swap(next);
    if (at_points) {
      PointEvaluation both;
      both.value.resize(e.value.rows(), 2 * m);
      both.jacobian.resize(e.jacobian.rows(), 2 * m);
      for (int k = 0; k < m; ++k) {
        both.value.col(2 * k) = e.value.col(k);
        both.value.col(2 * k + 1) = em.value.col(k);
        both.jacobian.col(2 * k) = e.jacobian.col(k);
        both.jacobian.col(2 * k + 1) = em.jacobian.col(k);
      }
      e = std::move(both);
    }
  }
  if (at_points) *at_points = std::move(e);
  if (stats) {
    stats->points = n;
    stats->max_relative_residual = worst;
  }
  return x;
}

void AttachProof(const ProvedCoverage& proved, CoverageResult* coverage) {
  coverage->proved = proved;
  coverage->value = 0.5 * (proved.lower + proved.upper);
  coverage->area = 0.5 * (proved.area_lower + proved.area_upper);
}

CoverageResult CoverageFromProof(const ProvedCoverage& proved, double safe_area) {
  CoverageResult r;
  r.polygon = false;
  r.safe_area = safe_area;
  r.converged = true;
  AttachProof(proved, &r);
  return r;
}

CoverageResult MeasureCoverage(const DiffeoMap& map, const geometry::SafeSet& safe_set,
                               const Normalization& normalization, const Eigen::Vector2d& center, double radius,
                               const CoverageOptions& options) {
  DC_THROW_UNLESS(radius >= 0);
  const auto start = std::chrono::steady_clock::now();
  CoverageResult r;
  r.safe_area = safe_set.Area();
  if (radius == 0) return r;
  const double chord_limit = options.max_chord_relative * std::sqrt(r.safe_area);
  // Preimages of points of the circle; a bisection's midpoints start Newton
  // from the mean of their neighbours' preimages (a chord's midpoint is close
  // to the curve's), as PreimagesOfCircle does for the initial ring.
  auto boundary = [&](const std::vector<double>& angles, const PointBatch& start, PointBatch* model,
                      PointBatch* world) {
    PointBatch z(2, static_cast<Eigen::Index>(angles.size()));
    for (size_t i = 0; i < angles.size(); ++i)
      z.col(i) = center + radius * Eigen::Vector2d(std::cos(angles[i]), std::sin(angles[i]));
    InverseStats stats;
    *model = map.InverseFrom(z, start, {}, &stats);
    r.max_inverse_residual = std::max(r.max_inverse_residual, stats.max_relative_residual);
    *world = normalization.ToWorld(*model);
  };
  std::vector<double> angles(options.initial_points);
  for (int k = 0; k < options.initial_points; ++k) angles[k] = 2 * M_PI * k / options.initial_points;
  InverseStats initial;
  PointBatch model = PreimagesOfCircle(map, center, radius, options.initial_points, 0, &initial);
  r.max_inverse_residual = initial.max_relative_residual;
  PointBatch world = normalization.ToWorld(model);
  std::vector<Eigen::Vector2d> ring(angles.size()), ring_model(angles.size());
  for (size_t k = 0; k < angles.size(); ++k) {
    ring[k] = world.col(static_cast<Eigen::Index>(k));
    ring_model[k] = model.col(static_cast<Eigen::Index>(k));
  }
  // Bisect every long chord (all of them in one batched inverse per round).
  while (true) {
    std::vector<size_t> long_chords;
    r.max_chord = 0;
    for (size_t k = 0; k < ring.size(); ++k) {
      const double len = (ring[(k + 1) % ring.size()] - ring[k]).norm();
      r.max_chord = std::max(r.max_chord, len);
      if (len > chord_limit) long_chords.push_back(k);
    }
    if (long_chords.empty()) {
      r.converged = true;
      break;
    }
    if (ring.size() + long_chords.size() > static_cast<size_t>(options.max_points)) break;
    std::vector<double> mid(long_chords.size());
    PointBatch start(2, static_cast<Eigen::Index>(long_chords.size()));
    for (size_t i = 0; i < long_chords.size(); ++i) {
      const size_t k = long_chords[i];
      const double next = k + 1 == angles.size() ? 2 * M_PI : angles[k + 1];
      mid[i] = 0.5 * (angles[k] + next);
      start.col(static_cast<Eigen::Index>(i)) = 0.5 * (ring_model[k] + ring_model[(k + 1) % ring.size()]);
    }
    boundary(mid, start, &model, &world);
    std::vector<double> new_angles;
    std::vector<Eigen::Vector2d> new_ring, new_ring_model;
    new_angles.reserve(angles.size() + mid.size());
    new_ring.reserve(angles.size() + mid.size());
    new_ring_model.reserve(angles.size() + mid.size());
    size_t m = 0;
    for (size_t k = 0; k < angles.size(); ++k) {
      new_angles.push_back(angles[k]);
      new_ring.push_back(ring[k]);
      new_ring_model.push_back(ring_model[k]);
      if (m < long_chords.size() && long_chords[m] == k) {
        new_angles.push_back(mid[m]);
        new_ring.push_back(world.col(static_cast<Eigen::Index>(m)));
        new_ring_model.push_back(model.col(static_cast<Eigen::Index>(m)));
        ++m;
      }
    }
    angles.swap(new_angles);
    ring.swap(new_ring);
    ring_model.swap(new_ring_model);
  }
  r.area = std::abs(geometry::PolygonArea(ring));
  r.points = static_cast<int>(ring.size());
  r.boundary_world = ring;
  r.simple = geometry::IsSimplePolygon(r.boundary_world);
  r.value = r.area / r.safe_area;
  r.polygon_value = r.value;
  r.polygon_area = r.area;
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace diffeocert::verify
