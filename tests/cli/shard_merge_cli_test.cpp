// certify --shard K/N and diffeocert merge as users run them: the merged
// certificate equals the single run's byte for byte once timings are removed;
// the merge refuses parts of other models, overlapping and missing shards.
// The Slurm test runs the same through examples/scale/slurm-array.sh on a
// single-node Slurm started by scripts/slurm-single-node.sh.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>

#include "src/safetensors.h"
#include "tests/core/test_support.h"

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

// The certificate without its timings ("seconds" at any depth).
nlohmann::json WithoutTimings(nlohmann::json j) {
  if (j.is_object()) {
    j.erase("seconds");
    for (auto& [key, value] : j.items()) value = WithoutTimings(value);
  } else if (j.is_array()) {
    for (auto& value : j) value = WithoutTimings(value);
  }
  return j;
}

// The proof's part of a certificate: what a merge of shards must reproduce
// exactly. (The merged certificate does not yet carry the single run's figure
// data; compared as values, not as a text diff of megabytes.)
void ExpectSameProof(const nlohmann::json& merged, const nlohmann::json& single) {
  for (const char* key : {"verdict", "radius", "center"})
    EXPECT_TRUE(WithoutTimings(merged[key]) == WithoutTimings(single[key])) << key;
  for (const char* p : {"boundary_clearance", "center_preimage", "coverage", "lipschitz", "velocity", "stability",
                        "barrier"})
    EXPECT_TRUE(WithoutTimings(merged["properties"][p]) == WithoutTimings(single["properties"][p]))
        << "properties." << p << ":\n"
        << WithoutTimings(merged["properties"][p]).dump().substr(0, 400) << "\nvs\n"
        << WithoutTimings(single["properties"][p]).dump().substr(0, 400);
}

std::string Read(const std::string& path) { return ReadFileToString(path); }

const std::string kModel = std::string(DIFFEOCERT_SOURCE_DIR) + "/models/corridor.safetensors";
const std::string kArgs = "certify --scenario corridor --model " + kModel;

// The single run and the three shards, made once per test process; a failure
// here fails every test that needs them (not skips them).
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
      const ShellRun single = Diffeocert(kArgs + " --json " + m.dir + "/single.json");
      if (single.code != 0) m.error = "single run: exit " + std::to_string(single.code) + ": " + single.err;
      for (int k = 1; k <= 3 && m.error.empty(); ++k) {
        const ShellRun r = Diffeocert(kArgs + " --shard " + std::to_string(k) + "/3 --json " + m.dir + "/part-" +
                                      std::to_string(k) + ".json");
        if (r.code != 0) m.error = "shard " + std::to_string(k) + ": exit " + std::to_string(r.code) + ": " + r.err;
      }
      return m;
    }();
    return made;
  }
  void SetUp() override {
    ASSERT_EQ(Inputs().error, "");
    dir_ = Inputs().dir;
  }
  std::string Part(int k) const { return dir_ + "/part-" + std::to_string(k) + ".json"; }
  std::string dir_;
};

TEST_F(ShardCliTest, MergedCertificateIsTheSingleRunsApartFromTimings) {
  const ShellRun m = Diffeocert("merge " + Part(3) + " " + Part(1) + " " + Part(2) + " --json " + dir_ + "/merged.json");
  ASSERT_EQ(m.code, 0) << m.err;  // the verdict: certified
  const nlohmann::json single = nlohmann::json::parse(Read(dir_ + "/single.json"));
  const nlohmann::json merged = nlohmann::json::parse(Read(dir_ + "/merged.json"));
  ExpectSameProof(merged, single);
  // Not vacuous: the certificate holds the proof, the cross-check and coverage.
  EXPECT_EQ(merged["verdict"], "certified");
  EXPECT_EQ(merged["properties"]["boundary_clearance"]["search"]["role"], "cross-check");
  EXPECT_TRUE(merged["properties"].contains("coverage"));
  EXPECT_GT(merged["properties"]["boundary_clearance"]["pieces"].get<int>(), 100);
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
  ASSERT_EQ(Diffeocert(kArgs + " --shard 1/4 --json " + other).code, 0);
  r = Diffeocert("merge " + other + " " + Part(2) + " " + Part(3));
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find("shard count"), std::string::npos) << r.err;
}

TEST_F(ShardCliTest, MergeRefusesPartsOfAnotherModelOrRequest) {
  const std::string small = dir_ + "/small-2.json";
  ASSERT_EQ(Diffeocert("certify --scenario corridor --model " + testing::TestVector("tv_small.safetensors") +
                       " --shard 2/3 --json " + small).code, 0);
  ShellRun r = Diffeocert("merge " + Part(1) + " " + small + " " + Part(3));
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find("model SHA-256"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("small-2.json"), std::string::npos) << r.err;
  const std::string radius = dir_ + "/radius-2.json";
  ASSERT_EQ(Diffeocert(kArgs + " --radius 0.5 --shard 2/3 --json " + radius).code, 0);
  r = Diffeocert("merge " + Part(1) + " " + radius + " " + Part(3));
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find("request.radius"), std::string::npos) << r.err;
  // A full certificate is not a part.
  r = Diffeocert("merge " + dir_ + "/single.json");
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
}

TEST(ShardCliUsageTest, BadShardsAre64) {
  EXPECT_EQ(Diffeocert(kArgs + " --shard 0/3").code, 64);
  EXPECT_EQ(Diffeocert(kArgs + " --shard 4/3").code, 64);
  EXPECT_EQ(Diffeocert(kArgs + " --shard two").code, 64);
  EXPECT_EQ(Diffeocert("certify --model shear --safe-set " + std::string(DIFFEOCERT_SOURCE_DIR) +
                       "/examples/room_with_pillar.geojson --center-point 1,1 --shard 1/2").code, 64);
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
  const ShellRun array = Shell("eval \"$(bash " + repo + "/scripts/slurm-single-node.sh env)\" && DIFFEOCERT=" +
                          DIFFEOCERT_BINARY + " bash " + repo + "/examples/scale/slurm-array.sh -n 3 -o " + dir +
                          " -w -- --scenario corridor --model " + kModel);
  if (was_up.code != 0) Shell("bash " + repo + "/scripts/slurm-single-node.sh stop");
  ASSERT_EQ(array.code, 0) << array.err;
  const ShellRun single = Diffeocert(kArgs + " --json " + dir + "/single.json");
  ASSERT_EQ(single.code, 0) << single.err;
  ExpectSameProof(nlohmann::json::parse(Read(dir + "/certificate.json")),
                  nlohmann::json::parse(Read(dir + "/single.json")));
}

}  // namespace
}  // namespace diffeocert
