// certify --shard K/N and diffeocert merge as users run them: the merged
// certificate equals the single run's byte for byte (both --reproducible, or
// with the timings removed), figures included;
// the merge refuses parts of other models, overlapping and missing shards.
// The Slurm test runs the same through examples/scale/slurm-array.sh on a
// single-node Slurm started by scripts/slurm-single-node.sh.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iomanip>
#include <nlohmann/json.hpp>
#include <sstream>

#include "tests/support/test_support.h"
#include <diffeocert/src/safetensors.h>

namespace diffeocert {
namespace {

struct ShellRun {
  int code;
  std::string out, err;
};

ShellRun Shell(const std::string& command) {
  const std::string dir = testing::TempDir();
  const std::string cmd = command + " > " + dir + "/shard_out.txt 2> " + dir + "/shard_err.txt";
  const int status = std::system(cmd.c_str());
  auto slurp = [](const std::string& p) {
    std::ifstream in(p);
    return std::string((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  };
  return {WEXITSTATUS(status), slurp(dir + "/shard_out.txt"), slurp(dir + "/shard_err.txt")};
}

ShellRun Diffeocert(const std::string& args) { return Shell(std::string(DIFFEOCERT_BINARY) + " " + args); }

std::string Read(const std::string& path) { return ReadFileToString(path); }

// The two files hold the same bytes; otherwise the failure names the first
// differing byte and the first JSON difference (not megabytes of text).
// The merged certificate's own `merged_from` block (what the merge re-verified
// and what it took from the parts) apart: the rest is written as one run
// writes it (dump(1)), so the bytes without the block are compared.
std::string WithoutMergedFrom(const std::string& text) {
  nlohmann::json j = nlohmann::json::parse(text, nullptr, false);
  if (j.is_discarded() || !j.is_object() || !j.contains("merged_from")) return text;
  j.erase("merged_from");
  return j.dump(1) + "\n";
}

void ExpectSameBytes(const std::string& merged_path, const std::string& single_path) {
  const std::string merged = WithoutMergedFrom(Read(merged_path)), single = Read(single_path);
  EXPECT_GT(single.size(), 10000u) << single_path;  // a whole certificate, figures included
  if (merged == single) return;
  const auto at = std::mismatch(merged.begin(), merged.end(), single.begin(), single.end());
  const std::size_t i = static_cast<std::size_t>(at.first - merged.begin());
  const std::size_t from = i > 100 ? i - 100 : 0;
  std::string first_difference = "(not JSON)";
  try {
    const nlohmann::json patch = nlohmann::json::diff(nlohmann::json::parse(single), nlohmann::json::parse(merged));
    if (!patch.empty()) first_difference = patch[0].dump().substr(0, 300);
  } catch (const nlohmann::json::exception&) {
  }
  ADD_FAILURE() << merged_path << " (" << merged.size() << " bytes) and " << single_path << " (" << single.size()
                << " bytes) differ from byte " << i << "; first JSON difference " << first_difference << "\nmerged: ..."
                << merged.substr(from, 200) << "\nsingle: ..." << single.substr(from, 200);
}

const std::string kModel = std::string(DIFFEOCERT_SOURCE_DIR) + "/models/corridor.safetensors";
// --with-figures: the parts and the single run carry the figures' data, so
// the merge is shown to remake it (a JSON-only run leaves it out).
const std::string kArgs = "certify --scenario corridor --with-figures --model " + kModel;

// A single run and the parts of one split of the same certify arguments.
std::string MakeSplit(const std::string& dir, const std::string& name, const std::string& args, int shards) {
  const ShellRun single = Diffeocert(args + " --json " + dir + "/" + name + "-single.json");
  if (single.code > 2) return name + " single run: exit " + std::to_string(single.code) + ": " + single.err;
  for (int k = 1; k <= shards; ++k) {
    const ShellRun r = Diffeocert(args + " --shard " + std::to_string(k) + "/" + std::to_string(shards) + " --json " +
                                  dir + "/" + name + "-part-" + std::to_string(k) + ".json");
    if (r.code != 0) return name + " shard " + std::to_string(k) + ": exit " + std::to_string(r.code) + ": " + r.err;
  }
  return "";
}

// The single run and the three shards, made once per test process, all with
// --reproducible; a failure here fails every test that needs them (not skips).
class ShardCliTest : public ::testing::Test {
 protected:
  struct Made {
    std::string dir, error;
  };
  static const Made& Inputs() {
    static const Made made = [] {
      Made m;
      m.dir = testing::TempDir() + "/shards";
      std::filesystem::create_directories(m.dir);
      m.error = MakeSplit(m.dir, "corridor", kArgs + " --reproducible", 3);
      return m;
    }();
    return made;
  }
  void SetUp() override {
    ASSERT_EQ(Inputs().error, "");
    dir_ = Inputs().dir;
  }
  std::string Part(int k) const { return dir_ + "/corridor-part-" + std::to_string(k) + ".json"; }
  std::string Single() const { return dir_ + "/corridor-single.json"; }
  // The parts `shards` (default all three), each edited by `edit(k, &json)`,
  // merged: the run, its certificate in <dir>/<name>-merged.json.
  ShellRun MergeEdited(const std::string& name, const std::function<void(int, nlohmann::json*)>& edit,
                       const std::vector<int>& shards = {1, 2, 3}) const {
    std::string args;
    for (int k : shards) {
      nlohmann::json j = nlohmann::json::parse(Read(Part(k)));
      edit(k, &j);
      const std::string path = dir_ + "/" + name + "-" + std::to_string(k) + ".json";
      std::ofstream(path) << j.dump();
      args += " " + path;
    }
    return Diffeocert("merge" + args + " --json " + dir_ + "/" + name + "-merged.json");
  }
  std::string dir_;
};

// Every floating-point number of a JSON value scaled (not the integers: edge
// indices, counts; not "inf"/"nan" strings).
void Scale(nlohmann::json* j, double factor) {
  if (j->is_number_float())
    *j = j->get<double>() * factor;
  else if (j->is_array() || j->is_object())
    for (auto& v : *j) Scale(&v, factor);
}

TEST_F(ShardCliTest, MergedCertificateIsTheSingleRunsByteForByte) {
  const std::string out = dir_ + "/merged.json";
  const ShellRun m = Diffeocert("merge " + Part(3) + " " + Part(1) + " " + Part(2) + " --json " + out);
  ASSERT_EQ(m.code, 0) << m.err;  // the verdict: certified
  ExpectSameBytes(out, Single());
  // Not vacuous: the certificate holds the proof, the cross-check, coverage,
  // the local constants, the gradient flow and the figures' data.
  const nlohmann::json merged = nlohmann::json::parse(Read(out));
  EXPECT_EQ(merged["verdict"], "certified");
  const nlohmann::json& props = merged["properties"];
  EXPECT_EQ(props["boundary_clearance"]["search"]["role"], "cross-check");
  EXPECT_GT(props["boundary_clearance"]["pieces"].get<int>(), 100);
  for (const char* p : {"coverage", "lipschitz", "velocity", "stability", "gradient_flow"})
    EXPECT_NE(props[p].value("status", "skipped"), "skipped") << p;
  EXPECT_TRUE(merged["figures"].is_object() && merged["figures"].size() >= 3)
      << merged["figures"].dump().substr(0, 200);
  EXPECT_FALSE(merged.contains("created_utc"));
}

// Parts made without --reproducible: the merge keeps its own timings and
// timestamp; without them it is the single run's certificate, and
// `merge --reproducible` writes it byte for byte.
TEST_F(ShardCliTest, TimedPartsMergeToTheSingleRunApartFromTimings) {
  const std::string dir = dir_ + "/timed";
  std::filesystem::create_directories(dir);
  for (int k = 1; k <= 2; ++k)
    ASSERT_EQ(Diffeocert(kArgs + " --shard " + std::to_string(k) + "/2 --json " + dir + "/part-" + std::to_string(k) +
                         ".json")
                  .code,
              0);
  const std::string parts = " " + dir + "/part-1.json " + dir + "/part-2.json";
  ShellRun m = Diffeocert("merge" + parts + " --json " + dir + "/merged.json");
  ASSERT_EQ(m.code, 0) << m.err;
  const nlohmann::json merged = nlohmann::json::parse(Read(dir + "/merged.json"));
  EXPECT_TRUE(merged.contains("created_utc"));
  EXPECT_TRUE(merged["properties"]["boundary_clearance"].contains("seconds"));
  EXPECT_TRUE(merged.contains("merged_from"));
  nlohmann::json stripped = merged;
  stripped.erase("merged_from");
  EXPECT_TRUE(testing::WithoutTimings(stripped) == nlohmann::json::parse(Read(Single())))
      << nlohmann::json::diff(nlohmann::json::parse(Read(Single())), testing::WithoutTimings(stripped))
             .dump()
             .substr(0, 600);
  m = Diffeocert("merge" + parts + " --reproducible --json " + dir + "/merged-reproducible.json");
  ASSERT_EQ(m.code, 0) << m.err;
  ExpectSameBytes(dir + "/merged-reproducible.json", Single());
}

// Another model on another safe set through a property file (GeoJSON with a
// hole, its normalisation and centre, a coverage gate), with labelled data,
// a goal-speed bound and a gate on a proved constant: byte for byte too.
TEST_F(ShardCliTest, PropertyFileDataAndGatesMergeByteForByte) {
  const std::string dir = dir_ + "/room";
  std::filesystem::create_directories(dir);
  const std::string data = dir + "/points.csv";
  std::ofstream(data) << "x,y,label\n0,6,safe\n3,-5,safe\n0,0,unsafe\n100,100,unsafe\n";
  const std::string args = "certify --property " + std::string(DIFFEOCERT_SOURCE_DIR) +
                           "/examples/room.property.json --model " + std::string(DIFFEOCERT_SOURCE_DIR) +
                           "/models/corridor-high-coverage.safetensors --data " + data +
                           " --goal-speed-bound 0.05 --max-kappa 1e7 --reproducible";
  ASSERT_EQ(MakeSplit(dir, "room", args, 2), "");
  const ShellRun m =
      Diffeocert("merge " + dir + "/room-part-2.json " + dir + "/room-part-1.json --json " + dir + "/merged.json");
  const nlohmann::json single = nlohmann::json::parse(Read(dir + "/room-single.json"));
  const std::string verdict = single["verdict"];
  EXPECT_EQ(m.code, verdict == "certified" ? 0 : verdict == "violated" ? 1 : 2) << m.err;
  ExpectSameBytes(dir + "/merged.json", dir + "/room-single.json");
  // Not vacuous: the inputs and statements this run adds are in it.
  EXPECT_EQ(single["property_name"], "room-with-pillar");
  EXPECT_EQ(single["data"]["points"], 4);
  EXPECT_EQ(single["properties"]["data"]["unsafe_points"], 2);
  EXPECT_TRUE(single["properties"].contains("gate_min_coverage"));
  EXPECT_TRUE(single["properties"].contains("moving_goal"));
  EXPECT_TRUE(single["figures"].is_object() && !single["figures"].empty());
}

TEST_F(ShardCliTest, MergeRefusesMissingAndOverlappingShards) {
  ShellRun r = Diffeocert("merge " + Part(1) + " " + Part(3));
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find("shard(s) 2 of 3 missing"), std::string::npos) << r.err;
  r = Diffeocert("merge " + Part(1) + " " + Part(2) + " " + Part(2) + " " + Part(3));
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find("given twice"), std::string::npos) << r.err;
  // A part of another split (4 shards) overlaps these.
  const std::string other = dir_ + "/part-1-of-4.json";
  ASSERT_EQ(Diffeocert(kArgs + " --reproducible --shard 1/4 --json " + other).code, 0);
  r = Diffeocert("merge " + other + " " + Part(2) + " " + Part(3));
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find("shard count"), std::string::npos) << r.err;
}

TEST_F(ShardCliTest, MergeRefusesPartsOfAnotherModelOrRequest) {
  const std::string small = dir_ + "/small-2.json";
  ASSERT_EQ(Diffeocert("certify --scenario corridor --reproducible --model " +
                       testing::TestVector("tv_small.safetensors") + " --shard 2/3 --json " + small)
                .code,
            0);
  ShellRun r = Diffeocert("merge " + Part(1) + " " + small + " " + Part(3));
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find("model SHA-256"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("small-2.json"), std::string::npos) << r.err;
  // The right parts, but --model points at another model.
  r = Diffeocert("merge " + Part(1) + " " + Part(2) + " " + Part(3) + " --model " +
                 testing::TestVector("tv_small.safetensors"));
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find("is not the parts' model"), std::string::npos) << r.err;
  const std::string radius = dir_ + "/radius-2.json";
  ASSERT_EQ(Diffeocert(kArgs + " --reproducible --radius 0.5 --shard 2/3 --json " + radius).code, 0);
  r = Diffeocert("merge " + Part(1) + " " + radius + " " + Part(3));
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find("request.radius"), std::string::npos) << r.err;
  // The same request from another job (no figures' data): the merge would finish it differently.
  const std::string no_figures = dir_ + "/no-figures-2.json";
  ASSERT_EQ(
      Diffeocert("certify --scenario corridor --model " + kModel + " --reproducible --shard 2/3 --json " + no_figures)
          .code,
      0);
  r = Diffeocert("merge " + Part(1) + " " + no_figures + " " + Part(3));
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find("job.figures"), std::string::npos) << r.err;
  // A full certificate is not a part.
  r = Diffeocert("merge " + Single());
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find("not a partial certificate"), std::string::npos) << r.err;
  // An edited part is refused with the field named.
  nlohmann::json j = nlohmann::json::parse(Read(Part(2)));
  j["clearance"]["sweep"]["pieces"] = "many";
  const std::string edited = dir_ + "/edited-2.json";
  std::ofstream(edited) << j.dump();
  r = Diffeocert("merge " + Part(1) + " " + edited + " " + Part(3));
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find("clearance.sweep.pieces"), std::string::npos) << r.err;
  // A job edited in every part so that it no longer resolves to the parts' request.
  for (int k = 1; k <= 3; ++k) {
    nlohmann::json e = nlohmann::json::parse(Read(Part(k)));
    e["job"]["property"]["lambda"] = 2.0;
    std::ofstream(dir_ + "/lambda-" + std::to_string(k) + ".json") << e.dump();
  }
  r = Diffeocert("merge " + dir_ + "/lambda-1.json " + dir_ + "/lambda-2.json " + dir_ + "/lambda-3.json");
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find("resolves to another request"), std::string::npos) << r.err;
}

