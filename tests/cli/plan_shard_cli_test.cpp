// plan --shard K/N and `diffeocert merge` of partial plans as users run them:
// the corridor with the shipped model and its certificate, 7 starts x 5
// goals; three shards merged out of order give the single run's JSON, CSV and
// figure byte for byte; the merge refuses parts of another model, starts file
// or option (naming the key), missing and repeated shards, and a partial
// certificate among partial plans.
#include <gtest/gtest.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>
#include <sstream>
#include <tuple>

#include "tests/cli/cli_run.h"
#include <diffeocert/src/file_io.h>

namespace diffeocert {
namespace {

using testing::Diffeocert;
using testing::Write;

const std::string kModel = std::string(DIFFEOCERT_SOURCE_DIR) + "/models/corridor.safetensors";
const std::string kOtherModel = std::string(DIFFEOCERT_SOURCE_DIR) + "/models/corridor-high-coverage.safetensors";

// 7 starts and 5 goals inside X' of the shipped model's certificate.
const char* kStarts = "x,y\n-6,6\n-7,-7\n7,5\n6,-6\n-7,0\n-3,6\n7,0\n";
const char* kGoals = R"({"points": [[0, 6], [3, -1], [-6, -6], [6, 6], [-3, -4]]})";

// The two files hold the same bytes; otherwise the failure names the first
// differing byte (not megabytes of text).
void ExpectSameBytes(const std::string& merged_path, const std::string& single_path, size_t min_size) {
  const std::string merged = ReadFileToString(merged_path), single = ReadFileToString(single_path);
  EXPECT_GT(single.size(), min_size) << single_path;
  if (merged == single) return;
  const auto at = std::mismatch(merged.begin(), merged.end(), single.begin(), single.end());
  const size_t i = static_cast<size_t>(at.first - merged.begin()), from = i > 100 ? i - 100 : 0;
  ADD_FAILURE() << merged_path << " (" << merged.size() << " bytes) and " << single_path << " (" << single.size()
                << " bytes) differ from byte " << i << "\nmerged: ..." << merged.substr(from, 200) << "\nsingle: ..."
                << single.substr(from, 200);
}

class PlanShard : public ::testing::Test {
 protected:
  // One certificate of the shipped model (kept beside the binary, rebuilt
  // when the binary is newer; written atomically). --reproducible: tests that
  // start at once under ctest -j may each rebuild it, and a shard made before
  // another test's rewrite must still name the same bytes (a CI sanitizer
  // run merged two shards whose certificates differed in their timestamps).
  static std::string Cert() {
    namespace fs = std::filesystem;
    const fs::path binary(DIFFEOCERT_BINARY);
    const fs::path cert = binary.parent_path() / "plan_shard_corridor.certificate.json";
    std::error_code ec;
    if (!fs::exists(cert) || fs::last_write_time(cert, ec) < fs::last_write_time(binary)) {
      const testing::CliRun c =
          Diffeocert("certify --model " + kModel + " --scenario corridor --no-local-bounds --reproducible --json " +
                     cert.string());
      EXPECT_EQ(c.code, 0) << c.err;
    }
    return cert.string();
  }
  void SetUp() override {
    dir_ = testing::TempDir();
    starts_ = Write("shard_starts.csv", kStarts);
    goals_ = Write("shard_goals.json", kGoals);
    args_ = "plan --certificate " + Cert() + " --starts " + starts_ + " --goals " + goals_ +
            " --samples 41 --t-final 15 --reproducible";
  }
  // Shard k/n of `args` into <dir>/<name>k.json; returns the path.
  std::string Shard(const std::string& args, int k, int n, const std::string& name) {
    const std::string path = dir_ + "/" + name + std::to_string(k) + ".json";
    const testing::CliRun r =
        Diffeocert(args + " --shard " + std::to_string(k) + "/" + std::to_string(n) + " --json " + path);
    EXPECT_EQ(r.code, 0) << r.err;
    return path;
  }
  std::string dir_, starts_, goals_, args_;
};

TEST_F(PlanShard, ThreeShardsMergedOutOfOrderAreTheSingleRunByteForByte) {
  const std::string d = dir_;
  const testing::CliRun single =
      Diffeocert(args_ + " --json " + d + "/single.json --csv " + d + "/single.csv --svg " + d + "/single.svg");
  ASSERT_EQ(single.code, 0) << single.err;
  const nlohmann::json s = testing::ReadJson(d + "/single.json");
  ASSERT_EQ(s["summary"]["pairs"], 35);
  EXPECT_EQ(s["safe_by"], "certificate");
  EXPECT_FALSE(s["inverse"].contains("seconds"));  // --reproducible
  const std::string p1 = Shard(args_, 1, 3, "part"), p2 = Shard(args_, 2, 3, "part"), p3 = Shard(args_, 3, 3, "part");
  // Blocks of 4 pairs (PairBlockSize(35)), round robin: shard 2 has blocks 1, 4, 7 (12 pairs), shard 3 11.
  const nlohmann::json j2 = testing::ReadJson(p2);
  EXPECT_EQ(j2["schema"], "diffeocert.partial-plan/1");
  ASSERT_EQ(j2["pairs"].size(), 12u);
  EXPECT_EQ(j2["pairs"][0]["pair"], 4);
  EXPECT_EQ(j2["pairs"][4]["pair"], 16);
  EXPECT_EQ(j2["pairs"][11]["pair"], 31);
  EXPECT_EQ(testing::ReadJson(p3)["pairs"].size(), 11u);
  EXPECT_EQ(j2["request"]["starts"]["points"], 7);
  EXPECT_EQ(j2["request"]["goals"]["points"], 5);
  EXPECT_EQ(j2["request"]["model"]["sha256"].get<std::string>().size(), 64u);
  EXPECT_EQ(j2["request"]["certificate"]["sha256"].get<std::string>().size(), 64u);

  const testing::CliRun m = Diffeocert("merge " + p3 + " " + p1 + " " + p2 + " --json " + d + "/merged.json --csv " +
                                       d + "/merged.csv --svg " + d + "/merged.svg");
  ASSERT_EQ(m.code, 0) << m.err;
  ExpectSameBytes(d + "/merged.json", d + "/single.json", 5000);
  ExpectSameBytes(d + "/merged.csv", d + "/single.csv", 35 * 41 * 10);
  ExpectSameBytes(d + "/merged.svg", d + "/single.svg", 5000);
}

// --speed-limit V in shards: the parts hold the flow's trajectories with
// their velocities and the merge re-times them, so the merged plan is the
// single run's byte for byte; a part whose velocities were zeroed cannot make
// the merged clock faster than V (each step takes at least its chord / V).
TEST_F(PlanShard, SpeedLimitedShardsMergeToTheSingleRun) {
  const std::string d = dir_, args = args_ + " --speed-limit 0.5";
  const testing::CliRun single = Diffeocert(args + " --json " + d + "/sl-single.json --csv " + d + "/sl-single.csv");
  ASSERT_EQ(single.code, 0) << single.err;
  const nlohmann::json s = testing::ReadJson(d + "/sl-single.json");
  ASSERT_EQ(s["speed_limit"]["speed_limit"], 0.5);
  const std::string p1 = Shard(args, 1, 2, "sl"), p2 = Shard(args, 2, 2, "sl");
  const nlohmann::json j1 = testing::ReadJson(p1);
  EXPECT_EQ(j1["job"]["speed_limit"], 0.5);
  ASSERT_TRUE(j1["pairs"][0].contains("velocity_world"));
  const testing::CliRun m =
      Diffeocert("merge " + p2 + " " + p1 + " --json " + d + "/sl-merged.json --csv " + d + "/sl-merged.csv");
  ASSERT_EQ(m.code, 0) << m.err;
  ExpectSameBytes(d + "/sl-merged.json", d + "/sl-single.json", 5000);
  ExpectSameBytes(d + "/sl-merged.csv", d + "/sl-single.csv", 35 * 41 * 10);

  nlohmann::json zeroed = j1;
  for (auto& pair : zeroed["pairs"])
    for (auto& v : pair["velocity_world"]) v = {0.0, 0.0};
  const std::string edited = Write("sl-zeroed.json", zeroed.dump());
  const testing::CliRun z = Diffeocert("merge " + edited + " " + p2 + " --csv " + d + "/sl-zeroed.csv");
  ASSERT_EQ(z.code, 0) << z.err;
  // Rows pair,t,x,y: the chord speed of every step <= V.
  std::istringstream rows(ReadFileToString(d + "/sl-zeroed.csv"));
  std::string line;
  std::getline(rows, line);  // header
  int last = -1, steps = 0;
  double t0 = 0, x0 = 0, y0 = 0, fastest = 0;
  while (std::getline(rows, line)) {
    int pair;
    double t, x, y;
    ASSERT_EQ(std::sscanf(line.c_str(), "%d,%lf,%lf,%lf", &pair, &t, &x, &y), 4) << line;
    if (pair == last) {
      ASSERT_GT(t, t0) << line;
      fastest = std::max(fastest, std::hypot(x - x0, y - y0) / (t - t0));
      ++steps;
    }
    last = pair;
    t0 = t;
    x0 = x;
    y0 = y;
  }
  EXPECT_EQ(steps, 35 * 40);
  EXPECT_LE(fastest, 0.5 * (1 + 1e-9));
  EXPECT_GT(fastest, 0.1);  // the paths do move

  // A part without its step lengths, or with a negative one: refused, naming it.
  nlohmann::json no_lengths = j1, negative = j1;
  no_lengths["pairs"][0].erase("step_length");
  negative["pairs"][0]["step_length"][3] = -1.0;
  for (const auto& [name, part, what] :
       {std::tuple<std::string, nlohmann::json, std::string>{"sl-nolengths.json", no_lengths,
                                                             "pairs[0].step_length: missing"},
        {"sl-negative.json", negative, "pairs[0].step_length[3]: expected a length >= 0"}}) {
    const testing::CliRun bad = Diffeocert("merge " + Write(name, part.dump()) + " " + p2 + " --json " + d + "/x.json");
    EXPECT_EQ(bad.code, 65) << bad.err;
    EXPECT_NE(bad.err.find(name + ": " + what), std::string::npos) << bad.err;
  }
  EXPECT_FALSE(std::filesystem::exists(d + "/x.json"));
}

// Issue 28, trap 6: the merge re-checks every sample against the safe set
// before it writes safe_by: certificate (an edited sample merged into the plan
// and its CSV before), and recounts the samples outside it without one.
TEST_F(PlanShard, AnEditedSampleIsRefused) {
  const std::string p1 = Shard(args_, 1, 2, "edit"), p2 = Shard(args_, 2, 2, "edit");
  nlohmann::json j = testing::ReadJson(p2);
  const int pair = j["pairs"][1]["pair"].get<int>();
  j["pairs"][1]["x_world"][7] = {0.0, 2.0};  // inside the corridor's bar
  const std::string edited = Write("edited-sample.json", j.dump());
  const std::string csv = dir_ + "/edited.csv";
  const testing::CliRun m = Diffeocert("merge " + p1 + " " + edited + " --json " + dir_ + "/edited.json --csv " + csv);
  EXPECT_EQ(m.code, 65) << m.err;
  EXPECT_NE(m.err.find("edited-sample.json: pairs[1].x_world[7]: pair " + std::to_string(pair) +
                       " sample 7 (0.000000, "
                       "2.000000) is not inside the safe set"),
            std::string::npos)
      << m.err;
  EXPECT_FALSE(std::filesystem::exists(csv));
  // Without a certificate: a sample moved into the bar with its count left at 0.
  const std::string args = "plan --model " + kModel + " --scenario corridor --starts " + starts_ + " --goals " +
                           goals_ + " --samples 21 --t-final 15";
  const std::string a = Shard(args, 1, 2, "count"), b = Shard(args, 2, 2, "count");
  nlohmann::json k = testing::ReadJson(b);
  ASSERT_EQ(k["pairs"][0]["samples_outside_safe_set"], 0);
  k["pairs"][0]["x_world"][3] = {0.0, 2.0};
  const testing::CliRun n = Diffeocert("merge " + a + " " + Write("edited-count.json", k.dump()));
  EXPECT_EQ(n.code, 65) << n.err;
  EXPECT_NE(n.err.find("edited-count.json: pairs[0].samples_outside_safe_set: "), std::string::npos) << n.err;
}

TEST_F(PlanShard, ClosedLoopAndSafeSetSamplesWithoutACertificateMergeToo) {
  // No certificate: the samples are checked against the safe set, geodesic
  // distances and the closed loop are per pair.
  const std::string d = dir_;
  const std::string args = "plan --model " + kModel + " --scenario corridor --starts " + starts_ + " --goals " +
                           goals_ + " --samples 21 --t-final 15 --closed-loop --integration-tolerance 1e-5";
  const testing::CliRun single =
      Diffeocert(args + " --reproducible --json " + d + "/nc-single.json --csv " + d + "/nc-single.csv");
  ASSERT_LE(single.code, 1) << single.err;
  const std::string a = Shard(args, 1, 2, "nc"), b = Shard(args, 2, 2, "nc");
  const testing::CliRun m = Diffeocert("merge " + b + " " + a + " --reproducible --json " + d +
                                       "/nc-merged.json --csv " + d + "/nc-merged.csv");
  EXPECT_EQ(m.code, single.code) << m.err;
  ExpectSameBytes(d + "/nc-merged.json", d + "/nc-single.json", 5000);
  ExpectSameBytes(d + "/nc-merged.csv", d + "/nc-single.csv", 35 * 21 * 10);
  // Without --reproducible the parts carry their wall times and the merge sums them.
  const nlohmann::json part = testing::ReadJson(a);
  EXPECT_TRUE(part["stats"].contains("seconds"));
}

TEST_F(PlanShard, RefusesPartsOfAnotherModelStartsFileOrOption) {
  const std::string d = dir_;
  // The model by its bytes: the same path, another model in it.
  const std::string model = d + "/shard_model.safetensors";
  std::filesystem::copy_file(kModel, model, std::filesystem::copy_options::overwrite_existing);
  const std::string args = "plan --model " + model + " --scenario corridor --starts " + starts_ + " --goals " + goals_ +
                           " --samples 11 --t-final 15 --reproducible";
  const std::string p1 = Shard(args, 1, 3, "ref"), p2 = Shard(args, 2, 3, "ref"), p3 = Shard(args, 3, 3, "ref");
  std::filesystem::copy_file(kOtherModel, model, std::filesystem::copy_options::overwrite_existing);
  const std::string other_model = Shard(args, 2, 3, "other-model");
  testing::CliRun r = Diffeocert("merge " + p1 + " " + other_model + " " + p3);
  EXPECT_EQ(r.code, 65);
  EXPECT_EQ(testing::Lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(other_model + ": request.model.sha256 differs"), std::string::npos) << r.err;
  // Consistent parts whose model changed since: the merge's own check.
  r = Diffeocert("merge " + p1 + " " + p2 + " " + p3);
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find("request.model.sha256: the parts' job resolves to another request here"), std::string::npos)
      << r.err;
  std::filesystem::copy_file(kModel, model, std::filesystem::copy_options::overwrite_existing);

