// Training onto a sphere world: the disk terms' gradient against central
// differences, a short training on an annulus checked by dense sampling, the
// model's "sphere_world" metadata read back, the holes' inner points for a
// non-convex hole, and the configuration's checks.
#include <diffeocert/train/sphere_world_training.h>

#include <gtest/gtest.h>
#include <unistd.h>

#include <array>
#include <cmath>
#include <filesystem>
#include <functional>
#include <limits>
#include <nlohmann/json.hpp>

#include <diffeocert/src/bilipnet.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/safetensors.h>
#include <diffeocert/src/sphere_world.h>
#include <diffeocert/train/bilipnet_gradient.h>
#include <diffeocert/train/trainer.h>

namespace diffeocert::train {
namespace {

using geometry::Location;

// A 4 x 4 square with a 1 x 1 square hole (an annulus), world metres.
const SafeSet& Annulus() {
  static const SafeSet set =
      SafeSet::ParseWkt("POLYGON((0 0, 4 0, 4 4, 0 4, 0 0), (1.5 1.5, 1.5 2.5, 2.5 2.5, 2.5 1.5, 1.5 1.5))", "annulus");
  return set;
}

// Two holes of different sizes, for the pairwise term.
const SafeSet& TwoHoles() {
  static const SafeSet set = SafeSet::ParseWkt(
      "POLYGON((0 0, 4 0, 4 4, 0 4, 0 0), (0.8 0.8, 0.8 1.6, 1.6 1.6, 1.6 0.8, 0.8 0.8), "
      "(2.2 2.2, 2.2 3.4, 3.4 3.4, 3.4 2.2, 2.2 2.2))",
      "two holes");
  return set;
}

TrainConfig AnnulusConfig() {
  TrainConfig c;
  c.depth = 3;
  c.units = {16, 16};
  c.epochs = 400;
  c.batch_size = 128;
  c.peak_learning_rate = 1e-2;
  c.seed = 3;
  c.threads = 2;
  c.safe_set = "annulus";
  c.goal_world = Eigen::Vector2d(0.5, 3.5);
  c.normalization.scale = Eigen::Vector2d::Constant(0.25);
  c.normalization.offset = Eigen::Vector2d::Zero();
  c.data.safe_samples = 1500;
  c.data.boundary_samples = 1500;
  c.data.outside_samples = 300;
  c.data.near_boundary_samples = 300;
  c.data.near_boundary_band = 0.1;
  c.data.seed = 4;
  c.coverage_boundary_samples = 2000;
  c.coverage_grid_step = 0.1;
  c.sphere_world.enabled = true;
  c.sphere_world.margin = 0.02;
  c.sphere_world.weight = 1;
  return c;
}

double CentralDifferenceError(const TrainConfig& c, const BiLipNetParams& p, const LabelledData& d,
                              const SafeSet& set) {
  BiLipNetParams grad;
  EvaluateLoss(c, p, d, &grad, &set);
  const Eigen::VectorXd an = FlattenParams(grad);
  Eigen::VectorXd theta = FlattenParams(p), fd(theta.size());
  const double h = 1e-6;
  for (Eigen::Index i = 0; i < theta.size(); ++i) {
    BiLipNetParams plus = p, minus = p;
    Eigen::VectorXd t = theta;
    t[i] += h;
    UnflattenParams(t, &plus);
    t[i] -= 2 * h;
    UnflattenParams(t, &minus);
    fd[i] = (EvaluateLoss(c, plus, d, nullptr, &set).loss - EvaluateLoss(c, minus, d, nullptr, &set).loss) / (2 * h);
  }
  return (fd - an).norm() / an.norm();
}

LossTerms AllTerms(const TrainConfig& c, const BiLipNetParams& p, const LabelledData& d, const SafeSet& set) {
  const PreparedData prep = PrepareData(c, d, &set);
  std::vector<int> idx(prep.x.cols());
  for (size_t i = 0; i < idx.size(); ++i) idx[i] = static_cast<int>(i);
  BatchIndices b;
  b.loss = idx.data();
  b.loss_count = static_cast<int>(idx.size());
  return LossAndGradient(DifferentiableBiLipNet(p), c, prep, nullptr, b, nullptr, false);
}

// A small network and few samples: loss and gradient checks, not training.
TrainConfig SmallTwoHoleConfig() {
  TrainConfig c = AnnulusConfig();
  c.depth = 2;
  c.units = {4, 3};
  c.data.safe_samples = 60;
  c.data.boundary_samples = 60;
  c.data.outside_samples = 20;
  c.data.near_boundary_samples = 20;
  return c;
}

TEST(SphereWorldTraining, LossGradientMatchesCentralDifferences) {
  TrainConfig c = SmallTwoHoleConfig();
  const LabelledData d = MakeTrainingData(c, TwoHoles());
  const BiLipNetParams p = InitialParams(c, 1);
  // Small disks: the hole samples lie outside theirs (the inside term acts);
  // large disks: safe samples inside them, disks overlapping and leaving the
  // ball (the outside term and P_disks act). Each term is checked active.
  for (double scale : {0.3, 300.0}) {
    SCOPED_TRACE(scale);
    c.sphere_world.radius_scale = scale;
    c.sphere_world.weight = 1.7;
    const PreparedData prep = PrepareData(c, d, &TwoHoles());
    ASSERT_EQ(prep.disk_radius.size(), 2);
    int in_holes = 0;
    for (int k : prep.disk) in_holes += k >= 0;
    EXPECT_GT(in_holes, 20);
    TrainConfig off = c;
    off.sphere_world.enabled = false;
    const LossTerms on = AllTerms(c, p, d, TwoHoles()), base = AllTerms(off, p, d, TwoHoles());
    if (scale < 1) {
      EXPECT_GT(on.unsafe, 0);
      EXPECT_NE(on.unsafe, base.unsafe);  // the hole samples' terms replace the ball's
    } else {
      EXPECT_GT(on.disks, 0);  // disks overlapping or leaving the ball
      // Safe samples inside a disk's rho + margin (the outside term acts).
      const DifferentiableBiLipNet net(p);
      const Eigen::MatrixXd z = net.Evaluate(prep.x), centers = net.Evaluate(prep.disk_points);
      int near = 0;
      for (int i : prep.safe_index)
        for (int k = 0; k < 2; ++k) near += (z.col(i) - centers.col(k)).norm() < prep.disk_radius[k] + prep.disk_margin;
      EXPECT_GT(near, 5);
    }
    EXPECT_LT(CentralDifferenceError(c, p, d, TwoHoles()), 1e-5);
  }
}

// P_disks takes the disks the model will record: each radius grown to its
// ring's reach (vertices and edge midpoints) plus the margin. Checked against
// the closed form for two disks, evaluated here from the rings themselves,
// and by central differences with every other term weighted 0. The planned
// disks are disjoint and inside the ball (the penalty on them alone, the old
// one, is 0), the recorded ones are not.
TEST(SphereWorldTraining, DiskPenaltyTakesTheRecordedRadiiAndMatchesTheClosedForm) {
  TrainConfig c = SmallTwoHoleConfig();
  c.sphere_world.radius_scale = 0.3;
  c.sphere_world.weight = 1.7;
  c.sphere_world.margin = 0.01;
  c.safe_weight = 0;  // P_disks alone
  c.unsafe_weight = 0;
  c.normalization.scale = Eigen::Vector2d::Constant(0.02);  // rings large in z: they outgrow their disks
  const LabelledData d = MakeTrainingData(c, TwoHoles());
  const BiLipNetParams p = InitialParams(c, 1);
  const PreparedData prep = PrepareData(c, d, &TwoHoles());
  ASSERT_EQ(prep.disk_radius.size(), 2);
  const DifferentiableBiLipNet net(p);
  auto image = [&](const Eigen::Vector2d& x) -> Eigen::Vector2d {
    return net.Evaluate(c.normalization.ToModel(Eigen::MatrixXd(x))).col(0);
  };
  const Eigen::Vector2d goal = image(c.goal_world);
  const double m = c.sphere_world.margin, w = c.sphere_world.weight, R = 2;
  std::array<Eigen::Vector2d, 2> center;
  std::array<double, 2> reach{}, radius{};
  for (int h = 0; h < 2; ++h) {
    const auto& ring = TwoHoles().polygons()[0].holes[h].vertices;
    center[h] = image(prep.sphere_plan.holes[h].hole_world);
    for (size_t i = 0; i < ring.size(); ++i) {
      const Eigen::Vector2d a = ring[i], b = ring[(i + 1) % ring.size()];
      reach[h] = std::max({reach[h], (image(a) - center[h]).norm(), (image(0.5 * (a + b)) - center[h]).norm()});
    }
    radius[h] = std::max(prep.disk_radius[h], reach[h] + m);
    EXPECT_GT(reach[h] + m, prep.disk_radius[h]) << "hole " << h << ": the ring must outgrow its planned disk";
  }
  auto hinge2 = [](double v) { return v > 0 ? v * v : 0.0; };
  const double dist = (center[0] - center[1]).norm();
  // Pairs, inside the ball, the goal's image outside each disk.
  auto penalty = [&](double r0, double r1) {
    double sum = hinge2(r0 + r1 + m - dist);
    for (int h = 0; h < 2; ++h) {
      const double r = h == 0 ? r0 : r1, to_goal = (center[h] - goal).norm();
      sum += hinge2(to_goal + r + m - R) + hinge2(r + m - to_goal);
    }
    return sum;
  };
  const double planned = penalty(prep.disk_radius[0], prep.disk_radius[1]);
  EXPECT_EQ(planned, 0) << "the planned disks should be disjoint, inside the ball and off the goal";
  const double expected = w * penalty(radius[0], radius[1]);
  EXPECT_GT(radius[0] + radius[1] + m, dist) << "the recorded disks should overlap";
  const LossTerms t = AllTerms(c, p, d, TwoHoles());
  EXPECT_GT(t.disks, 0);
  EXPECT_NEAR(t.disks, expected, 1e-12 * expected);
  EXPECT_EQ(t.safe, 0);
  EXPECT_EQ(t.unsafe, 0);
  EXPECT_EQ(EvaluateLoss(c, p, d, nullptr, &TwoHoles()).loss, t.disks);
  EXPECT_LT(CentralDifferenceError(c, p, d, TwoHoles()), 1e-5);

  // The ramp's share scales P_disks (and only it) linearly.
  {
    BatchIndices all;
    std::vector<int> idx(prep.x.cols());
    for (size_t i = 0; i < idx.size(); ++i) idx[i] = static_cast<int>(i);
    all.loss = idx.data();
    all.loss_count = static_cast<int>(idx.size());
    all.disks_share = 0.25;
    const LossTerms quarter = LossAndGradient(net, c, prep, nullptr, all, nullptr, false);
    EXPECT_NEAR(quarter.disks, 0.25 * t.disks, 1e-12 * t.disks);
  }

  // "planned" (models/room-sphere-world's recipe): radii from sqrt(area / pi),
  // P_disks on them alone (no ring reach, no goal term): 0 here.
  TrainConfig old = c;
  old.sphere_world.disk_penalty = "planned";
  const PreparedData prep_old = PrepareData(old, d, &TwoHoles());
  EXPECT_EQ(prep_old.probe_points.cols(), 0);
  EXPECT_FALSE(prep_old.disks_as_recorded);
  double old_expected = hinge2(prep_old.disk_radius[0] + prep_old.disk_radius[1] + m - dist);
  for (int h = 0; h < 2; ++h) old_expected += hinge2((center[h] - goal).norm() + prep_old.disk_radius[h] + m - R);
  EXPECT_EQ(AllTerms(old, p, d, TwoHoles()).disks, w * old_expected);
  EXPECT_EQ(old_expected, 0);
  // Its radii: the smaller of the equal-area radius and the labels' room
  // across the hole times sqrt(area / pi); "recorded" takes the ring's reach
  // (>= sqrt(area / pi) for a ring around hole_world), so never smaller.
  for (int h = 0; h < 2; ++h) EXPECT_LE(prep_old.disk_radius[h], prep.disk_radius[h]) << h;
}

TEST(SphereWorldTraining, PenaltyRampRisesLinearlyOverItsEpochs) {
  // 4 steps per epoch, a ramp of 2 epochs: 1/8, 2/8, ..., 1 from the 8th step on.
  EXPECT_EQ(DiskPenaltyShare(2, 1, 0, 4), 0.125);
  EXPECT_EQ(DiskPenaltyShare(2, 1, 3, 4), 0.5);
  EXPECT_EQ(DiskPenaltyShare(2, 2, 2, 4), 0.875);
  EXPECT_EQ(DiskPenaltyShare(2, 2, 3, 4), 1.0);
  EXPECT_EQ(DiskPenaltyShare(2, 7, 0, 4), 1.0);
  EXPECT_EQ(DiskPenaltyShare(0, 1, 0, 4), 1.0);  // no ramp
}

TEST(SphereWorldTraining, DisabledLeavesTheLossUnchangedBitForBit) {
  TrainConfig c = AnnulusConfig();
  c.sphere_world.enabled = false;
  c.depth = 2;
  c.units = {4};
  c.data.safe_samples = 60;
  c.data.boundary_samples = 60;
  const LabelledData d = MakeTrainingData(c, Annulus());
  const BiLipNetParams p = InitialParams(c, 2);
  BiLipNetParams g1, g2;
  const LossBreakdown a = EvaluateLoss(c, p, d, &g1), b = EvaluateLoss(c, p, d, &g2, &Annulus());
  EXPECT_EQ(a.loss, b.loss);
  EXPECT_EQ(FlattenParams(g1), FlattenParams(g2));
}

TEST(SphereWorldTraining, ShortTrainingMapsTheHoleIntoItsDiskAndKeepsSafeSamplesOut) {
  const TrainConfig c = AnnulusConfig();
  const LabelledData d = MakeTrainingData(c, Annulus());
  TrainOptions o;
  o.set = &Annulus();
  const TrainResult r = Train(c, d, o);
  ASSERT_EQ(r.sphere_world.disks.size(), 1u);
  const SphereWorldDisk& disk = r.sphere_world.disks[0];
  // Equal-area radius: 2 sqrt(1 / 16) = 0.5; the labels' room across the hole
  // is smaller; the trained radius is grown only where the ring reaches beyond
  // rho - margin.
  EXPECT_DOUBLE_EQ(PlanSphereWorld(c.sphere_world, Annulus()).holes[0].radius, 0.5);
  const PreparedData prep = PrepareData(c, d, &Annulus());
  EXPECT_LT(prep.disk_radius[0], 0.5);
  EXPECT_GE(disk.radius, prep.disk_radius[0]);
  const BiLipNet net(BiLipNetParams::FromTensorFile(ModelTensorFile(r), "annulus model"));
  // Dense sampling (1 mm on the rings, 2 cm grid).
  const SphereWorldSample s =
      SampleSphereWorld(net, Annulus(), c.normalization, c.goal_world, r.sphere_world, 0.001, 0.02);
  ASSERT_EQ(s.disks.size(), 1u);
  EXPECT_GT(s.ring_points, 16000);
  EXPECT_EQ(s.unassigned_holes, 0);
  EXPECT_GT(s.disks[0].margin(), 0) << "hole ring leaves its disk: max |g - c| " << s.disks[0].ring_max;
  EXPECT_GT(s.ball_margin, 0) << "outer ring min " << s.outer_min << ", disk extent " << s.disks[0].extent;
  // Safe samples by distance from the hole: the share that maps into the
  // disk, against the same run without the sphere world (the disk then has
  // the same radius around that map's image of the hole point).
  const SafeSet hole = SafeSet::ParseWkt("POLYGON((1.5 1.5, 2.5 1.5, 2.5 2.5, 1.5 2.5, 1.5 1.5))", "hole");
  auto shares = [&](const DiffeoMap& map, const SphereWorldDisk& dk) {
    std::array<int, 3> in{}, all{};
    for (Eigen::Index i = 0; i < d.points.cols(); ++i) {
      if (d.label[i] != LabelledData::kSafe) continue;
      const Eigen::Vector2d x = d.points.col(i);
      const double dist = hole.DistanceToBoundary(x);
      const int band = dist < 0.1 ? 0 : dist < 0.3 ? 1 : 2;
      Eigen::MatrixXd z;
      map.Evaluate(c.normalization.ToModel(Eigen::MatrixXd(x)), &z);
      ++all[band];
      in[band] += (Eigen::Vector2d(z.col(0)) - dk.center).norm() <= dk.radius;
    }
    return std::array<double, 3>{double(in[0]) / all[0], double(in[1]) / all[1], double(in[2]) / all[2]};
  };
  const auto with = shares(net, disk);
  TrainConfig off = c;
  off.sphere_world.enabled = false;
  const TrainResult r_off = Train(off, d, o);
  // The log's disk fields: on a sphere-world run only, and the last entry's
  // room to the ball is that of the recorded disk (float32 weights there).
  ASSERT_FALSE(r.log.empty());
  const EpochLog& last = r.log.back();
  EXPECT_GE(last.loss_disks, 0);
  EXPECT_EQ(last.disk_min_gap, std::numeric_limits<double>::infinity());  // one disk: no pair
  EXPECT_NEAR(last.disk_ball_room, 2 - (disk.center - s.goal_image).norm() - disk.radius, 1e-5);
  EXPECT_TRUE(std::isnan(r_off.log.back().loss_disks));
  EXPECT_TRUE(std::isnan(r_off.log.back().disk_ball_room));
  EXPECT_EQ(EpochLogJson(r_off.log.back()).find("disk"), std::string::npos);
  const BiLipNet net_off(BiLipNetParams::FromTensorFile(ModelTensorFile(r_off), "single-ball model"));
  SphereWorldDisk disk_off = disk;
  Eigen::MatrixXd z_off;
  net_off.Evaluate(c.normalization.ToModel(Eigen::MatrixXd(disk.hole_world)), &z_off);
  disk_off.center = z_off.col(0);
  const auto without = shares(net_off, disk_off);  // for the message
  const std::string both = "with " + std::to_string(with[0]) + " " + std::to_string(with[1]) + " " +
                           std::to_string(with[2]) + ", without " + std::to_string(without[0]) + " " +
                           std::to_string(without[1]) + " " + std::to_string(without[2]);
  // A short run of a small net keeps the safe samples beyond 0.3 m from the
  // hole out of its disk (all but a few per cent); nearer ones it loses
  // (measured: most of those within 0.3 m map inside), as the single ball
  // loses a band along the walls.
  EXPECT_LT(with[2], 0.06) << both;
  // Most of the annulus maps into Z; the single ball of the same map (the
  // hole's ring then bounds it) covers far less.
  EXPECT_GT(s.coverage, 0.8);
  EXPECT_GT(s.coverage, 4 * s.coverage_single_ball);
  // The single-ball run's own ball covers the annulus only around the goal
  // (its slit aside, the hole's ring bounds it).
  const SphereWorldSample s_off =
      SampleSphereWorld(net_off, Annulus(), c.normalization, c.goal_world, SphereWorld{}, 0.001, 0.02);
  EXPECT_LT(s_off.coverage_single_ball, s.coverage);
}

TEST(SphereWorldTraining, ModelMetadataParsesBackToTheTrainersDisks) {
  TrainConfig c = AnnulusConfig();
  c.epochs = 2;
  c.data.safe_samples = 200;
  c.data.boundary_samples = 200;
  const LabelledData d = MakeTrainingData(c, TwoHoles());
  TrainOptions o;
  o.set = &TwoHoles();
  const TrainResult r = Train(c, d, o);
  const std::string path =
      (std::filesystem::temp_directory_path() / ("sphere_world_meta_" + std::to_string(::getpid()) + ".safetensors"))
          .string();
  WriteModel(path, r);
  const auto net = BiLipNet::Load(path);
  std::filesystem::remove(path);
  const auto& meta = net->params().metadata;
  ASSERT_TRUE(meta.count("sphere_world"));
  const SphereWorld back = ParseSphereWorldJson(meta.at("sphere_world"), "model");
  const SphereWorldPlan plan = PlanSphereWorld(c.sphere_world, TwoHoles());
  const PreparedData prep = PrepareData(c, d, &TwoHoles());
  ASSERT_EQ(back.disks.size(), 2u);
  ASSERT_EQ(r.sphere_world.disks.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_EQ(back.disks[i].center, r.sphere_world.disks[i].center);
    EXPECT_GE(back.disks[i].radius, prep.disk_radius[i]);  // the trainer's planned radius (labels'), or grown
    EXPECT_EQ(back.disks[i].hole_world, plan.holes[i].hole_world);
    // The centre is the file's own image of the hole point (to rounding: a
    // batch of one point may sum in another order).
    Eigen::MatrixXd z;
    net->Evaluate(c.normalization.ToModel(Eigen::MatrixXd(back.disks[i].hole_world)), &z);
    EXPECT_LT((Eigen::Vector2d(z.col(0)) - back.disks[i].center).norm(), 1e-12);
    EXPECT_EQ(TwoHoles().Locate(back.disks[i].hole_world), Location::kOutside);
  }
  // Equal-area radii: 2 sqrt(0.64 / 16) and 2 sqrt(1.44 / 16).
  EXPECT_NEAR(plan.holes[0].radius, 0.4, 1e-12);
  EXPECT_NEAR(plan.holes[1].radius, 0.6, 1e-12);
  // Every recorded disk holds its ring's image with the margin (dense sampling, 1 mm).
  const SphereWorldSample s = SampleSphereWorld(*net, TwoHoles(), c.normalization, c.goal_world, back, 0.001, 0.1);
  for (const auto& d : s.disks) EXPECT_GT(d.margin(), 0.9 * c.sphere_world.margin) << d.ring_max;
  // The recorded configuration says sphere world; reading it back gives the same run.
  const TrainConfig recorded = TrainConfigFromJson(meta.at("diffeocert_train_config"), "model");
  EXPECT_TRUE(recorded.sphere_world.enabled);
  EXPECT_EQ(recorded.sphere_world.margin, c.sphere_world.margin);
  EXPECT_EQ(RecordedTrainConfigJson(recorded), RecordedTrainConfigJson(c));
}

TEST(SphereWorldTraining, HolePointIsInsideANonConvexHole) {
  // A thin L whose centroid (2.8, 2.8) lies outside it.
  const std::vector<Point2> l = {{0, 0}, {0, 10}, {1, 10}, {1, 1}, {10, 1}, {10, 0}};
  Point2 centroid = Point2::Zero();
  double area = 0;
  for (size_t i = 0; i < l.size(); ++i) {
    const Point2 &a = l[i], &b = l[(i + 1) % l.size()];
    const double cross = a.x() * b.y() - b.x() * a.y();
    area += cross / 2;
    centroid += cross * (a + b) / 6;
  }
  centroid /= area;
  const SafeSet region =
      SafeSet::FromPolygons({geometry::PolygonWithHoles{geometry::Ring{{l.rbegin(), l.rend()}}, {}}}, "L");
  EXPECT_EQ(region.Locate(centroid), Location::kOutside) << centroid.transpose();
  const Point2 p = RingInteriorPoint(l, "L");
  EXPECT_EQ(region.Locate(p), Location::kInside) << p.transpose();
  EXPECT_GE(region.DistanceToBoundary(p), 0.45);  // the arms are 1 wide: about their middle
  // As a hole of a room: the disk's hole_world is in the hole, not in the room.
  const SafeSet room = SafeSet::ParseWkt(
      "POLYGON((-5 -5, 15 -5, 15 15, -5 15, -5 -5), (0 0, 0 10, 1 10, 1 1, 10 1, 10 0, 0 0))", "room");
  const SphereWorldPlan plan = PlanSphereWorld(SphereWorldOptions{true, 0.01, 1, 1}, room);
  ASSERT_EQ(plan.holes.size(), 1u);
  EXPECT_EQ(region.Locate(plan.holes[0].hole_world), Location::kInside);
  EXPECT_EQ(room.Locate(plan.holes[0].hole_world), Location::kOutside);
  // A U-shaped hole too (its centroid is in the gap).
  const std::vector<Point2> u = {{0, 0}, {3, 0}, {3, 3}, {2, 3}, {2, 1}, {1, 1}, {1, 3}, {0, 3}};
  const SafeSet ur = SafeSet::FromPolygons({geometry::PolygonWithHoles{geometry::Ring{u}, {}}}, "U");
  EXPECT_EQ(ur.Locate(RingInteriorPoint(u, "U")), Location::kInside);
}

TEST(SphereWorldTraining, SamplesAreAssignedToTheHoleThatHoldsThem) {
  const SphereWorldPlan plan = PlanSphereWorld(SphereWorldOptions{true, 0.01, 1, 1}, TwoHoles());
  Eigen::MatrixXd x(2, 6);
  x << 1.2, 0.8, 2.8, 3.4, 0.5, 2.0,  //
      1.2, 1.0, 2.8, 2.5, 0.5, 2.0;
  const std::vector<int> h = AssignToHoles(plan, x);
  EXPECT_EQ(h, (std::vector<int>{0, 0, 1, 1, -1, -1}));  // inside, on the ring, inside, on the ring, safe, safe
}

void ExpectError(const std::function<void()>& fn, const std::string& part) {
  try {
    fn();
    ADD_FAILURE() << "no error, expected: " << part;
  } catch (const Error& e) {
    const std::string what = e.what();
    EXPECT_NE(what.find(part), std::string::npos) << what;
    EXPECT_EQ(what.find('\n'), std::string::npos) << what;
  }
}

TEST(SphereWorldTraining, BadSettingsAreRefusedWithOneLine) {
  auto read = [](const std::string& text) { return [text] { TrainConfigFromJson(text, "c.json"); }; };
  ExpectError(read("{\"sphere_world\": {\"margin\": 0}}"),
              "c.json: train config: sphere_world.margin: must be finite and > 0");
  ExpectError(read("{\"sphere_world\": {\"margin\": -0.1}}"), "sphere_world.margin: must be finite and > 0");
  ExpectError(read("{\"sphere_world\": {\"weight\": -1}}"), "sphere_world.weight: must be finite and >= 0");
  ExpectError(read("{\"sphere_world\": {\"radius_scale\": 0}}"), "sphere_world.radius_scale: must be finite and > 0");
  ExpectError(read("{\"sphere_world\": {\"penalty_ramp_epochs\": -1}}"),
              "sphere_world.penalty_ramp_epochs: must be >= 0");
  ExpectError(read("{\"sphere_world\": {\"disk_penalty\": \"area\"}}"),
              "sphere_world.disk_penalty: expected \"recorded\" or \"planned\"");
  ExpectError(read("{\"sphere_world\": {\"enabled\": \"yes\"}}"),
              "c.json: sphere_world.enabled: expected true or false");
  ExpectError(read("{\"sphere_world\": {\"disks\": []}}"), "c.json: sphere_world.disks: unknown key");
  ExpectError(read("{\"sphere_world\": true}"), "c.json: sphere_world: expected an object");
  // Set-dependent: a margin not below a radius; a set without holes; no set.
  ExpectError(
      [] {
        PlanSphereWorld(SphereWorldOptions{true, 0.5, 1, 1}, Annulus());
      },
      "train config: sphere_world.margin: 0.5 is not below the disk radius 0.5 of annulus: polygon 0 hole 0");
  ExpectError(
      [] {
        PlanSphereWorld(SphereWorldOptions{true, 0.01, 1, 1}, SafeSet::Corridor());
      },
      "corridor: sphere_world: the safe set has no holes");
  TrainConfig c = AnnulusConfig();
  const LabelledData d = MakeTrainingData(c, Annulus());
  ExpectError([&] { PrepareData(c, d, nullptr); },
              "train config: sphere_world: training onto disks needs the safe set");
}

}  // namespace
}  // namespace diffeocert::train
