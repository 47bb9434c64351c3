// plan --certificate on a sphere-world certificate (issue 26, "Planning in Z"):
// the room with its pillars (examples/room_pillars.geojson) certified with the
// 3 disks of models/room-sphere-world.safetensors. A pair on either side of
// the square pillar is planned along Z's shortest path: every sample lies in
// the safe set (its point-in-polygon, and the pillar's square in closed form),
// the plan arrives, and its path is shorter than the single-ball model's
// (models/room-single-ball.safetensors, same training budget) for the same
// pair. A tampered disk radius is refused with 65, a flow without a
// sphere-world form with 64, a point whose image is inside a disk with 1;
// --closed-loop integrates the navigation-function feedback.
#include <gtest/gtest.h>

#include <algorithm>

#include <cmath>

#include <nlohmann/json.hpp>

#include "tests/cli/cli_run.h"
#include <diffeocert/geometry/safe_set.h>

namespace diffeocert::testing {
namespace {

const std::string kSource = DIFFEOCERT_SOURCE_DIR;
const std::string kRoom = kSource + "/examples/room_pillars.geojson";

std::string Certify(const std::string& model, const std::string& name) {
  const std::string json = TempDir() + "/" + name;
  const CliRun c =
      Diffeocert("certify --model " + kSource + "/models/" + model + " --safe-set " + kRoom +
                 " --no-coverage --no-local-bounds --no-figures --no-search --reproducible --json " + json);
  EXPECT_EQ(c.code, 0) << c.err;
  return json;
}

nlohmann::json ReadJson(const std::string& path) { return nlohmann::json::parse(Slurp(path)); }

const char* kPair = " --start=-5.5,2 --goal=-2.5,2";  // either side of the square pillar [-4.5, -3.5] x [1.5, 2.5]

TEST(SphereWorldPlanCli, PlansAroundThePillarInsideTheSafeSetAndShorterThanTheSingleBall) {
  const std::string sphere = Certify("room-sphere-world.safetensors", "room-sphere.json");
  const std::string ball = Certify("room-single-ball.safetensors", "room-ball.json");
  ASSERT_EQ(ReadJson(sphere)["properties"]["sphere_world"]["disks"].size(), 3u);

  const std::string out = TempDir() + "/plan-sphere.json", csv = TempDir() + "/plan-sphere.csv",
                    svg = TempDir() + "/plan-sphere.svg";
  const CliRun p = Diffeocert("plan --certificate " + sphere + kPair + " --reproducible --json " + out + " --csv " +
                              csv + " --svg " + svg);
  ASSERT_EQ(p.code, 0) << p.err;
  const nlohmann::json j = ReadJson(out);
  EXPECT_EQ(j["safe_by"], "certificate");
  EXPECT_EQ(j["z_path"], "sphere-world shortest path");
  EXPECT_EQ(j["certificate"]["reproved"]["sphere_world_disks"], 3);
  EXPECT_EQ(j["sphere_world"]["disks"].size(), 3u);
  const nlohmann::json& pair = j["pairs"][0];
  ASSERT_FALSE(pair["arrival_time"].is_null());
  // Independently of the plan's own count: every sample in the room, outside the pillars.
  const geometry::SafeSet room = geometry::SafeSet::ReadFile(kRoom);
  ASSERT_GT(j["x_world"].size(), 100u);
  int64_t passed_square = 0;
  for (const auto& x : j["x_world"]) {
    const Eigen::Vector2d p2(x[0].get<double>(), x[1].get<double>());
    EXPECT_EQ(room.Locate(p2), geometry::Location::kInside) << p2.transpose();
    EXPECT_FALSE(p2.x() >= -4.5 && p2.x() <= -3.5 && p2.y() >= 1.5 && p2.y() <= 2.5) << p2.transpose();
    passed_square += p2.x() > -3.5;
  }
  EXPECT_GT(passed_square, 0);  // it went round, not back
  const auto& last = j["x_world"].back();
  EXPECT_NEAR(last[0].get<double>(), -2.5, 1e-3);
  EXPECT_NEAR(last[1].get<double>(), 2.0, 1e-3);
  EXPECT_EQ(Lines(Slurp(csv)), 1 + static_cast<int>(j["x_world"].size()));
  EXPECT_NE(Slurp(svg).find("safe by certificate"), std::string::npos);

  // The single ball for the same pair: straight in its z, a longer path.
  const std::string out_ball = TempDir() + "/plan-ball.json";
  const CliRun b = Diffeocert("plan --certificate " + ball + kPair + " --reproducible --json " + out_ball);
  ASSERT_EQ(b.code, 0) << b.err;
  const nlohmann::json jb = ReadJson(out_ball);
  EXPECT_FALSE(jb.contains("z_path"));  // the no-disk plan is unchanged
  const double sphere_length = pair["path_length"].get<double>(), ball_length = jb["pairs"][0]["path_length"];
  const double geodesic = pair["geodesic"].get<double>();
  // Measured: 3.454 (sphere world) vs 4.17 (single ball), geodesic 3.236.
  EXPECT_GE(sphere_length, geodesic * (1 - 1e-9));
  EXPECT_LT(sphere_length, 0.9 * ball_length);
}

TEST(SphereWorldPlanCli, TamperedDiskRefusedAndFlowsWithoutASphereWorldForm) {
  const std::string sphere = Certify("room-sphere-world.safetensors", "room-sphere-2.json");
  nlohmann::json c = ReadJson(sphere);
  const double rho = c["properties"]["sphere_world"]["disks"][0]["radius"].get<double>();
  c["properties"]["sphere_world"]["disks"][0]["radius"] = 0.5 * rho;
  const std::string tampered = Write("tampered-disk.json", c.dump(1));
  const CliRun t = Diffeocert("plan --certificate " + tampered + kPair + " --json " + TempDir() + "/t.json");
  EXPECT_EQ(t.code, 65) << t.err;
  EXPECT_NE(t.err.find(tampered + ": properties.sphere_world.disks[0].radius: "), std::string::npos) << t.err;
  EXPECT_NE(t.err.find("is not proved now"), std::string::npos) << t.err;
  EXPECT_EQ(Lines(t.err), 1) << t.err;

  const CliRun gf =
      Diffeocert("plan --certificate " + sphere + kPair + " --compare-gradient-flow --json " + TempDir() + "/c.json");
  EXPECT_EQ(gf.code, 64) << gf.err;
  EXPECT_NE(gf.err.find("--compare-gradient-flow has no sphere-world form"), std::string::npos) << gf.err;
}

// --closed-loop on a sphere world: the navigation-function feedback
// (planner/sphere_world_feedback.h) integrated from the start, checked here
// independently: every sample of its path in the room and outside the square
// pillar (closed form), its end at the goal, and the certificate's statement
// of what is proved (forward invariance) and what is only measured
// (convergence). Its exponent is refused outside that use.
TEST(SphereWorldPlanCli, ClosedLoopNavigationFeedbackStaysInTheRoomAndArrives) {
  const std::string sphere = Certify("room-sphere-world.safetensors", "room-sphere-4.json");
  const std::string out = TempDir() + "/plan-feedback.json";
  const CliRun p =
      Diffeocert("plan --certificate " + sphere + kPair + " --closed-loop --t-final 40 --reproducible --json " + out);
  ASSERT_EQ(p.code, 0) << p.err;
  const nlohmann::json j = ReadJson(out);
  ASSERT_TRUE(j.contains("closed_loop")) << j.dump(1).substr(0, 2000);
  EXPECT_NE(j["closed_loop"]["proved"].get<std::string>().find("forward invariance"), std::string::npos);
  EXPECT_NE(j["closed_loop"]["not_proved"].get<std::string>().find("convergence"), std::string::npos);
  EXPECT_EQ(j["closed_loop"]["exponent"], 8.0);
  const geometry::SafeSet room = geometry::SafeSet::ReadFile(kRoom);
  const nlohmann::json& path = j["closed_loop_x_world"];
  ASSERT_EQ(path.size(), j["x_world"].size());
  int64_t passed_square = 0;
  for (const auto& x : path) {
    const Eigen::Vector2d p2(x[0].get<double>(), x[1].get<double>());
    EXPECT_EQ(room.Locate(p2), geometry::Location::kInside) << p2.transpose();
    EXPECT_FALSE(p2.x() >= -4.5 && p2.x() <= -3.5 && p2.y() >= 1.5 && p2.y() <= 2.5) << p2.transpose();
    passed_square += p2.x() > -3.5;
  }
  EXPECT_GT(passed_square, 0);
  const auto& last = path.back();
  const double final_distance = std::hypot(last[0].get<double>() + 2.5, last[1].get<double>() - 2.0);
  EXPECT_NEAR(j["pairs"][0]["closed_loop"]["final_distance"].get<double>(), final_distance, 1e-12);
  EXPECT_LT(final_distance, 1e-2);
  EXPECT_EQ(j["pairs"][0]["closed_loop"]["samples_outside_safe_set"], 0);
  EXPECT_EQ(j["summary"]["closed_loop_samples_outside_safe_set"], 0);

  // At a top speed: the feedback scaled by min(1, V / |f|), observed at the
  // plan's re-timed samples: in the room, past the pillar, at most V between
  // samples, at the goal by the end.
  const std::string slow = TempDir() + "/plan-feedback-slow.json";
  const CliRun s = Diffeocert("plan --certificate " + sphere + kPair +
                              " --closed-loop --t-final 40 --speed-limit 0.5 --reproducible --json " + slow);
  ASSERT_EQ(s.code, 0) << s.err;
  const nlohmann::json js = ReadJson(slow);
  const nlohmann::json& spath = js["closed_loop_x_world"];
  const nlohmann::json& st = js["t"];
  ASSERT_EQ(spath.size(), st.size());
  double fastest = 0;
  for (size_t k = 0; k < spath.size(); ++k) {
    const Eigen::Vector2d p2(spath[k][0].get<double>(), spath[k][1].get<double>());
    EXPECT_EQ(room.Locate(p2), geometry::Location::kInside) << p2.transpose();
    if (k == 0) continue;
    const Eigen::Vector2d q(spath[k - 1][0].get<double>(), spath[k - 1][1].get<double>());
    fastest = std::max(fastest, (p2 - q).norm() / (st[k].get<double>() - st[k - 1].get<double>()));
  }
  EXPECT_LE(fastest, 0.5 * (1 + 1e-4));
  EXPECT_GT(fastest, 0.4);
  EXPECT_LT(js["pairs"][0]["closed_loop"]["final_distance"].get<double>(), 1e-2);
  EXPECT_EQ(js["summary"]["closed_loop_samples_outside_safe_set"], 0);

  const CliRun no_loop =
      Diffeocert("plan --certificate " + sphere + kPair + " --navigation-exponent 4 --json " + TempDir() + "/n.json");
  EXPECT_EQ(no_loop.code, 64) << no_loop.err;
  EXPECT_NE(no_loop.err.find("--navigation-exponent is the sphere-world feedback's"), std::string::npos);
  const CliRun low = Diffeocert("plan --certificate " + sphere + kPair +
                                " --closed-loop --navigation-exponent 0.5 --json " + TempDir() + "/n.json");
  EXPECT_EQ(low.code, 64) << low.err;
  EXPECT_NE(low.err.find("--navigation-exponent must be a number >= 1, got 0.5"), std::string::npos) << low.err;
  const CliRun shard =
      Diffeocert("plan --certificate " + sphere + kPair + " --closed-loop --shard 1/2 --json " + TempDir() + "/n.json");
  EXPECT_EQ(shard.code, 64) << shard.err;
  EXPECT_NE(shard.err.find("--shard: the sphere-world feedback"), std::string::npos) << shard.err;
}

TEST(SphereWorldPlanCli, ShardsMergeToTheSingleRunsBytes) {
  const std::string sphere = Certify("room-sphere-world.safetensors", "room-sphere-3.json");
  const std::string pts = Write("pts.csv", "x,y\n-5.5,2\n-2.5,2\n0,-5\n5,5\n-6,-6\n");
  const std::string common =
      "plan --certificate " + sphere + " --starts " + pts + " --goals " + pts + " --reproducible";
  const std::string one = TempDir() + "/one.json", p1 = TempDir() + "/p1.json", p2 = TempDir() + "/p2.json",
                    merged = TempDir() + "/merged.json";
  ASSERT_EQ(Diffeocert(common + " --json " + one).code, 0);
  ASSERT_EQ(Diffeocert(common + " --shard 1/2 --json " + p1).code, 0);
  ASSERT_EQ(Diffeocert(common + " --shard 2/2 --json " + p2).code, 0);
  const CliRun m = Diffeocert("merge " + p1 + " " + p2 + " --json " + merged);
  ASSERT_EQ(m.code, 0) << m.err;
  EXPECT_EQ(ReadJson(one)["pairs"].size(), 25u);
  EXPECT_EQ(ReadJson(one)["z_path"], "sphere-world shortest path");
  EXPECT_EQ(Slurp(merged), Slurp(one));
}

}  // namespace
}  // namespace diffeocert::testing