// The local constants split by tile: each part holds its round-robin share of
// the region enumeration's tiles, made at the radius the merge concludes (here
// --radius max: every shard proved the whole boundary to find it); together
// they are every tile once, with the single run's region count.
TEST_F(ShardCliTest, LocalConstantTilesAreSplitOverTheShards) {
  const nlohmann::json single = nlohmann::json::parse(Read(Single()));
  const double radius = single["radius"].get<double>();
  std::vector<int> seen;
  int64_t regions = 0, total = -1;
  for (int k = 1; k <= 3; ++k) {
    const nlohmann::json part = nlohmann::json::parse(Read(Part(k)));
    ASSERT_TRUE(part.contains("local_constants")) << Part(k);
    const nlohmann::json& lc = part["local_constants"];
    EXPECT_EQ(lc["radius"].get<double>(), radius);
    total = lc["tiles_total"].get<int64_t>();
    ASSERT_FALSE(lc["tiles"].empty());
    for (const auto& t : lc["tiles"]) {
      const int index = t["index"].get<int>();
      EXPECT_EQ(index % 3, k - 1) << "tile " << index << " in part " << k;
      seen.push_back(index);
      regions += t["counts"][0].get<int64_t>();
    }
  }
  std::sort(seen.begin(), seen.end());
  ASSERT_EQ(static_cast<int64_t>(seen.size()), total);
  for (int i = 0; i < static_cast<int>(seen.size()); ++i) EXPECT_EQ(seen[i], i);
  EXPECT_GT(total, 30);  // the 8 x 8 grid clipped to the corridor's hull
  EXPECT_EQ(regions, single["properties"]["lipschitz"]["regions"].get<int64_t>());
  EXPECT_GT(regions, 10000);
}

