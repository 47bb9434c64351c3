// A map of one's own, as a new user runs it (issue 27): train with no
// configuration file, certify, plan; the errors that name the fix; the
// documented configuration; the shipped recipe unchanged.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <nlohmann/json.hpp>

#include "tests/cli/cli_run.h"
#include <diffeocert/src/parse_number.h>
#include <diffeocert/src/safetensors.h>

namespace diffeocert {
namespace {

using testing::Diffeocert;
using testing::ReadJson;
using testing::Slurp;
using testing::TempDir;
using testing::Write;

// An L-shaped room, 12 x 10 m: box [0, 12] x [0, 10], so the rule gives
// scale 1/12 and offsets (0.5 - 6/12, 0.5 - 5/12) = (0, 1/12).
const char* kLRoom = "POLYGON((0 0, 12 0, 12 4, 4 4, 4 10, 0 10, 0 0))";

TEST(OwnMapCliTest, TrainWithoutAConfigCertifiesAndPlans) {
  const std::string dir = TempDir();
  const std::string map = Write("lroom.wkt", kLRoom);
  const std::string model = dir + "/lroom.safetensors";
  testing::CliRun r = Diffeocert("train --safe-set " + map + " --goal 2,8 --epochs 30 --out " + model);
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json c = nlohmann::json::parse(ReadSafetensors(model).metadata.at("diffeocert_train_config"));
  EXPECT_NEAR(c["normalization"]["scale"][0].get<double>(), 1.0 / 12, 1e-17);
  EXPECT_NEAR(c["normalization"]["scale"][1].get<double>(), 1.0 / 12, 1e-17);
  EXPECT_NEAR(c["normalization"]["offset"][0].get<double>(), 0.0, 1e-16);
  EXPECT_NEAR(c["normalization"]["offset"][1].get<double>(), 1.0 / 12, 1e-16);
  EXPECT_EQ(c["goal_world"], nlohmann::json::array({2.0, 8.0}));
  EXPECT_EQ(c["data"]["box"]["lo"], nlohmann::json::array({0.0, 0.0}));
  EXPECT_EQ(c["data"]["box"]["hi"], nlohmann::json::array({12.0, 10.0}));
  EXPECT_EQ(c["distortion_weight"], 1.0);  // the shipped recipe's
  r = Diffeocert("info --model " + model);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("goal_world  (2, 8) (certify's default centre point)\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("train box   [0, 12] x [0, 10]\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("safe set    " + map + "\n"), std::string::npos) << r.out;
  const std::string cert = dir + "/lroom.cert.json";
  r = Diffeocert("certify --model " + model + " --safe-set " + map + " --no-figures --json " + cert);
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = ReadJson(cert);
  EXPECT_EQ(j["verdict"], "certified");
  EXPECT_EQ(j["normalization"]["source"], "model metadata");
  EXPECT_GT(j["properties"]["coverage"]["proved"]["lower"].get<double>(), 0.5);
  r = Diffeocert("plan --certificate " + cert + " --start 10,2 --goal 2,8 --json " + dir + "/lroom.plan.json");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json p = ReadJson(dir + "/lroom.plan.json");
  EXPECT_EQ(p["safe_by"], "certificate");
  EXPECT_EQ(p["samples_outside_safe_set"], 0);
  EXPECT_LT(p["pairs"][0]["final_error"].get<double>(), 0.01);
}

TEST(OwnMapCliTest, ErrorsNameTheMapsExtentAndTheFix) {
  const std::string map = Write("lroom.wkt", kLRoom);
  const std::string out = TempDir() + "/never.safetensors";
  testing::CliRun r = Diffeocert("train --safe-set " + map + " --out " + out);
  EXPECT_EQ(r.code, 64);
  EXPECT_NE(r.err.find("needs --goal X,Y: a point inside the map (x in [0, 12], y in [0, 10])"), std::string::npos)
      << r.err;
  r = Diffeocert("train --safe-set " + map + " --goal 8,8 --out " + out);  // the L's missing corner
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find("goal (8, 8) from --goal is not inside the safe set " + map +
                       " (its extent: x in [0, 12], y in [0, 10]); pass --goal X,Y"),
            std::string::npos)
      << r.err;
  EXPECT_EQ(testing::Lines(r.err), 1) << r.err;
  r = Diffeocert("train --safe-set " + map + " --goal 8 --out " + out);
  EXPECT_EQ(r.code, 64);
  EXPECT_NE(r.err.find("--goal: expected X,Y"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
}

TEST(OwnMapCliTest, TheWrittenConfigurationTrainsTheSameModel) {
  const std::string dir = TempDir();
  const std::string map = Write("lroom.wkt", kLRoom);
  const std::string cfg = dir + "/lroom.train.json";
  testing::CliRun r = Diffeocert("train --safe-set " + map + " --goal 2,8 --write-config " + cfg);
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = ReadJson(cfg);
  ASSERT_TRUE(j.contains("_doc"));
  EXPECT_EQ(j["_doc"].size(), 56u);  // sphere_world has 4, robot_radius 1
  EXPECT_EQ(j["epochs"], 2000);
  EXPECT_EQ(j["label_power"], 0.5);  // the own-map recipe (train/own_map.h): square-root labels
  EXPECT_EQ(j["distortion_weight"], 1.0);
  r = Diffeocert("train --safe-set " + map + " --goal 2,8 --sphere-world --write-config " + dir + "/sw.json");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(ReadJson(dir + "/sw.json")["label_power"], 1.0);  // a sphere world keeps linear labels
  r = Diffeocert("train --safe-set " + map + " --goal 2,8 --epochs 10 --no-report --out " + dir + "/a.safetensors");
  ASSERT_EQ(r.code, 0) << r.err;
  r = Diffeocert("train --config " + cfg + " --epochs 10 --no-report --out " + dir + "/b.safetensors");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(Slurp(dir + "/a.safetensors"), Slurp(dir + "/b.safetensors"));
}

TEST(OwnMapCliTest, NoConfigIsTheShippedRecipe) {
  // `train --scenario corridor` with no file trains what models/corridor.train.json does.
  const std::string dir = TempDir();
  testing::CliRun r = Diffeocert("train --scenario corridor --epochs 5 --no-report --out " + dir + "/a.safetensors");
  ASSERT_EQ(r.code, 0) << r.err;
  r = Diffeocert("train --config " + testing::SourceDir() +
                 "/models/corridor.train.json --epochs 5 --no-report --out " + dir + "/b.safetensors");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(Slurp(dir + "/a.safetensors"), Slurp(dir + "/b.safetensors"));
}

TEST(OwnMapCliTest, InfoShowsWhatTheModelStores) {
  const std::string model = testing::SourceDir() + "/models/corridor.safetensors";
  testing::CliRun r = Diffeocert("info --model " + model);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("coordinates x_model = (0.0625, 0.0625) * x_world + (0.5, 0.5)\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("goal_world  (0, 6) (certify's default centre point)\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("train box   [-8, 8] x [-8, 8]\n"), std::string::npos) << r.out;
  EXPECT_NE(r.out.find("safe set    corridor\n"), std::string::npos) << r.out;
  const std::string out = TempDir() + "/info.json";
  r = Diffeocert("info --model " + model + " --json " + out);
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json s = ReadJson(out)["stored"];
  EXPECT_EQ(s["normalization"]["scale"], nlohmann::json::array({0.0625, 0.0625}));
  EXPECT_EQ(s["normalization"]["offset"], nlohmann::json::array({0.5, 0.5}));
  EXPECT_EQ(s["goal_world"], nlohmann::json::array({0.0, 6.0}));
  EXPECT_EQ(s["training_box"]["lo"], nlohmann::json::array({-8.0, -8.0}));
  EXPECT_EQ(s["training_box"]["hi"], nlohmann::json::array({8.0, 8.0}));
  EXPECT_EQ(s["safe_set"], "corridor");
  r = Diffeocert("info --model shear");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("goal_world  not stored (certify needs --center-point)\n"), std::string::npos) << r.out;
}

TEST(OwnMapCliTest, CertifyNamesTheModelsDefaultsThatDoNotFitTheMap) {
  // A 20 x 12 m map at x in [10, 30]: the shipped model's training goal (0, 6)
  // is off it, and the map leaves its training box [-8, 8]^2.
  const std::string map = Write("far.wkt", "POLYGON((10 0, 30 0, 30 12, 10 12, 10 0))");
  const std::string model = testing::SourceDir() + "/models/corridor.safetensors";
  const std::string cert = TempDir() + "/far.json";
  testing::CliRun r = Diffeocert("certify --model " + model + " --safe-set " + map + " --no-figures --json " + cert);
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("warning: the centre point (0, 6) comes from the model metadata (training goal) and is not "
                       "inside this safe set (x in [10, 30], y in [0, 12]): pass --center-point X,Y inside it"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("warning: the safe set's bounding box [10, 30] x [0, 12] extends beyond the box the model was "
                       "trained on [-8, 8] x [-8, 8] (model metadata)"),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("violated at radius"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("; the centre came from model metadata (training goal))\n"), std::string::npos) << r.err;
  const nlohmann::json j = ReadJson(cert);
  EXPECT_EQ(j["verdict"], "violated");
  EXPECT_NE(j["explanation"].get<std::string>().find("the centre came from model metadata (training goal)"),
            std::string::npos);
  // A centre given on the command line inside the map: no warning about it.
  r = Diffeocert("certify --model " + model + " --safe-set " + map + " --center-point 20,6 --no-figures --json " +
                 cert);
  EXPECT_EQ(r.err.find("warning: the centre point"), std::string::npos) << r.err;
  // The corridor: no warning at all.
  r = Diffeocert("certify --model " + model + " --scenario corridor --no-figures --no-local-bounds --json " + cert);
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err.find("warning"), std::string::npos) << r.err;
}

TEST(OwnMapCliTest, LowCoverageSaysWhatItMeansAndWhatToDo) {
  // The shipped corridor model on a 16 m room with a pillar: certified, but X'
  // covers 61.2% of the room (proved lower bound 0.6134...).
  const std::string dir = TempDir();
  const std::string model = testing::SourceDir() + "/models/corridor.safetensors";
  const std::string room = testing::SourceDir() + "/examples/room_with_pillar.geojson";
  testing::CliRun r =
      Diffeocert("certify --model " + model + " --safe-set " + room + " --center-point 0,6 --no-figures --json " + dir +
                 "/room.json --markdown " + dir + "/room.md --html " + dir + "/room.html");
  EXPECT_EQ(r.code, 0) << r.err;  // the exit code stays the safety verdict
  const std::string low =
      "low coverage: X' covers at least 61.2% of the safe set, below 80.0% (the default 80%): the robot is certified "
      "only for starts and goals inside X', and up to 38.8% of this map lies outside it. Retrain on this map with its "
      "goal (diffeocert train --safe-set MAP --goal X,Y), use a sphere-world model where the map has holes, or a "
      "larger "
      "model";
  EXPECT_NE(r.err.find("(every boundary point maps at distance >= 2.5224528672164945); " + low), std::string::npos)
      << r.err;
  const double lower = ReadJson(dir + "/room.json")["properties"]["coverage"]["proved"]["lower"];
  EXPECT_GE(lower, 0.612);
  EXPECT_LT(lower, 0.613);
  EXPECT_NE(Slurp(dir + "/room.md").find("**Low coverage:** X' covers at least 61.2% of the safe set, below 80.0%"),
            std::string::npos);
  EXPECT_NE(Slurp(dir + "/room.html")
                .find("<p class=\"coverage coverage-low\" id=\"coverage-advice\"><strong>Low "
                      "coverage:</strong> X&#39; covers at least 61.2% of the safe set"),
            std::string::npos);
  // A gate the room passes is the threshold: no warning; one it fails sets the exit code.
  r = Diffeocert("certify --model " + model + " --safe-set " + room + " --min-coverage 0.5 --no-figures --json " + dir +
                 "/room.json");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("; X' covers at least 61.2% of the safe set\n"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("low coverage"), std::string::npos) << r.err;
  r = Diffeocert("certify --model " + model + " --safe-set " + room + " --min-coverage 0.7 --no-figures --json " + dir +
                 "/room.json");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("low coverage: X' covers at least 61.2% of the safe set, below 70.0% (the min_coverage gate)"),
            std::string::npos)
      << r.err;
  // The corridor it was trained on: covered, no advice.
  r = Diffeocert("certify --model " + model + " --scenario corridor --no-figures --json " + dir +
                 "/c.json --markdown " + dir + "/c.md");
  EXPECT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("; X' covers at least 94.3% of the safe set\n"), std::string::npos) << r.err;
  EXPECT_EQ(r.err.find("low coverage"), std::string::npos) << r.err;
  EXPECT_EQ(Slurp(dir + "/c.md").find("Low coverage"), std::string::npos);
}

std::string Digits17(double x) {
  char b[40];
  std::snprintf(b, sizeof b, "%.17g", x);
  return b;
}

TEST(OwnMapCliTest, MaxSpeedCertifiesTheLargestLambdaAndPlanUsesIt) {
  const std::string dir = TempDir();
  const std::string model = testing::SourceDir() + "/models/corridor.safetensors";
  const std::string base = "certify --model " + model + " --scenario corridor --no-figures --no-coverage ";
  testing::CliRun r = Diffeocert(base + "--max-speed 1 --json " + dir + "/v1.json");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = ReadJson(dir + "/v1.json");
  const double lambda = j["lambda"];
  const nlohmann::json& ms = j["properties"]["max_speed"];
  EXPECT_EQ(ms["status"], "certified");
  EXPECT_EQ(ms["lambda"].get<double>(), lambda);
  EXPECT_EQ(j["options"]["lambda"].get<double>(), lambda);
  EXPECT_EQ(j["options"]["max_speed"].get<double>(), 1.0);
  const double speed = j["properties"]["velocity"]["upper_bound_world"];
  EXPECT_LE(speed, 1.0);
  EXPECT_EQ(ms["certified_speed"].get<double>(), speed);
  // Linear in lambda: lambda* = 1 / U(1) to a few ulps (the shipped model: U(1) = 143.5 m/s).
  const double u1 = ms["speed_at_lambda_1"];
  EXPECT_GT(u1, 100);
  EXPECT_NEAR(lambda * u1, 1.0, 1e-14);
  EXPECT_NE(r.err.find("--max-speed 1: lambda = " + FormatDouble(lambda)), std::string::npos) << r.err;
  // Independently: certify at lambda* itself, and just above it.
  r = Diffeocert(base + "--lambda " + Digits17(lambda) + " --json " + dir + "/at.json");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_LE(ReadJson(dir + "/at.json")["properties"]["velocity"]["upper_bound_world"].get<double>(), 1.0);
  r = Diffeocert(base + "--lambda " + Digits17(lambda * (1 + 1e-12)) + " --json " + dir + "/above.json");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_GT(ReadJson(dir + "/above.json")["properties"]["velocity"]["upper_bound_world"].get<double>(), 1.0);
  // A gate at V passes at lambda*.
  r = Diffeocert(base + "--max-speed 1 --max-velocity 1 --json " + dir + "/gate.json");
  EXPECT_EQ(r.code, 0) << r.err;
  // plan --certificate runs at the certificate's lambda, and says so; --lambda overrides.
  r = Diffeocert("plan --certificate " + dir + "/v1.json --start 3,-1 --goal 0,6 --json " + dir + "/p.json");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(ReadJson(dir + "/p.json")["lambda"].get<double>(), lambda);
  EXPECT_NE(r.err.find("diffeocert plan: lambda = " + FormatDouble(lambda) + " (the certificate's)"), std::string::npos)
      << r.err;
  // ... over a horizon of 10 / lambda (the 10 s default would leave a 1 m/s robot far from its goal),
  // and the pair arrives within it.
  const nlohmann::json slow = ReadJson(dir + "/p.json");
  EXPECT_EQ(slow["t_final"].get<double>(), 10.0 / lambda);
  EXPECT_EQ(slow["summary"]["arrived"].get<int>(), 1) << slow["summary"].dump();
  EXPECT_NE(r.err.find("diffeocert plan: t-final = " + FormatDouble(10.0 / lambda) + " s (10 / lambda)"),
            std::string::npos)
      << r.err;
  r = Diffeocert("plan --certificate " + dir + "/v1.json --start 3,-1 --goal 0,6 --lambda 1 --json " + dir + "/p.json");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(ReadJson(dir + "/p.json")["lambda"].get<double>(), 1.0);
  EXPECT_NE(r.err.find("lambda = 1 (--lambda; the certificate's is " + FormatDouble(lambda) + ")"), std::string::npos)
      << r.err;
  // The property file's max_speed, and the flag that excludes it.
  const std::string prop = Write("speed.yaml", "safe_set: {scenario: corridor}\nmax_speed: 2\n");
  r = Diffeocert("certify --model " + model + " --property " + prop + " --no-figures --no-coverage --json " + dir +
                 "/v2.json");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NEAR(ReadJson(dir + "/v2.json")["lambda"].get<double>(), 2 * lambda, 1e-15);
  r = Diffeocert(base + "--max-speed 1 --lambda 0.5 --json " + dir + "/x.json");
  EXPECT_EQ(r.code, 64);
  EXPECT_NE(r.err.find("--max-speed and --lambda exclude each other"), std::string::npos) << r.err;
  r = Diffeocert(base + "--max-speed 0 --json " + dir + "/x.json");
  EXPECT_EQ(r.code, 64);
}

// The reports speak the robot's units: with --max-speed 1 the key numbers
// give the robot's speed in m/s and how long paths take at that lambda, and
// the planner's own trajectory at that lambda agrees with both times.
TEST(OwnMapCliTest, ReportsGiveTheRobotsSpeedAndPathTime) {
  const std::string dir = TempDir();
  const std::string model = testing::SourceDir() + "/models/corridor.safetensors";
  testing::CliRun r = Diffeocert("certify --model " + model + " --scenario corridor --no-figures --no-coverage " +
                                 "--max-speed 1 --json " + dir + "/v1.json --markdown " + dir + "/v1.md");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json j = ReadJson(dir + "/v1.json");
  const double lambda = j["lambda"];
  const nlohmann::json& t = j["typical_path"];
  EXPECT_EQ(t["lambda"].get<double>(), lambda);
  EXPECT_EQ(t["world_unit"], "m");
  EXPECT_EQ(t["speed_bound_world"], j["properties"]["velocity"]["upper_bound_world"]);
  const double z99 = t["z_line_99_percent_time"], c1 = t["certified_1_percent_time"];
  EXPECT_NEAR(z99 * lambda, std::log(100.0), 1e-13);
  EXPECT_NEAR(t["median_pair_distance_z"].get<double>(), 0.8912907750 * j["radius"].get<double>(), 1e-9);
  EXPECT_GE(c1 * lambda, std::log(100 * j["properties"]["stability"]["kappa"]["upper_bound"].get<double>()));
  char clause[96];
  std::snprintf(clause, sizeof clause, "paths cover 99%% of their way in %.4g s (ln(100) / lambda)", z99);
  EXPECT_NE(r.err.find(clause), std::string::npos) << r.err;
  const std::string md = Slurp(dir + "/v1.md");
  EXPECT_NE(md.find("| robot top speed | 1 m/s: lambda = "), std::string::npos) << md;
  EXPECT_NE(md.find(" s to 99% of the way (any pair"), std::string::npos) << md;
  // The planner at the certificate's lambda, past c1: its z-line has covered
  // 99% of the way at z99 (interpolated between samples), and the world path
  // is within 1% of its start distance from the goal at every sample after c1.
  r = Diffeocert("plan --certificate " + dir + "/v1.json --start 3,-1 --goal 0,6 --samples 2001 --t-final " +
                 std::to_string(1.2 * c1) + " --json " + dir + "/p.json");
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json p = ReadJson(dir + "/p.json");
  const auto& ts = p["t"];
  const auto& z = p["z"];
  const auto& x = p["x_world"];
  const size_t n = ts.size();
  ASSERT_GT(n, 100u);
  // z* from the last sample: z(T) - z* = e^{-lambda T} (z0 - z*).
  const double q = std::exp(-lambda * ts[n - 1].get<double>());
  double zs[2], d0 = 0;
  for (int k = 0; k < 2; ++k) zs[k] = (z[n - 1][k].get<double>() - q * z[0][k].get<double>()) / (1 - q);
  d0 = std::hypot(z[0][0].get<double>() - zs[0], z[0][1].get<double>() - zs[1]);
  size_t i = 1;
  while (i < n && ts[i].get<double>() < z99) ++i;
  ASSERT_LT(i, n);
  auto zd = [&](size_t k) { return std::hypot(z[k][0].get<double>() - zs[0], z[k][1].get<double>() - zs[1]) / d0; };
  const double a = ts[i - 1], b = ts[i];
  const double at99 = zd(i - 1) + (zd(i) - zd(i - 1)) * (z99 - a) / (b - a);
  EXPECT_NEAR(at99, 0.01, 1e-5);
  const double x0 = std::hypot(x[0][0].get<double>() - 0, x[0][1].get<double>() - 6);
  int after = 0;
  for (size_t k = 0; k < n; ++k)
    if (ts[k].get<double>() >= c1) {
      ++after;
      EXPECT_LE(std::hypot(x[k][0].get<double>(), x[k][1].get<double>() - 6), 0.01 * x0) << ts[k];
    }
  EXPECT_GT(after, 100);
  // Without --max-speed the same fields at lambda = 1.
  r = Diffeocert("certify --model " + model + " --scenario corridor --no-figures --no-coverage --json " + dir +
                 "/l1.json");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NEAR(ReadJson(dir + "/l1.json")["typical_path"]["z_line_99_percent_time"].get<double>(), std::log(100.0),
              1e-15);
}

TEST(OwnMapCliTest, RobotRadiusErodesTheSafeSetTheCertificateSpeaksFor) {
  const std::string dir = TempDir();
  const std::string model = testing::SourceDir() + "/models/corridor.safetensors";
  const std::string base = "certify --model " + model + " --scenario corridor --no-figures --no-local-bounds ";
  testing::CliRun r = Diffeocert(base + "--json " + dir + "/point.json");
  ASSERT_EQ(r.code, 0) << r.err;
  r = Diffeocert(base + "--robot-radius 0.2 --json " + dir + "/disk.json");
  ASSERT_LE(r.code, 2) << r.err;
  const nlohmann::json point = ReadJson(dir + "/point.json"), disk = ReadJson(dir + "/disk.json");
  EXPECT_FALSE(point.contains("robot"));
  const nlohmann::json& robot = disk["robot"];
  EXPECT_EQ(robot["footprint"], "disk");
  EXPECT_EQ(robot["radius"], 0.2);
  const double before = robot["area_before_erosion"], after = robot["eroded_area"];
  EXPECT_EQ(before, point["safe_set"]["area"].get<double>());
  EXPECT_EQ(after, disk["safe_set"]["area"].get<double>());
  // The corridor loses a band of 0.2 m along its walls: at most perimeter * rho, at least a good part of it.
  EXPECT_LT(after, before);
  EXPECT_GT(after, before - 0.2 * 200);
  EXPECT_NE(disk["safe_set"]["sha256"], point["safe_set"]["sha256"]);
  // plan --certificate checks against the certificate's (eroded) set.
  r = Diffeocert("plan --certificate " + dir + "/disk.json --start 3,-1 --goal 0,6 --json " + dir + "/p.json");
  EXPECT_LE(r.code, 2) << r.err;
  r = Diffeocert(base + "--robot-radius -1 --json " + dir + "/x.json");
  EXPECT_EQ(r.code, 64);
  r = Diffeocert(base + "--robot-radius 50 --json " + dir + "/x.json");
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find("nothing is left after eroding by the robot radius 50"), std::string::npos) << r.err;
}

// train --robot-radius RHO trains in the map eroded by rho and records rho;
// certify then erodes by the model's rho unless told otherwise, says so, and
// warns when a given radius differs from the model's.
TEST(OwnMapCliTest, TrainedRobotRadiusIsRecordedAndCertifyUsesIt) {
  const std::string dir = TempDir();
  const std::string map = Write("lroom.wkt", kLRoom);
  const std::string model = dir + "/disk.safetensors";
  testing::CliRun r =
      Diffeocert("train --safe-set " + map + " --goal 2,8 --robot-radius 0.5 --epochs 10 --no-report --out " + model);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("robot radius 0.5: training in the map eroded by it (area 72 -> "), std::string::npos) << r.err;
  const TensorFile f = ReadSafetensors(model);
  EXPECT_EQ(f.metadata.at("robot_radius"), "0.5");
  EXPECT_EQ(nlohmann::json::parse(f.metadata.at("diffeocert_train_config"))["robot_radius"], 0.5);
  r = Diffeocert("info --model " + model);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.out.find("robot       disk of radius 0.5 (certify's default --robot-radius)\n"), std::string::npos)
      << r.out;

  const std::string base = "certify --model " + model + " --safe-set " + map + " --no-figures --no-local-bounds ";
  r = Diffeocert(base + "--json " + dir + "/default.json");
  ASSERT_LE(r.code, 2) << r.err;
  EXPECT_NE(r.err.find("note: robot radius 0.5 taken from the model (model metadata robot_radius"), std::string::npos)
      << r.err;
  EXPECT_EQ(r.err.find("warning"), std::string::npos) << r.err;
  const nlohmann::json def = ReadJson(dir + "/default.json");
  EXPECT_EQ(def["robot"]["radius"], 0.5);
  EXPECT_EQ(def["robot"]["radius_source"], "model metadata robot_radius");
  EXPECT_EQ(def["robot"]["area_before_erosion"], 72.0);
  // The L room eroded by 0.5 (closed form): two bars 11 x 3 and 3 x 9 that
  // share a 3 x 3 square, plus the corner [3.5, 4]^2 outside the quarter disk
  // around the reflex corner (4, 4). The 32-gon around the disk erodes the
  // walls by at most its circumradius R = 0.5 / cos(pi / 32), which gives the
  // lower end (the same bars at R, no corner).
  const double pi = std::acos(-1.0);
  const double exact = 11 * 3 + 3 * 9 - 3 * 3 + (0.25 - pi * 0.25 / 4);
  const double big = 0.5 / std::cos(pi / 32);
  const double lower = (12 - 2 * big) * (4 - 2 * big) + (4 - 2 * big) * (10 - 2 * big) - (4 - 2 * big) * (4 - 2 * big);
  const double eroded = def["robot"]["eroded_area"];
  EXPECT_LE(eroded, exact);
  EXPECT_GE(eroded, lower);
  EXPECT_EQ(eroded, def["safe_set"]["area"].get<double>());
  EXPECT_NE(def["safe_set"]["wkt"].get<std::string>(), kLRoom);
  // The same polygon as an explicit --robot-radius 0.5, with no warning.
  r = Diffeocert(base + "--robot-radius 0.5 --json " + dir + "/given.json");
  ASSERT_LE(r.code, 2) << r.err;
  EXPECT_EQ(r.err.find("warning"), std::string::npos) << r.err;
  const nlohmann::json given = ReadJson(dir + "/given.json");
  EXPECT_EQ(given["safe_set"]["sha256"], def["safe_set"]["sha256"]);
  EXPECT_EQ(given["robot"]["radius_source"], "--robot-radius");
  // Another radius: a warning on stderr and in the certificate.
  r = Diffeocert(base + "--robot-radius 0.3 --json " + dir + "/other.json");
  ASSERT_LE(r.code, 2) << r.err;
  const std::string warning = "the robot radius 0.3 (--robot-radius) differs from the 0.5 the model was trained for";
  EXPECT_NE(r.err.find("warning: " + warning), std::string::npos) << r.err;
  const nlohmann::json other = ReadJson(dir + "/other.json");
  EXPECT_EQ(other["robot"]["radius"], 0.3);
  ASSERT_EQ(other["warnings"].size(), 1u);
  EXPECT_NE(other["warnings"][0].get<std::string>().find(warning), std::string::npos);
  // evaluate (the planner report) measures in the same eroded set.
  r = Diffeocert("evaluate --model " + model + " --safe-set " + map + " --json " + dir + "/eval.json");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_NE(r.err.find("evaluate: note: robot radius 0.5 taken from the model"), std::string::npos) << r.err;
  EXPECT_EQ(ReadJson(dir + "/eval.json")["radius"].get<double>(), def["radius"].get<double>());
  // plan --model plans in the same eroded set: (0.3, 5) is in the room but
  // within 0.5 of its wall, so the path's first samples lie outside it.
  r = Diffeocert("plan --model " + model + " --safe-set " + map + " --start 0.3,5 --goal 2,8 --json " + dir +
                 "/plan.json");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_NE(r.err.find("plan: robot radius 0.5 taken from the model (model metadata robot_radius)"), std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("is outside the safe set " + map + " eroded by 0.5"), std::string::npos) << r.err;
  const nlohmann::json plan = ReadJson(dir + "/plan.json");
  EXPECT_EQ(plan["safe_by"], "violated");
  EXPECT_GT(plan["samples_outside_safe_set"].get<int>(), 0);
  // A point-robot model (no record) takes no radius, and --robot-radius on it warns of nothing.
  r = Diffeocert("certify --model " + testing::SourceDir() +
                 "/models/corridor.safetensors --scenario corridor "
                 "--no-figures --no-local-bounds --no-coverage --robot-radius 0.2 --json " +
                 dir + "/point.json");
  ASSERT_LE(r.code, 2) << r.err;
  EXPECT_EQ(r.err.find("robot radius"), std::string::npos) << r.err;
}

