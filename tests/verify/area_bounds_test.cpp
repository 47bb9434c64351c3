// Proved areas (verify/area_bounds.h) against closed forms, long double
// references and dense sampling.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <random>

#include <diffeocert/geometry/predicates.h>
#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/verify/area_bounds.h>

namespace diffeocert::verify {
namespace {

std::vector<Eigen::Vector2d> Square(double h) { return {{-h, -h}, {h, -h}, {h, h}, {-h, h}}; }

void ExpectBrackets(const AreaInterval& a, long double exact, double width) {
  EXPECT_LE(static_cast<long double>(a.lo), exact) << a.lo << " " << a.hi;
  EXPECT_GE(static_cast<long double>(a.hi), exact) << a.lo << " " << a.hi;
  EXPECT_LT(a.hi - a.lo, width) << a.lo << " " << a.hi;
}

TEST(AreaBoundsTest, PolygonsAndTheCorridor) {
  ExpectBrackets(ProvedConvexArea(Square(1)), 4.0L, 2e-14);
  ExpectBrackets(ProvedRingArea({{0, 0}, {0, 1}, {1, 1}, {1, 0}}), -1.0L, 2e-14);  // clockwise: negative
  // The corridor is 160 m^2 (geometry/safe_set.h).
  ExpectBrackets(ProvedSafeSetArea(geometry::SafeSet::Corridor()), 160.0L, 1e-11);
  // Inflation: a unit square with r = 0.1 has area 1 + 4 * 0.1 + pi * 0.01.
  const double up = InflatedConvexAreaUpper({{0, 0}, {1, 0}, {1, 1}, {0, 1}}, 0.1);
  EXPECT_GE(up, 1.4 + M_PI * 0.01);
  EXPECT_LT(up, 1.4 + M_PI * 0.01 + 1e-14);
  // A segment of length 2: both sides of it, 4 r + pi r^2.
  EXPECT_GE(InflatedConvexAreaUpper({{0, 0}, {2, 0}}, 0.5), 2 + M_PI * 0.25);
}

TEST(AreaBoundsTest, DisksInSquaresInClosedForm) {
  const Eigen::Matrix2d I = Eigen::Matrix2d::Identity();
  const Eigen::Vector2d o = Eigen::Vector2d::Zero();
  // The disk inside the square: pi rho^2.
  ExpectBrackets(*ProvedEllipseCellArea(Square(2), I, o, o, o, 1.0), std::acos(-1.0L), 1e-12);
  // The square inside the disk: its area.
  ExpectBrackets(*ProvedEllipseCellArea(Square(1), I, o, o, o, 1.5), 4.0L, 1e-12);
  // Crossing (1 < rho < sqrt 2): 4 (rho^2 theta / 2 + sqrt(rho^2 - 1)), theta = pi/2 - 2 acos(1/rho).
  for (long double rho : {1.01L, 1.2L, 1.4L}) {
    const long double theta = std::acos(-1.0L) / 2 - 2 * std::acos(1 / rho);
    const long double exact = 4 * (rho * rho * theta / 2 + std::sqrt(rho * rho - 1));
    ExpectBrackets(*ProvedEllipseCellArea(Square(1), I, o, o, o, static_cast<double>(rho)), exact, 1e-12);
  }
  // Far from the disk: nothing.
  const auto far = ProvedEllipseCellArea({{5, 5}, {6, 5}, {6, 6}}, I, o, o, o, 1.0);
  ASSERT_TRUE(far);
  EXPECT_LE(far->lo, 0.0);
  EXPECT_GE(far->lo, -1e-15);
  EXPECT_LT(far->hi, 1e-13);  // the images' rounding band
}

// The disk's centre on a vertex or an edge of the image: the fan has
// degenerate triangles (angles 0 or pi), which have no area; found by a review
// (the corridor's training goal is a tile corner), they used to void the bound.
TEST(AreaBoundsTest, CentreOnAVertexOrAnEdge) {
  const Eigen::Matrix2d I = Eigen::Matrix2d::Identity();
  const Eigen::Vector2d o = Eigen::Vector2d::Zero();
  const std::vector<Eigen::Vector2d> unit = {{0, 0}, {1, 0}, {1, 1}, {0, 1}};
  const long double pi = std::acos(-1.0L);
  // Centre on the vertex (0, 0): a quarter disk.
  for (long double rho : {1e-6L, 0.3L, 0.9L})
    ExpectBrackets(*ProvedEllipseCellArea(unit, I, o, o, o, static_cast<double>(rho)), pi * rho * rho / 4,
                   static_cast<double>(1e-12L * rho * rho + 1e-13L));  // + the rounding band
  // Centre on the edge's middle (0.5, 0): half a disk.
  const Eigen::Vector2d mid(0.5, 0);
  for (long double rho : {1e-6L, 0.3L})
    ExpectBrackets(*ProvedEllipseCellArea(unit, I, o, o, mid, static_cast<double>(rho)), pi * rho * rho / 2,
                   static_cast<double>(1e-12L * rho * rho + 1e-13L));  // + the rounding band
  // Within rounding of the vertex, as the enumeration's images are (the
  // corridor's training goal is a tile corner: its image misses the centre by
  // ~1e-15): a quarter disk plus the thin strips the offset adds, rho (ex + ey).
  for (const Eigen::Vector2d& eps : {Eigen::Vector2d(1e-15, 2e-16), Eigen::Vector2d(-2e-15, 1e-15)})
    for (long double rho : {1e-6L, 1e-3L})
      ExpectBrackets(*ProvedEllipseCellArea(unit, I, o, o, -eps, static_cast<double>(rho)),
                     pi * rho * rho / 4 + rho * (static_cast<long double>(eps.x()) + static_cast<long double>(eps.y())),
                     static_cast<double>(1e-12L * rho * rho + 1e-13L));
  // On the line of an edge but outside the cell (its fan triangle degenerates
  // too): the disk of radius 1.5 about (2, 0) over the square, with u = x - 2,
  // int_{-1.5}^{uk} sqrt(rho^2 - u^2) du + (1 - xk) where the arc leaves y <= 1.
  const Eigen::Vector2d beyond(2, 0);
  const long double r2 = 2.25L, uk = -std::sqrt(r2 - 1);
  auto F = [&](long double u) { return (u * std::sqrt(std::max(0.0L, r2 - u * u)) + r2 * std::asin(u / 1.5L)) / 2; };
  ExpectBrackets(*ProvedEllipseCellArea(unit, I, o, o, beyond, 1.5), F(uk) - F(-1.5L) + (1 - (2 + uk)), 1e-12);
}

// Overflowing intermediates (an inf - inf is a NaN that min/max used to drop,
// leaving a finite, wrong bracket) and a NaN radius prove nothing; found by a
// review with a square of half-width h and a disk of radius 1.2 h (area
// 3.80364 h^2), which read as the whole disk from h = 1e77 on.
TEST(AreaBoundsTest, OverflowAndNaNProveNothing) {
  const Eigen::Matrix2d I = Eigen::Matrix2d::Identity();
  const Eigen::Vector2d o = Eigen::Vector2d::Zero();
  const long double theta = std::acos(-1.0L) / 2 - 2 * std::acos(1 / 1.2L);
  const long double per_h2 = 4 * (1.2L * 1.2L * theta / 2 + std::sqrt(1.2L * 1.2L - 1));
  for (double h : {1.0, 1e70, 1e76, 1e77, 1e78, 1e100, 1e150, 1e300}) {
    const auto a = ProvedEllipseCellArea(Square(h), I, o, o, o, 1.2 * h);
    if (!a) continue;  // nothing proved: sound
    const long double exact = per_h2 * static_cast<long double>(h) * static_cast<long double>(h);
    EXPECT_LE(static_cast<long double>(a->lo), exact) << h;
    EXPECT_GE(static_cast<long double>(a->hi), exact) << h;
  }
  EXPECT_TRUE(ProvedEllipseCellArea(Square(1), I, o, o, o, 1.2).has_value());
  EXPECT_FALSE(ProvedEllipseCellArea(Square(1), I, o, o, o, std::numeric_limits<double>::quiet_NaN()).has_value());
  // NaN areas of the domain or the safe set: the trivial bracket.
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const ProvedCoverage p = CoverageFromCellSums({nan, nan}, 1, 1, Eigen::Vector2d(1, 1), {2, 2});
  EXPECT_EQ(p.lower, 0);
  EXPECT_EQ(p.upper, 1);
}

TEST(AreaBoundsTest, EllipsesOfAffineMaps) {
  // {x : |c + A (x - x0) - center| <= rho} is an ellipse of area pi rho^2 / |det A|,
  // orientation-reversing maps included.
  const double th = 0.7;
  Eigen::Matrix2d R;
  R << std::cos(th), -std::sin(th), std::sin(th), std::cos(th);
  for (double flip : {1.0, -1.0}) {
    Eigen::Matrix2d A = R * Eigen::Vector2d(3.0, 0.25 * flip).asDiagonal();
    const Eigen::Vector2d c(0.3, -0.2), x0(1.5, 2.0), center(0.1, 0.4);
    // The ellipse's centre: A (x - x0) = center - c.
    const Eigen::Vector2d xc = x0 + A.inverse() * (center - c);
    std::vector<Eigen::Vector2d> box = Square(10);
    for (auto& v : box) v += xc;
    const long double exact = std::acos(-1.0L) * 0.8L * 0.8L / 0.75L;
    ExpectBrackets(*ProvedEllipseCellArea(box, A, c, x0, center, 0.8), exact, 1e-10);
  }
  // A polygon that turns left at every vertex but winds twice (a pentagram)
  // is refused: its fan would count the middle twice.
  std::vector<Eigen::Vector2d> star;
  for (int k : {0, 2, 4, 1, 3}) star.emplace_back(std::cos(2 * M_PI * k / 5), std::sin(2 * M_PI * k / 5));
  EXPECT_FALSE(ProvedEllipseCellArea(star, Eigen::Matrix2d::Identity(), Eigen::Vector2d::Zero(),
                                     Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero(), 0.5));
  Eigen::Matrix2d singular;
  singular << 1, 2, 2, 4;
  EXPECT_FALSE(ProvedEllipseCellArea(Square(1), singular, Eigen::Vector2d::Zero(), Eigen::Vector2d::Zero(),
                                     Eigen::Vector2d::Zero(), 1.0));
}

TEST(AreaBoundsTest, RandomCellsAgainstDenseSampling) {
  std::mt19937_64 rng(11);
  std::uniform_real_distribution<double> U(-1, 1);
  for (int trial = 0; trial < 40; ++trial) {
    std::vector<Eigen::Vector2d> pts;
    for (int i = 0; i < 7; ++i) pts.emplace_back(U(rng), U(rng));
    const std::vector<Eigen::Vector2d> cell = geometry::ConvexHull(pts);
    Eigen::Matrix2d A;
    A << U(rng) * 2, U(rng), U(rng), U(rng) * 2;
    if (std::abs(A.determinant()) < 0.1) continue;
    const Eigen::Vector2d c(U(rng), U(rng)), x0(U(rng), U(rng)), center(U(rng) * 0.5, U(rng) * 0.5);
    const double rho = 0.2 + 0.8 * (U(rng) + 1) / 2;
    const auto a = ProvedEllipseCellArea(cell, A, c, x0, center, rho);
    ASSERT_TRUE(a) << trial;
    EXPECT_LT(a->hi - a->lo, 1e-11) << trial;
    // A 1000 x 1000 midpoint grid of [-1, 1]^2 (its error: well below perimeter * h).
    const int N = 1000;
    const double h = 2.0 / N;
    int64_t hits = 0;
    for (int i = 0; i < N; ++i)
      for (int j = 0; j < N; ++j) {
        const Eigen::Vector2d x(-1 + (i + 0.5) * h, -1 + (j + 0.5) * h);
        bool inside = true;
        for (size_t k = 0; k < cell.size() && inside; ++k) {
          const Eigen::Vector2d e = cell[(k + 1) % cell.size()] - cell[k], q = x - cell[k];
          inside = e.x() * q.y() - e.y() * q.x() >= 0;
        }
        if (inside && (c + A * (x - x0) - center).norm() <= rho) ++hits;
      }
    EXPECT_NEAR(hits * h * h, 0.5 * (a->lo + a->hi), 2e-3) << trial;
  }
}

TEST(AreaBoundsTest, CoverageFromSumsAndTheShearMap) {
  // A domain of world area 100, model scale 1/16 per axis: 100 / 256 model units.
  const Eigen::Vector2d scale(1.0 / 16, 1.0 / 16);
  const AreaInterval safe{80, 80};
  // Outside X' (model) at most 30 / 256 -> area(X') >= 70; inside at most 75 / 256 -> <= 75.
  const ProvedCoverage p = CoverageFromCellSums({100, 100}, 75.0 / 256, 30.0 / 256, scale, safe);
  EXPECT_LE(p.area_lower, 70);
  EXPECT_GT(p.area_lower, 70 - 1e-12);
  EXPECT_GE(p.area_upper, 75);
  EXPECT_LT(p.area_upper, 75 + 1e-12);
  EXPECT_NEAR(p.lower, 0.875, 1e-14);
  EXPECT_NEAR(p.upper, 0.9375, 1e-14);
  EXPECT_LE(p.lower, 0.875);
  EXPECT_GE(p.upper, 0.9375);
  // Unbounded sums (an incomplete enumeration) prove nothing.
  const ProvedCoverage none = CoverageFromCellSums({100, 100}, std::numeric_limits<double>::infinity(), 1, scale, safe);
  EXPECT_EQ(none.lower, 0);
  EXPECT_EQ(none.upper, 1);
  // det G = 1: area(X') = pi r^2 / |s1 s2| exactly.
  const ProvedCoverage shear = CoverageOfAreaPreservingMap(0.25, scale, {400, 400});
  const long double exact = std::acos(-1.0L) * 0.0625L * 256 / 400;
  EXPECT_LE(static_cast<long double>(shear.lower), exact);
  EXPECT_GE(static_cast<long double>(shear.upper), exact);
  EXPECT_LT(shear.upper - shear.lower, 1e-14);
}

}  // namespace
}  // namespace diffeocert::verify
