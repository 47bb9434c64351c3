#include <diffeocert/verify/claim_checks.h>

#include <Eigen/LU>
#include <Eigen/SVD>
#include <cmath>
#include <iomanip>
#include <limits>
#include <sstream>

namespace diffeocert::verify {

namespace {

constexpr double kTol = kClaimRelativeTolerance;

std::string Exact(double v) {
  std::ostringstream s;
  s << std::setprecision(17) << v;
  return s.str();
}

// a exceeds b by more than the margin (relative to the larger, plus a floor).
bool Above(double a, double b) { return a > b + kTol * (std::abs(a) + std::abs(b)) + 1e-300; }

struct Singular {
  double min = 0, max = 0;
};
Singular SingularValues(const Eigen::Matrix2d& G) {
  const Eigen::Vector2d s = Eigen::JacobiSVD<Eigen::Matrix2d>(G).singularValues();
  return {s(1), s(0)};
}
Eigen::Matrix2d JacobianAt(const DiffeoMap& map, const Eigen::Vector2d& x_model) {
  return map.Jacobian(Eigen::VectorXd(x_model));
}

std::optional<ClaimProblem> Problem(std::string field, std::string what) {
  return ClaimProblem{std::move(field), std::move(what)};
}

}  // namespace

std::optional<ClaimProblem> RecheckClearanceClaims(const MapEnclosure& enclosure, const geometry::SafeSet& safe_set,
                                                   const Normalization& n, const Eigen::Vector2d& center,
                                                   const ClearanceResult& b) {
  const BoundaryWitness& w = b.witness;
  if (w.edge < 0 || !w.x_model.allFinite()) return std::nullopt;  // no witness (nothing proved from it)
  const std::string f = "properties.boundary_clearance.";
  const Eigen::Vector2d world = n.ToWorld(Eigen::VectorXd(w.x_model));
  if ((world - w.x_world).norm() > 1e-9 * (1 + w.x_world.norm()))
    return Problem(f + "witness.x_world", "not the world point of witness.x_model");
  const double off = safe_set.DistanceToBoundary(w.x_world);
  if (off > 1e-9 * (1 + w.x_world.norm()))
    return Problem(f + "witness.x_world", "lies " + Exact(off) + " from the safe set's boundary");
  const PointBound p = enclosure.EnclosePoint(w.x_model, 0);
  const double d = (p.value - center).norm();
  // |g_exact(x) - c| lies in [d - e, d + e].
  const double e = p.error + kTol * d;
  if (b.lower_bound > d + e)
    return Problem(f + "lower_bound",
                   Exact(b.lower_bound) + " is above |g(x) - c| = " + Exact(d) + " re-evaluated at its own witness");
  if (b.upper_bound < d - e)
    return Problem(f + "upper_bound",
                   Exact(b.upper_bound) + " is below |g(x) - c| = " + Exact(d) + " re-evaluated at its witness");
  if (std::abs(w.value - d) > e) return Problem(f + "witness.value", Exact(w.value) + " re-evaluates to " + Exact(d));
  if (Above(b.lower_bound, b.upper_bound))
    return Problem(f + "lower_bound", Exact(b.lower_bound) + " is above its upper bound " + Exact(b.upper_bound));
  return std::nullopt;
}

std::optional<ClaimProblem> RecheckSweepEdges(const MapEnclosure& enclosure,
                                              const std::vector<geometry::BoundaryEdge>& edges, const Normalization& n,
                                              const Eigen::Vector2d& center, const ExactSweepPart& part) {
  const EdgeShard& shard = part.shard;
  const std::string f = "clearance.sweep.edge_lower";
  const long long want = shard.ItemsOf(static_cast<long long>(edges.size()));
  if (static_cast<long long>(part.edge_lower.size()) != want)
    return Problem(f, std::to_string(part.edge_lower.size()) + " edges' lower bounds, shard " +
                          std::to_string(shard.index) + "/" + std::to_string(shard.count) + " of " +
                          std::to_string(edges.size()) + " edges has " + std::to_string(want) +
                          " (a dropped, relabelled or edited part)");
  double least = std::numeric_limits<double>::infinity();
  for (size_t k = 0; k < part.edge_lower.size(); ++k) {
    const double lower = part.edge_lower[k];
    least = std::min(least, lower);
    const size_t e = static_cast<size_t>(shard.index - 1) + k * static_cast<size_t>(shard.count);
    const ModelSegment s = ToModelSegment(edges[e], n);
    const PointBound p = enclosure.EnclosePoint(s.a, s.input_error);
    const double d = (p.value - center).norm();
    if (!(lower <= d + p.error + kTol * d))
      return Problem(f + "[" + std::to_string(k) + "]", "edge " + std::to_string(e) + "'s lower bound " + Exact(lower) +
                                                            " is above |g(x) - c| = " + Exact(d) +
                                                            " re-evaluated at the edge's start");
  }
  if (least != part.pass1.lower && !(std::isnan(least) && std::isnan(part.pass1.lower)))
    return Problem(f, "the least edge's lower bound " + Exact(least) + " is not pass 1's " + Exact(part.pass1.lower));
  return std::nullopt;
}

namespace {

// A witness of sigma_min or sigma_max: its value, re-evaluated.
std::optional<ClaimProblem> CheckWitnessValue(const std::string& f, const ConstantWitness& w, double reevaluated) {
  if (std::abs(w.value - reevaluated) > kTol * (std::abs(w.value) + std::abs(reevaluated)) + 1e-300)
    return Problem(f + ".witness.value", Exact(w.value) + " re-evaluates to " + Exact(reevaluated));
  return std::nullopt;
}

std::optional<ClaimProblem> CheckLocalConstants(const DiffeoMap& map, const Normalization& n,
                                                const LocalConstantsResult& l) {
  const std::string lip = "properties.lipschitz.";
  using Named = std::pair<const char*, const BoundedConstant*>;
  for (const auto& [name, b] :
       {Named{"sigma_min", &l.sigma_min}, Named{"sigma_max", &l.sigma_max}, Named{"sigma_max_hull", &l.sigma_max_hull}})
    if (b->proved && Above(b->lower_bound, b->upper_bound))
      return Problem(lip + name + ".lower_bound",
                     Exact(b->lower_bound) + " is above its upper bound " + Exact(b->upper_bound));
  double smin_at_witness = NAN, smax_hull_at_witness = NAN;
  if (l.sigma_min.witness.found) {
    const double s = SingularValues(JacobianAt(map, l.sigma_min.witness.x_model)).min;
    smin_at_witness = s;
    if (auto p = CheckWitnessValue(lip + "sigma_min", l.sigma_min.witness, s)) return p;
    if (Above(l.sigma_min.lower_bound, s))
      return Problem(lip + "sigma_min.lower_bound", Exact(l.sigma_min.lower_bound) + " is above sigma_min = " +
                                                        Exact(s) + " re-evaluated at its witness");
  }
  for (const auto& [name, b] : {Named{"sigma_max", &l.sigma_max}, Named{"sigma_max_hull", &l.sigma_max_hull}}) {
    if (!b->witness.found) continue;
    const double s = SingularValues(JacobianAt(map, b->witness.x_model)).max;
    if (b == &l.sigma_max_hull) smax_hull_at_witness = s;
    if (auto p = CheckWitnessValue(lip + name, b->witness, s)) return p;
    if (Above(s, b->upper_bound))
      return Problem(lip + name + ".upper_bound",
                     Exact(b->upper_bound) + " is below sigma_max = " + Exact(s) + " re-evaluated at its witness");
  }
  if (!l.proved) return std::nullopt;
  const std::string kappa = "properties.stability.kappa.upper_bound";
  if (Above(l.kappa_lower, l.kappa_upper))
    return Problem(kappa, Exact(l.kappa_upper) + " is below its lower bound " + Exact(l.kappa_lower));
  if (std::isfinite(smin_at_witness) && std::isfinite(smax_hull_at_witness) && smin_at_witness > 0 &&
      Above(smax_hull_at_witness / smin_at_witness, l.kappa_upper))
    return Problem(kappa, Exact(l.kappa_upper) + " is below M_hull / m = " +
                              Exact(smax_hull_at_witness / smin_at_witness) + " re-evaluated at the witnesses");
  const VelocityResult& v = l.velocity;
  const std::string vel = "properties.velocity.";
  if (Above(v.finite_time_lower, v.finite_time_upper))
    return Problem(vel + "finite_time.lower_bound",
                   Exact(v.finite_time_lower) + " is above its upper bound " + Exact(v.finite_time_upper));
  if (v.attained_found) {
    if (Above(v.attained, v.upper_bound))
      return Problem(vel + "upper_bound", Exact(v.upper_bound) + " is below the attained speed " + Exact(v.attained));
    if (Above(v.attained_world, v.upper_bound_world))
      return Problem(vel + "upper_bound_world",
                     Exact(v.upper_bound_world) + " is below the attained speed " + Exact(v.attained_world));
    // |f(x, x*)| = lambda |G(x)^{-1} (g(x*) - g(x))|, re-evaluated at the pair.
    const Eigen::VectorXd x = n.ToModel(Eigen::VectorXd(v.x_world)), goal = n.ToModel(Eigen::VectorXd(v.goal_world));
    const Eigen::Matrix2d G = map.Jacobian(x);
    const Eigen::Vector2d dz = map.Evaluate(goal) - map.Evaluate(x);
    const double speed = l.lambda * G.partialPivLu().solve(dz).norm();
    if (std::isfinite(speed) && Above(speed, v.upper_bound))
      return Problem(vel + "upper_bound", Exact(v.upper_bound) + " is below the speed " + Exact(speed) +
                                              " re-evaluated at the attained pair");
  }
  return std::nullopt;
}

}  // namespace

std::optional<ClaimProblem> RecheckCertificateClaims(const DiffeoMap& map, const MapEnclosure& enclosure,
                                                     const geometry::SafeSet& safe_set,
                                                     const Normalization& normalization, const Certificate& c) {
  if (auto p = RecheckClearanceClaims(enclosure, safe_set, normalization, c.center, c.clearance)) return p;
  if (c.local_constants) return CheckLocalConstants(map, normalization, *c.local_constants);
  return std::nullopt;
}

std::optional<ClaimProblem> RecheckRegionTile(const DiffeoMap& map, const RegionTile& tile) {
  struct List {
    const char* name;
    const std::vector<RegionRecord>* records;
  };
  for (const List& list :
       {List{"min_sigma_min", &tile.min_sigma_min}, List{"max_sigma_max", &tile.max_sigma_max},
        List{"max_sigma_max_hull", &tile.max_sigma_max_hull}, List{"max_velocity", &tile.max_velocity}}) {
    for (size_t i = 0; i < list.records->size(); ++i) {
      const RegionRecord& r = (*list.records)[i];
      const std::string f = std::string(list.name) + "[" + std::to_string(i) + "]";
      if (r.polygon.size() < 3) continue;
      // The cell is convex: its vertices' mean lies inside it, where the
      // cell's proved bounds hold for the exact Jacobian of every pattern the
      // cell can have (the baseline's among them where it is decided).
      Eigen::Vector2d mean = Eigen::Vector2d::Zero();
      for (const auto& v : r.polygon) mean += v;
      mean /= static_cast<double>(r.polygon.size());
      if (!mean.allFinite()) continue;
      const Singular s = SingularValues(JacobianAt(map, mean));
      // (The point's computed pattern is one the cell can have: a unit whose
      // sign rounding could flip there is ambiguous on the cell.)
      if (Above(r.sigma_min_lower, s.min))
        return Problem(f + ".sigma", "sigma_min lower bound " + Exact(r.sigma_min_lower) +
                                         " is above sigma_min = " + Exact(s.min) + " re-evaluated inside its cell");
      if (Above(s.max, r.sigma_max_upper))
        return Problem(f + ".sigma", "sigma_max upper bound " + Exact(r.sigma_max_upper) +
                                         " is below sigma_max = " + Exact(s.max) + " re-evaluated inside its cell");
      // The tile's aggregates over its cells cover each of its records.
      if (list.records == &tile.min_sigma_min && r.meets_ball && Above(tile.sigma_min_lower, r.sigma_min_lower))
        return Problem("bounds", "sigma_min lower bound " + Exact(tile.sigma_min_lower) + " is above its record " + f +
                                     "'s " + Exact(r.sigma_min_lower));
      if (list.records == &tile.max_sigma_max && r.meets_ball && Above(r.sigma_max_upper, tile.sigma_max_upper))
        return Problem("bounds", "sigma_max upper bound " + Exact(tile.sigma_max_upper) + " is below its record " + f +
                                     "'s " + Exact(r.sigma_max_upper));
      if (list.records == &tile.max_sigma_max_hull && Above(r.sigma_max_upper, tile.sigma_max_hull_upper))
        return Problem("bounds", "sigma_max_hull upper bound " + Exact(tile.sigma_max_hull_upper) +
                                     " is below its record " + f + "'s " + Exact(r.sigma_max_upper));
      if (list.records == &tile.max_velocity && r.meets_ball && Above(r.velocity_bound, tile.velocity_upper))
        return Problem("bounds", "velocity upper bound " + Exact(tile.velocity_upper) + " is below its record " + f +
                                     "'s " + Exact(r.velocity_bound));
    }
  }
  return std::nullopt;
}

}  // namespace diffeocert::verify
