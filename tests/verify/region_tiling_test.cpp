// The region enumeration's tiles (verify/region_tiling.cpp): the domain in
// model coordinates against the normalisation's closed form, tiles that
// partition it (areas by the shoelace formula), the checks of tiles from
// other shards (their messages) and the merge against sums worked by hand.
#include <gtest/gtest.h>

#include <cmath>
#include <limits>
#include <string>

#include <diffeocert/src/error.h>
#include <diffeocert/verify/area_bounds.h>
#include <diffeocert/verify/region_tiling_internal.h>

namespace diffeocert::verify::regions {
namespace {

double Area(const std::vector<Eigen::Vector2d>& ccw) {
  double a = 0;
  for (size_t k = 0; k < ccw.size(); ++k) {
    const Eigen::Vector2d p = ccw[k], q = ccw[(k + 1) % ccw.size()];
    a += p.x() * q.y() - q.x() * p.y();
  }
  return a / 2;
}

TEST(RegionTiling, TheDomainInModelCoordinatesHoldsTheExactImages) {
  const Normalization n = Normalization::FromLists({0.25, 0.5}, {-1, 2}, 2);
  // Clockwise on purpose: the model polygon comes out counter-clockwise.
  const std::vector<Eigen::Vector2d> world = {{0, 0}, {0, 4}, {8, 4}, {8, 0}};
  const ModelDomain d = DomainInModel(world, n);
  ASSERT_EQ(d.cell.vertices.size(), 4u);
  EXPECT_NEAR(Area(d.cell.vertices), 0.25 * 8 * 0.5 * 4, 1e-15);
  for (const auto& v : world) {
    const Eigen::Vector2d m = n.ToModel(Eigen::VectorXd(v));
    bool found = false;
    for (const auto& c : d.cell.vertices) found |= (c - m).norm() == 0;
    EXPECT_TRUE(found) << v.transpose();
  }
  EXPECT_GE(d.cell.inflation, 0.0);  // the normalisation's rounding
  EXPECT_LT(d.cell.inflation, 1e-14);
  EXPECT_EQ(d.world_lo, Eigen::Vector2d(0, 0));
  EXPECT_EQ(d.world_hi, Eigen::Vector2d(8, 4));
}

TEST(RegionTiling, TilesPartitionTheDomain) {
  ConvexCell square;
  square.vertices = {{0, 0}, {3, 0}, {3, 3}, {0, 3}};
  const std::vector<ConvexCell> tiles = CutIntoTiles(square, 3);
  ASSERT_EQ(tiles.size(), 9u);
  for (const ConvexCell& t : tiles) {
    EXPECT_NEAR(Area(t.vertices), 1.0, 1e-15);
    const Eigen::Vector2d c = TileCentre(t);
    // Each tile is one unit square of the grid: its centre at half-integers.
    EXPECT_NEAR(c.x() - std::floor(c.x()), 0.5, 1e-15);
    EXPECT_NEAR(c.y() - std::floor(c.y()), 0.5, 1e-15);
  }
  // A triangle over a 4 x 4 grid: the tiles above the diagonal are dropped,
  // the rest sum to its area.
  ConvexCell triangle;
  triangle.vertices = {{0, 0}, {4, 0}, {0, 4}};
  const std::vector<ConvexCell> parts = CutIntoTiles(triangle, 4);
  double area = 0;
  for (const ConvexCell& t : parts) area += Area(t.vertices);
  EXPECT_NEAR(area, 8.0, 1e-14);
  EXPECT_GE(parts.size(), 10u);  // 4 + 3 + 2 + 1 grid squares meet the triangle's interior
  EXPECT_LE(parts.size(), 16u);
  EXPECT_EQ(CutIntoTiles(triangle, 1).size(), 1u);
}

std::string MessageOf(const RegionTile& p, const std::vector<ConvexCell>& tiles, size_t pixels,
                      const std::vector<char>& given) {
  try {
    CheckPrecomputedTile(p, tiles, pixels, given);
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::kDataError);
    return e.what();
  }
  return "";
}

TEST(RegionTiling, TilesFromOtherShardsAreChecked) {
  ConvexCell square;
  square.vertices = {{0, 0}, {2, 0}, {2, 2}, {0, 2}};
  const std::vector<ConvexCell> tiles = CutIntoTiles(square, 2);
  std::vector<char> given(tiles.size(), 0);
  RegionTile p;
  p.index = 1;
  RegionRecord r;
  r.polygon = {TileCentre(tiles[1])};
  p.max_sigma_max.push_back(r);
  p.raster = {{99, 0.5}};
  EXPECT_EQ(MessageOf(p, tiles, 100, given), "");
  EXPECT_EQ(MessageOf(p, tiles, 99, given),
            "region enumeration: precomputed tile 1 has raster pixel 99 outside the 99-pixel raster");
  given[1] = 1;
  EXPECT_EQ(MessageOf(p, tiles, 100, given),
            "region enumeration: precomputed tile 1 is not one of the 4 tiles, or given twice");
  given[1] = 0;
  p.index = 4;
  EXPECT_EQ(MessageOf(p, tiles, 100, given),
            "region enumeration: precomputed tile 4 is not one of the 4 tiles, or given twice");
  // Relabelled: tile 1's record under another tile's index.
  p.index = 1;
  for (int other = 0; other < 4; ++other) {
    if (other == 1) continue;
    p.index = other;
    EXPECT_EQ(MessageOf(p, tiles, 100, given),
              "region enumeration: precomputed tile " + std::to_string(other) +
                  ": a record's cell lies outside this tile (a relabelled or edited tile)");
  }
}

TEST(RegionTiling, MergeAddsCountsAndAreasAndKeepsTheExtremes) {
  RegionTile a, b;
  a.index = 0;
  b.index = 1;
  a.regions = 3;
  b.regions = 4;
  a.regions_x_prime = 2;
  b.regions_x_prime = 1;
  a.sigma_min_lower = 0.5;
  b.sigma_min_lower = 0.25;
  a.sigma_max_upper = 2;
  b.sigma_max_upper = 3;
  a.x_prime_area_upper = 1;
  b.x_prime_area_upper = 2;
  RegionRecord r1, r2;
  r1.sigma_min = 0.6;
  r2.sigma_min = 0.3;
  a.min_sigma_min = {r1};
  b.min_sigma_min = {r2};
  a.raster = {{0, 0.5}, {1, 0.5}};
  b.raster = {{1, 0.25}};
  RegionEnumerationResult result;
  result.raster.sigma_min.assign(3, std::numeric_limits<double>::quiet_NaN());
  MergeTiles({a, b}, 1, &result);
  EXPECT_TRUE(result.complete);
  EXPECT_EQ(result.regions, 7);
  EXPECT_EQ(result.regions_x_prime, 3);
  EXPECT_EQ(result.sigma_min_lower, 0.25);
  EXPECT_EQ(result.sigma_max_upper, 3.0);
  EXPECT_GE(result.x_prime_area_upper, 3.0);
  EXPECT_LE(result.x_prime_area_upper, 3.0 * (1 + 1e-15));
  ASSERT_EQ(result.min_sigma_min.size(), 1u);  // one candidate kept: the smallest
  EXPECT_EQ(result.min_sigma_min[0].sigma_min, 0.3);
  EXPECT_EQ(result.raster.sigma_min[0], 0.5);
  EXPECT_EQ(result.raster.sigma_min[1], 0.25);
  EXPECT_TRUE(std::isnan(result.raster.sigma_min[2]));
  // An incomplete tile: nothing is proved.
  b.complete = false;
  RegionEnumerationResult partial;
  partial.raster.sigma_min.assign(3, 0.0);
  MergeTiles({a, b}, 1, &partial);
  EXPECT_FALSE(partial.complete);
  EXPECT_EQ(partial.sigma_min_lower, 0.0);
  EXPECT_EQ(partial.sigma_max_upper, std::numeric_limits<double>::infinity());
  EXPECT_EQ(partial.x_prime_area_upper, std::numeric_limits<double>::infinity());
}

}  // namespace
}  // namespace diffeocert::verify::regions
