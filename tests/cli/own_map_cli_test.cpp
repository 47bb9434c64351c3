// A map of one's own, as a new user runs it (issue 27): train with no
// configuration file, certify, plan; the errors that name the fix; the
// documented configuration; the shipped recipe unchanged.
#include <gtest/gtest.h>

#include <cmath>
#include <nlohmann/json.hpp>

#include "src/safetensors.h"
#include "tests/cli/cli_run.h"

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
  EXPECT_EQ(j["_doc"].size(), 49u);
  EXPECT_EQ(j["epochs"], 2000);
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
  r = Diffeocert("train --config " + testing::SourceDir() + "/models/corridor.train.json --epochs 5 --no-report --out " +
                 dir + "/b.safetensors");
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(Slurp(dir + "/a.safetensors"), Slurp(dir + "/b.safetensors"));
}

}  // namespace
}  // namespace diffeocert
