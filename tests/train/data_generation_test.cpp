// Cost-to-go labels: geodesic labels equal geometry::GeodesicDistance (tested
// against closed forms in tests/geometry/geodesic_test.cpp), RRT labels against
// the geodesic (triangle inequality), sampling.
#include <diffeocert/train/data_generation.h>

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include <diffeocert/src/error.h>

namespace diffeocert::train {
namespace {

using geometry::CorridorScenario;
using geometry::Location;

// The corridor: the box [-8, 8]^2 minus a T-shaped obstacle (stem
// [-2, 2] x [-8, 0], bar [-6, 6] x [0, 4], legs [-6, -4] and [4, 6] x [-4, 0]).
const SafeSet& Corridor() {
  static const SafeSet set = SafeSet::Corridor();
  return set;
}

TEST(DataGenerationTest, GeodesicSamplesAreInsideWithExactLabels) {
  DataGenerationOptions o;
  o.labels = LabelSource::kGeodesic;
  o.safe_samples = 500;
  o.boundary_samples = 300;
  o.outside_samples = 100;
  o.near_boundary_samples = 50;
  o.near_boundary_band = 0.2;
  o.seed = 3;
  const Point2 goal = CorridorScenario::TrainingGoal();
  const LabelledData d = GenerateLabelledData(Corridor(), goal, o);
  ASSERT_EQ(d.size(), 950);
  EXPECT_EQ(d.CountSafe(), 500);
  const GeodesicDistance geo(Corridor(), goal);
  int counts[4] = {0, 0, 0, 0};
  for (int i = 0; i < d.size(); ++i) {
    const Point2 p = d.points.col(i);
    ++counts[d.raw_label[i]];
    switch (d.raw_label[i]) {
      case 0:
        EXPECT_EQ(Corridor().Locate(p), Location::kInside);
        EXPECT_EQ(d.cost[i], geo(p));
        // Never shorter than the straight line.
        EXPECT_GE(d.cost[i], (p - goal).norm() - 1e-12);
        break;
      case 1:
        EXPECT_EQ(Corridor().Locate(p), Location::kOnBoundary);
        break;
      case 2:
        EXPECT_EQ(Corridor().Locate(p), Location::kOutside);
        break;
      case 3:
        EXPECT_EQ(Corridor().Locate(p), Location::kOutside);
        EXPECT_LE(Corridor().DistanceToBoundary(p), 0.2);
        break;
    }
    if (d.label[i] == LabelledData::kUnsafe) {
      EXPECT_TRUE(std::isinf(d.cost[i]));
    }
  }
  EXPECT_EQ(counts[0], 500);
  EXPECT_EQ(counts[1], 300);
  EXPECT_EQ(counts[2], 100);
  EXPECT_EQ(counts[3], 50);
}

TEST(DataGenerationTest, RrtLabelsAreNeverShorterThanGeodesic) {
  DataGenerationOptions o;
  o.labels = LabelSource::kRrt;
  o.safe_samples = 1500;
  o.boundary_samples = 100;
  o.rrt_step = 0.4;
  o.seed = 5;
  const Point2 goal = CorridorScenario::TrainingGoal();
  const LabelledData d = GenerateLabelledData(Corridor(), goal, o);
  ASSERT_EQ(d.CountSafe(), 1500);
  const GeodesicDistance geo(Corridor(), goal);
  double sum_ratio = 0;
  int far = 0;
  for (int i = 0; i < d.size(); ++i) {
    if (d.label[i] != LabelledData::kSafe) continue;
    const Point2 p = d.points.col(i);
    ASSERT_EQ(Corridor().Locate(p), Location::kInside);
    const double g = geo(p);
    EXPECT_GE(d.cost[i], g - 1e-9) << "RRT label below the geodesic at " << p.transpose();
    if (g > 1) {
      sum_ratio += d.cost[i] / g;
      ++far;
    }
  }
  // A tree path is longer than the shortest path, but not absurdly so on average.
  const double mean_ratio = sum_ratio / far;
  std::printf("RRT label / geodesic label, mean over %d samples: %.3f\n", far, mean_ratio);
  EXPECT_LT(mean_ratio, 1.6);
  // The tree reaches the far pockets of the corridor.
  double max_cost = 0;
  for (int i = 0; i < d.size(); ++i)
    if (d.label[i] == LabelledData::kSafe) max_cost = std::max(max_cost, d.cost[i]);
  EXPECT_GT(max_cost, 15.0);
}

TEST(DataGenerationTest, RrtTreeEdgesAreFreeAndCostsAdd) {
  std::mt19937_64 rng(9);
  RrtOptions o;
  o.nodes = 400;
  o.step = 0.5;
  const RrtTree t = GrowRrt(Corridor(), Point2(0, 6), o, rng);
  ASSERT_EQ(t.nodes.size(), 400u);
  EXPECT_EQ(t.parent[0], -1);
  EXPECT_EQ(t.cost[0], 0.0);
  const SetGeometry g(Corridor());
  for (size_t i = 1; i < t.nodes.size(); ++i) {
    const int p = t.parent[i];
    ASSERT_GE(p, 0);
    ASSERT_LT(p, static_cast<int>(i));
    EXPECT_LE((t.nodes[i] - t.nodes[p]).norm(), 0.5 + 1e-12);
    EXPECT_NEAR(t.cost[i], t.cost[p] + (t.nodes[i] - t.nodes[p]).norm(), 1e-12);
    EXPECT_TRUE(g.SegmentInSet(t.nodes[i], t.nodes[p]));
  }
}

TEST(DataGenerationTest, DeterministicForASeed) {
  DataGenerationOptions o;
  o.safe_samples = 200;
  o.boundary_samples = 50;
  o.outside_samples = 20;
  o.seed = 42;
  const Point2 goal(0, 6);
  for (LabelSource s : {LabelSource::kGeodesic, LabelSource::kRrt}) {
    o.labels = s;
    const LabelledData a = GenerateLabelledData(Corridor(), goal, o);
    const LabelledData b = GenerateLabelledData(Corridor(), goal, o);
    EXPECT_EQ(a.points, b.points);
    EXPECT_EQ(a.cost.array().isInf().count(), b.cost.array().isInf().count());
    for (int i = 0; i < a.size(); ++i)
      if (std::isfinite(a.cost[i])) {
        EXPECT_EQ(a.cost[i], b.cost[i]);
      }
    o.seed = 43;
    const LabelledData c = GenerateLabelledData(Corridor(), goal, o);
    EXPECT_NE(a.points, c.points);
    o.seed = 42;
  }
}

TEST(DataGenerationTest, GoalOutsideIsADataError) {
  DataGenerationOptions o;
  try {
    GenerateLabelledData(Corridor(), Point2(0, 2), o);
    ADD_FAILURE() << "no error";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::kDataError);
    EXPECT_NE(std::string(e.what()).find("corridor"), std::string::npos) << e.what();
  }
  EXPECT_EQ(ParseLabelSource("rrt"), LabelSource::kRrt);
  EXPECT_THROW(ParseLabelSource("prm"), Error);
}

}  // namespace
}  // namespace diffeocert::train
