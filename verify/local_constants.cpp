#include <diffeocert/verify/local_constants.h>

#include <Eigen/Dense>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <queue>
#include <stdexcept>
#include <string>

#include <diffeocert/geometry/predicates.h>
#include <diffeocert/src/error.h>
#include <diffeocert/verify/constants_engine.h>
#include <diffeocert/verify/ipopt_c.h>
#include <diffeocert/verify/rounding.h>

namespace diffeocert::verify {

namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// ---------------------------------------------------------------- worst velocity pair (Ipopt)

// max |Ginv(z) (s - z)|^2 over z, s with |z - c|^2 <= r^2, |s - c|^2 <= r^2, for
// maps whose G varies (the shear map; a relu region's pair is found from its
// extreme points, WorstPairOfLinearRegion). Ginv(z) and its derivative in z1
// come from a callback.
// (Ipopt's C interface, opened on first use: verify/ipopt_c.h.)
class VelocityPairProblem {
 public:
  using InverseJacobian =
      std::function<void(const Eigen::Vector2d& z, Eigen::Matrix2d* Ginv, Eigen::Matrix2d* dGinv_dz1)>;
  VelocityPairProblem(InverseJacobian ginv, Eigen::Vector2d center, double radius, Eigen::Vector4d start)
      : ginv_(std::move(ginv)), c_(center), r_(radius), start_(start), best_(start) {}
  const Eigen::Vector4d& best() const { return best_; }

  // Runs Ipopt from the start; best() is its final point (the start if Ipopt
  // could not run).
  void Solve(const IpoptC& ipopt) {
    Number x_l[4] = {-1e19, -1e19, -1e19, -1e19}, x_u[4] = {1e19, 1e19, 1e19, 1e19};
    Number g_l[2] = {-1e19, -1e19}, g_u[2] = {r_ * r_, r_ * r_};
    IpoptProblem p = ipopt.create(4, x_l, x_u, 2, g_l, g_u, 4, 0, 0, &Value, &Constraints, &Gradient,
                                  &ConstraintJacobian, &NoHessian);
    if (!p) return;
    ipopt.SetQuietDefaults(p, 1e-12, 200);
    Number x[4] = {start_(0), start_(1), start_(2), start_(3)}, obj = 0;
    ipopt.solve(p, x, nullptr, &obj, nullptr, nullptr, nullptr, this);
    ipopt.free(p);
    for (int i = 0; i < 4; ++i) best_(i) = x[i];
  }

 private:
  static VelocityPairProblem& Self(UserDataPtr data) { return *static_cast<VelocityPairProblem*>(data); }
  static Bool Value(Index, Number* x, Bool, Number* obj, UserDataPtr data) {
    const VelocityPairProblem& self = Self(data);
    Eigen::Matrix2d Gi, dG;
    const Eigen::Vector2d z(x[0], x[1]), s(x[2], x[3]);
    self.ginv_(z, &Gi, &dG);
    *obj = -(Gi * (s - z)).squaredNorm();
    return TRUE;
  }
  static Bool Gradient(Index, Number* x, Bool, Number* grad, UserDataPtr data) {
    const VelocityPairProblem& self = Self(data);
    Eigen::Matrix2d Gi, dG;
    const Eigen::Vector2d z(x[0], x[1]), s(x[2], x[3]);
    self.ginv_(z, &Gi, &dG);
    const Eigen::Vector2d v = Gi * (s - z);
    const Eigen::Vector2d gs = 2 * Gi.transpose() * v;  // d|v|^2 / ds
    grad[0] = -(-gs(0) + 2 * v.dot(dG * (s - z)));
    grad[1] = gs(1);
    grad[2] = -gs(0);
    grad[3] = -gs(1);
    return TRUE;
  }
  static Bool Constraints(Index, Number* x, Bool, Index, Number* g, UserDataPtr data) {
    const VelocityPairProblem& self = Self(data);
    const Eigen::Vector2d z(x[0], x[1]), s(x[2], x[3]);
    g[0] = (z - self.c_).squaredNorm();
    g[1] = (s - self.c_).squaredNorm();
    return TRUE;
  }
  static Bool ConstraintJacobian(Index, Number* x, Bool, Index, Index, Index* iRow, Index* jCol, Number* values,
                                 UserDataPtr data) {
    const VelocityPairProblem& self = Self(data);
    if (!values) {
      int k = 0;
      iRow[k] = 0, jCol[k++] = 0;
      iRow[k] = 0, jCol[k++] = 1;
      iRow[k] = 1, jCol[k++] = 2;
      iRow[k] = 1, jCol[k++] = 3;
      return TRUE;
    }
    int k = 0;
    values[k++] = 2 * (x[0] - self.c_.x());
    values[k++] = 2 * (x[1] - self.c_.y());
    values[k++] = 2 * (x[2] - self.c_.x());
    values[k++] = 2 * (x[3] - self.c_.y());
    return TRUE;
  }
  static Bool NoHessian(Index, Number*, Bool, Number, Index, Number*, Bool, Index, Index*, Index*, Number*,
                        UserDataPtr) {
    return FALSE;  // limited-memory quasi-Newton
  }

