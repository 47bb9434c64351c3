// The local constants of relu BiLipNets by exact linear-region enumeration
// (verify/region_enumeration.h): the sigma brackets with proved witness
// points, the velocity bound per region, the coverage from the cells.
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

// ---------------------------------------------------------------- witnesses

// A world point inside the domain polygon (exact predicates), strictly.
bool StrictlyInside(const std::vector<Eigen::Vector2d>& hull_world, const Eigen::Vector2d& p) {
  const size_t n = hull_world.size();
  if (n < 3) return false;
  for (size_t i = 0; i < n; ++i)
    if (geometry::Orientation(hull_world[i], hull_world[(i + 1) % n], p) <= 0) return false;
  return true;
}

struct WitnessContext {
  const MapEnclosure& enclosure;
  const Normalization& normalization;
  Eigen::Vector2d center;
  double radius;
  std::vector<Eigen::Vector2d> hull_world;
};

// The baseline pattern of `rec` holds on a disk of radius `rho` around x.
bool BaselineHolds(const RegionRecord& rec, const Eigen::Vector2d& x, double rho) {
  for (const auto& [f, tol] : rec.undecided) {
    const Evaluated e = Evaluate(f, x);
    if (!(e.value - e.error - f.gradient.norm() * rho * (1 + 1e-15) > tol)) return false;
  }
  return true;
}

// Candidate points of a record's cell: its centroid, and (for X') points of
// the cell whose images lie between the image point nearest the centre and
// the centroid's image (inside the image polygon by convexity, inside the ball
// near the nearest point).
std::vector<Eigen::Vector2d> CandidatePoints(const RegionRecord& rec, const Eigen::Vector2d& center) {
  Eigen::Vector2d centroid = Eigen::Vector2d::Zero();
  for (const auto& v : rec.polygon) centroid += v;
  centroid /= static_cast<double>(rec.polygon.size());
  std::vector<Eigen::Vector2d> out{centroid};
  if (!(std::abs(rec.G.determinant()) > 0)) return out;
  const Eigen::PartialPivLU<Eigen::Matrix2d> lu(rec.G);
  std::vector<Eigen::Vector2d> Z;
  for (const auto& v : rec.polygon) Z.push_back(rec.c + rec.G * (v - rec.x0));
  const Eigen::Vector2d zc = rec.c + rec.G * (centroid - rec.x0);
  // Nearest point of conv(Z) to the centre: the centre itself when inside.
  Eigen::Vector2d q = center;
  const size_t n = Z.size();
  bool inside = n >= 3;
  const double orient = rec.G.determinant() > 0 ? 1.0 : -1.0;  // image orientation
  for (size_t i = 0; i < n && inside; ++i) {
    const Eigen::Vector2d a = Z[i], b = Z[(i + 1) % n];
    inside = orient * ((b - a).x() * (center - a).y() - (b - a).y() * (center - a).x()) >= 0;
  }
  if (!inside) {
    double best = kInf;
    for (size_t i = 0; i < n; ++i) {
      const Eigen::Vector2d a = Z[i], b = Z[(i + 1) % n], d = b - a;
      const double t = d.squaredNorm() > 0 ? std::clamp((center - a).dot(d) / d.squaredNorm(), 0.0, 1.0) : 0.0;
      const Eigen::Vector2d p = a + t * d;
      if ((p - center).norm() < best) {
        best = (p - center).norm();
        q = p;
      }
    }
  }
  for (double t : {0.5, 0.25, 0.1, 1e-2, 1e-3, 1e-4, 1e-5, 1e-6})
    out.push_back(rec.x0 + lu.solve(q + t * (zc - q) - rec.c));
  return out;
}

// The first candidate of `list` with a point x where the baseline pattern is
// proved (and x in X' when `in_x_prime`, in the domain otherwise); returns the
// record's index or -1.
int FindWitness(const WitnessContext& w, const std::vector<RegionRecord>& list, bool in_x_prime, ConstantWitness* out,
                const std::function<double(const Eigen::Matrix2d&)>& value) {
  for (size_t i = 0; i < list.size(); ++i) {
    const RegionRecord& rec = list[i];
    if (rec.polygon.empty()) continue;
    for (const Eigen::Vector2d& xm : CandidatePoints(rec, w.center)) {
      const Eigen::Vector2d xw = w.normalization.ToWorld(Eigen::VectorXd(xm));
      const Eigen::Vector2d x_model = w.normalization.ToModel(Eigen::VectorXd(xw));
      const double rho = NormalizationError(w.normalization, xw);
      if (!BaselineHolds(rec, x_model, rho)) continue;
      if (!StrictlyInside(w.hull_world, xw)) continue;
      if (in_x_prime) {
        const PointBound b = w.enclosure.EnclosePoint(x_model, rho);
        if (!((b.value - w.center).norm() + b.error < w.radius)) continue;
      }
      PointBatch y;
      Eigen::MatrixXd J;
      w.enclosure.map().EvaluateWithJacobian(PointBatch(x_model), &y, &J);
      out->x_world = xw;
      out->x_model = x_model;
      out->value = value(Eigen::Map<const Eigen::Matrix2d>(J.col(0).data()));
      out->found = true;
      return static_cast<int>(i);
    }
  }
  return -1;
}