// A given radius: the shards enumerate their tiles at it without proving the
// other shards' edges; merged, the certificate is the single run's.
TEST_F(ShardCliTest, GivenRadiusSplitsTheTilesByteForByte) {
  const std::string dir = dir_ + "/given";
  std::filesystem::create_directories(dir);
  ASSERT_EQ(
      MakeSplit(dir, "given", "certify --scenario corridor --model " + kModel + " --radius 2.25 --reproducible", 2),
      "");
  const ShellRun m =
      Diffeocert("merge " + dir + "/given-part-2.json " + dir + "/given-part-1.json --json " + dir + "/merged.json");
  ASSERT_EQ(m.code, 0) << m.err;
  ExpectSameBytes(dir + "/merged.json", dir + "/given-single.json");
  const nlohmann::json part = nlohmann::json::parse(Read(dir + "/given-part-1.json"));
  EXPECT_EQ(part["local_constants"]["radius"].get<double>(), 2.25);
  EXPECT_EQ(nlohmann::json::parse(Read(dir + "/merged.json"))["properties"]["lipschitz"]["status"], "certified");
}

// Tiles a part does not bring (a shard on a long boundary with --radius max
// leaves them out) the merge enumerates itself: the same certificate.
TEST_F(ShardCliTest, TheMergeEnumeratesTilesNoPartBrought) {
  const auto merged_with = [&](const std::string& name, const std::function<void(nlohmann::json*)>& edit) {
    nlohmann::json j = nlohmann::json::parse(Read(Part(2)));
    edit(&j);
    const std::string path = dir_ + "/" + name + "-2.json", out = dir_ + "/" + name + "-merged.json";
    std::ofstream(path) << j.dump();
    const ShellRun r = Diffeocert("merge " + Part(1) + " " + path + " " + Part(3) + " --json " + out);
    EXPECT_EQ(r.code, 0) << r.err;
    ExpectSameBytes(out, Single());
  };
  merged_with("no-tiles", [](nlohmann::json* j) { j->erase("local_constants"); });
  merged_with("one-tile-fewer", [](nlohmann::json* j) { (*j)["local_constants"]["tiles"].erase(0); });
}

