// Convex cells: splits cover their parent whatever the rounding, and the
// feasibility test only refutes what is infeasible.
#include <gtest/gtest.h>

#include <random>

#include <diffeocert/geometry/predicates.h>
#include <diffeocert/verify/convex_cell.h>

namespace diffeocert::verify {
namespace {

// Distance from p to conv(cell.vertices) (a convex CCW polygon, or 1-2 points).
double DistanceTo(const ConvexCell& c, const Eigen::Vector2d& p) {
  const auto& v = c.vertices;
  const size_t n = v.size();
  if (n == 1) return (p - v[0]).norm();
  bool inside = n >= 3;
  double best = std::numeric_limits<double>::infinity();
  for (size_t i = 0; i < n; ++i) {
    const Eigen::Vector2d a = v[i], b = v[(i + 1) % n], d = b - a;
    if ((d.x() * (p - a).y() - d.y() * (p - a).x()) < 0) inside = false;
    const double t = std::clamp((p - a).dot(d) / d.squaredNorm(), 0.0, 1.0);
    best = std::min(best, (a + t * d - p).norm());
  }
  return inside ? 0.0 : best;
}

TEST(ConvexCellTest, SplitsCoverTheParentAndRespectTheLine) {
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> U(-1, 1);
  for (int trial = 0; trial < 400; ++trial) {
    // A random convex polygon (hull of random points), with nearly-degenerate lines too.
    std::vector<Eigen::Vector2d> pts;
    for (int i = 0; i < 8; ++i) pts.emplace_back(U(rng), U(rng));
    ConvexCell cell{geometry::ConvexHull(pts), trial % 3 == 0 ? 1e-14 : 0.0};
    ASSERT_EQ(ConvexPosition(cell.vertices), cell.vertices);  // already convex: unchanged
    AffineFunction2 f;
    f.origin = Eigen::Vector2d(U(rng), U(rng));
    f.gradient = Eigen::Vector2d(U(rng), U(rng));
    if (trial % 5 == 0) f.gradient.y() *= 1e-12;  // almost parallel to an axis
    f.value = U(rng) * 0.5;
    if (trial % 7 == 0) f.value = -f.gradient.dot(cell.vertices[0] - f.origin);  // through a vertex
    const CellSplit s = SplitCell(cell, f);
    ASSERT_TRUE(s.nonnegative || s.nonpositive);
    for (int k = 0; k < 500; ++k) {
      // Random points of the parent polygon: convex combinations of its vertices.
      Eigen::Vector2d p = Eigen::Vector2d::Zero();
      double wsum = 0;
      for (const auto& v : cell.vertices) {
        const double w = -std::log(std::uniform_real_distribution<double>(1e-12, 1)(rng));
        p += w * v;
        wsum += w;
      }
      p /= wsum;
      const double fp = f.value + f.gradient.dot(p - f.origin);
      // Each point lies in (the inflation of) the child of its side.
      const ConvexCell* child =
          fp >= 0 ? (s.nonnegative ? &*s.nonnegative : nullptr) : (s.nonpositive ? &*s.nonpositive : nullptr);
      if (!child) {
        ASSERT_LT(std::abs(fp), 1e-12) << "a side was dropped although points lie on it";
        continue;
      }
      EXPECT_LE(DistanceTo(*child, p), child->inflation + 1e-15 * (1 + p.norm())) << "trial " << trial;
    }
    for (const auto* child : {&s.nonnegative, &s.nonpositive})
      if (*child) {
        EXPECT_GE((*child)->inflation, cell.inflation);
      }
  }
}

TEST(ConvexCellTest, RecursiveSplitsByNearlyConcurrentLinesLeaveNoGap) {
  // Many lines through nearly one point and nearly parallel ones: slivers and
  // near-degenerate vertices everywhere. Every point of the square must stay
  // within the inflation of some leaf.
  std::mt19937_64 rng(5);
  std::uniform_real_distribution<double> U(-1, 1);
  std::vector<ConvexCell> leaves{
      ConvexCell{{Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 0), Eigen::Vector2d(1, 1), Eigen::Vector2d(0, 1)}, 0}};
  const Eigen::Vector2d hub(0.3, 0.6);
  for (int line = 0; line < 40; ++line) {
    AffineFunction2 f;
    f.origin = hub + 1e-13 * Eigen::Vector2d(U(rng), U(rng));
    const double angle = line < 20 ? U(rng) * M_PI : 0.7 + 1e-12 * U(rng);  // a bundle of near-parallel lines
    f.gradient = Eigen::Vector2d(std::cos(angle), std::sin(angle));
    std::vector<ConvexCell> next;
    for (const auto& c : leaves) {
      CellSplit s = SplitCell(c, f);
      if (s.nonnegative) next.push_back(*s.nonnegative);
      if (s.nonpositive) next.push_back(*s.nonpositive);
    }
    leaves.swap(next);
  }
  ASSERT_GT(leaves.size(), 40u);
  std::uniform_real_distribution<double> V(0, 1);
  for (int k = 0; k < 20000; ++k) {
    // Half the points crowd the hub, where the slivers are.
    const Eigen::Vector2d p =
        k % 2 ? Eigen::Vector2d(V(rng), V(rng)) : Eigen::Vector2d(hub + 1e-11 * Eigen::Vector2d(U(rng), U(rng)));
    double best = std::numeric_limits<double>::infinity();
    for (const auto& c : leaves) best = std::min(best, DistanceTo(c, p) - c.inflation);
    EXPECT_LE(best, 1e-15) << "point " << p.transpose() << " not covered";
  }
}

TEST(ConvexCellTest, RangesBoundTheFunctionOnTheInflatedCell) {
  ConvexCell cell{{Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 0), Eigen::Vector2d(0, 1)}, 0.25};
  AffineFunction2 f{0.5, Eigen::Vector2d(3, -4), Eigen::Vector2d(0.2, 0.2)};
  const auto [lo, hi] = RangeOver(f, cell);
  // Vertex values 0.5 + 3(-0.2) - 4(-0.2) = 0.7, 3.7, -3.3; inflation adds |grad| 0.25 = 1.25.
  EXPECT_LE(lo, -3.3 - 1.25);
  EXPECT_GE(hi, 3.7 + 1.25);
  EXPECT_NEAR(lo, -4.55, 1e-14);
  EXPECT_NEAR(hi, 4.95, 1e-14);
}