  InverseJacobian ginv_;
  Eigen::Vector2d c_;
  double r_;
  Eigen::Vector4d start_, best_;
};

// A start for the pair (z, z*): the maximum of |Ginv(z) (z* - z)| is attained
// at an extreme point z of (image polygon ∩ ball) and z* on the circle (the
// objective is convex in each), so try the image's vertices (pulled into the
// ball) and circle points inside the image, each against z* on the circle
// (dense angles, then a golden-section refinement).
struct PairStart {
  double value = 0;
  Eigen::Vector4d zs = Eigen::Vector4d::Zero();
};

// A maximiser of f on [a, b] by 40 golden-section steps (f unimodal there):
// the midpoint of the last bracket.
template <typename F>
double GoldenSectionArgmax(const F& f, double a, double b) {
  const double g = 0.5 * (std::sqrt(5.0) - 1);
  for (int it = 0; it < 40; ++it) {
    const double x1 = b - g * (b - a), x2 = a + g * (b - a);
    if (f(x1) > f(x2))
      b = x2;
    else
      a = x1;
  }
  return 0.5 * (a + b);
}

// max over s on the circle c + r (cos t, sin t) of |A (s - z)|: dense angles,
// then a golden-section refinement of the best bracket. `angle`: the maximiser.
double MaxOverCircle(const Eigen::Matrix2d& A, const Eigen::Vector2d& z, const Eigen::Vector2d& center, double r,
                     double* angle) {
  const Eigen::Vector2d w = A * (center - z);
  const Eigen::Matrix2d Ar = r * A;
  auto f = [&](double t) { return (w + Ar * Eigen::Vector2d(std::cos(t), std::sin(t))).norm(); };
  double bt = 0, bv = -1;
  for (int k = 0; k < 128; ++k)
    if (const double v = f(k * M_PI / 64); v > bv) {
      bv = v;
      bt = k * M_PI / 64;
    }
  *angle = GoldenSectionArgmax(f, bt - M_PI / 64, bt + M_PI / 64);
  const double v = f(*angle);
  if (v >= bv) return v;
  *angle = bt;  // the grid's node was better: return its angle with its value
  return bv;
}

PairStart BestStart(const std::function<void(const Eigen::Vector2d&, Eigen::Matrix2d*, Eigen::Matrix2d*)>& ginv,
                    const Eigen::Vector2d& center, double r, const std::vector<Eigen::Vector2d>& image) {
  auto inside_image = [&](const Eigen::Vector2d& p) {
    const size_t n = image.size();
    if (n < 3) return true;
    double sign = 0;
    for (size_t i = 0; i < n; ++i) {
      const Eigen::Vector2d a = image[i], b = image[(i + 1) % n];
      const double c = (b - a).x() * (p - a).y() - (b - a).y() * (p - a).x();
      if (sign == 0)
        sign = c > 0 ? 1 : c < 0 ? -1 : 0;
      else if (c * sign < 0)
        return false;
    }
    return true;
  };
  std::vector<Eigen::Vector2d> zs;
  for (const auto& v : image) {
    const double d = (v - center).norm();
    zs.push_back(d > r ? Eigen::Vector2d(center + (v - center) * (r / d)) : v);
  }
  for (int k = 0; k < 64; ++k) {
    const Eigen::Vector2d p = center + r * Eigen::Vector2d(std::cos(k * M_PI / 32), std::sin(k * M_PI / 32));
    if (inside_image(p)) zs.push_back(p);
  }
  if (zs.empty()) zs.push_back(center);
  PairStart best;
  Eigen::Matrix2d Gi, dG;
  for (const auto& z : zs) {
    ginv(z, &Gi, &dG);
    double t = 0;
    if (const double v = MaxOverCircle(Gi, z, center, r, &t); v > best.value) {
      best.value = v;
      best.zs << z, center + r * Eigen::Vector2d(std::cos(t), std::sin(t));
    }
  }
  return best;
}

// Angles t in [0, 2 pi) with c + r (cos t, sin t) in every half-plane n . z <= b,
// as disjoint intervals. Each half-plane keeps one arc of the circle (all of it,
// or none), so the set is an intersection of arcs.
std::vector<std::pair<double, double>> ArcsInside(const std::vector<std::pair<Eigen::Vector2d, double>>& halfplanes,
                                                  const Eigen::Vector2d& center, double r) {
  constexpr double kTwoPi = 2 * M_PI;
  std::vector<std::pair<double, double>> arcs = {{0, kTwoPi}};
  for (const auto& [n, b] : halfplanes) {
    const double nn = n.norm();
    if (!(nn > 0)) continue;
    // n . (c + r u(t)) <= b  <=>  cos(t - alpha) <= k.
    const double k = (b - n.dot(center)) / (r * nn);
    if (k >= 1) continue;
    if (!(k > -1)) return {};
    const double alpha = std::atan2(n.y(), n.x()), beta = std::acos(k);
    double lo = std::fmod(alpha + beta, kTwoPi);
    if (lo < 0) lo += kTwoPi;
    const double hi = lo + kTwoPi - 2 * beta;  // the kept arc [lo, hi], hi may pass 2 pi
    std::vector<std::pair<double, double>> keep = {{lo, std::min(hi, kTwoPi)}};
    if (hi > kTwoPi) keep.push_back({0, hi - kTwoPi});
    std::vector<std::pair<double, double>> next;
    for (const auto& [a0, a1] : arcs)
      for (const auto& [k0, k1] : keep)
        if (std::max(a0, k0) < std::min(a1, k1)) next.push_back({std::max(a0, k0), std::min(a1, k1)});
    arcs = std::move(next);
    if (arcs.empty()) break;
  }
  return arcs;
}

}  // namespace