// A long boundary with --radius max: the shards leave the tiles to the merge
// (proving every shard's edges in each would cost more than the tiles).
TEST_F(ShardCliTest, LongBoundariesLeaveTheTilesToTheMerge) {
  const std::string dir = dir_ + "/long";
  std::filesystem::create_directories(dir);
  // The corridor with every edge cut into 20: 320 edges, the same set.
  std::ostringstream wkt;
  const std::vector<std::pair<double, double>> ring = {{-8, -8}, {-2, -8}, {-2, 0}, {-4, 0}, {-4, -4}, {-6, -4},
                                                       {-6, 4},  {6, 4},   {6, -4}, {4, -4}, {4, 0},   {2, 0},
                                                       {2, -8},  {8, -8},  {8, 8},  {-8, 8}};
  wkt << std::setprecision(17) << "POLYGON((";
  for (size_t i = 0; i < ring.size(); ++i)
    for (int s = 0; s < 20; ++s) {
      const auto& a = ring[i];
      const auto& b = ring[(i + 1) % ring.size()];
      wkt << a.first + (b.first - a.first) * s / 20 << " " << a.second + (b.second - a.second) * s / 20 << ", ";
    }
  wkt << "-8 -8))";
  const std::string safe = dir + "/long.wkt";
  std::ofstream(safe) << wkt.str();
  const std::string args = "certify --model " + kModel + " --safe-set " + safe +
                           " --input-scale 0.0625 --input-offset 0.5 --center-point 0,6 --reproducible --no-figures";
  ASSERT_EQ(MakeSplit(dir, "long", args, 2), "");
  for (int k = 1; k <= 2; ++k)
    EXPECT_FALSE(
        nlohmann::json::parse(Read(dir + "/long-part-" + std::to_string(k) + ".json")).contains("local_constants"));
  const ShellRun m =
      Diffeocert("merge " + dir + "/long-part-1.json " + dir + "/long-part-2.json --json " + dir + "/merged.json");
  ASSERT_EQ(m.code, 0) << m.err;
  ExpectSameBytes(dir + "/merged.json", dir + "/long-single.json");
  const nlohmann::json merged = nlohmann::json::parse(Read(dir + "/merged.json"));
  EXPECT_EQ(merged["properties"]["lipschitz"]["status"], "certified");
  // Here the sweep's pieces are taken from the parts (the certificate says
  // so), the witness re-evaluated: bounds scaled by 1.02 are refused by it.
  ASSERT_FALSE(merged["merged_from"]["taken_from_parts"].empty());
  EXPECT_NE(merged["merged_from"]["taken_from_parts"][0].get<std::string>().find("boundary_clearance"),
            std::string::npos);
  std::string scaled_parts;
  for (int k = 1; k <= 2; ++k) {
    nlohmann::json j = nlohmann::json::parse(Read(dir + "/long-part-" + std::to_string(k) + ".json"));
    // The lower bounds and the witnesses' values (the upper bounds kept: the
    // same shard holds the worst case).
    auto& sweep = j["clearance"]["sweep"];
    Scale(&sweep["pass1"]["lower"], 1.02);
    Scale(&sweep["edge_lower"], 1.02);  // consistently: the witness is what refuses them
    for (const char* key : {"unrefined_lower", "others_lower"}) Scale(&sweep[key], 1.02);
    for (auto& piece : sweep["refined"]) {
      Scale(&piece["pass1_lower"], 1.02);
      Scale(&piece["bounds"]["lower"], 1.02);
    }
    for (const char* key : {"pass1_witness", "final_witness"}) Scale(&j["clearance"][key]["value"], 1.02);
    const std::string path = dir + "/long-scaled-" + std::to_string(k) + ".json";
    std::ofstream(path) << j.dump();
    scaled_parts += " " + path;
  }
  // Refused by the first raised bound found above |g - c| where it is
  // re-evaluated: an edge's at its start (the per-edge bounds, scaled with the
  // rest), or else the merged bound at its own witness.
  const ShellRun scaled = Diffeocert("merge" + scaled_parts);
  EXPECT_EQ(scaled.code, 65) << scaled.err;
  EXPECT_NE(scaled.err.find("long-scaled-1.json"), std::string::npos) << scaled.err;
  EXPECT_NE(scaled.err.find(" is above |g(x) - c| = "), std::string::npos) << scaled.err;
  // The per-edge bounds left as they were: pass 1's bound is no longer the least edge's.
  for (int k = 1; k <= 2; ++k) {
    nlohmann::json j = nlohmann::json::parse(Read(dir + "/long-scaled-" + std::to_string(k) + ".json"));
    j["clearance"]["sweep"]["edge_lower"] = nlohmann::json::parse(
        Read(dir + "/long-part-" + std::to_string(k) + ".json"))["clearance"]["sweep"]["edge_lower"];
    std::ofstream(dir + "/long-scaled-" + std::to_string(k) + ".json") << j.dump();
  }
  const ShellRun unscaled_edges = Diffeocert("merge" + scaled_parts);
  EXPECT_EQ(unscaled_edges.code, 65) << unscaled_edges.err;
  EXPECT_NE(unscaled_edges.err.find("long-scaled-1.json: clearance.sweep.edge_lower: the least edge's lower bound "),
            std::string::npos)
      << unscaled_edges.err;
}

