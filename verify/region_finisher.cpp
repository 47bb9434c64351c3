#include <diffeocert/verify/region_finisher_internal.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>

#include <diffeocert/verify/rounding.h>

namespace diffeocert::verify::regions {

void Finisher::FinishAll(const std::vector<Region>& regions) {
  const size_t n = regions.size();
  base_.resize(n);
  geo_.resize(n);
  for (size_t i = 0; i < n; ++i) Baseline(regions[i], &base_[i], &geo_[i]);
  for (size_t i = 0; i < n; ++i) Flip(regions[i], base_[i], geo_[i]);
}

void Finisher::Baseline(const Region& g, ProductBounds* base, CellGeometry* geo) {
  ++out_->regions;
  // Image of the cell: z = c + A (v - x0) at its vertices, within `spread` of the exact image.
  double dmax = 0;
  z_.clear();
  for (const auto& v : g.cell.vertices) {
    z_.push_back(g.c + g.A * (v - ctx_.x0));
    dmax = std::max(dmax, (z_.back() - ctx_.center).norm());
  }
  geo->spread = ImageSpread(ctx_, g, g.cell.inflation, g.R);
  geo->meets = !ProvablyMissesBall(ctx_, z_, geo->spread);
  geo->inside = Up(dmax * (1 + 4 * u) + geo->spread) < ctx_.radius;
  geo->max_dist = std::min(ctx_.radius, Up(dmax + geo->spread));
  const AreaShares areas = CellAreaShares(ctx_, g, *geo);
  out_->x_prime_area_upper = Up(out_->x_prime_area_upper + areas.in_ball, 1);
  out_->outside_area_upper = Up(out_->outside_area_upper + areas.outside, 1);
  M_.clear();
  eps_.clear();
  for (const auto& l : g.layers) {
    M_.push_back(&l.J);
    eps_.push_back(l.error);
  }
  *base = BoundProduct(M_, eps_);
  out_->max_jacobian_error = std::max(out_->max_jacobian_error, base->error);
  // Velocity of the baseline pattern: |G^{-1}(z* - z)| <= |G^{-1}(z* - c)| + |G^{-1}(c - z)|
  // <= r / sigma_min + max over the image's vertices of |G^{-1}(c - z_v)| (convex in z),
  // G^{-1} = adj(G) / det(G) in long double, plus the image's spread and the
  // distance of the exact inverse: |G_ex^{-1} - G^{-1}| <= E / (sigma_min_lo sigma_min).
  geo->velocity = VelocityBound(ctx_, *base, *geo, z_);
  out_->sigma_max_hull_upper = std::max(out_->sigma_max_hull_upper, base->sigma_max_upper);
  if (geo->meets) {
    out_->sigma_max_upper = std::max(out_->sigma_max_upper, base->sigma_max_upper);
    out_->sigma_min_lower = std::min(out_->sigma_min_lower, base->sigma_min_lower);
    out_->velocity_upper = std::max(out_->velocity_upper, geo->velocity);
  }
}

void Finisher::Flip(const Region& g, const ProductBounds& base, const CellGeometry& geo) {
  // z_: the cell's image (the velocity bounds of the flip sets use it).
  z_.clear();
  for (const auto& v : g.cell.vertices) z_.push_back(g.c + g.A * (v - ctx_.x0));
  const bool meets = geo.meets;
  const double max_dist = geo.max_dist;
  M_.clear();
  eps_.clear();
  for (const auto& l : g.layers) {
    M_.push_back(&l.J);
    eps_.push_back(l.error);
  }
  double smin_lo = base.sigma_min_lower, smax_up = base.sigma_max_upper;
  double velocity = geo.velocity;  // baseline; flips: fb.xp_velocity
  // Flips of ambiguous units, over sets whose units can be near zero together.
  std::vector<int>& live = live_;
  live.clear();
  for (size_t q = 0; q < g.ambiguous.size(); ++q)
    if (!g.ambiguous[q].pruned) live.push_back(static_cast<int>(q));
  out_->ambiguous += static_cast<int64_t>(live.size());
  double smax_hull = smax_up;
  if (!live.empty()) {
    const FlipBounds fb = flip_sets_.Bound(g, live, M_, eps_, base, geo, z_);
    velocity = std::max(velocity, fb.xp_velocity);
    smin_lo = std::min(smin_lo, fb.xp_sigma_min_lower);
    smax_up = std::max(smax_up, fb.xp_sigma_max_upper);
    smax_hull = std::max(smax_hull, fb.sigma_max_upper);
  }
  out_->sigma_max_hull_upper = std::max(out_->sigma_max_hull_upper, smax_hull);
  RegionRecord rec;
  rec.G = base.G;
  rec.c = g.c;
  rec.x0 = ctx_.x0;
  rec.sigma_min = base.sigma_min;
  rec.sigma_max = base.sigma_max;
  rec.max_distance = max_dist;
  rec.velocity_bound = velocity;
  rec.sigma_min_lower = smin_lo;
  rec.sigma_max_upper = smax_up;
  rec.meets_ball = meets;
  rec.jacobian_error = base.error;
  rec.sigma_min_upper = base.sigma_min_upper;
  rec.sigma_max_lower = base.sigma_max_lower;
  const int n = ctx_.options.candidates;
  auto keep = [&](std::vector<RegionRecord>* list, auto key) {
    if (static_cast<int>(list->size()) < n || key(rec) > key(list->back())) {
      if (rec.polygon.empty()) {
        rec.polygon = g.cell.vertices;
        for (int q : live) {
          const Ambiguous& a = g.ambiguous[q];
          AffineFunction2 f = a.form;  // oriented: baseline holds where f > tolerance
          if (!a.on) {
            f.value = -f.value;
            f.gradient = -f.gradient;
          }
          rec.undecided.push_back({f, a.tolerance});
        }
      }
      KeepBest(list, rec, n, key);
    }
  };
  keep(&out_->max_sigma_max_hull, [](const RegionRecord& r) { return r.sigma_max; });
  if (!meets) return;
  ++out_->regions_x_prime;
  out_->sigma_min_lower = std::min(out_->sigma_min_lower, smin_lo);
  out_->sigma_max_upper = std::max(out_->sigma_max_upper, smax_up);
  out_->velocity_upper = std::max(out_->velocity_upper, velocity);
  out_->kappa_upper = std::max(out_->kappa_upper, smin_lo > 0 ? Up(smax_up / smin_lo) : kInf);
  keep(&out_->min_sigma_min, [](const RegionRecord& r) { return -r.sigma_min; });
  keep(&out_->max_sigma_max, [](const RegionRecord& r) { return r.sigma_max; });
  keep(&out_->max_velocity, [](const RegionRecord& r) { return r.velocity_bound; });
  Rasterize(g, smin_lo);
}

void Finisher::Rasterize(const Region& g, double sigma_min_lower) {
  if (raster_.nx == 0) return;
  // Pixel centres (world) inside the cell polygon (model): approximate, for figures only.
  Eigen::Vector2d lo(kInf, kInf), hi(-kInf, -kInf);
  std::vector<Eigen::Vector2d> w;
  for (const auto& v : g.cell.vertices) {
    w.push_back(normalization_.ToWorld(Eigen::VectorXd(v)));
    lo = lo.cwiseMin(w.back());
    hi = hi.cwiseMax(w.back());
  }
  const Eigen::Vector2d step((raster_.hi.x() - raster_.lo.x()) / raster_.nx,
                             (raster_.hi.y() - raster_.lo.y()) / raster_.ny);
  const int i0 = std::max(0, static_cast<int>(std::floor((lo.x() - raster_.lo.x()) / step.x() - 0.5)));
  const int i1 = std::min(raster_.nx - 1, static_cast<int>(std::ceil((hi.x() - raster_.lo.x()) / step.x() - 0.5)));
  const int j0 = std::max(0, static_cast<int>(std::floor((lo.y() - raster_.lo.y()) / step.y() - 0.5)));
  const int j1 = std::min(raster_.ny - 1, static_cast<int>(std::ceil((hi.y() - raster_.lo.y()) / step.y() - 0.5)));
  const size_t n = w.size();
  for (int jj = j0; jj <= j1; ++jj)
    for (int ii = i0; ii <= i1; ++ii) {
      const Eigen::Vector2d p(raster_.lo.x() + (ii + 0.5) * step.x(), raster_.lo.y() + (jj + 0.5) * step.y());
      bool inside = n >= 3;
      for (size_t q = 0; q < n && inside; ++q) {
        const Eigen::Vector2d a = w[q], b = w[(q + 1) % n];
        inside = (b - a).x() * (p - a).y() - (b - a).y() * (p - a).x() >= 0;
      }
      if (inside) out_->raster.push_back({jj * raster_.nx + ii, sigma_min_lower});
    }
}

}  // namespace diffeocert::verify::regions