// Why extreme points suffice: local_constants.h.
LinearRegionPair WorstPairOfLinearRegion(const Eigen::Matrix2d& A, const Eigen::Vector2d& center, double r,
                                         const std::vector<Eigen::Vector2d>& image) {
  DC_THROW_UNLESS(r > 0 && std::isfinite(r) && A.allFinite());
  // Half-planes of the image polygon (counter-clockwise): n . z <= n . a, n the outward normal.
  std::vector<std::pair<Eigen::Vector2d, double>> halfplanes;
  for (size_t i = 0; image.size() >= 3 && i < image.size(); ++i) {
    const Eigen::Vector2d p = image[i], q = image[(i + 1) % image.size()];
    const Eigen::Vector2d n(q.y() - p.y(), p.x() - q.x());
    if (n.norm() > 0) halfplanes.push_back({n, n.dot(p)});
  }
  LinearRegionPair best;
  auto consider = [&](const Eigen::Vector2d& z) {
    double t = 0;
    const double v = MaxOverCircle(A, z, center, r, &t);
    if (v > best.value) {
      best.z = z;
      best.s = center + r * Eigen::Vector2d(std::cos(t), std::sin(t));
      best.value = (A * (best.s - best.z)).norm();
    }
    return v;
  };
  for (const auto& v : image)
    if ((v - center).norm() <= r) consider(v);
  const std::vector<std::pair<double, double>> arcs =
      image.size() >= 3 ? ArcsInside(halfplanes, center, r) : std::vector<std::pair<double, double>>{{0, 2 * M_PI}};
  auto on_circle = [&](double t) { return Eigen::Vector2d(center + r * Eigen::Vector2d(std::cos(t), std::sin(t))); };
  for (const auto& [a, b] : arcs) {
    constexpr int kNodes = 24;
    double bt = a, bv = -1;
    for (int k = 0; k <= kNodes; ++k) {
      const double t = k == kNodes ? b : a + (b - a) * k / kNodes;
      if (const double v = consider(on_circle(t)); v > bv) {
        bv = v;
        bt = t;
      }
    }
    const double h = (b - a) / kNodes;
    consider(on_circle(GoldenSectionArgmax([&](double t) { return consider(on_circle(t)); }, std::max(a, bt - h),
                                           std::min(b, bt + h))));
  }
  if (best.value <= 0) consider(center);
  return best;
}