// Issue 28, trap 3 on a boundary longer than 256 edges (where the merge takes
// the sweep from the parts, not recomputing every share): shard 3/3
// relabelled 1/1, alone or with its per-edge bounds padded to look whole, is
// refused; the honest split merges. (Before, the relabelled part merged to a
// certified radius from a third of the boundary.)
TEST_F(ShardCliTest, LongBoundariesRefuseADroppedOrRelabelledShard) {
  const std::string dir = dir_ + "/long3";
  std::filesystem::create_directories(dir);
  // A 300-vertex star-shaped ring around the corridor's goal: 300 edges.
  std::ostringstream wkt;
  wkt << std::setprecision(17) << "POLYGON((";
  for (int i = 0; i <= 300; ++i) {
    const double a = 2 * M_PI * (i % 300) / 300, r = 1.5 + 0.3 * std::cos(7 * a);
    wkt << (i ? ", " : "") << r * std::cos(a) << " " << 6 + 0.8 * r * std::sin(a);
  }
  wkt << "))";
  const std::string safe = dir + "/star.wkt";
  std::ofstream(safe) << wkt.str();
  const std::string args = "certify --model " + kModel + " --safe-set " + safe +
                           " --input-scale 0.0625 --input-offset 0.5 --center-point 0,6 --reproducible --no-figures "
                           "--no-local-bounds --no-coverage";
  ASSERT_EQ(MakeSplit(dir, "star", args, 3), "");
  const auto part = [&](int k) { return dir + "/star-part-" + std::to_string(k) + ".json"; };
  ASSERT_EQ(nlohmann::json::parse(Read(part(1)))["clearance"]["edges"], 300);
  const ShellRun honest = Diffeocert("merge " + part(1) + " " + part(2) + " " + part(3) + " --json " + dir + "/m.json");
  ASSERT_EQ(honest.code, 0) << honest.err;
  ExpectSameBytes(dir + "/m.json", dir + "/star-single.json");
  nlohmann::json j = nlohmann::json::parse(Read(part(3)));
  j["shard"] = {{"index", 1}, {"count", 1}};
  std::ofstream(dir + "/relabelled.json") << j.dump();
  ShellRun r = Diffeocert("merge " + dir + "/relabelled.json --json " + dir + "/r.json");
  EXPECT_EQ(r.code, 65) << r.err;
  EXPECT_NE(r.err.find("relabelled.json: clearance.sweep.edge_lower: 100 edges' lower bounds, shard 1/1 of 300 edges "
                       "has 300 (a dropped, relabelled or edited part)"),
            std::string::npos)
      << r.err;
  EXPECT_FALSE(std::filesystem::exists(dir + "/r.json"));
  // Padded to 300 values with copies of its own: an edge's bound above |g - c| at its start.
  nlohmann::json& lower = j["clearance"]["sweep"]["edge_lower"];
  const nlohmann::json own = lower;
  while (lower.size() < 300) lower.push_back(own[lower.size() % own.size()]);
  std::ofstream(dir + "/padded.json") << j.dump();
  r = Diffeocert("merge " + dir + "/padded.json --json " + dir + "/p.json");
  EXPECT_EQ(r.code, 65) << r.err;
  EXPECT_NE(r.err.find("padded.json: clearance.sweep.edge_lower["), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("re-evaluated at the edge's start"), std::string::npos) << r.err;
  // A shard dropped from the per-edge bounds of an honest part: one value missing.
  j = nlohmann::json::parse(Read(part(2)));
  j["clearance"]["sweep"]["edge_lower"].erase(0);
  std::ofstream(dir + "/short-2.json") << j.dump();
  r = Diffeocert("merge " + part(1) + " " + dir + "/short-2.json " + part(3));
  EXPECT_EQ(r.code, 65) << r.err;
  EXPECT_NE(r.err.find("short-2.json: clearance.sweep.edge_lower: 99 edges' lower bounds, shard 2/3"),
            std::string::npos)
      << r.err;
}

