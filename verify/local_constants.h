// Statements S3-S6 (and the bounds of S8) of docs/proofs.md, proved over the
// certified set X' = g^{-1}(B(c, r)) and over the convex hull of the safe set:
//
//   m      = min over X' of sigma_min(G(x))   (certified lower bound, attained upper)
//   M      = max over X' of sigma_max(G(x))   (certified upper bound, attained lower)
//   M_hull = max of sigma_max(G(x)) over conv(X_safe), which contains every
//            segment between points of X'
//
// and what they give the planner (paper Thm 1, Cor. 1, Prop. 1):
//   Lipschitz:  |g(x) - g(y)| <= M_hull |x - y| and, because the ball is
//               convex (the z-segment between g(x) and g(y) stays in the ball,
//               its preimage in X'), |x - y| <= |g(x) - g(y)| / m, x, y in X';
//   velocity:   sup over x, x* in X' of |f(x, x*)|, f = lambda G(x)^{-1} (g(x*) - g(x)),
//               bounded per region by lambda (r + max |g(x) - c|) / sigma_min,
//               beside the paper's 2 lambda r / mu_g and the worst pair Ipopt finds;
//               finite-time flow (S8): lambda / M <= |f| <= lambda / m;
//   stability:  |x(t) - x*| <= kappa e^{-lambda t} |x0 - x*| with kappa = M_hull / m;
//   barrier:    h = r^2 - |g(x) - c|^2 has dh/dt + 2 lambda h = 2 lambda (r^2 -
//               <g(x) - c, g(x*) - c>) >= 0 for the exact flow; for the implemented
//               one (a 2 x 2 LU solve) the push-forward residual is bounded per region.
//
// The map-specific part comes from the map's engine (verify/constants_engine.h):
// relu BiLipNets: exact linear-region enumeration (verify/region_enumeration.h).
// The shear map: branch-and-bound over x1 with Taylor enclosures of phi'
// (its Jacobian is [[1, 0], [phi'(x1), 1]]: det 1, closed-form singular values).
#pragma once

#include <Eigen/Core>
#include <optional>
#include <string>
#include <vector>

#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/normalization.h>
#include <diffeocert/verify/area_bounds.h>
#include <diffeocert/verify/map_enclosure.h>
#include <diffeocert/verify/methods.h>
#include <diffeocert/verify/region_enumeration.h>

