// `evaluate` as a job (api/evaluate_job.h), called as a library: the planner
// report of tv_small in the corridor against the test vector's independent
// float64 values (the structural bounds; the Jacobians at the points whose
// image lies in the certified ball, which the proved sigma_min / sigma_max
// over X' must bracket), and what ResolveEvaluate refuses, by flag.
#include <diffeocert/api/evaluate_job.h>

#include <gtest/gtest.h>

#include <Eigen/SVD>
#include <cmath>
#include <filesystem>
#include <vector>

#include "tests/support/test_support.h"
#include <diffeocert/src/error.h>
#include <diffeocert/src/safetensors.h>

namespace diffeocert::api {
namespace {

const std::string kSmall = testing::TestVector("tv_small.safetensors");

EvaluateJob CorridorJob() {
  EvaluateJob job;
  job.model = kSmall;
  job.scenario = "corridor";
  job.center_point = "0,6";
  return job;
}

TEST(EvaluateJob, ReportOfTvSmallAgreesWithTheTestVector) {
  const nlohmann::json tv = testing::ReadJson(testing::TestVector("tv_small.json"));
  const EvaluateJob job = CorridorJob();
  const ResolvedEvaluate r = ResolveEvaluate(job);
  // The corridor's normalisation and the given goal (tv_small carries no metadata).
  EXPECT_EQ(r.normalization.scale(0), 0.0625);
  EXPECT_EQ(r.normalization.offset(1), 0.5);
  EXPECT_EQ(r.goal_world.y(), 6.0);
  const EvaluateOutcome out = FinishEvaluate(RunEvaluate(r));
  const train::PlannerReport& p = out.report;
  EXPECT_EQ(p.verdict, "certified");
  EXPECT_NEAR(p.structural_mu, tv.at("structural_mu").get<double>(), 1e-13);
  EXPECT_NEAR(p.structural_nu, tv.at("structural_nu").get<double>(), 1e-10);
  EXPECT_EQ(out.json.at("structural").at("mu").get<double>(), p.structural_mu);
  EXPECT_EQ(out.json.at("schema"), "diffeocert.planner-report/1");
  EXPECT_LE(p.coverage_lower, p.coverage);
  EXPECT_LE(p.coverage, p.coverage_upper);

  // The ball's centre c = g(normalised goal); the test vector's points with
  // |g(x) - c| < r lie in X' = g^{-1}(B(c, r)).
  const Eigen::VectorXd goal_model = r.normalization.ToModel(Eigen::VectorXd(r.goal_world));
  const Eigen::VectorXd c = r.net->Evaluate(goal_model);
  int inside = 0;
  double max_sigma = 0;
  for (size_t i = 0; i < tv.at("points").size(); ++i) {
    const Eigen::Vector2d g(tv["g"][i][0].get<double>(), tv["g"][i][1].get<double>());
    if (!((g - c).norm() < p.radius)) continue;
    Eigen::Matrix2d J;
    for (int row = 0; row < 2; ++row)
      for (int col = 0; col < 2; ++col) J(row, col) = tv["jacobian"][i][row][col].get<double>();
    const Eigen::Vector2d s = Eigen::JacobiSVD<Eigen::Matrix2d>(J).singularValues();
    EXPECT_LE(p.sigma_min, s(1) * (1 + 1e-12)) << "point " << i;
    EXPECT_GE(p.sigma_max, s(0) * (1 - 1e-12)) << "point " << i;
    EXPECT_GE(p.sigma_max_hull, s(0) * (1 - 1e-12)) << "point " << i;
    max_sigma = std::max(max_sigma, s(0));
    ++inside;
  }
  EXPECT_EQ(inside, 5);  // |g(x) - c| = 0.145 ... 0.714 against r = 0.9996
  // A ReLU network's Jacobian is constant on each linear region: the region
  // of the largest sigma over X' holds a test point, so the bound is tight.
  EXPECT_NEAR(p.sigma_max, max_sigma, 1e-9 * max_sigma);
  EXPECT_NEAR(p.sigma_max, 20.413443362, 1e-8);
  EXPECT_LE(p.kappa_local_attained, p.kappa_local);
  EXPECT_GE(p.sigma_min, p.structural_mu);
  EXPECT_LE(p.sigma_max_hull, p.structural_nu);
}

TEST(EvaluateJob, EachInvalidFieldIsNamed) {
  std::string why;
  EXPECT_TRUE(CorridorJob().IsValid(&why)) << why;
  EvaluateJob job = CorridorJob();
  job.scenario = "room";
  EXPECT_FALSE(job.IsValid(&why));
  EXPECT_NE(why.find("--scenario"), std::string::npos) << why;
  job = CorridorJob();
  job.safe_set = "x.wkt";
  EXPECT_FALSE(job.IsValid(&why));
  EXPECT_NE(why.find("--safe-set excludes --scenario"), std::string::npos) << why;
  job = CorridorJob();
  job.scenario.clear();
  EXPECT_FALSE(job.IsValid(&why));
  EXPECT_EQ(why, "evaluate: give --scenario or --safe-set");
  EXPECT_DC_ERROR(ResolveEvaluate(job), ExitCode::kUsage, "evaluate: give --scenario or --safe-set");
  for (double lambda : {0.0, -1.0, double(INFINITY), double(NAN)}) {
    job = CorridorJob();
    job.lambda = lambda;
    EXPECT_FALSE(job.IsValid(&why));
    EXPECT_NE(why.find("--lambda must be a finite number > 0"), std::string::npos) << why;
  }
}

TEST(EvaluateJob, RefusalsNameTheFlagOrTheFile) {
  EvaluateJob job = CorridorJob();
  job.center_point = "0";
  EXPECT_DC_ERROR(ResolveEvaluate(job), ExitCode::kUsage, "--center-point: expected two numbers X,Y");
  // Outside the corridor scenario (whose training goal is the default) and
  // without a training configuration in tv_small, nothing gives the goal.
  job.center_point.clear();
  job.scenario.clear();
  job.safe_set = testing::SourceDir() + "/examples/room_with_pillar.geojson";
  EXPECT_DC_ERROR(ResolveEvaluate(job), ExitCode::kUsage,
                  "evaluate: the model carries no training goal; give --center-point");
  job = CorridorJob();
  job.input_scale = "0";
  EXPECT_DC_ERROR(ResolveEvaluate(job), ExitCode::kUsage, "--input-scale");
  job = CorridorJob();
  job.model = "/nonexistent/m.safetensors";
  EXPECT_DC_ERROR(ResolveEvaluate(job), ExitCode::kNoInput, "/nonexistent/m.safetensors");
}

// evaluate reads a model's metadata as certify does (api::ReadMapHints):
// top-level "normalization" and "goal_world" keys too, not only the training
// configuration (they used to be ignored: identity coordinates, and "no
// training goal").
TEST(EvaluateJob, TopLevelMetadataGivesTheDefaultsAsForCertify) {
  const std::string dir = testing::TempDir();
  BiLipNetParams params = BiLipNet::Load(kSmall)->params();
  params.metadata["normalization"] = R"({"scale": [0.0625, 0.0625], "offset": [0.5, 0.5]})";
  params.metadata["goal_world"] = "[0, 6]";
  params.metadata["robot_radius"] = "0.25";
  const std::string model = dir + "/small_meta.safetensors";
  WriteSafetensors(model, params.ToTensorFile());
  EvaluateJob job;
  job.model = model;
  job.safe_set = testing::SourceDir() + "/examples/room_with_pillar.geojson";
  std::vector<std::string> notes;
  job.on_note = [&](const std::string& n) { notes.push_back(n); };
  const ResolvedEvaluate r = ResolveEvaluate(job);
  EXPECT_EQ(r.normalization.scale, Eigen::Vector2d(0.0625, 0.0625));
  EXPECT_EQ(r.normalization.offset, Eigen::Vector2d(0.5, 0.5));
  EXPECT_EQ(r.goal_world, Eigen::Vector2d(0, 6));
  EXPECT_EQ(r.robot_radius, 0.25);
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_EQ(notes[0],
            "robot radius 0.25 taken from the model (model metadata robot_radius): the safe set is eroded by it");
  // The flags over the metadata, axis by axis.
  job.input_offset = "0.25";
  EXPECT_EQ(ResolveEvaluate(job).normalization.offset, Eigen::Vector2d(0.25, 0.25));
  EXPECT_EQ(ResolveEvaluate(job).normalization.scale, Eigen::Vector2d(0.0625, 0.0625));
  // A malformed key is named, with the file.
  params.metadata["goal_world"] = "[0]";
  WriteSafetensors(model, params.ToTensorFile());
  EXPECT_DC_ERROR(ResolveEvaluate(job), ExitCode::kDataError, model, "goal_world");
  std::filesystem::remove_all(dir);
}

}  // namespace
}  // namespace diffeocert::api
