#include <diffeocert/verify/region_sampling_internal.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

namespace diffeocert::verify::regions {

void SampleHints(const BiLipNet& net, const ConvexCell& domain, const Normalization& normalization,
                 EnumerationContext* ctx, RegionEnumerationResult::Sampled* sampled, SampleGrid* grid) {
  const Eigen::Vector2d center = ctx->center;
  const double radius = ctx->radius;
  const int S = 64;
  PointBatch x(2, S * S), y;
  Eigen::MatrixXd J;
  Eigen::Vector2d mlo = domain.vertices[0], mhi = domain.vertices[0];
  for (const auto& v : domain.vertices) {
    mlo = mlo.cwiseMin(v);
    mhi = mhi.cwiseMax(v);
  }
  for (int i = 0; i < S; ++i)
    for (int j = 0; j < S; ++j)
      x.col(i * S + j) = mlo + Eigen::Vector2d((i + 0.5) / S * (mhi - mlo).x(), (j + 0.5) / S * (mhi - mlo).y());
  net.EvaluateWithJacobian(x, &y, &J);
  for (int q = 0; q < S * S; ++q) {
    bool inside = true;  // in the domain polygon (approximate: hints only)
    for (size_t e = 0; e < domain.vertices.size() && inside && domain.vertices.size() >= 3; ++e) {
      const Eigen::Vector2d a = domain.vertices[e], b = domain.vertices[(e + 1) % domain.vertices.size()];
      inside = (b - a).x() * (x.col(q) - a).y() - (b - a).y() * (x.col(q) - a).x() >= 0;
    }
    if (!inside) continue;
    ++sampled->points;
    const Eigen::Map<const Eigen::Matrix2d> G(J.col(q).data());
    const auto [smax, smin] = SingularValues2(G);
    ctx->sigma_max_hull_hint = std::max(ctx->sigma_max_hull_hint, smax);
    const double d = (y.col(q) - center).norm();
    if (d >= radius) continue;
    ++sampled->points_x_prime;
    ctx->sigma_max_hint = std::max(ctx->sigma_max_hint, smax);
    ctx->sigma_min_hint = std::min(ctx->sigma_min_hint, smin);
    // An attained value (hints must not exceed the final bounds): the goal
    // c +- r u, u the direction G^{-1} stretches most.
    if (smin > 0) {
      const Eigen::JacobiSVD<Eigen::Matrix2d> svd(G, Eigen::ComputeFullU);
      const Eigen::Matrix2d Gi = G.inverse();
      for (double sign : {1.0, -1.0}) {
        const Eigen::Vector2d f = Gi * (center + sign * radius * svd.matrixU().col(1) - y.col(q));
        ctx->velocity_hint = std::max(ctx->velocity_hint, f.norm() * (1 - 1e-9));
        sampled->velocity = std::max(sampled->velocity, f.norm());
        sampled->velocity_world =
            std::max(sampled->velocity_world, f.cwiseQuotient(normalization.scale.head<2>()).norm());
      }
    }
  }
  if (grid) *grid = {std::move(x), std::move(y), std::move(J)};
  sampled->sigma_min = std::isfinite(ctx->sigma_min_hint) ? ctx->sigma_min_hint : 0.0;
  sampled->sigma_max = ctx->sigma_max_hint;
  sampled->sigma_max_hull = ctx->sigma_max_hull_hint;
}

}  // namespace diffeocert::verify::regions
