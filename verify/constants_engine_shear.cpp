// The local constants of the shear map (the paper's Example 1) by
// branch-and-bound over x1: G = [[1, 0], [phi'(x1), 1]] has det 1 and
// closed-form singular values, so |phi'| bounds them all.
#include <diffeocert/verify/constants_engine.h>

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <queue>
#include <utility>
#include <vector>

#include <diffeocert/geometry/predicates.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/shear_map.h>
#include <diffeocert/verify/rounding.h>

namespace diffeocert::verify {

namespace {

constexpr double u = kUnitRoundoff;
constexpr double kInf = std::numeric_limits<double>::infinity();

// ---------------------------------------------------------------- shear map

// max of |phi'(x1)| over [lo, hi] by branch-and-bound: a proved upper bound and the attained argmax.
struct ShearMax {
  double upper = 0, attained = 0, argmax = 0;
  int64_t boxes = 0;
};

ShearMax MaxAbsPhiPrime(double lo, double hi, double tolerance, int64_t max_boxes) {
  struct Box {
    double upper, lo, hi;
    bool operator<(const Box& o) const { return upper < o.upper; }  // max-heap
  };
  ShearMax out;
  std::priority_queue<Box> queue;
  auto push = [&](double a, double b) {
    const auto [plo, phi] = ShearMapEnclosure::PhiPrimeRange(a, b);
    ++out.boxes;
    for (double x : {a, b, 0.5 * (a + b)}) {
      const double v = std::abs(ShearMap::PhiPrime(x));
      if (v > out.attained) {
        out.attained = v;
        out.argmax = x;
      }
    }
    queue.push({std::max(std::abs(plo), std::abs(phi)), a, b});
  };
  const int n0 = 64;
  for (int i = 0; i < n0; ++i) push(lo + (hi - lo) * i / n0, i + 1 == n0 ? hi : lo + (hi - lo) * (i + 1) / n0);
  while (!queue.empty()) {
    const Box top = queue.top();
    if (top.upper <= out.attained * (1 + tolerance) || out.boxes >= max_boxes) break;
    queue.pop();
    const double mid = 0.5 * (top.lo + top.hi);
    if (!(mid > top.lo && mid < top.hi)) {
      out.upper = std::max(out.upper, top.upper);
      continue;
    }
    push(top.lo, mid);
    push(mid, top.hi);
  }
  out.upper = std::max(out.upper, queue.empty() ? out.attained : queue.top().upper);
  return out;
}

// sigma_max of [[1, 0], [a, 1]] = (|a| + sqrt(a^2 + 4)) / 2; sigma_min = 1 / sigma_max (det 1).
double ShearSigmaMax(double a) { return 0.5 * (std::abs(a) + std::sqrt(a * a + 4)); }

class ShearConstantsEngine final : public ConstantsEngine {
 public:
  LocalConstantsMethod method() const override { return LocalConstantsMethod::kBranchAndBound; }
  ConstantsEngineAttributes attributes() const override { return {false}; }
  EngineSupport Supports(const MapEnclosure& enclosure) const override {
    if (shear_ != nullptr && shear_ == &enclosure) return EngineSupport::Yes();
    return EngineSupport::No(
        "the local constants' branch-and-bound needs the shear map (its Jacobian in closed "
        "form); map kind '" +
        enclosure.map().kind() + "' is not it");
  }
  explicit ShearConstantsEngine(const ShearMapEnclosure* shear) : shear_(shear) {}

