// The enumeration of a tile's linear regions (verify/linear_regions.cpp)
// against independent evaluations of test vector models: the number of cells
// against the activation patterns a dense lattice meets (the library's
// forward layers, not the enumeration's), each cell's Jacobian against
// central finite differences of the forward map, its form against the map,
// and the cells' areas against the tile's.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <atomic>
#include <chrono>
#include <map>
#include <set>
#include <string>

#include "tests/support/test_support.h"
#include <diffeocert/src/bilipnet.h>
#include <diffeocert/verify/area_bounds.h>
#include <diffeocert/verify/linear_regions_internal.h>
#include <diffeocert/verify/map_enclosure.h>

namespace diffeocert::verify::regions {
namespace {

struct Enumerated {
  std::vector<Region> cells;
  bool complete = false;
};

// The square [lo, hi]^2 (model coordinates) as one tile.
ConvexCell Square(double lo, double hi) {
  ConvexCell c;
  c.vertices = {{lo, lo}, {hi, lo}, {hi, hi}, {lo, hi}};
  return c;
}

Enumerated Enumerate(const BiLipNet& net, const ReluBiLipNetEnclosure& enclosure, const ConvexCell& tile,
                     int64_t budget = 1'000'000) {
  EnumerationContext ctx;
  ctx.net = &net;
  ctx.w = &enclosure.weights();
  ctx.x0 = Eigen::Vector2d::Zero();
  for (const auto& v : tile.vertices) ctx.x0 += v / static_cast<double>(tile.vertices.size());
  ctx.center = Eigen::Vector2d::Zero();
  ctx.radius = 1;
  std::atomic<int64_t> left{budget};
  Enumerated out;
  out.complete = EnumerateLinearRegions(
      ctx, tile, &left, std::chrono::steady_clock::now() + std::chrono::hours(1),
      [&](const std::vector<Region>& cells) { out.cells.insert(out.cells.end(), cells.begin(), cells.end()); });
  return out;
}

// The activation pattern of every hidden unit at x, through BiLipNet's own layers.
std::string Pattern(const BiLipNet& net, const Eigen::Vector2d& x) {
  Eigen::MatrixXd a = x, b, hidden;
  std::string bits;
  for (int k = 0; k < net.depth(); ++k) {
    BiLipNet::ApplyUni(net.uni_layers()[k], a, 1, &b);
    BiLipNet::ApplyMon(net.mon_layers()[k], b, 1, &a, &hidden);
    for (Eigen::Index r = 0; r < hidden.rows(); ++r) bits += hidden(r, 0) > 0 ? '1' : '0';
  }
  return bits;
}

bool Inside(const std::vector<Eigen::Vector2d>& ccw, const Eigen::Vector2d& p) {
  for (size_t e = 0; e < ccw.size(); ++e) {
    const Eigen::Vector2d a = ccw[e], d = ccw[(e + 1) % ccw.size()] - a;
    if (d.x() * (p.y() - a.y()) - d.y() * (p.x() - a.x()) < 0) return false;
  }
  return true;
}

Eigen::Matrix2d CellJacobian(const Region& g) {
  Eigen::Matrix2d G = Eigen::Matrix2d::Identity();
  for (const LayerJacobian& l : g.layers) G = l.J * G;
  return G;
}

TEST(LinearRegions, CellsAreTheActivationPatternsADenseLatticeMeets) {
  const auto net = BiLipNet::Load(testing::TestVector("tv_small.safetensors"));
  const ReluBiLipNetEnclosure enclosure(*net);
  const ConvexCell tile = Square(-1.5, 1.5);
  const Enumerated e = Enumerate(*net, enclosure, tile);
  ASSERT_TRUE(e.complete);
  // A 600 x 600 lattice: the patterns it meets, and which cell holds each point.
  const int n = 600;
  std::set<std::string> patterns;
  std::map<size_t, std::string> pattern_of_cell;
  int mismatched = 0;
  for (int i = 0; i < n; ++i)
    for (int j = 0; j < n; ++j) {
      const Eigen::Vector2d p(-1.5 + 3.0 * (i + 0.5) / n, -1.5 + 3.0 * (j + 0.5) / n);
      const std::string bits = Pattern(*net, p);
      patterns.insert(bits);
      for (size_t c = 0; c < e.cells.size(); ++c)
        if (Inside(e.cells[c].cell.vertices, p)) {
          auto [it, fresh] = pattern_of_cell.emplace(c, bits);
          if (!fresh && it->second != bits) ++mismatched;  // one cell, one pattern
          break;
        }
    }
  EXPECT_EQ(mismatched, 0);
  // Every lattice point lies in a cell; each pattern the lattice meets is one cell.
  EXPECT_EQ(pattern_of_cell.size(), patterns.size());
  // The cells it misses are slivers (no disk of radius h / sqrt(2) fits in
  // one: it would hold a lattice point), and their patterns, at their vertex
  // centroids, are new ones: each cell is one pattern, no two cells share one.
  std::set<std::string> all = patterns;
  const double h = 3.0 / n;
  double widest_missed = 0;  // distance from a missed cell's centroid to its nearest edge
  for (size_t c = 0; c < e.cells.size(); ++c) {
    if (pattern_of_cell.count(c)) continue;
    Eigen::Vector2d p = Eigen::Vector2d::Zero();
    for (const auto& v : e.cells[c].cell.vertices) p += v / static_cast<double>(e.cells[c].cell.vertices.size());
    EXPECT_TRUE(all.insert(Pattern(*net, p)).second) << "cell " << c << " repeats a pattern";
    const auto& vs = e.cells[c].cell.vertices;
    double room = 1e300;
    for (size_t k = 0; k < vs.size(); ++k) {
      const Eigen::Vector2d a = vs[k], d = vs[(k + 1) % vs.size()] - a;
      room = std::min(room, std::abs(d.x() * (p.y() - a.y()) - d.y() * (p.x() - a.x())) / d.norm());
    }
    widest_missed = std::max(widest_missed, room);
  }
  EXPECT_EQ(all.size(), e.cells.size());
  EXPECT_LT(widest_missed, h / std::sqrt(2.0));
  RecordProperty("lattice_patterns", std::to_string(patterns.size()));
  RecordProperty("regions", std::to_string(e.cells.size()));
  // The cells cover the tile exactly once: their areas sum to its area.
  double area = 0;
  for (const Region& g : e.cells) area += ProvedConvexArea(g.cell.vertices).lo;
  EXPECT_NEAR(area, 9.0, 1e-12);
}

TEST(LinearRegions, EachCellsJacobianAndFormMatchTheForwardMap) {
  for (const char* model : {"tv_small", "tv_uneven", "tv_lognu"}) {
    SCOPED_TRACE(model);
    const auto net = BiLipNet::Load(testing::TestVector(std::string(model) + ".safetensors"));
    const ReluBiLipNetEnclosure enclosure(*net);
    const Enumerated e = Enumerate(*net, enclosure, Square(-0.5, 0.5));
    ASSERT_TRUE(e.complete);
    ASSERT_GT(e.cells.size(), 5u);
    int checked = 0;
    for (const Region& g : e.cells) {
      // The centroid of the vertices and the largest step that stays inside the cell.
      Eigen::Vector2d p = Eigen::Vector2d::Zero();
      for (const auto& v : g.cell.vertices) p += v / static_cast<double>(g.cell.vertices.size());
      double room = 1e300;
      const auto& vs = g.cell.vertices;
      for (size_t k = 0; k < vs.size(); ++k) {
        const Eigen::Vector2d a = vs[k], d = vs[(k + 1) % vs.size()] - a;
        room = std::min(room, std::abs(d.x() * (p.y() - a.y()) - d.y() * (p.x() - a.x())) / d.norm());
      }
      if (room < 1e-6) continue;  // slivers: finite differences would leave the cell
      const double h = room / 4;
      Eigen::Matrix2d fd;
      for (int c = 0; c < 2; ++c) {
        const Eigen::Vector2d step = h * Eigen::Vector2d::Unit(c);
        fd.col(c) = (net->Evaluate(Eigen::VectorXd(p + step)) - net->Evaluate(Eigen::VectorXd(p - step))) / (2 * h);
      }
      const Eigen::Matrix2d G = CellJacobian(g);
      // g is affine on the cell: the differences are exact up to the evaluations' rounding.
      EXPECT_LE((fd - G).norm(), 1e-7 * G.norm() + 1e-9 / h) << "cell at " << p.transpose();
      // The form c + A (x - x0): A is the product, and |g(x) - form| <= error.
      EXPECT_LE((g.A - G).norm(), 1e-12 * G.norm());
      const Eigen::Vector2d x0 = Eigen::Vector2d::Zero();  // the square's centre
      for (const auto& v : vs) {
        const Eigen::Vector2d q = p + 0.999 * (v - p);
        const Eigen::Vector2d form = g.c + g.A * (q - x0);
        EXPECT_LE((net->Evaluate(Eigen::VectorXd(q)) - form).norm(), g.error + 1e-13 * form.norm());
      }
      ++checked;
    }
    EXPECT_GT(checked, static_cast<int>(e.cells.size()) / 2);
  }
}

TEST(LinearRegions, StopsAtTheRegionBudget) {
  const auto net = BiLipNet::Load(testing::TestVector("tv_uneven.safetensors"));
  const ReluBiLipNetEnclosure enclosure(*net);
  const Enumerated all = Enumerate(*net, enclosure, Square(-1, 1));
  ASSERT_TRUE(all.complete);
  const Enumerated cut = Enumerate(*net, enclosure, Square(-1, 1), 3);
  EXPECT_FALSE(cut.complete);
  EXPECT_LT(cut.cells.size(), all.cells.size());
}

}  // namespace
}  // namespace diffeocert::verify::regions
