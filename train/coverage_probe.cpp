#include <diffeocert/train/coverage_probe.h>

#include <tbb/parallel_for.h>

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

#include <diffeocert/src/error.h>
#include <diffeocert/train/loss.h>

namespace diffeocert::train {

using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

constexpr int kChunk = 1024;

template <typename Fn>
void ForEachChunk(int n, bool parallel, Fn&& fn) {
  const int chunks = (n + kChunk - 1) / kChunk;
  auto run = [&](int c) { fn(c * kChunk, std::min(kChunk, n - c * kChunk)); };
  if (parallel)
    tbb::parallel_for(0, chunks, run);
  else
    for (int c = 0; c < chunks; ++c) run(c);
}

VectorXd Distances(const DifferentiableBiLipNet& net, const MatrixXd& x, const VectorXd& ys, bool parallel) {
  const int n = static_cast<int>(x.cols());
  VectorXd out(n);
  ForEachChunk(n, parallel, [&](int b, int len) {
    MatrixXd y = net.Evaluate(x.middleCols(b, len));
    y.colwise() -= ys;
    out.segment(b, len) = y.colwise().norm().transpose();
  });
  return out;
}

}  // namespace

CoverageProbe::CoverageProbe(const geometry::SafeSet& set, const Eigen::Vector2d& goal_world,
                             const Normalization& normalization, int boundary_samples, double grid_step)
    : goal_(normalization.ToModel(VectorXd(goal_world))) {
  DC_THROW_UNLESS(boundary_samples >= 1 && grid_step > 0);
  world_per_model_ = 1.0 / normalization.scale.cwiseAbs().minCoeff();
  const std::vector<geometry::Point2> b = set.SampleBoundary(boundary_samples);
  boundary_world_.resize(2, b.size());
  for (size_t i = 0; i < b.size(); ++i) boundary_world_.col(i) = b[i];
  boundary_ = normalization.ToModel(boundary_world_);
  const geometry::Box box = set.BoundingBox();
  // The grid's size before it is built: a tiny step would allocate without
  // bound (1e-9 m over the corridor: 2.6e20 points) or never advance x.
  const double columns = std::ceil((box.hi.x() - box.lo.x()) / grid_step);
  const double rows = std::ceil((box.hi.y() - box.lo.y()) / grid_step);
  if (!(columns * rows <= static_cast<double>(kMaxCoverageGridPoints))) {
    std::ostringstream o;
    o << "train config: coverage_grid_step: " << grid_step << " puts " << columns << " x " << rows
      << " grid points on the safe set's bounding box, more than " << kMaxCoverageGridPoints << "; give a larger step";
    ThrowDataError(o.str());
  }
  std::vector<geometry::Point2> g;
  int ix = 0;
  for (double x = box.lo.x() + 0.5 * grid_step; x < box.hi.x(); x += grid_step, ++ix) {
    int iy = 0;
    for (double y = box.lo.y() + 0.5 * grid_step; y < box.hi.y(); y += grid_step, ++iy) {
      const geometry::Point2 q(x, y);
      if (set.Locate(q) != geometry::Location::kInside) continue;
      g.push_back(q);
      jacobian_point_.push_back(ix % 2 == 0 && iy % 2 == 0);
    }
  }
  MatrixXd gw(2, g.size());
  for (size_t i = 0; i < g.size(); ++i) gw.col(i) = g[i];
  grid_ = normalization.ToModel(gw);
}

CoverageEstimate CoverageProbe::Estimate(const DifferentiableBiLipNet& net, bool parallel) const {
  CoverageEstimate e;
  const VectorXd ys = net.Evaluate(goal_).col(0);
  const VectorXd rb = Distances(net, boundary_, ys, parallel);
  Eigen::Index at = 0;
  e.r_star = rb.size() ? rb.minCoeff(&at) : std::numeric_limits<double>::infinity();
  if (rb.size()) e.r_star_witness = boundary_world_.col(at);
  const VectorXd rg = Distances(net, grid_, ys, parallel);
  e.grid_points = static_cast<int>(rg.size());
  e.covered = static_cast<int>((rg.array() < e.r_star).count());
  e.coverage = e.grid_points ? static_cast<double>(e.covered) / e.grid_points : 0.0;
  // Local constants on the covered points of the coarser grid.
  std::vector<int> idx;
  for (int i = 0; i < e.grid_points; ++i)
    if (jacobian_point_[i] && rg[i] < e.r_star) idx.push_back(i);
  e.jacobian_points = static_cast<int>(idx.size());
  if (idx.empty()) return e;
  MatrixXd x(2, idx.size());
  for (size_t i = 0; i < idx.size(); ++i) x.col(i) = grid_.col(idx[i]);
  const int n = e.jacobian_points;
  VectorXd smax(n), smin(n);
  ForEachChunk(n, parallel, [&](int b, int len) {
    MatrixXd y, J;
    net.EvaluateWithJacobian(x.middleCols(b, len), &y, &J);
    for (int i = 0; i < len; ++i) SingularValues2x2(J(0, i), J(2, i), J(1, i), J(3, i), &smax[b + i], &smin[b + i]);
  });
  e.sigma_min = smin.minCoeff();
  e.sigma_max = smax.maxCoeff();
  e.kappa_local = e.sigma_max / e.sigma_min;
  for (int i = 0; i < n; ++i) e.velocity_bound = std::max(e.velocity_bound, (e.r_star + rg[idx[i]]) / smin[i]);
  e.velocity_bound_world = e.velocity_bound * world_per_model_;
  return e;
}

CoverageEstimate EstimateCoverage(const BiLipNetParams& params, const geometry::SafeSet& set,
                                  const Eigen::Vector2d& goal_world, const Normalization& normalization,
                                  int boundary_samples, double grid_step) {
  const CoverageProbe probe(set, goal_world, normalization, boundary_samples, grid_step);
  return probe.Estimate(DifferentiableBiLipNet(params), true);
}

}  // namespace diffeocert::train
