#include <diffeocert/train/path_quality.h>

#include <Eigen/LU>
#include <algorithm>
#include <chrono>
#include <cmath>

#include <diffeocert/geometry/geodesic.h>
#include <diffeocert/src/error.h>

namespace diffeocert::train {

using Eigen::MatrixXd;
using Eigen::VectorXd;

double Quantile(std::vector<double> values, double q) {
  if (values.empty()) return 0;
  std::sort(values.begin(), values.end());
  const size_t rank = static_cast<size_t>(std::ceil(q * static_cast<double>(values.size())));
  return values[std::clamp<size_t>(rank, 1, values.size()) - 1];
}

PathQuality MeasurePathQuality(const DiffeoMap& g, const geometry::SafeSet& set, const Normalization& normalization,
                               const Eigen::Vector2d& center, double radius, const PathQualityOptions& o) {
  DC_THROW_UNLESS(g.dim() == 2 && o.grid_step > 0 && o.wall_margin >= 0 && o.samples >= 2);
  const auto t0 = std::chrono::steady_clock::now();
  PathQuality q;
  // Candidate points and the ones inside X'.
  const geometry::Box box = set.BoundingBox();
  std::vector<geometry::Point2> cand;
  for (double x = box.lo.x() + 0.5 * o.grid_step; x < box.hi.x(); x += o.grid_step)
    for (double y = box.lo.y() + 0.5 * o.grid_step; y < box.hi.y(); y += o.grid_step) {
      const geometry::Point2 p(x, y);
      if (set.Locate(p) == geometry::Location::kInside && set.DistanceToBoundary(p) >= o.wall_margin) cand.push_back(p);
    }
  q.candidates = static_cast<int>(cand.size());
  MatrixXd cw(2, cand.size());
  for (size_t i = 0; i < cand.size(); ++i) cw.col(i) = cand[i];
  const MatrixXd cm = normalization.ToModel(cw);
  MatrixXd cz;
  g.Evaluate(cm, &cz);
  std::vector<int> in;
  for (int i = 0; i < q.candidates; ++i)
    if ((cz.col(i) - center).norm() < radius) in.push_back(i);
  q.points = static_cast<int>(in.size());
  const int P = q.points;
  if (P < 2) return q;
  // One geodesic distance field per point.
  const auto graph = std::make_shared<const geometry::VisibilityGraph>(set);
  std::vector<geometry::GeodesicDistance> geo;
  geo.reserve(P);
  for (int i : in) geo.emplace_back(graph, cand[i]);
  const int K = o.samples;
  std::vector<double> length_ratio, speed_ratio;
  const Eigen::Vector2d world_per_model = normalization.scale.cwiseInverse().cwiseAbs();
  // Pairs in batches (one inverse call per batch of paths).
  std::vector<std::pair<int, int>> pairs;
  for (int a = 0; a < P; ++a)
    for (int b = a + 1; b < P; ++b) pairs.emplace_back(a, b);
  q.pairs = static_cast<int>(pairs.size());
  const int per_batch = 64;
  for (size_t start = 0; start < pairs.size(); start += per_batch) {
    const int count = static_cast<int>(std::min<size_t>(per_batch, pairs.size() - start));
    MatrixXd z(2, static_cast<Eigen::Index>(count) * K);
    for (int p = 0; p < count; ++p) {
      const Eigen::Vector2d za = cz.col(in[pairs[start + p].first]), zb = cz.col(in[pairs[start + p].second]);
      for (int k = 0; k < K; ++k) {
        const double s = static_cast<double>(k) / (K - 1);
        for (int r = 0; r < 2; ++r) z(r, static_cast<Eigen::Index>(p) * K + k) = za[r] + (zb[r] - za[r]) * s;
      }
    }
    InverseStats stats;
    MatrixXd x = g.Inverse(z, InverseOptions{}, &stats);
    // The end points are the grid points themselves (exactly).
    for (int p = 0; p < count; ++p) {
      x.col(static_cast<Eigen::Index>(p) * K) = cm.col(in[pairs[start + p].first]);
      x.col(static_cast<Eigen::Index>(p) * K + K - 1) = cm.col(in[pairs[start + p].second]);
    }
    q.max_inverse_residual = std::max(q.max_inverse_residual, stats.max_relative_residual);
    MatrixXd y, J;
    g.EvaluateWithJacobian(x, &y, &J);
    for (int p = 0; p < count; ++p) {
      const auto [a, b] = pairs[start + p];
      const Eigen::Vector2d dz = cz.col(in[b]) - cz.col(in[a]);
      double length = 0;
      std::vector<double> speed(K);
      for (int k = 0; k < K; ++k) {
        const Eigen::Index c = static_cast<Eigen::Index>(p) * K + k;
        if (k > 0) length += (x.col(c) - x.col(c - 1)).cwiseProduct(world_per_model).norm();
        const Eigen::Map<const Eigen::Matrix2d> G(J.col(c).data());
        speed[k] = G.partialPivLu().solve(dz).cwiseProduct(world_per_model).norm();
      }
      const double geodesic = geo[b](cand[in[a]]);
      length_ratio.push_back(length / geodesic);
      const double median = Quantile(speed, 0.5);
      speed_ratio.push_back(*std::max_element(speed.begin(), speed.end()) / median);
    }
  }
  q.length_ratio_median = Quantile(length_ratio, 0.5);
  q.length_ratio_p95 = Quantile(length_ratio, 0.95);
  q.length_ratio_max = Quantile(length_ratio, 1.0);
  q.speed_ratio_median = Quantile(speed_ratio, 0.5);
  q.speed_ratio_p95 = Quantile(speed_ratio, 0.95);
  q.speed_ratio_max = Quantile(speed_ratio, 1.0);
  q.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  return q;
}

}  // namespace diffeocert::train
