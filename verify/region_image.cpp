#include <diffeocert/verify/region_image_internal.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include <diffeocert/verify/area_bounds.h>
#include <diffeocert/verify/rounding.h>

namespace diffeocert::verify::regions {

// Bound on the distance between the exact image of a cell of `g` (inflated
// by `inflation`, |x - x0| <= R on it) and the convex hull of its computed
// vertex images c + A (v - x0): the form's error, the inflation through A,
// the rounding of the images.
double ImageSpread(const EnumerationContext& ctx, const Region& g, double inflation, double R) {
  return Up(
      g.error + g.A.norm() * inflation + Gamma(6) * (g.c.norm() + g.A.norm() * (R + ctx.x0.norm()) + ctx.center.norm()),
      4);
}

bool ProvablyMissesBall(const EnumerationContext& ctx, const std::vector<Eigen::Vector2d>& z, double spread) {
  // Candidate direction: towards the nearest vertex or edge point.
  Eigen::Vector2d best = Eigen::Vector2d::Zero();
  double best_d = kInf;
  const size_t n = z.size();
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d a = z[i] - ctx.center, b = z[(i + 1) % n] - ctx.center;
    const Eigen::Vector2d d = b - a;
    const double t = d.squaredNorm() > 0 ? std::clamp(-a.dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
    const Eigen::Vector2d p = a + t * d;
    if (p.norm() < best_d) {
      best_d = p.norm();
      best = p;
    }
  }
  if (!(best_d > ctx.radius)) return false;
  const Eigen::Vector2d dir = best / best_d;
  const double len_up = Up(dir.norm());
  const double need = Up(ctx.radius + spread, 2);
  for (const auto& zi : z) {
    const Eigen::Vector2d a = zi - ctx.center;
    const double s = dir.dot(a);
    const double err = Gamma(4) * (std::abs(dir.x() * a.x()) + std::abs(dir.y() * a.y())) +
                       Gamma(2) * (zi.cwiseAbs() + ctx.center.cwiseAbs()).norm();
    if (!(RoundDown(s - err, 2) / len_up >= need)) return false;
  }
  return true;
}

double VelocityBound(const EnumerationContext& ctx, const ProductBounds& pb, const CellGeometry& geo,
                     const std::vector<Eigen::Vector2d>& z) {
  if (!(pb.sigma_min_lower > 0)) return kInf;
  double v = Up((ctx.radius + geo.max_dist) / pb.sigma_min_lower);
  if (!(pb.error < pb.sigma_min)) return v;
  const Mat2L Gl = pb.G.cast<Ld>();
  const Ld det = Gl(0, 0) * Gl(1, 1) - Gl(0, 1) * Gl(1, 0);
  if (det == 0) return v;
  const Ld rel =
      (3 * (std::abs(Gl(0, 0) * Gl(1, 1)) + std::abs(Gl(0, 1) * Gl(1, 0))) / std::abs(det) + 8) * kUnitRoundoffLd;
  double worst = 0, wmax = 0;
  for (const auto& zv : z) {
    const Eigen::Matrix<Ld, 2, 1> w = (ctx.center - zv).cast<Ld>();
    const Ld a = (Gl(1, 1) * w(0) - Gl(0, 1) * w(1)) / det, b = (-Gl(1, 0) * w(0) + Gl(0, 0) * w(1)) / det;
    worst = std::max(worst, static_cast<double>(std::sqrt(a * a + b * b) * (1 + rel)));
    wmax = std::max(wmax, (ctx.center - zv).norm());
  }
  const double inv_norm = 1 / pb.sigma_min_lower;
  const double inv_dev = pb.error / (pb.sigma_min_lower * RoundDown(pb.sigma_min, 2));
  const double tight = Up(
      ctx.radius * inv_norm + Up(worst * (1 + 4 * u) + inv_norm * (geo.spread + Gamma(4) * (wmax + ctx.center.norm())) +
                                 inv_dev * (wmax + geo.spread)),
      4);
  return std::min(v, tight);
}

AreaShares CellAreaShares(const EnumerationContext& ctx, const Region& g, const CellGeometry& geo) {
  const double full = InflatedConvexAreaUpper(g.cell.vertices, g.cell.inflation);
  double in_ball = full, outside = 0;
  if (!geo.meets) {
    in_ball = 0;
    outside = full;
  } else if (!geo.inside) {
    const double r_in = RoundDown(ctx.radius - g.error, 1), r_out = Up(ctx.radius + g.error, 1);
    const EllipseCellImage image(g.cell.vertices, g.A, g.c, ctx.x0, ctx.center);
    const auto inner = image.Area(r_in), outer = image.Area(r_out);
    const double cell_lo = ProvedConvexArea(g.cell.vertices).lo;
    if (outer) in_ball = std::min(full, Up(outer->hi + Up(full - cell_lo, 1), 1));
    // (o < 0 ? 0 : o), not max(0, o): a NaN must reach the sum, which is then no bound.
    const double o = inner ? Up(full - inner->lo, 1) : full;
    outside = o < 0 ? 0.0 : o;
  }
  return {in_ball, outside};
}

}  // namespace diffeocert::verify::regions