class RegionEnumerationConstantsEngine final : public ConstantsEngine {
 public:
  // `relu`: the enclosure the factory found to be a relu BiLipNet's, or null.
  explicit RegionEnumerationConstantsEngine(const ReluBiLipNetEnclosure* relu) : relu_(relu) {}
  LocalConstantsMethod method() const override { return LocalConstantsMethod::kRegionEnumeration; }
  ConstantsEngineAttributes attributes() const override { return {true}; }
  EngineSupport Supports(const MapEnclosure& enclosure) const override {
    if (relu_ != nullptr && relu_ == &enclosure) return EngineSupport::Yes();
    return EngineSupport::No("region enumeration needs a relu BiLipNet (exact linear regions); map kind '" +
                             enclosure.map().kind() + "' has none");
  }

  ConstantsEngineResult Run(const ConstantsProblem& p, const LocalConstantsOptions& options) const override {
    const ReluBiLipNetEnclosure& relu = Relu(p);
    const Normalization& normalization = p.normalization;
    const double lambda = options.lambda;
    const std::vector<Eigen::Vector2d> hull = geometry::ConvexHull(p.safe_set);
    WitnessContext wc{p.enclosure, normalization, p.center, p.radius, hull};
    ConstantsEngineResult result;
    LocalConstantsResult& out = result.constants;
    out.method = LocalConstantsMethod::kRegionEnumeration;
    RegionEnumerationResult e = EnumerateRegions(relu, hull, normalization, p.center, p.radius, options.regions);
    out.proved = e.complete;
    out.regions = e.regions;
    out.regions_x_prime = e.regions_x_prime;
    out.sigma_min.proved = out.sigma_max.proved = out.sigma_max_hull.proved = e.complete;
    out.sigma_min.lower_bound = e.sigma_min_lower;
    out.sigma_max.upper_bound = e.sigma_max_upper;
    out.sigma_max_hull.upper_bound = e.sigma_max_hull_upper;
    auto smin = [](const Eigen::Matrix2d& G) { return SingularValues2(G).second; };
    auto smax = [](const Eigen::Matrix2d& G) { return SingularValues2(G).first; };
    // Attained sides: the candidate's proved baseline value at a proved witness point.
    out.sigma_min.upper_bound = kInf;
    if (int i = FindWitness(wc, e.min_sigma_min, true, &out.sigma_min.witness, smin); i >= 0)
      out.sigma_min.upper_bound = e.min_sigma_min[i].sigma_min_upper;
    if (int i = FindWitness(wc, e.max_sigma_max, true, &out.sigma_max.witness, smax); i >= 0)
      out.sigma_max.lower_bound = e.max_sigma_max[i].sigma_max_lower;
    if (int i = FindWitness(wc, e.max_sigma_max_hull, false, &out.sigma_max_hull.witness, smax); i >= 0)
      out.sigma_max_hull.lower_bound = e.max_sigma_max_hull[i].sigma_max_lower;
    out.velocity.upper_bound = RoundUp(lambda * e.velocity_factor_upper, 2);
    out.max_pushforward_residual = RoundUp(8 * u * e.kappa_region_upper, 2);
    for (const RegionRecord& rec : e.max_velocity) {
      VelocityPairCandidate pc;
      pc.G = rec.G;
      for (const auto& v : rec.polygon) pc.image.push_back(rec.c + rec.G * (v - rec.x0));
      pc.constant_jacobian = true;
      result.pair_candidates.push_back(std::move(pc));
    }
    if (e.complete)
      out.coverage = CoverageFromCellSums(ProvedConvexArea(hull), e.x_prime_area_upper, e.outside_area_upper,
                                          normalization.scale.head<2>(), ProvedSafeSetArea(p.safe_set));
    out.enumeration = std::move(e);
    return result;
  }

  std::optional<ProvedCoverage> ProveBallPreimageArea(const ConstantsProblem& p,
                                                      const LocalConstantsOptions& options) const override {
    RegionEnumerationOptions regions = options.regions;
    regions.tile_shard = EdgeShard{};  // every tile here: the shards' tiles are the certified ball's
    regions.keep_tiles = false;
    regions.precomputed_tiles = nullptr;
    regions.raster = 0;
    const std::vector<Eigen::Vector2d> hull = geometry::ConvexHull(p.safe_set);
    const RegionEnumerationResult e = EnumerateRegions(Relu(p), hull, p.normalization, p.center, p.radius, regions);
    if (!e.complete) return std::nullopt;
    return CoverageFromCellSums(ProvedConvexArea(hull), e.x_prime_area_upper, e.outside_area_upper,
                                p.normalization.scale.head<2>(), ProvedSafeSetArea(p.safe_set));
  }

  std::vector<RegionTile> EnumerateTiles(const ConstantsProblem& p, const LocalConstantsOptions& options,
                                         const EdgeShard& shard, int* tiles_total) const override {
    RegionEnumerationOptions regions = options.regions;
    regions.tile_shard = shard;
    regions.keep_tiles = true;
    regions.precomputed_tiles = nullptr;
    RegionEnumerationResult e =
        EnumerateRegions(Relu(p), geometry::ConvexHull(p.safe_set), p.normalization, p.center, p.radius, regions);
    if (tiles_total) *tiles_total = e.tiles_total;
    return std::move(e.tiles);
  }

 private:
  const ReluBiLipNetEnclosure& Relu(const ConstantsProblem& p) const {
    if (const EngineSupport s = Supports(p.enclosure); !s.supported) ThrowInternal(s.reason);
    return *relu_;
  }
  const ReluBiLipNetEnclosure* relu_;
};

}  // namespace

std::unique_ptr<ConstantsEngine> MakeRegionEnumerationConstantsEngine(const MapEnclosure& enclosure) {
  // The registry's factory is the one place that asks which map an enclosure holds.
  return std::make_unique<RegionEnumerationConstantsEngine>(dynamic_cast<const ReluBiLipNetEnclosure*>(&enclosure));
}

}  // namespace diffeocert::verify