  // Another starts file (same path, one start moved), another option.
  const std::string moved = d + "/moved_starts.csv";
  std::filesystem::copy_file(starts_, moved, std::filesystem::copy_options::overwrite_existing);
  std::string moved_args = args;
  moved_args.replace(moved_args.find(starts_), starts_.size(), moved);
  const std::string m1 = Shard(moved_args, 1, 3, "moved");
  std::string moved_text = kStarts;
  moved_text.replace(moved_text.find("\n7,0"), 4, "\n7,1");
  Write("moved_starts.csv", moved_text);
  const std::string m2 = Shard(moved_args, 2, 3, "moved");
  r = Diffeocert("merge " + m1 + " " + m2 + " " + p3);
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find(m2 + ": request.starts.sha256 differs"), std::string::npos) << r.err;
  r = Diffeocert("merge " + p1 + " " + m2 + " " + p3);
  EXPECT_NE(r.err.find(m2 + ": job.starts differs"), std::string::npos) << r.err;
  const std::string lambda = Shard(args + " --lambda 2", 2, 3, "lambda");
  r = Diffeocert("merge " + p1 + " " + lambda + " " + p3);
  EXPECT_EQ(r.code, 65);
  EXPECT_EQ(testing::Lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(lambda + ": job.lambda differs"), std::string::npos) << r.err;