// Issue 28: a tile that under-reports away from its records (its records
// dropped, its bounds lowered, so that it no longer holds the merged
// constant) is refused by the Jacobian at the sampling pre-pass's points in
// it. Before, the merge certified sigma_max below the tile's true one (exit 0).
TEST_F(ShardCliTest, MergeRefusesATileThatUnderReportsAwayFromItsRecords) {
  // The tile holding the largest sigma_max upper bound, over the three parts.
  int best_part = 0;
  size_t best_tile = 0;
  double best = -1, second = -1;
  for (int k = 1; k <= 3; ++k) {
    const nlohmann::json j = nlohmann::json::parse(Read(Part(k)));
    const auto& tiles = j["local_constants"]["tiles"];
    for (size_t i = 0; i < tiles.size(); ++i) {
      if (!tiles[i]["bounds"][1].is_number()) continue;
      const double v = tiles[i]["bounds"][1].get<double>();
      if (v > best) {
        second = best;
        best = v, best_part = k, best_tile = i;
      } else {
        second = std::max(second, v);
      }
    }
  }
  ASSERT_GT(best, second);
  const auto edit = [&](const std::function<void(nlohmann::json&)>& change) {
    return [&, change](int k, nlohmann::json* j) {
      if (k != best_part) return;
      nlohmann::json& t = (*j)["local_constants"]["tiles"][best_tile];
      for (const char* l : {"min_sigma_min", "max_sigma_max", "max_sigma_max_hull", "max_velocity"})
        t[l] = nlohmann::json::array();
      change(t);
    };
  };
  // sigma_max (over X' and the hull) half the second largest: the merge would take the second.
  ShellRun r = MergeEdited("away-sigma-max", edit([&](nlohmann::json& t) {
                             t["bounds"][1] = 0.5 * second;
                             t["bounds"][2] = 0.5 * second;
                           }));
  EXPECT_EQ(r.code, 65) << r.err;
  EXPECT_NE(r.err.find("away-sigma-max-" + std::to_string(best_part) + ".json: local_constants.tiles[" +
                       std::to_string(best_tile) + "]: region enumeration: precomputed tile "),
            std::string::npos)
      << r.err;
  EXPECT_NE(r.err.find("upper bound"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("at the sampled point"), std::string::npos) << r.err;
  // Its area sums lowered (the certified coverage is made of them).
  r = MergeEdited("away-area", edit([&](nlohmann::json& t) {
                    Scale(&t["bounds"][6], 1e-3);
                    Scale(&t["bounds"][7], 1e-3);
                  }));
  EXPECT_EQ(r.code, 65) << r.err;
  EXPECT_NE(r.err.find("are below the tile's area"), std::string::npos) << r.err;
  // The honest tile with its records dropped only (its bounds intact) still merges.
  r = MergeEdited("away-honest", edit([](nlohmann::json&) {}));
  EXPECT_NE(r.code, 65) << r.err;
}

// Parts whose tiles do not make one enumeration are refused, naming what.
TEST_F(ShardCliTest, MergeRefusesTilesThatAreNotOneSplit) {
  const auto edited = [&](const std::string& name, const std::function<void(nlohmann::json*)>& edit) {
    nlohmann::json j = nlohmann::json::parse(Read(Part(2)));
    edit(&j);
    const std::string path = dir_ + "/" + name + "-2.json";
    std::ofstream(path) << j.dump();
    return Diffeocert("merge " + Part(1) + " " + path + " " + Part(3));
  };
  ShellRun r = edited("tile-radius", [](nlohmann::json* j) { (*j)["local_constants"]["radius"] = 1.5; });
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find("shard 2/3: local-constant tiles made for radius 1.5"), std::string::npos) << r.err;
  r = edited("tile-moved", [](nlohmann::json* j) { (*j)["local_constants"]["tiles"][0]["index"] = 0; });
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find("local-constant tile 0 is not this shard's"), std::string::npos) << r.err;
  r = edited("tile-pixel", [](nlohmann::json* j) {
    for (auto& t : (*j)["local_constants"]["tiles"])
      if (!t["raster"].empty()) t["raster"][0][0] = 40000;  // one past the 200 x 200 raster
  });
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find("outside the 40000-pixel raster"), std::string::npos) << r.err;
  r = edited("tile-field", [](nlohmann::json* j) { (*j)["local_constants"]["tiles"][1]["bounds"] = "low"; });
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find("local_constants.tiles[1].bounds"), std::string::npos) << r.err;
}

