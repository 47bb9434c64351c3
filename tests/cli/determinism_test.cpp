// What the certificate records, and that it is the same for the same inputs.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>

#include "tests/cli/cli_run.h"
#include <diffeocert/src/safetensors.h>

namespace diffeocert {
namespace {

using testing::CliRun;
using testing::Diffeocert;

const std::string kUneven = testing::TestVector("tv_uneven.safetensors");
const std::string kCorridorWkt =
    "POLYGON ((-8 -8, -2 -8, -2 0, -4 0, -4 -4, -6 -4, -6 4, 6 4, 6 -4, 4 -4, 4 0, 2 0, 2 -8, 8 -8, 8 8, -8 8, -8 -8))";

// Default flags (search, coverage, local bounds) at 1, 2 and 3 threads.
TEST(DeterminismTest, SameInputsGiveByteIdenticalCertificatesAtAnyThreadCount) {
  const std::string dir = testing::TempDir();
  std::string first_json, first_html;
  for (int threads : {1, 2, 3}) {
    const std::string t = std::to_string(threads);
    const CliRun r = Diffeocert("certify --model " + kUneven + " --scenario corridor --reproducible --threads " + t +
                                " --json " + dir + "/c" + t + ".json --html " + dir + "/c" + t + ".html");
    ASSERT_EQ(r.code, 0) << r.err;
    const std::string json = ReadFileToString(dir + "/c" + t + ".json");
    const std::string html = ReadFileToString(dir + "/c" + t + ".html");
    EXPECT_EQ(json.find("\"seconds\""), std::string::npos);
    EXPECT_EQ(json.find("created_utc"), std::string::npos);
    if (threads == 1) {
      first_json = json;
      first_html = html;
    } else {
      EXPECT_EQ(json, first_json) << threads << " threads";
      EXPECT_EQ(html, first_html) << threads << " threads";
    }
  }
  std::filesystem::remove_all(dir);
}

TEST(DeterminismTest, CertificateRecordsWhatShapedIt) {
  const std::string dir = testing::TempDir();
  ASSERT_EQ(Diffeocert("certify --model " + kUneven +
                       " --scenario corridor --no-search --tolerance 1e-5 --lambda 2 "
                       "--no-coverage --json " +
                       dir + "/c.json")
                .code,
            0);
  const auto c = testing::ReadJson(dir + "/c.json");
  EXPECT_EQ(c["options"]["method_requested"], "auto");
  EXPECT_EQ(c["options"]["tolerance"], 1e-5);
  EXPECT_EQ(c["options"]["search"], false);
  EXPECT_EQ(c["options"]["coverage"], false);
  EXPECT_EQ(c["options"]["lambda"], 2.0);
  EXPECT_EQ(c["options"]["radius_requested"], "max");
  EXPECT_EQ(c["options"]["center_source"], "scenario corridor (training goal)");
  EXPECT_EQ(c["normalization"]["source"], "scenario corridor");
  EXPECT_EQ(c["tool"]["version"], "0.1.0");
  EXPECT_FALSE(c["tool"]["revision"].get<std::string>().empty());
  const std::string t = c["created_utc"];
  EXPECT_EQ(t.size(), 20u) << t;  // 2025-01-31T12:00:00Z
  EXPECT_EQ(t.back(), 'Z');
  std::filesystem::remove_all(dir);
}

// Before: a model trained with x_model = x_world / 16 + 0.5 (in its metadata)
// was certified in world coordinates unless --input-scale was given.
TEST(DeterminismTest, ModelMetadataGivesTheDefaultsAndOverridesAreStated) {
  const std::string dir = testing::TempDir();
  TensorFile f = ReadSafetensors(kUneven);
  f.metadata["normalization"] = R"({"scale": [0.0625, 0.0625], "offset": [0.5, 0.5]})";
  f.metadata["goal_world"] = "[0, 6]";
  const std::string model = dir + "/with_metadata.safetensors";
  WriteSafetensors(model, f);
  const std::string wkt = testing::Write("corridor.wkt", kCorridorWkt);
  const std::string flags = " --no-search --no-coverage --no-local-bounds --reproducible --json ";
  ASSERT_EQ(Diffeocert("certify --model " + kUneven + " --scenario corridor" + flags + dir + "/scenario.json").code, 0);
  const CliRun own = Diffeocert("certify --model " + model + " --safe-set " + wkt + flags + dir + "/own.json");
  ASSERT_EQ(own.code, 0) << own.err;
  const auto a = testing::ReadJson(dir + "/scenario.json"), b = testing::ReadJson(dir + "/own.json");
  EXPECT_EQ(a["radius"], b["radius"]);
  EXPECT_EQ(a["center"], b["center"]);
  EXPECT_EQ(b["normalization"]["source"], "model metadata");
  EXPECT_EQ(b["options"]["center_source"], "model metadata (training goal)");
  // A flag that overrides the model's (or the scenario's) normalisation is stated.
  const CliRun over =
      Diffeocert("certify --model " + model + " --scenario corridor --input-scale 0.07" + flags + dir + "/over.json");
  EXPECT_NE(over.err.find("note: --input-scale/--input-offset override the model metadata normalisation"),
            std::string::npos)
      << over.err;
  const auto o = testing::ReadJson(dir + "/over.json");
  EXPECT_EQ(o["normalization"]["source"], "flags");
  EXPECT_EQ(o["normalization"]["scale"][0], 0.07);
  ASSERT_EQ(o["options"]["notes"].size(), 1u);
  const CliRun scenario =
      Diffeocert("certify --model " + kUneven + " --scenario corridor --input-scale 0.07" + flags + dir + "/s.json");
  EXPECT_NE(scenario.err.find("override the scenario corridor normalisation"), std::string::npos) << scenario.err;
  // The safe set beyond the box the model was trained on: a warning.
  f.metadata.erase("normalization");
  f.metadata["diffeocert_train_config"] =
      R"({"normalization": {"scale": [0.0625, 0.0625], "offset": [0.5, 0.5]}, "goal_world": [0, 6],)"
      R"( "data": {"box": {"lo": [-4, -4], "hi": [4, 4]}}})";
  WriteSafetensors(model, f);
  const CliRun warned = Diffeocert("certify --model " + model + " --safe-set " + wkt + flags + dir + "/w.json");
  EXPECT_NE(warned.err.find("warning: the safe set's bounding box"), std::string::npos) << warned.err;
  EXPECT_EQ(testing::ReadJson(dir + "/w.json")["warnings"].size(), 1u);
  // Malformed metadata is a data error naming the key.
  f.metadata["normalization"] = R"({"scale": [0, 1], "offset": [0, 0]})";
  WriteSafetensors(model, f);
  const CliRun bad = Diffeocert("certify --model " + model + " --safe-set " + wkt + flags + dir + "/x.json");
  EXPECT_EQ(bad.code, 65) << bad.err;
  EXPECT_NE(bad.err.find("__metadata__ normalization.scale"), std::string::npos) << bad.err;
  std::filesystem::remove_all(dir);
}

// Before: "r = 2.44157 lies between the bounds [2.44157, 2.44157]" (the high-coverage model).
TEST(DeterminismTest, InconclusiveExplanationTellsTheNumbersApart) {
  const std::string dir = testing::TempDir();
  ASSERT_EQ(Diffeocert("certify --model " + kUneven +
                       " --scenario corridor --no-search --no-coverage --no-local-bounds "
                       "--json " +
                       dir + "/m.json")
                .code,
            0);
  const auto m = testing::ReadJson(dir + "/m.json");
  const double lo = m["properties"]["boundary_clearance"]["lower_bound"];
  const double hi = m["properties"]["boundary_clearance"]["upper_bound"];
  const double mid = lo + 0.5 * (hi - lo);
  char radius[64];
  std::snprintf(radius, sizeof radius, "%.17g", mid);
  const CliRun r = Diffeocert("certify --model " + kUneven +
                              " --scenario corridor --no-search --no-coverage "
                              "--no-local-bounds --radius " +
                              std::string(radius) + " --json " + dir + "/i.json");
  ASSERT_EQ(r.code, 2) << r.err;
  const std::string why = testing::ReadJson(dir + "/i.json")["explanation"];
  // The three numbers read back exactly.
  const size_t eq = why.find("r = "), open = why.find('['), comma = why.find(", ", open);
  ASSERT_NE(open, std::string::npos) << why;
  const double r_read = std::stod(why.substr(eq + 4)), lo_read = std::stod(why.substr(open + 1)),
               hi_read = std::stod(why.substr(comma + 2));
  EXPECT_EQ(lo_read, lo) << why;
  EXPECT_EQ(hi_read, hi) << why;
  EXPECT_EQ(r_read, mid) << why;
  EXPECT_LT(lo_read, r_read);
  EXPECT_LT(r_read, hi_read);
  std::filesystem::remove_all(dir);
}

// A model file is the same bytes on 1 and 2 threads and in a second run (the
// trainer's sums are chunked by the batch, and the recorded configuration
// leaves the thread count out); it records the revision that trained it.
TEST(DeterminismTest, TrainWritesTheSameModelBytesAtAnyThreadCount) {
  const std::string dir = testing::TempDir();
  const std::string cfg = dir + "/tiny.train.json";
  std::ofstream(cfg) << "{\"depth\": 2, \"units\": [6, 6], \"epochs\": 3, \"batch_size\": 64, \"seed\": 3, "
                        "\"data\": {\"safe_samples\": 300, \"boundary_samples\": 200, \"outside_samples\": 50, "
                        "\"near_boundary_samples\": 50}}";
  std::string first;
  for (const char* run : {"1", "2", "2b"}) {
    const std::string threads = run[0] == '1' ? "1" : "2";
    const std::string out = dir + "/m" + run + ".safetensors";
    const CliRun r =
        Diffeocert("train --config " + cfg + " --no-report --quiet --threads " + threads + " --out " + out);
    ASSERT_EQ(r.code, 0) << r.err;
    const std::string bytes = testing::Slurp(out);
    ASSERT_FALSE(bytes.empty());
    if (first.empty())
      first = bytes;
    else
      EXPECT_TRUE(bytes == first) << "run " << run << " (" << threads << " threads) wrote other bytes";
  }
  const TensorFile f = ReadSafetensors(dir + "/m1.safetensors");
  EXPECT_FALSE(f.metadata.at("diffeocert_revision").empty());
  EXPECT_EQ(f.metadata.at("diffeocert_train_config").find("\"threads\""), std::string::npos);
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace diffeocert
