// Linear-region enumeration of a relu BiLipNet over a convex domain of the
// plane, with every bound proved (floating-point rounding included).
//
// g is piecewise affine: its Jacobian G is constant on each linear region.
// The engine pushes convex cells through the network layer by layer as affine
// forms and splits them along every hidden unit's zero line (the boundary
// sweep's idea one dimension up; SyReNN does this for 2-D inputs), so that
// each final cell is one linear region. What makes it a proof:
//   - cells cover the domain exactly (verify/convex_cell.h);
//   - every form carries a proved bound on its distance to the exact map of
//     the users' parameters, as the boundary sweep does;
//   - a unit whose exact sign on a cell is not decided by those bounds is
//     *ambiguous*: the cell's Jacobian is bounded over every pattern its
//     ambiguous units allow (each flip is an exact rank-one change of that
//     layer's Jacobian, J_k + s_u eps_u, from an impulse pushed through the
//     layer), restricted to sets of units that can be near zero together;
//   - each layer's Jacobian carries a proved error bound, and the Jacobian of
//     the whole map is bounded through the products of the cell's own later
//     and earlier layer Jacobians (not the structural constants);
//   - singular values of 2 x 2 matrices are closed forms (Weyl's inequality
//     turns the matrix error into a singular-value error).
// A cell is counted for X' = g^{-1}(B(c, r)) unless its image provably misses
// the ball; every cell counts for the domain (the convex hull of the safe set).
//
// The parts (internal headers, not installed): linear_region_internal.h (a
// cell's state), linear_regions (the layer-by-layer splitting),
// jacobian_product_bounds (the layers' product), region_image (the image
// against the ball), flip_sets (ambiguous units), region_finisher (a tile's
// bounds and records), region_sampling (the hints), region_tiling (tiles, merge).
#pragma once

#include <string>

#include <Eigen/Core>
#include <cstdint>
#include <functional>
#include <limits>
#include <memory>
#include <optional>
#include <vector>

#include <diffeocert/src/normalization.h>
#include <diffeocert/verify/convex_cell.h>
#include <diffeocert/verify/edge_shard.h>
#include <diffeocert/verify/map_enclosure.h>
#include <diffeocert/verify/progress.h>