bool LocalConstantsOptions::IsValid(std::string* error) const {
  if (!(lambda > 0 && std::isfinite(lambda))) return Invalid(error, "LocalConstantsOptions::lambda must be > 0");
  if (!(tolerance > 0 && tolerance < 1)) return Invalid(error, "LocalConstantsOptions::tolerance must be in (0, 1)");
  if (!(max_boxes >= 1)) return Invalid(error, "LocalConstantsOptions::max_boxes must be >= 1");
  if (!regions.IsValid(error)) return false;
  return true;
}

std::vector<RegionTile> ConstantsEngine::EnumerateTiles(const ConstantsProblem& problem, const LocalConstantsOptions&,
                                                        const EdgeShard&, int*) const {
  ThrowInternal(std::string("the local constants' ") + LocalConstantsMethodName(method()) +
                " do not split by tile (map kind '" + problem.enclosure.map().kind() + "')");
}

std::unique_ptr<ConstantsEngine> FindConstantsEngine(const MapEnclosure& enclosure, std::string* why_not) {
  for (const ConstantsMethodEntry& entry : ConstantsMethods()) {
    std::unique_ptr<ConstantsEngine> engine = entry.make(enclosure);
    if (engine->Supports(enclosure).supported) return engine;
  }
  if (why_not) *why_not = "no local-constant engine for map kind '" + enclosure.map().kind() + "'";
  return nullptr;
}

std::vector<RegionTile> EnumerateLocalConstantTiles(const MapEnclosure& enclosure, const geometry::SafeSet& safe_set,
                                                    const Normalization& normalization, const Eigen::Vector2d& center,
                                                    double radius, const LocalConstantsOptions& options,
                                                    const EdgeShard& shard, int* tiles_total) {
  ThrowUnlessValid(options);
  DC_THROW_UNLESS(radius > 0 && std::isfinite(radius));
  std::string why_not;
  const std::unique_ptr<ConstantsEngine> engine = FindConstantsEngine(enclosure, &why_not);
  if (!engine) ThrowUsageError(why_not);
  return engine->EnumerateTiles({enclosure, safe_set, normalization, center, radius}, options, shard, tiles_total);
}

bool LocalConstantsSplitByTile(const MapEnclosure& enclosure) {
  const std::unique_ptr<ConstantsEngine> engine = FindConstantsEngine(enclosure);
  return engine && engine->attributes().splits_by_tile;
}

std::optional<ProvedCoverage> ProveBallPreimageArea(const MapEnclosure& enclosure, const geometry::SafeSet& safe_set,
                                                    const Normalization& normalization, const Eigen::Vector2d& center,
                                                    double radius, const LocalConstantsOptions& options) {
  ThrowUnlessValid(options);
  DC_THROW_UNLESS(radius > 0 && std::isfinite(radius));
  const std::unique_ptr<ConstantsEngine> engine = FindConstantsEngine(enclosure);
  if (!engine) return std::nullopt;
  return engine->ProveBallPreimageArea({enclosure, safe_set, normalization, center, radius}, options);
}

