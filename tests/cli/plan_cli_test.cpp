// `diffeocert plan` as a user runs it: with and without a certificate, the
// refusals (start outside X', hash mismatch, malformed point, a path leaving the
// safe set), all-pairs JSON/CSV/SVG outputs, moving and finite-time goals, and
// the certificate's gradient-flow and moving-goal entries.
#include <gtest/gtest.h>
#include <sys/wait.h>

#include <unistd.h>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>

#include "tests/support/test_support.h"
#include <diffeocert/src/safetensors.h>

namespace diffeocert {
namespace {

struct PlanRun {
  int code;
  std::string out, err;
};

PlanRun Diffeocert(const std::string& args) {
  const std::string dir = testing::TempDir();
  const std::string cmd =
      std::string(DIFFEOCERT_BINARY) + " " + args + " > " + dir + "/stdout.txt 2> " + dir + "/stderr.txt";
  const int status = std::system(cmd.c_str());
  return {WEXITSTATUS(status), ReadFileToString(dir + "/stdout.txt"), ReadFileToString(dir + "/stderr.txt")};
}

std::string Write(const std::string& name, const std::string& contents) {
  const std::string path = testing::TempDir() + "/" + name;
  std::ofstream(path, std::ios::binary) << contents;
  return path;
}

int Lines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

const std::string kShipped = std::string(DIFFEOCERT_SOURCE_DIR) + "/models/corridor-high-coverage.safetensors";

// One certificate of the shipped model for all tests (certify takes a few
// seconds): kept beside the binary, rebuilt when the binary is newer. CTest
// runs every test in its own process, possibly two at once; certify writes
// its output atomically.
class PlanCli : public ::testing::Test {
 protected:
  static std::string Cert() {
    namespace fs = std::filesystem;
    const fs::path binary(DIFFEOCERT_BINARY);
    const fs::path cert = binary.parent_path() / "plan_cli_corridor.certificate.json";
    std::error_code ec;
    if (!fs::exists(cert) || fs::last_write_time(cert, ec) < fs::last_write_time(binary)) {
      const std::string cmd = std::string(DIFFEOCERT_BINARY) + " certify --model " + kShipped +
                              " --scenario corridor --no-local-bounds --goal-speed-bound 0.5 --json " + cert.string() +
                              " 2> /dev/null";
      EXPECT_EQ(WEXITSTATUS(std::system(cmd.c_str())), 0);
    }
    return cert.string();
  }
};

TEST_F(PlanCli, WithoutACertificateAPathThroughTheObstacleFails) {
  // The issue's example: the start (0, -6) lies inside the T's stem.
  const PlanRun r = Diffeocert("plan --model " + kShipped + " --scenario corridor --start 0,-6 --goal 0,6 --json " +
                               testing::TempDir() + "/p.json");
  EXPECT_EQ(r.code, 1) << r.err;
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("sample 0 at t = 0 s, x = (0, -6) is outside the safe set"), std::string::npos) << r.err;
  const auto p = testing::ReadJson(testing::TempDir() + "/p.json");
  EXPECT_EQ(p["safe_by"], "violated");
  EXPECT_GT(p["samples_outside_safe_set"].get<int>(), 0);
}

// Without a certificate or a scenario, world points are read in the model's
// own normalisation (its metadata), as certify reads them: the same plan as
// with --scenario corridor's normalisation, which the shipped model shares.
TEST_F(PlanCli, WithoutACertificateTheModelsOwnNormalisationIsUsed) {
  const std::string model = std::string(DIFFEOCERT_SOURCE_DIR) + "/models/corridor.safetensors";
  const std::string d = testing::TempDir();
  ASSERT_EQ(Diffeocert("plan --model " + model + " --start -6,6 --goal 3,-1 --json " + d + "/meta.json").code, 0);
  ASSERT_EQ(Diffeocert("plan --model " + model +
                       " --input-scale 0.0625 --input-offset 0.5 --start -6,6 --goal 3,-1 "
                       "--json " +
                       d + "/flags.json")
                .code,
            0);
  const auto a = testing::ReadJson(d + "/meta.json"), b = testing::ReadJson(d + "/flags.json");
  ASSERT_EQ(a["pairs"].size(), 1u);
  EXPECT_FALSE(a["pairs"][0]["arrival_time"].is_null());
  EXPECT_LE(a["pairs"][0]["final_error"].get<double>(), 1e-2);
  EXPECT_EQ(a["pairs"][0]["final_error"], b["pairs"][0]["final_error"]);
  EXPECT_EQ(a["pairs"][0]["path_length"], b["pairs"][0]["path_length"]);
}

// --speed-limit V: the same path (x_world bit for bit the flow's), at most V
// at every sample, never faster than V over the path (arrival >= length / V),
// never earlier than the flow at the same lambda, and the certified rate
// min(lambda, V / S) from the certificate's velocity bound S.
TEST_F(PlanCli, SpeedLimitKeepsThePathAndBoundsTheSpeed) {
  const std::string d = testing::TempDir();
  const std::string base = "plan --certificate " + Cert() + " --start -6,6 --goal 3,-1 ";
  PlanRun r = Diffeocert(base + "--json " + d + "/free.json");
  ASSERT_EQ(r.code, 0) << r.err;
  r = Diffeocert(base + "--speed-limit 2 --json " + d + "/limited.json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto a = testing::ReadJson(d + "/free.json"), b = testing::ReadJson(d + "/limited.json");
  EXPECT_EQ(a["x_world"], b["x_world"]);
  EXPECT_EQ(a["z"], b["z"]);
  const auto& pa = a["pairs"][0];
  const auto& pb = b["pairs"][0];
  ASSERT_GT(pa["max_speed"].get<double>(), 2.0);  // the flow exceeds the limit somewhere
  EXPECT_EQ(pb["max_speed"].get<double>(), 2.0);
  for (const auto& v : b["velocity_world"]) EXPECT_LE(std::hypot(v[0].get<double>(), v[1].get<double>()), 2 + 1e-12);
  EXPECT_GE(pb["arrival_time"].get<double>(), pb["path_length"].get<double>() / 2 * (1 - 1e-3));
  EXPECT_GE(pb["arrival_time"].get<double>(), pa["arrival_time"].get<double>());
  const auto t = b["t"];
  for (size_t k = 1; k < t.size(); ++k) EXPECT_GT(t[k].get<double>(), t[k - 1].get<double>());
  EXPECT_FALSE(b["speed_limit"].contains("certified_rate"));  // this certificate has no velocity bound
  EXPECT_EQ(b["speed_limit"]["speed_limit"], 2.0);
  EXPECT_FALSE(a.contains("speed_limit"));
  // The committed certificate has one: the rate is min(lambda, V / S).
  const std::string example = std::string(DIFFEOCERT_SOURCE_DIR) + "/examples/corridor.certificate.json";
  r = Diffeocert("plan --certificate " + example + " --model " + std::string(DIFFEOCERT_SOURCE_DIR) +
                 "/models/corridor.safetensors --start -6,6 --goal 3,-1 --speed-limit 1 --json " + d + "/ex.json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto e = testing::ReadJson(d + "/ex.json"), cert = testing::ReadJson(example);
  const double S = cert["properties"]["velocity"]["upper_bound_world"].get<double>() /
                   cert["properties"]["velocity"]["lambda"].get<double>();
  ASSERT_GT(S, 100.0);  // 134 m/s at lambda = 1
  EXPECT_DOUBLE_EQ(e["speed_limit"]["certified_rate"].get<double>(), std::min(e["lambda"].get<double>(), 1 / S));
  EXPECT_DOUBLE_EQ(e["speed_limit"]["time_to_99_percent_at_most"].get<double>(), std::log(100.0) * S);
  EXPECT_LE(e["speed_limit"]["certified_rate"].get<double>(), 1 / S);                            // rounded down
  EXPECT_GE(e["speed_limit"]["time_to_99_percent_at_most"].get<double>(), std::log(100.0) * S);  // rounded up
  EXPECT_EQ(e["pairs"][0]["max_speed"].get<double>(), 1.0);
  // --closed-loop integrates the scaled field, observed at the re-timed
  // samples: it follows the planned (re-timed) path.
  r = Diffeocert(base + "--speed-limit 2 --closed-loop --json " + d + "/cl.json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto cl = testing::ReadJson(d + "/cl.json");
  EXPECT_EQ(cl["x_world"], b["x_world"]);
  EXPECT_EQ(cl["t"], b["t"]);
  const double deviation = cl["pairs"][0]["closed_loop"]["max_deviation"].get<double>();
  EXPECT_LT(deviation, 1e-2 * pb["path_length"].get<double>());
  // Refused where the scaled flow is not the flow's path (shards:
  // plan_shard_cli_test.cpp).
  for (const std::string& extra : {std::string("--speed-limit 0"), std::string("--speed-limit -1"),
                                   std::string("--speed-limit 2 --compare-gradient-flow")}) {
    r = Diffeocert(base + extra + " --json " + d + "/never.json");
    EXPECT_EQ(r.code, 64) << extra << ": " << r.err;
    EXPECT_NE(r.err.find("--speed-limit"), std::string::npos) << r.err;
    EXPECT_EQ(Lines(r.err), 1) << r.err;
    EXPECT_FALSE(std::filesystem::exists(d + "/never.json")) << extra;
  }
}

TEST_F(PlanCli, ACertifiedPlanIsSafeByTheCertificate) {
  const std::string out = testing::TempDir() + "/p.json";
  const PlanRun r = Diffeocert("plan --certificate " + Cert() + " --start -6,6 --goal 3,-1 --json " + out);
  ASSERT_EQ(r.code, 0) << r.err;
  EXPECT_EQ(r.err, "");
  const auto p = testing::ReadJson(out);
  EXPECT_EQ(p["safe_by"], "certificate");
  EXPECT_EQ(p["samples_outside_safe_set"].get<int>(), 0);
  EXPECT_EQ(p["pairs"].size(), 1u);
  const auto& pair = p["pairs"][0];
  EXPECT_FALSE(pair["arrival_time"].is_null());
  EXPECT_LE(pair["final_error"].get<double>(), 1e-2);
  // The unseen goal (3, -1) sits in the right pocket: the geodesic goes round the bar.
  EXPECT_NEAR(pair["geodesic"].get<double>(), std::hypot(12, 2) + 8 + 2 + std::hypot(1, 3), 1e-9);
  EXPECT_GE(pair["path_to_geodesic"].get<double>(), 0.995);
  EXPECT_LE(p["max_inverse_residual"].get<double>(), 1e-11);
}

TEST_F(PlanCli, AStartOutsideXPrimeIsRefused) {
  const PlanRun r = Diffeocert("plan --certificate " + Cert() + " --start 0,-6 --goal 0,6");
  EXPECT_EQ(r.code, 1);
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("--start (0, -6): |g(x) - c| = "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find(" >= r = 2.44157"), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("outside the certified set X'"), std::string::npos) << r.err;
  EXPECT_EQ(r.out, "");  // nothing written
  // A goal outside X' too, named as the goal.
  const PlanRun g = Diffeocert("plan --certificate " + Cert() + " --start -6,6 --goal 7.99,-7.99");
  EXPECT_EQ(g.code, 1);
  EXPECT_NE(g.err.find("--goal (7.99, -7.99)"), std::string::npos) << g.err;
}

// A malformed flag value is a usage error (64, the CLI's argument checks); a
// malformed point in a file is bad data (65).
TEST_F(PlanCli, AMalformedPointIs64InAFlagAnd65InAFile) {
  const PlanRun r = Diffeocert("plan --certificate " + Cert() + " --start nan,0 --goal 0,6");
  EXPECT_EQ(r.code, 64) << r.err;
  EXPECT_NE(r.err.find("--start"), std::string::npos) << r.err;
  const PlanRun f =
      Diffeocert("plan --certificate " + Cert() + " --starts " + Write("bad.csv", "x,y\n1,2\n3,abc\n") + " --goal 0,6");
  EXPECT_EQ(f.code, 65) << f.err;
  EXPECT_NE(f.err.find("bad.csv: line 3"), std::string::npos) << f.err;
}

TEST_F(PlanCli, AModelThatIsNotTheCertifiedOneIsRefused) {
  const std::string other = testing::TestVector("tv_small.safetensors");
  const PlanRun r = Diffeocert("plan --certificate " + Cert() + " --model " + other + " --start -6,6 --goal 0,6");
  EXPECT_EQ(r.code, 65);
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("tv_small.safetensors: SHA-256 "), std::string::npos) << r.err;
  EXPECT_NE(r.err.find("does not match the certificate"), std::string::npos) << r.err;
  // A certificate that is not certified plans nothing.
  auto j = testing::ReadJson(Cert());
  j["verdict"] = "inconclusive";
  const PlanRun v = Diffeocert("plan --certificate " + Write("inc.json", j.dump()) + " --model " + kShipped +
                               " --start -6,6 --goal 0,6");
  EXPECT_EQ(v.code, 2);
  EXPECT_NE(v.err.find("verdict is inconclusive"), std::string::npos) << v.err;
  // A certificate without its model entry names the field.
  j.erase("model");
  j["verdict"] = "certified";
  const PlanRun m = Diffeocert("plan --certificate " + Write("nomodel.json", j.dump()) + " --start -6,6 --goal 0,6");
  EXPECT_EQ(m.code, 65);
  EXPECT_NE(m.err.find("nomodel.json: model: missing"), std::string::npos) << m.err;
}

// Issue 28, trap 5: plan --certificate re-proves the boundary about the
// certificate's centre on its model and safe set (re-read from its source)
// and plans only within what is proved now. Each tampered file planned with
// safe_by: certificate (samples inside the obstacles) or exited 70 before.
TEST_F(PlanCli, ATamperedCertificatePlansNothing) {
  const nlohmann::json cert = testing::ReadJson(Cert());
  ASSERT_EQ(cert["safe_set"]["source"], "scenario:corridor");
  const auto plan = [&](const std::string& name, const std::function<void(nlohmann::json&)>& edit) {
    nlohmann::json j = cert;
    edit(j);
    return Diffeocert("plan --certificate " + Write(name, j.dump()) + " --start 0,6 --goal 0,2");
  };
  PlanRun r = plan("radius3.json", [](nlohmann::json& j) { j["radius"] = 3.0; });
  EXPECT_EQ(r.code, 65) << r.err;
  EXPECT_EQ(Lines(r.err), 1) << r.err;
  EXPECT_NE(r.err.find("radius3.json: radius: 3 is not proved now"), std::string::npos) << r.err;
  // The safe-set block replaced by another set's (its WKT and SHA-256 agree).
  const std::string square = Write("square.wkt", "POLYGON((-20 -20, 20 -20, 20 20, -20 20, -20 -20))");
  const std::string other = testing::TempDir() + "/square.certificate.json";
  const PlanRun c =
      Diffeocert("certify --model " + kShipped + " --safe-set " + square +
                 " --center-point 0,6 --no-local-bounds --no-coverage --no-figures --no-search --json " + other);
  ASSERT_LE(c.code, 2) << c.err;
  const nlohmann::json square_cert = testing::ReadJson(other);
  r = plan("replaced.json", [&](nlohmann::json& j) {
    j["radius"] = 3.0;
    for (const char* k : {"wkt", "sha256", "area"}) j["safe_set"][k] = square_cert["safe_set"][k];
  });
  EXPECT_EQ(r.code, 65) << r.err;
  EXPECT_NE(r.err.find("replaced.json: safe_set: not the safe set its source scenario:corridor holds"),
            std::string::npos)
      << r.err;
  // A moved centre: not g(center_point); without the centre point, the radius is not proved about it.
  r = plan("moved.json", [](nlohmann::json& j) { j["center"][0] = j["center"][0].get<double>() + 0.5; });
  EXPECT_EQ(r.code, 65) << r.err;
  EXPECT_NE(r.err.find("moved.json: center: "), std::string::npos) << r.err;
  r = plan("moved-free.json", [](nlohmann::json& j) {
    j["center"][0] = j["center"][0].get<double>() + 0.5;
    j["center_point"] = nullptr;
  });
  EXPECT_EQ(r.code, 65) << r.err;
  EXPECT_NE(r.err.find("moved-free.json: radius: "), std::string::npos) << r.err;
  // The honest certificate: planned, with the bound proved now recorded.
  const std::string out = testing::TempDir() + "/reproved.json";
  r = Diffeocert("plan --certificate " + Cert() + " --start -6,6 --goal 0,6 --json " + out);
  ASSERT_EQ(r.code, 0) << r.err;
  const nlohmann::json p = testing::ReadJson(out);
  EXPECT_GE(p["certificate"]["reproved"]["boundary_lower_bound"].get<double>(), cert["radius"].get<double>());
  EXPECT_EQ(p["certificate"]["reproved"]["safe_set_reread_from"], "scenario:corridor");
}

TEST_F(PlanCli, AllPairsWritesJsonCsvAndSvg) {
  const std::string d = testing::TempDir();
  const std::string starts = Write("starts.csv", "x,y\n-6,6\n-7,-7\n7,5\n");
  const std::string goals = Write("goals.json", R"({"points": [[0, 6], [3, -1]]})");
  const PlanRun r =
      Diffeocert("plan --certificate " + Cert() + " --starts " + starts + " --goals " + goals +
                 " --samples 101 --t-final 20 --json " + d + "/p.json --csv " + d + "/p.csv --svg " + d + "/p.svg");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto p = testing::ReadJson(d + "/p.json");
  ASSERT_EQ(p["pairs"].size(), 6u);
  EXPECT_EQ(p["summary"]["pairs"], 6);
  EXPECT_EQ(p["summary"]["arrived"], 6);
  for (int i = 0; i < 6; ++i) {
    EXPECT_EQ(p["pairs"][i]["pair"], i);
    EXPECT_EQ(p["pairs"][i]["samples_outside_safe_set"], 0);
  }
  EXPECT_EQ(p["pairs"][1]["start"][0], -6.0);  // start-major: pair 1 = start 0, goal 1
  EXPECT_EQ(p["pairs"][1]["goal"][0], 3.0);
  EXPECT_GE(p["summary"]["path_to_geodesic"]["min"].get<double>(), 0.995);
  const std::string csv = ReadFileToString(d + "/p.csv");
  EXPECT_EQ(csv.substr(0, 11), "pair,t,x,y\n");
  EXPECT_EQ(Lines(csv), 1 + 6 * 101);
  EXPECT_NE(csv.find("\n5,20,"), std::string::npos);  // the last pair's final sample at t_final = 20
  const std::string svg = ReadFileToString(d + "/p.svg");
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_NE(svg.find("x (world units)"), std::string::npos);
  EXPECT_NE(svg.find("boundary of X&#39;"), std::string::npos);
  EXPECT_NE(svg.find("6 trajectories"), std::string::npos);
  // Outside points are refused by name, or skipped with --skip-outside.
  const std::string mixed = Write("mixed.csv", "x,y\n-6,6\n0,-6\n");
  const PlanRun refused = Diffeocert("plan --certificate " + Cert() + " --starts " + mixed + " --goal 0,6");
  EXPECT_EQ(refused.code, 1);
  EXPECT_NE(refused.err.find("mixed.csv: point 1 (0, -6)"), std::string::npos) << refused.err;
  const PlanRun skipped = Diffeocert("plan --certificate " + Cert() + " --starts " + mixed +
                                     " --goal 0,6 --skip-outside --json " + d + "/s.json");
  EXPECT_EQ(skipped.code, 0) << skipped.err;
  EXPECT_EQ(testing::ReadJson(d + "/s.json")["pairs"].size(), 1u);
  EXPECT_NE(skipped.err.find("mixed.csv: point 1 (0, -6): |g(x) - c| = "), std::string::npos) << skipped.err;
  EXPECT_NE(skipped.err.find("skipped"), std::string::npos);
}

TEST_F(PlanCli, FiniteTimeAndMovingGoal) {
  const std::string d = testing::TempDir();
  ASSERT_EQ(
      Diffeocert("plan --certificate " + Cert() + " --start -6,6 --goal 0,6 --flow finite-time --json " + d + "/f.json")
          .code,
      0);
  const auto f = testing::ReadJson(d + "/f.json");
  const double T = f["pairs"][0]["finite_time_arrival"].get<double>();
  EXPECT_NEAR(T, f["pairs"][0]["z_distance"].get<double>(), 1e-15);  // lambda = 1
  EXPECT_LE(f["pairs"][0]["arrival_time"].get<double>(), T);
  // A goal moving along the top corridor at 0.4 m/s.
  const std::string path = Write("goal.csv", "t,x,y\n0,-5,6\n10,-1,6\n20,3,6.5\n");
  const PlanRun m = Diffeocert("plan --certificate " + Cert() + " --start 6,-6 --goal-path " + path +
                               " --t-final 25 --json " + d + "/m.json");
  ASSERT_EQ(m.code, 0) << m.err;
  const auto mg = testing::ReadJson(d + "/m.json")["moving_goal"];
  EXPECT_EQ(mg["status"], "certified");
  EXPECT_NEAR(mg["goal_speed_bound"].get<double>(), std::hypot(4, 0.5) / 10, 1e-12);
  EXPECT_LE(mg["sampled"]["max_ratio_to_bound"].get<double>(), 1.0);
  EXPECT_LE(mg["sampled"]["z_max_ratio"].get<double>(), 1.0 + 1e-6);
  // A goal path leaving X' is refused (sample 1 is inside the obstacle).
  const PlanRun out = Diffeocert("plan --certificate " + Cert() + " --start 6,-6 --goal-path " +
                                 Write("bad_goal.csv", "t,x,y\n0,-5,6\n1,0,-6\n"));
  EXPECT_EQ(out.code, 1);
  EXPECT_NE(out.err.find("bad_goal.csv: sample 1 (0, -6)"), std::string::npos) << out.err;
}

TEST_F(PlanCli, TheCertificateCarriesGradientFlowAndMovingGoalEntries) {
  const auto c = testing::ReadJson(Cert());
  const auto& gf = c["properties"]["gradient_flow"];
  EXPECT_EQ(gf["status"], "certified");
  EXPECT_EQ(gf["natural_gradient"]["status"], "certified");
  EXPECT_LT(gf["natural_gradient"]["max_outward_sampled"].get<double>(), 0);
  // The shipped model distorts strongly: the gradient flow leaves X' somewhere.
  EXPECT_EQ(gf["gradient"]["status"], "violated");
  EXPECT_GT(gf["gradient"]["witness"]["outward"].get<double>(), 0);
  EXPECT_TRUE(gf["gradient"]["witness"]["goal_in_x_prime"].get<bool>());
  const auto& mg = c["properties"]["moving_goal"];
  EXPECT_EQ(mg["status"], "certified");
  EXPECT_EQ(mg["goal_speed_bound"], 0.5);
  EXPECT_TRUE(mg["sampled"]["bound_holds"].get<bool>());
  EXPECT_GT(mg["kappa"].get<double>(), 1.0);
}

TEST(PlanCliShear, TheGradientFlowFigureOfExampleOne) {
  // The paper's Fig. 5(b): X' = g^{-1}(B(0, 1)) of the shear map; the gradient
  // flow leaves X' from near the witness, the natural gradient flow never does.
  const std::string d = testing::TempDir();
  const PlanRun r = Diffeocert(
      "plan --model shear --center 0,0 --radius 1 --compare-gradient-flow --start 0.5,0.2 --goal "
      "-0.3,0.4 --json " +
      d + "/g.json --svg " + d + "/g.svg");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto g = testing::ReadJson(d + "/g.json");
  EXPECT_EQ(g["gradient_flow"]["gradient"]["status"], "violated");
  EXPECT_GT(g["gradient_flow"]["gradient"]["witness"]["outward"].get<double>(), 0);
  const std::string svg = ReadFileToString(d + "/g.svg");
  EXPECT_NE(svg.find("gradient flow"), std::string::npos);
  EXPECT_NE(svg.find("gradient-flow witness"), std::string::npos);
}

// A map with too many vertices for geodesic distances (the visibility graph
// checks V^2 E / 2 segment-edge pairs: 2,500 vertices are 7.8e9, over the 4e9
// limit; before, such maps ran out of memory with exit 70): the plan still
// checks every sample and exits 0, without path/geodesic ratios and saying why.
TEST(PlanCliShear, AMapTooLargeForGeodesicsPlansWithoutRatiosAndSaysWhy) {
  const std::string d = testing::TempDir();
  std::ostringstream wkt;
  wkt.precision(17);
  wkt << "POLYGON ((";
  const int n = 2500;
  for (int k = 0; k <= n; ++k) {
    const double a = 2 * M_PI * (k % n) / n;
    wkt << (k ? ", " : "") << 2 * std::cos(a) << " " << 2 * std::sin(a);
  }
  wkt << "))";
  const std::string map = d + "/many-vertices.wkt";
  std::ofstream(map) << wkt.str() << "\n";
  const PlanRun r = Diffeocert("plan --model shear --safe-set " + map + " --start 0.5,0.2 --goal -0.3,0.4 --json " + d +
                               "/many.json");
  ASSERT_EQ(r.code, 0) << r.err;
  const auto j = testing::ReadJson(d + "/many.json");
  EXPECT_EQ(j["summary"]["samples_outside_safe_set"], 0);
  EXPECT_FALSE(j["summary"].contains("path_to_geodesic"));
  const std::string why = j["summary"]["geodesic_skipped"].get<std::string>();
  EXPECT_NE(why.find("2500 boundary vertices are too many for geodesic distances"), std::string::npos) << why;
  EXPECT_NE(r.err.find("no path/geodesic ratios"), std::string::npos) << r.err;
}

}  // namespace
}  // namespace diffeocert