TEST(ConvexCellTest, FeasibilityRefutesOnlyWhatIsInfeasible) {
  // Unit square; strips near opposite edges cannot meet, near adjacent edges they can.
  ConvexCell square{{Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 0), Eigen::Vector2d(1, 1), Eigen::Vector2d(0, 1)}, 0};
  const AffineFunction2 left{0, Eigen::Vector2d(1, 0), Eigen::Vector2d(0, 0)};    // x <= t
  const AffineFunction2 right{0, Eigen::Vector2d(-1, 0), Eigen::Vector2d(1, 0)};  // 1 - x <= t
  const AffineFunction2 bottom{0, Eigen::Vector2d(0, 1), Eigen::Vector2d(0, 0)};  // y <= t
  EXPECT_FALSE(JointlyFeasible(square, {{left, 0.1}, {right, 0.1}}));
  EXPECT_TRUE(JointlyFeasible(square, {{left, 0.1}, {bottom, 0.1}}));
  EXPECT_TRUE(JointlyFeasible(square, {{left, 0.5}, {right, 0.5}}));  // they meet at x = 1/2
  // Three strips along a triangle's edges meet only if the triangle is small.
  ConvexCell tri{{Eigen::Vector2d(0, 0), Eigen::Vector2d(1, 0), Eigen::Vector2d(0, 1)}, 0};
  const AffineFunction2 hyp{0, Eigen::Vector2d(-1, -1), Eigen::Vector2d(1, 0)};  // 1 - x - y <= t
  EXPECT_TRUE(JointlyFeasible(tri, {{left, 0.1}, {bottom, 0.1}}));
  EXPECT_FALSE(JointlyFeasible(tri, {{left, 0.1}, {bottom, 0.1}, {hyp, 0.1}}));
  EXPECT_TRUE(JointlyFeasible(tri, {{left, 0.4}, {bottom, 0.4}, {hyp, 0.4}}));
  // The cell's inflation counts.
  ConvexCell fat = square;
  fat.inflation = 0.5;
  EXPECT_TRUE(JointlyFeasible(fat, {{left, 0.1}, {right, 0.1}}));
}

}  // namespace
}  // namespace diffeocert::verify