// Issue 28, "claims taken from files without a check": each planted
// tampering of a part is refused (65), naming the file and the field; each
// merged to a false certificate (exit 0) or to exit 70 before.
TEST_F(ShardCliTest, MergeRecomputesTheCentre) {  // trap 1
  const ShellRun r = MergeEdited(
      "moved-center", [](int, nlohmann::json* j) { (*j)["center"][0] = (*j)["center"][0].get<double>() + 0.5; });
  EXPECT_EQ(r.code, 65) << r.err;
  EXPECT_NE(r.err.find("moved-center-1.json: center: not what the merge recomputes"), std::string::npos) << r.err;
  EXPECT_EQ(std::count(r.err.begin(), r.err.end(), '\n'), 1) << r.err;
}

TEST_F(ShardCliTest, MergeRecomputesTheBoundaryShares) {  // trap 2
  // Lower bounds and witness values scaled by 1.02 in every part.
  ShellRun r = MergeEdited("scaled", [](int, nlohmann::json* j) {
    auto& c = (*j)["clearance"];
    for (const char* k : {"pass1", "unrefined_lower", "others_lower", "refined"}) Scale(&c["sweep"][k], 1.02);
    for (const char* k : {"pass1_witness", "final_witness"}) Scale(&c[k]["value"], 1.02);
  });
  EXPECT_EQ(r.code, 65) << r.err;
  EXPECT_NE(r.err.find("scaled-1.json: clearance."), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("not what the merge recomputes for shard 1/3"), std::string::npos) << r.err;
  // Edited bounds in one part ("no shard holds the worst case", exit 70 before).
  r = MergeEdited("lowered", [](int k, nlohmann::json* j) {
    if (k == 2) Scale(&(*j)["clearance"]["sweep"]["refined"], 0.9);
  });
  EXPECT_EQ(r.code, 65) << r.err;
  EXPECT_NE(r.err.find("lowered-2.json: clearance.sweep.refined"), std::string::npos) << r.err;
}

TEST_F(ShardCliTest, MergeRefusesARelabelledShard) {  // trap 3
  const ShellRun r = MergeEdited("relabelled",
                                 [](int, nlohmann::json* j) {
                                   (*j)["shard"] = {{"index", 1}, {"count", 1}};
                                 },
                                 {3});
  EXPECT_EQ(r.code, 65) << r.err;
  EXPECT_NE(r.err.find("relabelled-3.json: clearance."), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("shard 1/1"), std::string::npos) << r.err;
}

TEST_F(ShardCliTest, MergeRechecksTheTilesAndTheMergedBounds) {  // trap 4
  const auto tiles = [](const std::function<void(nlohmann::json&)>& edit) {
    return [edit](int, nlohmann::json* j) {
      for (auto& t : (*j)["local_constants"]["tiles"]) edit(t);
    };
  };
  const auto records = [](nlohmann::json& t, const char* list, int sigma, double factor) {
    for (auto& rec : t[list]) Scale(&rec["sigma"][sigma], factor);
  };
  // sigma_min >= 3x the true one: the tiles' lower bounds and their records'.
  ShellRun r =
      MergeEdited("sigma-min", tiles([&](nlohmann::json& t) {
                    Scale(&t["bounds"][0], 3.0);
                    for (const char* l : {"min_sigma_min", "max_sigma_max", "max_sigma_max_hull", "max_velocity"})
                      records(t, l, 2, 3.0);
                  }));
  EXPECT_EQ(r.code, 65) << r.err;
  EXPECT_NE(r.err.find("sigma-min-1.json: local_constants.tiles[0].min_sigma_min[0].sigma: sigma_min lower bound"),
            std::string::npos)
      << r.err;
  // sigma_max <= half the true one, and the velocity bound with it.
  r = MergeEdited("sigma-max", tiles([&](nlohmann::json& t) {
                    for (int b : {1, 2, 3}) Scale(&t["bounds"][b], 0.5);
                    for (const char* l : {"min_sigma_min", "max_sigma_max", "max_sigma_max_hull", "max_velocity"}) {
                      records(t, l, 3, 0.5);
                      for (auto& rec : t[l]) Scale(&rec["velocity_bound"], 0.5);
                    }
                  }));
  EXPECT_EQ(r.code, 65) << r.err;
  EXPECT_NE(r.err.find("sigma-max-1.json: local_constants.tiles[0]."), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("sigma_max upper bound"), std::string::npos) << r.err;
  // Only the tiles' aggregates edited (records intact): the tile against its own records.
  r = MergeEdited("velocity", tiles([&](nlohmann::json& t) { Scale(&t["bounds"][3], 0.5); }));
  EXPECT_EQ(r.code, 65) << r.err;
  EXPECT_NE(r.err.find("velocity-1.json: local_constants.tiles["), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("velocity upper bound"), std::string::npos) << r.err;
  // The hull's bound a tenth: kappa's upper bound would fall below its lower bound.
  r = MergeEdited("kappa", tiles([&](nlohmann::json& t) {
                    Scale(&t["bounds"][2], 0.1);
                    for (const char* l : {"min_sigma_min", "max_sigma_max", "max_sigma_max_hull", "max_velocity"})
                      records(t, l, 3, 0.1);
                  }));
  EXPECT_EQ(r.code, 65) << r.err;
  EXPECT_NE(r.err.find("kappa-1.json: "), std::string::npos) << r.err;
  // A tile given twice.
  r = MergeEdited("twice", [](int k, nlohmann::json* j) {
    if (k == 2) (*j)["local_constants"]["tiles"].push_back((*j)["local_constants"]["tiles"][0]);
  });
  EXPECT_EQ(r.code, 65) << r.err;
  EXPECT_NE(r.err.find("twice-2.json: local_constants.tiles["), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("given twice"), std::string::npos) << r.err;
  // Two tiles of a part swapping indices (each still in its shard): each stands for a tile it is not.
  r = MergeEdited("swapped", [](int k, nlohmann::json* j) {
    if (k != 2) return;
    auto& tiles = (*j)["local_constants"]["tiles"];
    const auto first = tiles[0]["index"], second = tiles[1]["index"];
    tiles[0]["index"] = second;
    tiles[1]["index"] = first;
  });
  EXPECT_EQ(r.code, 65) << r.err;
  EXPECT_NE(r.err.find("swapped-2.json: local_constants.tiles["), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("a record's cell lies outside this tile"), std::string::npos) << r.err;
}

