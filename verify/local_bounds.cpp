#include "verify/local_bounds.h"

#include <Eigen/Dense>
#include <chrono>
#include <random>

#include "src/error.h"

namespace diffeocert::verify {

LocalBoundsResult MeasureLocalBounds(const DiffeoMap& map, const geometry::SafeSet& safe_set,
                                     const Normalization& normalization, const Eigen::Vector2d& center, double radius,
                                     const LocalBoundsOptions& options) {
  DC_THROW_UNLESS(map.dim() == 2 && radius > 0 && options.grid >= 2 && options.lambda > 0);
  const auto start = std::chrono::steady_clock::now();
  const geometry::Box box = safe_set.BoundingBox();
  const int G = options.grid;
  PointBatch grid(2, static_cast<Eigen::Index>(G) * G), y;
  for (int i = 0; i < G; ++i)
    for (int j = 0; j < G; ++j) {
      const Eigen::Vector2d w(box.lo.x() + (box.hi.x() - box.lo.x()) * (i + 0.5) / G,
                              box.lo.y() + (box.hi.y() - box.lo.y()) * (j + 0.5) / G);
      grid.col(static_cast<Eigen::Index>(i) * G + j) = normalization.ToModel(Eigen::VectorXd(w));
    }
  map.Evaluate(grid, &y);
  std::vector<int> keep;
  for (Eigen::Index k = 0; k < grid.cols(); ++k)
    if ((y.col(k) - center).norm() < radius) keep.push_back(static_cast<int>(k));
  LocalBoundsResult r;
  r.samples = static_cast<int>(keep.size());
  if (keep.empty()) return r;
  PointBatch x(2, r.samples), z;
  for (int i = 0; i < r.samples; ++i) x.col(i) = grid.col(keep[i]);
  Eigen::MatrixXd J;
  map.EvaluateWithJacobian(x, &z, &J);
  r.sigma_min = std::numeric_limits<double>::infinity();
  std::vector<Eigen::Matrix2d> Gs(r.samples);
  for (int i = 0; i < r.samples; ++i) {
    Gs[i] = Eigen::Map<const Eigen::Matrix2d>(J.col(i).data());
    const Eigen::Vector2d s = Gs[i].jacobiSvd().singularValues();
    if (s(1) < r.sigma_min) {
      r.sigma_min = s(1);
      r.sigma_min_at = normalization.ToWorld(Eigen::VectorXd(x.col(i)));
    }
    if (s(0) > r.sigma_max) {
      r.sigma_max = s(0);
      r.sigma_max_at = normalization.ToWorld(Eigen::VectorXd(x.col(i)));
    }
  }
  // Velocities are in model units per second; world = model / scale.
  const double to_world = 1.0 / normalization.scale.cwiseAbs().minCoeff();
  r.kappa_local = r.sigma_max / r.sigma_min;
  r.velocity_bound_local = 2 * radius * options.lambda / r.sigma_min * to_world;
  if (auto b = map.structural_bounds()) {
    r.structural_mu = b->mu;
    r.structural_nu = b->nu;
    r.kappa_structural = b->nu / b->mu;
    r.velocity_bound_paper = 2 * radius * options.lambda / b->mu * to_world;
  }
  // f(x, x*) = lambda G^{-1} (z* - z) for goals drawn from the samples.
  std::mt19937_64 rng(7);
  std::uniform_int_distribution<int> pick(0, r.samples - 1);
  r.min_barrier_margin = std::numeric_limits<double>::infinity();
  for (int g = 0; g < options.goals; ++g) {
    const Eigen::Vector2d zs = z.col(pick(rng));
    for (int i = 0; i < r.samples; ++i) {
      const Eigen::Vector2d dz = zs - z.col(i);
      const Eigen::Vector2d f = options.lambda * Gs[i].partialPivLu().solve(dz);
      r.max_velocity_sampled = std::max(r.max_velocity_sampled, (f.array() / normalization.scale.array()).matrix().norm());
      r.max_pushforward_residual = std::max(
          r.max_pushforward_residual, (Gs[i] * f - options.lambda * dz).norm() / std::max(1.0, dz.norm()));
      // h = r^2 - |z - c|^2, dh/dt = -2 (z - c) . G f.
      const Eigen::Vector2d e = z.col(i) - center;
      const double h = radius * radius - e.squaredNorm();
      const double hdot = -2.0 * e.dot(Gs[i] * f);
      r.min_barrier_margin = std::min(r.min_barrier_margin, (hdot + 2 * options.lambda * h) / (options.lambda * radius * radius));
    }
  }
  r.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return r;
}

}  // namespace diffeocert::verify