TEST(OwnMapCliTest, TrainRobotRadiusErrorsNameTheErodedMap) {
  const std::string dir = TempDir();
  const std::string map = Write("lroom.wkt", kLRoom);
  const std::string out = dir + "/never.safetensors";
  // (0.2, 5) is in the room but within 0.5 of its wall.
  testing::CliRun r = Diffeocert("train --safe-set " + map + " --goal 0.2,5 --robot-radius 0.5 --out " + out);
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find("goal (0.2, 5) from --goal is not inside the safe set " + map +
                       " eroded by the robot radius 0.5 (its extent: x in ["),
            std::string::npos)
      << r.err;
  EXPECT_EQ(testing::Lines(r.err), 1) << r.err;
  r = Diffeocert("train --safe-set " + map + " --goal 2,8 --robot-radius 2.5 --out " + out);  // the bars are 4 wide
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find("nothing is left after eroding by the robot radius 2.5"), std::string::npos) << r.err;
  for (const char* bad : {"-1", "inf"}) {
    r = Diffeocert("train --safe-set " + map + " --goal 2,8 --robot-radius " + std::string(bad) + " --out " + out);
    EXPECT_EQ(r.code, 64) << bad;
    EXPECT_NE(r.err.find("--robot-radius must be a finite number >= 0"), std::string::npos) << r.err;
  }
  const std::string cfg = Write("r.train.json", R"({"robot_radius": -0.5})");
  r = Diffeocert("train --config " + cfg + " --out " + out);
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find("robot_radius: must be finite and >= 0"), std::string::npos) << r.err;
  // A model whose metadata robot_radius is not a radius is refused, naming the key.
  TensorFile f = ReadSafetensors(testing::SourceDir() + "/models/corridor.safetensors");
  f.metadata["robot_radius"] = "-1";
  const std::string model = dir + "/bad.safetensors";
  WriteSafetensors(model, f);
  r = Diffeocert("certify --model " + model + " --scenario corridor --no-figures --json " + dir + "/x.json");
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find("__metadata__ robot_radius: expected a finite number >= 0"), std::string::npos) << r.err;
  EXPECT_FALSE(std::filesystem::exists(out));
  EXPECT_FALSE(std::filesystem::exists(dir + "/x.json"));
}

}  // namespace
}  // namespace diffeocert