namespace diffeocert::verify {

struct RegionTile;

struct RegionEnumerationOptions {
  int tiles_per_axis = 8;            // the domain is cut into tiles x tiles work units
  int64_t max_regions = 20'000'000;  // budget; beyond it the result is incomplete
  double time_limit_seconds = 3600;
  int max_flip_sets = 512;    // flip sets per region; beyond, the structural bounds stand in
  int candidates = 8;         // regions kept per extreme for witnesses
  int raster = 200;           // sigma_min raster per axis for figures (0: none)
  ProgressCallback progress;  // optional: tiles done, regions so far (observes only)
  // Work split over processes (`certify --shard K/N`): enumerate only the
  // tiles i with tile_shard.Contains(i), and return each one's result in
  // RegionEnumerationResult::tiles; the rest count as not reached (the
  // result is then incomplete). `precomputed_tiles`: tiles enumerated by the
  // shards of such a split (same domain, centre, radius, options), used
  // instead of enumerating them again (the others in tile_shard are
  // enumerated here): the result is the one a single run gives (tiles are
  // combined in index order). Tiles that cannot be this domain's throw
  // Error(kDataError) (they come from files).
  EdgeShard tile_shard;
  bool keep_tiles = false;  // fill RegionEnumerationResult::tiles
  std::shared_ptr<const std::vector<RegionTile>> precomputed_tiles;
  bool IsValid(std::string* error) const;  // false with a one-line message naming the field
};

// One region kept as a witness candidate.
struct RegionRecord {
  std::vector<Eigen::Vector2d> polygon;         // model coordinates (the computed cell)
  Eigen::Matrix2d G = Eigen::Matrix2d::Zero();  // computed Jacobian of the cell's baseline pattern
  Eigen::Vector2d c = Eigen::Vector2d::Zero();  // g(x) ~ c + G (x - x0) on the cell
  Eigen::Vector2d x0 = Eigen::Vector2d::Zero();
  double sigma_min = 0, sigma_max = 0;  // of G (computed, not bounds)
  double max_distance = 0;              // upper bound of |g(x) - center| on the cell (capped at r for X' cells)
  double velocity_bound = 0;            // proved sup over the cell (and X') of |G^{-1}(z* - g(x))|, |z* - c| < r
  double sigma_min_lower = 0;           // proved, over the cell's possible patterns
  double sigma_max_upper = 0;
  bool meets_ball = false;    // not excluded from X'
  double jacobian_error = 0;  // ||G_exact - G||_2 where the baseline pattern holds
  // Proved bounds of the baseline pattern's exact Jacobian (the attained sides
  // at a witness where the baseline pattern holds).
  double sigma_min_upper = 0, sigma_max_lower = 0;
  // The baseline pattern holds at x (model) if every f(x) > tolerance here
  // (oriented forms of the cell's ambiguous units); elsewhere on the cell it
  // is proved.
  std::vector<std::pair<AffineFunction2, double>> undecided;
};

// What one tile of the domain contributes: counts, proved aggregates over its
// cells, its best witness candidates and its raster pixels. Tiles are
// independent (each one's flip screens compare against its own aggregates and
// the global sampling hints), so a tile's result does not depend on which
// process or thread enumerated it.
struct RegionTile {
  int index = 0;  // position in the domain's tiling (row-major over the grid, empty tiles dropped)
  int64_t regions = 0, regions_x_prime = 0, ambiguous = 0, flip_sets = 0, flip_sets_precise = 0, fallback = 0;
  double sigma_min_lower = std::numeric_limits<double>::infinity(), sigma_max_upper = 0, sigma_max_hull_upper = 0;
  double velocity_upper = 0, kappa_upper = 0, max_jacobian_error = 0;
  // Area sums (model units, rounded up) for the certified coverage: see
  // RegionEnumerationResult::x_prime_area_upper.
  double x_prime_area_upper = 0, outside_area_upper = 0;
  std::vector<RegionRecord> min_sigma_min, max_sigma_max, max_sigma_max_hull, max_velocity;
  std::vector<std::pair<int, double>> raster;  // pixel (row-major), proved sigma_min lower bound
  bool complete = true;                        // every cell of the tile processed
};

struct RegionEnumerationResult {
  bool complete = false;          // every cell processed (no budget stop)
  int64_t regions = 0;            // final cells over the domain
  int64_t regions_x_prime = 0;    // ... whose image may meet B(c, r)
  int64_t ambiguous_units = 0;    // summed over final cells
  int64_t flip_sets = 0;          // patterns bounded beyond the baselines
  int64_t flip_sets_precise = 0;  // ... of which bounded through their own layer products (the rest: first order)
  int64_t fallback_regions = 0;   // cells bounded by the structural constants (too many flips)
  double max_jacobian_error = 0;  // largest proved ||G_exact - G|| among the deciding cells
  // Proved bounds (over every exact pattern of every cell of the set):
  double sigma_min_lower = 0;        // <= min over X' of sigma_min(G)
  double sigma_max_upper = 0;        // >= max over X' of sigma_max(G)
  double sigma_max_hull_upper = 0;   // >= max over the domain of sigma_max(G)
  double velocity_factor_upper = 0;  // >= sup over x, x* in X' of |G(x)^{-1} (g(x*) - g(x))|
  double kappa_region_upper = 0;     // >= max over X' cells of sigma_max / sigma_min of one pattern
  // Areas (model units) for the coverage: the inflated cells C_i cover the
  // domain D and |g - form| <= error on each, so D has a partition into E_i ⊂ C_i
  // (E_i = D ∩ C_i minus the earlier C_j), and
  //   area(X' ∩ D) <= sum_i area(E_i ∩ X') <= x_prime_area_upper,
  //   area(D \ X') <= sum_i area(E_i \ X') <= outside_area_upper,
  // with area(E_i ∩ X') bounded through the cell's ellipse {|form - c| <= r + error}
  // and area(E_i \ X') through area(cell) minus its ellipse {|form - c| <= r - error}
  // (verify/area_bounds.h). Infinite when the enumeration is incomplete.
  double x_prime_area_upper = 0;
  double outside_area_upper = 0;
  // Witness candidates, best first (baseline patterns, computed values).
  std::vector<RegionRecord> min_sigma_min;  // X' cells with the smallest sigma_min
  std::vector<RegionRecord> max_sigma_max;  // X' cells with the largest sigma_max
  std::vector<RegionRecord> max_sigma_max_hull;
  std::vector<RegionRecord> max_velocity;  // X' cells with the largest (r + max|z - c|) / sigma_min
  // What sampling alone says (the pre-pass that sets the flip screens'
  // thresholds: a 64 x 64 grid of the domain's bounding box, the points in
  // the domain; attained values, not bounds).
  struct Sampled {
    int points = 0, points_x_prime = 0;
    double sigma_min = 0, sigma_max = 0, sigma_max_hull = 0;
    double velocity = 0, velocity_world = 0;  // sup of |G^{-1}(z* - g(x))| over the samples, |z* - c| = r (lambda = 1)
  } sampled;
  // Figure: proved sigma_min lower bound per raster pixel centre (world
  // coordinates; NaN where no X' cell covers the centre).
  struct Raster {
    Eigen::Vector2d lo = Eigen::Vector2d::Zero(), hi = Eigen::Vector2d::Zero();
    int nx = 0, ny = 0;
    std::vector<double> sigma_min;  // row-major, y outer
  } raster;
  int tiles_total = 0;            // tiles of the domain
  std::vector<RegionTile> tiles;  // with options.keep_tiles: the tiles enumerated here
  double seconds = 0;
};

// `domain_world`: a convex polygon (counter-clockwise, exact doubles, world
// coordinates), e.g. geometry::ConvexHull(safe_set). X' = g^{-1}(B(center, radius)).
RegionEnumerationResult EnumerateRegions(const ReluBiLipNetEnclosure& enclosure,
                                         const std::vector<Eigen::Vector2d>& domain_world,
                                         const Normalization& normalization, const Eigen::Vector2d& center,
                                         double radius, const RegionEnumerationOptions& options = {});

// Closed-form singular values of a 2 x 2 matrix (max, min), computed stably.
std::pair<double, double> SingularValues2(const Eigen::Matrix2d& G);

}  // namespace diffeocert::verify