  // Missing, repeated, another N.
  r = Diffeocert("merge " + p1 + " " + p3);
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find("shard(s) 2 of 3 missing"), std::string::npos) << r.err;
  r = Diffeocert("merge " + p1 + " " + p2 + " " + p2 + " " + p3);
  EXPECT_EQ(r.code, 65);
  EXPECT_NE(r.err.find(p2 + ": shard 2/3 given twice (also " + p2), std::string::npos) << r.err;
  const std::string half = Shard(args, 1, 2, "half");
  r = Diffeocert("merge " + p1 + " " + p2 + " " + half);
  EXPECT_EQ(r.code, 65);
  EXPECT_EQ(testing::Lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find(half + ": shard 1/2: shard count 2"), std::string::npos) << r.err;
  // The good parts still merge.
  EXPECT_LE(Diffeocert("merge " + p2 + " " + p3 + " " + p1 + " --json " + d + "/ok.json").code, 1);
}

TEST_F(PlanShard, RefusesMixedKindsAndFlagsOfTheOtherKind) {
  const std::string d = dir_;
  const std::string plan_part = Shard(args_, 1, 2, "mixed");
  const std::string cert_part = d + "/cert-part.json";
  const testing::CliRun c =
      Diffeocert("certify --model " + kModel +
                 " --scenario corridor --no-local-bounds --no-coverage --shard 1/2 --json " + cert_part);
  ASSERT_EQ(c.code, 0) << c.err;
  for (const std::string& order : {plan_part + " " + cert_part, cert_part + " " + plan_part}) {
    const testing::CliRun r = Diffeocert("merge " + order);
    EXPECT_EQ(r.code, 65) << order;
    EXPECT_EQ(testing::Lines(r.err), 1) << r.err;
    EXPECT_NE(r.err.find(cert_part + ": diffeocert.partial-certificate/1, not a partial plan like " + plan_part),
              std::string::npos)
        << r.err;
  }
  testing::CliRun r = Diffeocert("merge " + plan_part + " --html " + d + "/x.html");
  EXPECT_EQ(r.code, 64);
  EXPECT_NE(r.err.find("--html is for partial certificates"), std::string::npos) << r.err;
  r = Diffeocert("merge " + cert_part + " --csv " + d + "/x.csv");
  EXPECT_EQ(r.code, 64);
  EXPECT_NE(r.err.find("--csv is for partial plans"), std::string::npos) << r.err;
  // plan --shard: certify's syntax and messages; a moving goal has no pairs to split.
  r = Diffeocert(args_ + " --shard 4/3");
  EXPECT_EQ(r.code, 64);
  EXPECT_NE(r.err.find("--shard: need 1 <= K <= N, got '4/3'"), std::string::npos) << r.err;
  r = Diffeocert(args_ + " --shard two");
  EXPECT_NE(r.err.find("--shard: expected K/N (e.g. 2/8), got 'two'"), std::string::npos) << r.err;
  r = Diffeocert("plan --certificate " + Cert() + " --start 6,-6 --goal-path " + Write("gp.csv", "0,6,-6\n10,0,6\n") +
                 " --shard 1/2");
  EXPECT_EQ(r.code, 64);
  EXPECT_NE(r.err.find("no pairs to split"), std::string::npos) << r.err;
  r = Diffeocert(args_ + " --shard 1/2 --csv " + d + "/x.csv");
  EXPECT_EQ(r.code, 64);
  EXPECT_FALSE(std::filesystem::exists(d + "/x.csv"));
}

}  // namespace
}  // namespace diffeocert