  ConstantsEngineResult Run(const ConstantsProblem& p, const LocalConstantsOptions& options) const override {
    Check(p);
    const Normalization& normalization = p.normalization;
    const Eigen::Vector2d& center = p.center;
    const double radius = p.radius;
    const double lambda = options.lambda;
    const std::vector<Eigen::Vector2d> hull = geometry::ConvexHull(p.safe_set);
    ConstantsEngineResult result;
    LocalConstantsResult& out = result.constants;
    out.method = LocalConstantsMethod::kBranchAndBound;
    // G depends on x1 only. On X', x1 (= z1) ranges over (c1 - r, c1 + r); on the hull over its x1 extent.
    double hlo = kInf, hhi = -kInf;
    for (const auto& v : hull) {
      const Eigen::Vector2d m = normalization.ToModel(Eigen::VectorXd(v));
      hlo = std::min(hlo, m.x());
      hhi = std::max(hhi, m.x());
    }
    const double rho = NormalizationError(normalization, hull[0]) + 4 * u * (std::abs(hlo) + std::abs(hhi));
    const ShearMax xp = MaxAbsPhiPrime(center.x() - RoundUp(radius, 2), center.x() + RoundUp(radius, 2),
                                       options.tolerance, options.max_boxes);
    const ShearMax hu = MaxAbsPhiPrime(hlo - rho, hhi + rho, options.tolerance, options.max_boxes);
    out.regions = xp.boxes + hu.boxes;
    out.proved = true;
    out.coverage = CoverageOfAreaPreservingMap(radius, normalization.scale.head<2>(), ProvedSafeSetArea(p.safe_set));
    auto up = [](double a) { return RoundUp(ShearSigmaMax(a), 6); };
    auto down = [](double a) { return RoundDown(ShearSigmaMax(a), 6); };
    out.sigma_max.proved = out.sigma_min.proved = out.sigma_max_hull.proved = true;
    out.sigma_max.upper_bound = up(xp.upper);
    out.sigma_max.lower_bound = down(xp.attained);
    out.sigma_min.lower_bound = RoundDown(1 / out.sigma_max.upper_bound, 2);
    out.sigma_min.upper_bound = RoundUp(1 / out.sigma_max.lower_bound, 2);
    out.sigma_max_hull.upper_bound = up(hu.upper);
    out.sigma_max_hull.lower_bound = down(hu.attained);
    auto witness = [&](double x1, bool in_x_prime, bool of_min, ConstantWitness* w) {
      // x2 = c2 - phi(x1) puts g(x) = (x1, c2): in X' when |x1 - c1| < r.
      double a = x1;
      if (in_x_prime) a = std::clamp(a, center.x() - radius * (1 - 1e-12), center.x() + radius * (1 - 1e-12));
      w->x_model = Eigen::Vector2d(a, center.y() - ShearMap::Phi(a));
      w->x_world = normalization.ToWorld(Eigen::VectorXd(w->x_model));
      const double s = ShearSigmaMax(ShearMap::PhiPrime(a));
      w->value = of_min ? 1 / s : s;
      w->found = true;
    };
    witness(xp.argmax, true, false, &out.sigma_max.witness);
    witness(xp.argmax, true, true, &out.sigma_min.witness);
    witness(hu.argmax, false, false, &out.sigma_max_hull.witness);
    // |f| <= lambda |G^{-1}| |z* - z| <= lambda sigma_max 2 r (1 / sigma_min = sigma_max for det 1).
    out.velocity.upper_bound = RoundUp(lambda * 2 * radius * out.sigma_max.upper_bound, 4);
    const double kappa = out.sigma_max.upper_bound * out.sigma_max.upper_bound;  // per point: sigma_max / sigma_min
    out.max_pushforward_residual = RoundUp(8 * u * kappa, 2);
    VelocityPairCandidate pc;
    pc.ginv = [](const Eigen::Vector2d& z, Eigen::Matrix2d* Gi, Eigen::Matrix2d* dG) {
      // G = [[1, 0], [a, 1]], G^{-1} = [[1, 0], [-a, 1]], a = phi'(z1) (z1 = x1).
      const double a = ShearMap::PhiPrime(z.x());
      // phi'' = h'' x + 2 h', h' = 2 cos x - 5 sin 5x - 3, h'' = -2 sin x - 25 cos 5x.
      const double x = z.x();
      const double h1 = 2 * std::cos(x) - 5 * std::sin(5 * x) - 3, h2 = -2 * std::sin(x) - 25 * std::cos(5 * x);
      *Gi << 1, 0, -a, 1;
      *dG << 0, 0, -(h2 * x + 2 * h1), 0;
    };
    pc.G << 1, 0, ShearMap::PhiPrime(xp.argmax), 1;
    pc.image = {Eigen::Vector2d(std::clamp(xp.argmax, center.x() - radius, center.x() + radius), center.y())};
    result.pair_candidates.push_back(std::move(pc));
    return result;
  }

  // det G = 1: area(X') = pi r^2 (model units).
  std::optional<ProvedCoverage> ProveBallPreimageArea(const ConstantsProblem& p,
                                                      const LocalConstantsOptions&) const override {
    Check(p);
    return CoverageOfAreaPreservingMap(p.radius, p.normalization.scale.head<2>(), ProvedSafeSetArea(p.safe_set));
  }

 private:
  void Check(const ConstantsProblem& p) const {
    if (const EngineSupport s = Supports(p.enclosure); !s.supported) ThrowInternal(s.reason);
  }
  const ShearMapEnclosure* shear_;
};

}  // namespace

std::unique_ptr<ConstantsEngine> MakeShearConstantsEngine(const MapEnclosure& enclosure) {
  // The registry's factory is the one place that asks which map an enclosure holds.
  return std::make_unique<ShearConstantsEngine>(dynamic_cast<const ShearMapEnclosure*>(&enclosure));
}

}  // namespace diffeocert::verify