LocalConstantsResult CertifyLocalConstants(const MapEnclosure& enclosure, const geometry::SafeSet& safe_set,
                                           const Normalization& normalization, const Eigen::Vector2d& center,
                                           double radius, const LocalConstantsOptions& options) {
  ThrowUnlessValid(options);
  DC_THROW_UNLESS(radius > 0 && std::isfinite(radius));
  const auto start = std::chrono::steady_clock::now();
  const DiffeoMap& map = enclosure.map();
  const double lambda = options.lambda;
  // The map-specific part from its engine (verify/constants_engine.h).
  std::string why_not;
  const std::unique_ptr<ConstantsEngine> engine = FindConstantsEngine(enclosure, &why_not);
  if (!engine) ThrowUsageError(why_not);
  ConstantsEngineResult run = engine->Run({enclosure, safe_set, normalization, center, radius}, options);
  LocalConstantsResult out = std::move(run.constants);
  const std::vector<VelocityPairCandidate>& pair_candidates = run.pair_candidates;
  out.lambda = lambda;
  out.structural = map.structural_bounds();
  const double min_scale = normalization.scale.cwiseAbs().minCoeff();
  const double max_scale = normalization.scale.cwiseAbs().maxCoeff();
  // Model-space velocity -> world: f_world = f_model / scale per axis.
  auto to_world = [&](const Eigen::Vector2d& f) { return (f.array() / normalization.scale.array()).matrix().norm(); };

  // Velocity: the paper's bound, the finite-time bounds, the worst pair.
  if (out.structural && out.structural->mu > 0)
    out.velocity.paper_bound = RoundUp(2 * lambda * radius / out.structural->mu, 4);
  out.velocity.upper_bound_world = RoundUp(out.velocity.upper_bound / min_scale, 2);
  out.velocity.paper_bound_world = RoundUp(out.velocity.paper_bound / min_scale, 2);
  if (out.sigma_max.upper_bound > 0 && std::isfinite(out.sigma_max.upper_bound))
    out.velocity.finite_time_lower = RoundDown(lambda / out.sigma_max.upper_bound, 2);
  out.velocity.finite_time_upper =
      out.sigma_min.lower_bound > 0 ? RoundUp(lambda / out.sigma_min.lower_bound, 2) : kInf;
  out.velocity.finite_time_lower_world = RoundDown(out.velocity.finite_time_lower / max_scale, 2);
  out.velocity.finite_time_upper_world = RoundUp(out.velocity.finite_time_upper / min_scale, 2);
  if (options.velocity_pair_search && !pair_candidates.empty()) {
    // Every candidate's best pair first (closed-form structure on a linear
    // region; a start grid elsewhere), then the best three are checked in X'.
    // Ipopt polishes only where G varies over the candidate (the shear map):
    // on a linear region the extreme-point search is already the maximum, and
    // Ipopt's ~25 ms a solve (MUMPS set-up, its mu oracle) bought nothing there.
    auto LinearRegionStart = [](const Eigen::Matrix2d& G, const Eigen::Vector2d& c, double r,
                                std::vector<Eigen::Vector2d> image) {
      if (G.determinant() < 0) std::reverse(image.begin(), image.end());  // a reflecting G reverses the orientation
      const LinearRegionPair p = WorstPairOfLinearRegion(G.inverse(), c, r, image);
      PairStart start;
      start.value = p.value;
      start.zs << p.z, p.s;
      return start;
    };
    std::vector<std::pair<PairStart, size_t>> starts;
    for (size_t i = 0; i < pair_candidates.size(); ++i) {
      const VelocityPairCandidate& pc = pair_candidates[i];
      starts.push_back({pc.constant_jacobian ? LinearRegionStart(pc.G, center, radius, pc.image)
                                             : BestStart(pc.ginv, center, radius, pc.image),
                        i});
    }
    // std::sort with the index as tie-break (the order std::stable_sort
    // gives): stable_sort's temporary buffer ignores the 32-byte alignment
    // of Eigen::Vector4d (misaligned AVX stores crash).
    std::sort(starts.begin(), starts.end(), [](const auto& a, const auto& b) {
      return a.first.value != b.first.value ? a.first.value > b.first.value : a.second < b.second;
    });
    if (starts.size() > 3) starts.resize(3);
    for (const auto& [start, candidate] : starts) {
      const VelocityPairCandidate& pc = pair_candidates[candidate];
      {
        Eigen::Vector4d s = start.zs;
        bool by_ipopt = false;
        if (!pc.constant_jacobian) {
          VelocityPairProblem problem(pc.ginv, center, radius, s);
          problem.Solve(IpoptC::Get());
          // Keep Ipopt's point only if it improves (and stays feasible).
          const Eigen::Vector4d p = problem.best();
          Eigen::Matrix2d Gi, dG;
          pc.ginv(p.head<2>(), &Gi, &dG);
          if (p.allFinite() && (p.head<2>() - center).norm() <= radius * (1 + 1e-12) &&
              (p.tail<2>() - center).norm() <= radius * (1 + 1e-12) &&
              (Gi * (p.tail<2>() - p.head<2>())).norm() > start.value) {
            s = p;
            by_ipopt = true;
          }
        }
        if (pc.image.size() >= 3) {
          // Into the region's interior: on its boundary G(x) may be a neighbour's.
          Eigen::Vector2d zc = Eigen::Vector2d::Zero();
          for (const auto& v : pc.image) zc += v;
          zc /= static_cast<double>(pc.image.size());
          s.head<2>() += 1e-6 * (zc - s.head<2>());
        }
        // Strictly inside the open ball (by more than the rounding bounds), then
        // back to x-space; both ends must be proved in X' for the pair to count.
        Eigen::Vector2d x, xg;
        bool in = false;
        for (double shrink : {1e-9, 1e-7, 1e-5}) {
          Eigen::Vector2d z = s.head<2>(), zs = s.tail<2>();
          for (Eigen::Vector2d* p : {&z, &zs}) {
            const double d = (*p - center).norm();
            if (d > radius * (1 - shrink)) *p = center + (*p - center) * (radius * (1 - shrink) / d);
          }
          PointBatch zz(2, 2);
          zz << z, zs;
          const PointBatch xx = map.Inverse(zz);
          x = xx.col(0);
          xg = xx.col(1);
          const PointBound bx = enclosure.EnclosePoint(x, 0), bg = enclosure.EnclosePoint(xg, 0);
          in = (bx.value - center).norm() + bx.error < radius && (bg.value - center).norm() + bg.error < radius;
          if (in) break;
        }
        if (!in) continue;
        PointBatch y;
        Eigen::MatrixXd J;
        map.EvaluateWithJacobian(PointBatch(x), &y, &J);
        const Eigen::Map<const Eigen::Matrix2d> G(J.col(0).data());
        const Eigen::Vector2d f =
            lambda * G.partialPivLu().solve(Eigen::Vector2d(map.Evaluate(Eigen::VectorXd(xg))) - y.col(0));
        if (f.norm() > out.velocity.attained) {
          out.velocity.attained = f.norm();
          out.velocity.attained_world = to_world(f);
          out.velocity.x_world = normalization.ToWorld(Eigen::VectorXd(x));
          out.velocity.goal_world = normalization.ToWorld(Eigen::VectorXd(xg));
          out.velocity.attained_found = true;
          out.velocity.found_by = pc.constant_jacobian ? "extreme-points" : by_ipopt ? "ipopt" : "sampling";
        }
      }
    }
  }

  // Stability: kappa = M_hull / m.
  if (out.sigma_min.lower_bound > 0)
    out.kappa_upper = RoundUp(out.sigma_max_hull.upper_bound / out.sigma_min.lower_bound, 2);
  else
    out.kappa_upper = kInf;
  if (std::isfinite(out.sigma_min.upper_bound) && out.sigma_min.upper_bound > 0)
    out.kappa_lower = RoundDown(out.sigma_max_hull.lower_bound / out.sigma_min.upper_bound, 2);
  if (out.structural && out.structural->mu > 0) out.kappa_structural = out.structural->nu / out.structural->mu;
  // Barrier: dh/dt + 2 lambda h = 2 lambda (r^2 - <z - c, z* - c>) + 2 <z - c, lambda (z* - z) - G f>
  // >= -2 r * residual * lambda * 2 r, i.e. margin (in units of lambda r^2) >= -4 residual.
  out.min_barrier_margin = -RoundUp(4 * out.max_pushforward_residual, 2);
  out.seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  return out;
}

}  // namespace diffeocert::verify
