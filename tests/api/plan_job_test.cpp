// `plan` as a job (api/plan_job.h), called as a library: what ResolvePlan
// refuses (a start outside X', a tampered or not-certified certificate, flags
// that do not go together) with the exit codes and messages the CLI gives;
// a certified plan whose samples are re-checked here against the ball B(c, r)
// through the map and against the safe set; all pairs on the shear map
// against its closed form; the verdict from samples against a safe set; the
// outputs made only when asked; the job's JSON round trip.
#include <diffeocert/api/plan_job.h>

#include <gtest/gtest.h>

#include <cmath>
#include <fstream>

#include "tests/support/test_support.h"
#include <diffeocert/api/plan_merge.h>
#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/file_io.h>
#include <diffeocert/src/load_map.h>
#include <diffeocert/src/shear_map.h>

namespace diffeocert::api {
namespace {

const std::string kSource = DIFFEOCERT_SOURCE_DIR;
const std::string kModel = kSource + "/models/corridor.safetensors";
// The committed certificate of the shipped model (scripts/regenerate-examples.sh).
const std::string kCertificate = kSource + "/examples/corridor.certificate.json";

std::string Write(const std::string& name, const std::string& text) {
  const std::string path = testing::TempDir() + "/" + name;
  std::ofstream(path) << text;
  return path;
}

PlanJob CertifiedJob(const std::string& start, const std::string& goal) {
  PlanJob job;
  job.certificate = kCertificate;
  job.model = kModel;  // the certificate records it relative to the repository
  job.start = start;
  job.goal = goal;
  job.reproducible = true;
  return job;
}

TEST(PlanJobResolve, AStartOutsideXPrimeIsRefused) {
  // (0, -6) lies in the T's stem, outside the safe set and X'.
  EXPECT_DC_ERROR(ResolvePlan(CertifiedJob("0,-6", "0,6")), ExitCode::kViolated, "--start (0, -6): |g(x) - c| = ",
                  ">= r = 2.417118823: outside the certified set X' of " + kCertificate);
  // A goal file's point is named by file and index.
  PlanJob job = CertifiedJob("-6,6", "");
  job.goals = Write("goals.csv", "x,y\n0,6\n0,-6\n");
  EXPECT_DC_ERROR(ResolvePlan(job), ExitCode::kViolated, "goals.csv: point 1 (0, -6)");
}

TEST(PlanJobResolve, SkipOutsideDropsThePointWithANote) {
  PlanJob job = CertifiedJob("", "0,6");
  job.starts = Write("starts.csv", "x,y\n-6,6\n0,-6\n6,-6\n");
  job.skip_outside = true;
  std::vector<std::string> said;
  job.on_note = [&](const std::string& line) { said.push_back(line); };
  const ResolvedPlan r = ResolvePlan(job);
  EXPECT_EQ(r.starts.points.cols(), 2);
  EXPECT_EQ(r.pairs(), 2u);
  ASSERT_EQ(said.size(), 1u);
  EXPECT_EQ(said, r.notes);
  EXPECT_EQ(said[0].rfind("skipped ", 0), 0u) << said[0];
  EXPECT_NE(said[0].find("starts.csv: point 1 (0, -6)"), std::string::npos) << said[0];
  EXPECT_EQ(r.request["starts"]["points"], 3);
  EXPECT_EQ(r.request["starts"]["kept"], 2);
}

TEST(PlanJobResolve, ATamperedCertificateIsRefused) {
  nlohmann::json c = testing::ReadJson(kCertificate);
  const double proved = c["radius"];
  // A larger radius than the boundary proof gives now.
  c["radius"] = proved * 1.01;
  PlanJob job = CertifiedJob("-6,6", "0,6");
  job.certificate = Write("bigger.json", c.dump());
  EXPECT_DC_ERROR(ResolvePlan(job), ExitCode::kDataError, "bigger.json: radius: ", "is not proved now");
  // Not certified: nothing is safe by it.
  c = testing::ReadJson(kCertificate);
  c["verdict"] = "violated";
  job.certificate = Write("violated.json", c.dump());
  EXPECT_DC_ERROR(ResolvePlan(job), ExitCode::kViolated, "violated.json: verdict is violated, not certified");
  // Another model than the certificate's.
  job = CertifiedJob("-6,6", "0,6");
  job.model = kSource + "/models/corridor-high-coverage.safetensors";
  EXPECT_DC_ERROR(ResolvePlan(job), ExitCode::kDataError, "corridor-high-coverage.safetensors: SHA-256 ",
                  "does not match the certificate");
}

TEST(PlanJobResolve, SettingsThatDoNotGoTogether) {
  PlanJob job = CertifiedJob("-6,6", "0,6");
  job.center = "0,0";
  job.radius = "1";
  EXPECT_DC_ERROR(ResolvePlan(job), ExitCode::kUsage, "--certificate brings the normalisation");
  PlanJob none;
  none.start = "0,0";
  none.goal = "1,1";
  EXPECT_DC_ERROR(ResolvePlan(none), ExitCode::kUsage, "plan: need --model (or --certificate)");
  PlanJob shear;
  shear.model = "shear";
  shear.start = "0,0";
  shear.goal = "1,1";
  shear.center = "0,0";
  EXPECT_DC_ERROR(ResolvePlan(shear), ExitCode::kUsage, "--center and --radius go together");
  shear.center.clear();
  shear.compare_gradient_flow = true;
  EXPECT_DC_ERROR(ResolvePlan(shear), ExitCode::kUsage, "--compare-gradient-flow needs X'");
  shear.compare_gradient_flow = false;
  shear.goal_path = Write("path.csv", "t,x,y\n0,0,0\n1,1,1\n");
  shear.goal.clear();
  shear.flow = "finite-time";
  EXPECT_DC_ERROR(ResolvePlan(shear), ExitCode::kUsage, "--goal-path needs --flow natural-gradient");
}

TEST(PlanJobRun, ACertifiedPlanStaysInTheBallAndTheSafeSet) {
  const PlanJob job = CertifiedJob("-6,6", "3,-1");
  const ResolvedPlan r = ResolvePlan(job);
  EXPECT_EQ(r.sources.model, "--model");
  EXPECT_EQ(r.sources.normalization, "certificate " + kCertificate);
  EXPECT_EQ(r.sources.x_prime, "certificate " + kCertificate);
  EXPECT_TRUE(r.safe_set_reread);  // scenario:corridor
  EXPECT_GE(r.reproved_lower_bound, *r.radius);
  const std::vector<Eigen::Index> all{0};
  const PlanOutcome out = FinishPlan(job, r, RunPlan(job, r, all));
  EXPECT_EQ(out.exit_code, 0);
  EXPECT_EQ(out.plan["safe_by"], "certificate");
  EXPECT_TRUE(out.warnings.empty());
  // Thm 1 re-checked sample by sample: g(x(t)) in B(c, r), x(t) in the safe set.
  const auto map = LoadMap(kModel);
  const PointBatch x = testing::JsonPoints(out.plan["x_world"]);
  ASSERT_EQ(x.cols(), 201);
  PointBatch z;
  map->Evaluate(r.normalization.ToModel(Eigen::MatrixXd(x)), &z);
  const geometry::SafeSet corridor = geometry::SafeSet::Corridor();
  double farthest = 0;
  for (Eigen::Index k = 0; k < x.cols(); ++k) {
    farthest = std::max(farthest, (z.col(k) - *r.center).norm());
    EXPECT_EQ(corridor.Locate(x.col(k)), geometry::Location::kInside) << k;
  }
  EXPECT_LT(farthest, *r.radius);
  // The arrival is where |x(t) - x*| <= 0.01 from then on: the samples agree.
  const double arrival = out.plan["pairs"][0]["arrival_time"];
  const std::vector<double> t = out.plan["t"];
  const Eigen::Vector2d goal(3, -1);
  for (size_t k = 0; k < t.size(); ++k) {
    const double e = (x.col(static_cast<Eigen::Index>(k)) - goal).norm();
    if (t[k] >= arrival) {
      EXPECT_LE(e, 1e-2 + 1e-12) << k;
    } else if (t[k] + 0.05 < arrival) {
      EXPECT_GT(e, 1e-2) << k;
    }
  }
  EXPECT_EQ(out.summary.rfind("1 pair, 1 arrived (median ", 0), 0u) << out.summary;
  EXPECT_NE(out.summary.find("safe by certificate"), std::string::npos) << out.summary;
}

// x(t) of the shear map's natural gradient flow at lambda 1, in closed form.
Eigen::Vector2d ShearX(const Eigen::Vector2d& start, const Eigen::Vector2d& goal, double t) {
  auto z_of = [](const Eigen::Vector2d& x) { return Eigen::Vector2d(x.x(), ShearMap::Phi(x.x()) + x.y()); };
  const Eigen::Vector2d z = z_of(goal) + (z_of(start) - z_of(goal)) * std::exp(-t);
  return Eigen::Vector2d(z.x(), z.y() - ShearMap::Phi(z.x()));
}

TEST(PlanJobRun, AllPairsOnTheShearMapMatchTheClosedForm) {
  PlanJob job;
  job.model = "shear";
  job.starts = Write("shear_starts.csv", "x,y\n0.5,0.2\n-0.3,0.1\n");
  job.goals = Write("shear_goals.json", R"({"points": [[-0.3, 0.4], [0.4, -0.2]]})");
  job.reproducible = true;
  const PlanOutcome out = RunPlanJob(job, {true, false});
  ASSERT_EQ(out.exit_code, 0);
  EXPECT_EQ(out.plan["safe_by"], "unchecked");
  EXPECT_TRUE(out.svg.empty());  // not asked for
  // CSV: a header and 201 rows per pair.
  EXPECT_EQ(std::count(out.csv.begin(), out.csv.end(), '\n'), 1 + 4 * 201);
  const nlohmann::json& pairs = out.plan["pairs"];
  ASSERT_EQ(pairs.size(), 4u);
  for (int p = 0; p < 4; ++p) {
    const Eigen::Vector2d start(pairs[p]["start"][0], pairs[p]["start"][1]);
    const Eigen::Vector2d goal(pairs[p]["goal"][0], pairs[p]["goal"][1]);
    // Dense closed form: the length and the last time |x - x*| > 0.01.
    double length = 0, arrival = 0;
    Eigen::Vector2d prev = start;
    const int n = 400000;
    for (int k = 1; k <= n; ++k) {
      const Eigen::Vector2d x = ShearX(start, goal, 10.0 * k / n);
      length += (x - prev).norm();
      if ((x - goal).norm() > 1e-2) arrival = 10.0 * k / n;
      prev = x;
    }
    EXPECT_NEAR(pairs[p]["arrival_time"].get<double>(), arrival, 1e-4) << p;
    EXPECT_NEAR(pairs[p]["path_length"].get<double>(), length, 1e-4 * length) << p;
  }
  EXPECT_EQ(out.plan["summary"]["arrived"], 4);
  EXPECT_FALSE(out.plan["inverse"].contains("seconds"));  // reproducible
  EXPECT_EQ(out.summary.rfind("4 pairs, 4 arrived", 0), 0u) << out.summary;
}

TEST(PlanJobFinish, TheVerdictFromSamplesAgainstASafeSet) {
  PlanJob job;
  job.model = "shear";
  job.start = "0.5,0.2";
  job.goal = "-0.3,0.4";
  // A box around both ends that the sheared path leaves (x2 = z2 - phi(z1)).
  job.safe_set = Write("box.wkt", "POLYGON ((-0.35 0.15, 0.55 0.15, 0.55 0.45, -0.35 0.45, -0.35 0.15))");
  const PlanOutcome out = RunPlanJob(job);
  EXPECT_EQ(out.exit_code, 1);
  EXPECT_EQ(out.plan["safe_by"], "violated");
  ASSERT_EQ(out.warnings.size(), 1u);
  EXPECT_EQ(out.warnings[0].rfind("pair 0 (--start (0.5, 0.2) -> --goal (-0.3, 0.4)): sample ", 0), 0u)
      << out.warnings[0];
  EXPECT_NE(out.warnings[0].find("is outside the safe set " + job.safe_set), std::string::npos);
  // The first sample outside, from the closed form.
  int first = -1;
  for (int k = 0; k <= 200 && first < 0; ++k) {
    const Eigen::Vector2d x = ShearX({0.5, 0.2}, {-0.3, 0.4}, 0.05 * k);
    if (!(x.x() > -0.35 && x.x() < 0.55 && x.y() > 0.15 && x.y() < 0.45)) first = k;
  }
  ASSERT_GE(first, 0);
  EXPECT_NE(out.warnings[0].find(": sample " + std::to_string(first) + " at t = "), std::string::npos)
      << out.warnings[0];
  // A box the path stays in: safe by samples.
  job.safe_set = Write("big.wkt", "POLYGON ((-2 -2, 2 -2, 2 2, -2 2, -2 -2))");
  const PlanOutcome ok = RunPlanJob(job);
  EXPECT_EQ(ok.exit_code, 0);
  EXPECT_EQ(ok.plan["safe_by"], "samples");
  EXPECT_EQ(ok.plan["samples_outside_safe_set"], 0);
}

TEST(PlanJobFinish, ShardsMergeIntoTheSingleRun) {
  PlanJob job;
  job.model = "shear";
  job.starts = Write("m_starts.csv", "x,y\n0.5,0.2\n-0.3,0.1\n0.1,0.1\n");
  job.goals = Write("m_goals.csv", "x,y\n-0.3,0.4\n0.4,-0.2\n");
  job.options.samples = 41;
  job.reproducible = true;
  const PlanOutcome single = RunPlanJob(job, {true, true});
  std::vector<std::string> parts;
  for (int k = 1; k <= 2; ++k) {
    const PlanShardOutcome s = RunPlanShard(job, {k, 2});
    parts.push_back(Write("part" + std::to_string(k) + ".json", s.part.dump(1)));
  }
  const PlanOutcome merged = MergePlanParts(ReadPlanParts(parts, {}, false), {true, true});
  EXPECT_EQ(merged.plan.dump(1), single.plan.dump(1));
  EXPECT_EQ(merged.csv, single.csv);
  EXPECT_EQ(merged.svg, single.svg);
}

TEST(PlanJobJson, RoundTrip) {
  PlanJob job = CertifiedJob("-6,6", "3,-1");
  job.closed_loop = true;
  job.options.samples = 77;
  job.input_scale = "0.5";
  const nlohmann::json j = PlanJobToJson(job);
  EXPECT_EQ(PlanJobToJson(PlanJobFromJson(j, "part.json")), j);
  nlohmann::json bad = j;
  bad["samples"] = "many";
  EXPECT_DC_ERROR(PlanJobFromJson(bad, "part.json"), ExitCode::kDataError, "part.json: job.samples: wrong type");
}

}  // namespace
}  // namespace diffeocert::api