namespace diffeocert::verify {

struct LocalConstantsOptions {
  double lambda = 1.0;                     // planner rate (velocity, barrier)
  RegionEnumerationOptions regions;        // relu maps
  double tolerance = 1e-9;                 // branch-and-bound relative gap (shear map)
  int64_t max_boxes = 1'000'000;           // branch-and-bound budget
  bool velocity_pair_search = true;        // search the attained worst pair (extreme points; Ipopt where G varies)
  bool IsValid(std::string* error) const;  // false with a one-line message naming the field
};

// A point where a bound is (nearly) attained; `value` re-evaluates there in double.
struct ConstantWitness {
  Eigen::Vector2d x_world = Eigen::Vector2d::Zero();
  Eigen::Vector2d x_model = Eigen::Vector2d::Zero();
  double value = 0;
  bool found = false;
};

// A constant bracketed by a proof and a witness: lower_bound <= value <= upper_bound.
struct BoundedConstant {
  bool proved = false;  // the proved side holds (sigma_min: lower_bound; sigma_max: upper_bound)
  double lower_bound = 0;
  double upper_bound = 0;
  ConstantWitness witness;
};

struct VelocityResult {
  double upper_bound = 0, upper_bound_world = 0;  // proved sup |f| over X' x X' (model, world units / s)
  double paper_bound = 0, paper_bound_world = 0;  // 2 lambda r / mu_g (0 without structural bounds)
  // The worst pair found (x, x* in X'), |f| re-evaluated there.
  Eigen::Vector2d x_world = Eigen::Vector2d::Zero(), goal_world = Eigen::Vector2d::Zero();
  double attained = 0, attained_world = 0;
  bool attained_found = false;
  // What found the pair: "extreme-points" (a linear region's exact structure:
  // BestPairOfLinearRegion), "ipopt" (a local search where G varies), "sampling".
  std::string found_by;
  // Finite-time flow f = lambda G^{-1} (z* - z) / |z* - z| (S8): lambda / M <= |f| <= lambda / m.
  double finite_time_lower = 0, finite_time_upper = 0;
  double finite_time_lower_world = 0, finite_time_upper_world = 0;
};

struct LocalConstantsResult {
  bool proved = false;  // every bound below is a proof (the enumeration completed)
  LocalConstantsMethod method = LocalConstantsMethod::kRegionEnumeration;
  double lambda = 1;
  BoundedConstant sigma_min, sigma_max, sigma_max_hull;
  std::optional<StructuralBounds> structural;
  int64_t regions = 0;          // linear regions over conv(X_safe) (or boxes for branch-and-bound)
  int64_t regions_x_prime = 0;  // ... that may meet X'
  VelocityResult velocity;
  double kappa_lower = 0, kappa_upper = 0;  // M_hull / m: attained ratio, proved bound
  double kappa_structural = 0;              // nu_g / mu_g
  // Barrier: for the implemented flow, |G f - lambda (z* - z)| <= residual * lambda |z* - z|
  // (a-priori LU bound, per region), so dh/dt + 2 lambda h >= margin * lambda r^2.
  double max_pushforward_residual = 0;
  double min_barrier_margin = 0;
  // area(X') / area(X_safe) proved (verify/area_bounds.h): relu maps from the
  // enumeration's cells (when complete), the shear map from det G = 1.
  std::optional<ProvedCoverage> coverage;
  std::optional<RegionEnumerationResult> enumeration;  // relu maps: the engine's details
  double seconds = 0;
};

LocalConstantsResult CertifyLocalConstants(const MapEnclosure& enclosure, const geometry::SafeSet& safe_set,
                                           const Normalization& normalization, const Eigen::Vector2d& center,
                                           double radius, const LocalConstantsOptions& options = {});

// The proved bracket of area(g^{-1}(B(center, radius)) ∩ conv(X_safe)) (and
// its share of area(X_safe)) that CertifyLocalConstants gives the certified
// ball, for any ball (a sphere world's disks): the region enumeration over
// the same domain and options (in one process, no raster), or pi r^2 for the
// shear map (det G = 1). Nothing when the enumeration is incomplete.
std::optional<ProvedCoverage> ProveBallPreimageArea(const MapEnclosure& enclosure, const geometry::SafeSet& safe_set,
                                                    const Normalization& normalization, const Eigen::Vector2d& center,
                                                    double radius, const LocalConstantsOptions& options = {});

// The worst velocity pair of one linear region of g, where G is constant
// (A = G^{-1}): the maximum of |A (s - z)| over z in P ∩ B and s in B (B = B(c, r) closed, P
// the region's image polygon, counter-clockwise) is attained at extreme points of both sets, the
// function being convex in each: s on the circle, and z a vertex of P inside
// B or a point of an arc of the circle inside P (every point of such an arc
// is extreme). A vertex is a 1-D search over s's angle, an arc a 2-D one over
// both angles (a grid of the arc, then a golden section around its best
// node): no local solver is needed, and a short arc, which a grid of the
// circle can miss, is searched like a long one.
// `value` is |A (s - z)| at the pair returned; z in P ∩ B and s on the circle
// up to rounding (the caller checks the pair in X' before it counts).
struct LinearRegionPair {
  double value = 0;
  Eigen::Vector2d z = Eigen::Vector2d::Zero(), s = Eigen::Vector2d::Zero();
};
LinearRegionPair WorstPairOfLinearRegion(const Eigen::Matrix2d& A, const Eigen::Vector2d& center, double radius,
                                         const std::vector<Eigen::Vector2d>& image_ccw);

// A shard's tiles of the region enumeration CertifyLocalConstants runs for a
// relu map (same domain, the convex hull of the safe set, and options), for
// work split over processes: passed back as options.regions.precomputed_tiles,
// every shard's tiles give CertifyLocalConstants' single-run result.
// Only where the map's engine splits by tile (LocalConstantsSplitByTile).
std::vector<RegionTile> EnumerateLocalConstantTiles(const MapEnclosure& enclosure, const geometry::SafeSet& safe_set,
                                                    const Normalization& normalization, const Eigen::Vector2d& center,
                                                    double radius, const LocalConstantsOptions& options,
                                                    const EdgeShard& shard, int* tiles_total);
// Whether the local constants of `enclosure`'s map split by tile (relu BiLipNets).
bool LocalConstantsSplitByTile(const MapEnclosure& enclosure);

}  // namespace diffeocert::verify