// The honest merge says what it re-verified and what it took from the parts.
TEST_F(ShardCliTest, TheMergedCertificateSaysWhatWasReverified) {
  const std::string out = dir_ + "/merged-from.json";
  const ShellRun m = Diffeocert("merge " + Part(1) + " " + Part(2) + " " + Part(3) + " --json " + out);
  ASSERT_EQ(m.code, 0) << m.err;
  const nlohmann::json j = nlohmann::json::parse(Read(out));
  ASSERT_TRUE(j.contains("merged_from"));
  const nlohmann::json& mf = j["merged_from"];
  ASSERT_EQ(mf["parts"].size(), 3u);
  EXPECT_EQ(mf["parts"][1]["shard"], "2/3");
  EXPECT_EQ(mf["parts"][1]["sha256"].get<std::string>().size(), 64u);
  EXPECT_NE(mf["reverified"]["boundary_clearance"].get<std::string>().find("recomputed"), std::string::npos);
  EXPECT_TRUE(mf["reverified"].contains("local_constants"));
  ASSERT_EQ(mf["taken_from_parts"].size(), 1u);  // the tiles' cells no record names
  EXPECT_NE(mf["taken_from_parts"][0].get<std::string>().find("local_constants"), std::string::npos);
}

TEST(ShardCliUsageTest, BadShardsAre64) {
  EXPECT_EQ(Diffeocert(kArgs + " --shard 0/3").code, 64);
  EXPECT_EQ(Diffeocert(kArgs + " --shard 4/3").code, 64);
  EXPECT_EQ(Diffeocert(kArgs + " --shard two").code, 64);
  EXPECT_EQ(Diffeocert("certify --model shear --safe-set " + std::string(DIFFEOCERT_SOURCE_DIR) +
                       "/examples/room_with_pillar.geojson --center-point 1,1 --shard 1/2")
                .code,
            64);
  // The full search does not split by edge, and excludes --no-search.
  ShellRun r = Diffeocert(kArgs + " --shard 1/2 --full-search");
  EXPECT_EQ(r.code, 64);
  EXPECT_NE(r.err.find("--full-search"), std::string::npos) << r.err;
  r = Diffeocert(kArgs + " --no-search --full-search");
  EXPECT_EQ(r.code, 64);
  EXPECT_NE(r.err.find("exclude each other"), std::string::npos) << r.err;
}

// Single-node Slurm: the job array and the dependent merge job, compared with
// the single-machine certificate. Skipped (with the reason) only where the
// Slurm daemons cannot start.
TEST(SlurmArrayTest, ArrayAndMergeJobGiveTheSingleRunsCertificate) {
  const std::string repo = DIFFEOCERT_SOURCE_DIR;
  const ShellRun was_up = Shell("bash " + repo + "/scripts/slurm-single-node.sh status");
  const ShellRun start = Shell("bash " + repo + "/scripts/slurm-single-node.sh start");
  if (start.code != 0) GTEST_SKIP() << "single-node Slurm cannot start here: " << start.err;
  const std::string dir = testing::TempDir() + "/slurm";
  std::filesystem::remove_all(dir);
  const ShellRun array =
      Shell("eval \"$(bash " + repo + "/scripts/slurm-single-node.sh env)\" && DIFFEOCERT=" + DIFFEOCERT_BINARY +
            " bash " + repo + "/examples/scale/slurm-array.sh -n 3 -o " + dir +
            " -w -- --scenario corridor --reproducible --model " + kModel);
  if (was_up.code != 0) Shell("bash " + repo + "/scripts/slurm-single-node.sh stop");
  ASSERT_EQ(array.code, 0) << array.err;
  // The array job's command (docs/scale.md) writes no figure output, so no figures' data.
  const ShellRun single =
      Diffeocert("certify --scenario corridor --model " + kModel + " --reproducible --json " + dir + "/single.json");
  ASSERT_EQ(single.code, 0) << single.err;
  ExpectSameBytes(dir + "/certificate.json", dir + "/single.json");
}

}  // namespace
}  // namespace diffeocert
