// Options validated one way (src/error.h, as Ceres' Solver::Options::IsValid):
// every options struct's defaults are valid, each invalid field makes
// IsValid false with a message naming it, and the jobs report it as
// InvalidOptions, a usage error (exit 64), before any work.
#include <gtest/gtest.h>

#include <cmath>
#include <functional>
#include <limits>

#include "tests/support/test_support.h"
#include <diffeocert/api/certify_job.h>
#include <diffeocert/api/plan_job.h>
#include <diffeocert/planner/sphere_world_feedback.h>
#include <diffeocert/planner/trajectories.h>
#include <diffeocert/src/error.h>
#include <diffeocert/verify/boundary_clearance.h>
#include <diffeocert/verify/gradient_flow.h>
#include <diffeocert/verify/local_constants.h>
#include <diffeocert/verify/moving_goal.h>

namespace diffeocert {
namespace {

constexpr double kNan = std::numeric_limits<double>::quiet_NaN();
constexpr double kInf = std::numeric_limits<double>::infinity();

// `valid` passes; each of `breaks` (a field set out of range) fails naming `field`.
template <class Options>
void ExpectEachFieldNamed(const Options& valid,
                          const std::vector<std::pair<std::string, std::function<void(Options*)>>>& breaks) {
  std::string why = "unchanged";
  EXPECT_TRUE(valid.IsValid(&why)) << why;
  EXPECT_EQ(why, "unchanged");
  EXPECT_NO_THROW(ThrowUnlessValid(valid));
  for (const auto& [field, spoil] : breaks) {
    Options o = valid;
    spoil(&o);
    why.clear();
    EXPECT_FALSE(o.IsValid(&why)) << field;
    EXPECT_FALSE(o.IsValid(nullptr)) << field;
    EXPECT_NE(why.find(field), std::string::npos) << field << ": " << why;
    EXPECT_EQ(why.find('\n'), std::string::npos) << why;
    EXPECT_DC_ERROR(ThrowUnlessValid(o), ExitCode::kUsage, field);
    EXPECT_THROW(ThrowUnlessValid(o), InvalidOptions);
  }
}

TEST(OptionsIsValid, VerifyOptionsNameTheField) {
  using namespace verify;
  ExpectEachFieldNamed<ExactSweepOptions>(
      {}, {{"max_refined_pieces", [](auto* o) { o->max_refined_pieces = -1; }},
           {"chunks", [](auto* o) { o->chunks = 0; }},
           {"cutoff_samples", [](auto* o) { o->cutoff_samples = 0; }},
           {"anchor_model", [](auto* o) { o->anchor_model = Eigen::Vector2d(kNan, 0); }}});
  ExpectEachFieldNamed<BranchAndBoundOptions>(
      {}, {{"tolerance", [](auto* o) { o->tolerance = 1; }},
           {"max_boxes", [](auto* o) { o->max_boxes = 0; }},
           {"time_limit_seconds", [](auto* o) { o->time_limit_seconds = 0; }},
           {"initial_boxes_per_edge", [](auto* o) { o->initial_boxes_per_edge = 0; }}});
  ExpectEachFieldNamed<ClearanceOptions>(
      {}, {{"ExactSweepOptions::chunks", [](auto* o) { o->exact.chunks = 0; }},
           {"BranchAndBoundOptions::tolerance", [](auto* o) { o->branch_and_bound.tolerance = kNan; }},
           {"samples_per_edge", [](auto* o) { o->search.samples_per_edge = 1; }},
           {"cross_check_min_samples", [](auto* o) { o->search.cross_check_min_samples = 0; }}});
  ExpectEachFieldNamed<RegionEnumerationOptions>({},
                                                 {{"tiles_per_axis", [](auto* o) { o->tiles_per_axis = 1025; }},
                                                  {"max_regions", [](auto* o) { o->max_regions = 0; }},
                                                  {"time_limit_seconds", [](auto* o) { o->time_limit_seconds = -1; }},
                                                  {"max_flip_sets", [](auto* o) { o->max_flip_sets = -1; }},
                                                  {"candidates", [](auto* o) { o->candidates = 0; }},
                                                  {"raster", [](auto* o) { o->raster = 4097; }},
                                                  {"tile_shard", [](auto* o) { o->tile_shard.index = 3; }}});
  ExpectEachFieldNamed<LocalConstantsOptions>(
      {}, {{"lambda", [](auto* o) { o->lambda = kInf; }},
           {"tolerance", [](auto* o) { o->tolerance = 0; }},
           {"max_boxes", [](auto* o) { o->max_boxes = 0; }},
           {"RegionEnumerationOptions::raster", [](auto* o) { o->regions.raster = -1; }}});
  ExpectEachFieldNamed<GradientFlowOptions>({},
                                            {{"lambda", [](auto* o) { o->lambda = 0; }},
                                             {"samples", [](auto* o) { o->samples = 15; }},
                                             {"global_evaluations", [](auto* o) { o->global_evaluations = -1; }},
                                             {"starts", [](auto* o) { o->starts = -1; }},
                                             {"goal_radius_fraction", [](auto* o) { o->goal_radius_fraction = 1; }}});
  MovingGoalOptions moving;
  moving.goal_speed_bound = 0.5;
  ExpectEachFieldNamed<MovingGoalOptions>(moving,
                                          {{"goal_speed_bound", [](auto* o) { o->goal_speed_bound = 0; }},
                                           {"lambda", [](auto* o) { o->lambda = kNan; }},
                                           {"path_radius_fraction", [](auto* o) { o->path_radius_fraction = 1; }},
                                           {"path_points", [](auto* o) { o->path_points = 7; }},
                                           {"samples", [](auto* o) { o->samples = 1; }}});
  ExpectEachFieldNamed<EdgeShard>({}, {{"index <= count", [](auto* o) { o->index = 0; }}});
}

TEST(OptionsIsValid, PlannerOptionsNameTheField) {
  ExpectEachFieldNamed<PlanOptions>(
      {}, {{"lambda", [](auto* o) { o->lambda = -1; }},
           {"t_final", [](auto* o) { o->t_final = kInf; }},
           {"samples", [](auto* o) { o->samples = 1; }},
           {"arrival_tolerance", [](auto* o) { o->arrival_tolerance = 0; }},
           {"arrival_bisections", [](auto* o) { o->arrival_bisections = 61; }},
           {"path_chord_relative", [](auto* o) { o->path_chord_relative = 0; }},
           {"path_refinement_rounds", [](auto* o) { o->path_refinement_rounds = 31; }},
           {"inverse.warm_start_iterations", [](auto* o) { o->inverse.warm_start_iterations = 0; }},
           {"gradient flow", [](auto* o) { o->flow = Flow::kGradient; }}});
  ExpectEachFieldNamed<IntegrationOptions>({}, {{"absolute_tolerance", [](auto* o) { o->absolute_tolerance = 0; }},
                                                {"relative_tolerance", [](auto* o) { o->relative_tolerance = -1; }},
                                                {"initial_step", [](auto* o) { o->initial_step = 0; }},
                                                {"max_steps", [](auto* o) { o->max_steps = 0; }}});
  ExpectEachFieldNamed<ClosedLoopOptions>({}, {{"lambda", [](auto* o) { o->lambda = 0; }},
                                               {"stop_distance", [](auto* o) { o->stop_distance = 0; }},
                                               {"initial_step", [](auto* o) { o->integration.initial_step = kNan; }}});
  ExpectEachFieldNamed<FeedbackOptions>({}, {{"lambda", [](auto* o) { o->lambda = kInf; }},
                                             {"exponent", [](auto* o) { o->exponent = 0.5; }},
                                             {"max_steps", [](auto* o) { o->integration.max_steps = 0; }}});
}

// The jobs check once where they start: a moving goal's speed bound from a
// property (no flag checks it on the way) is refused before any proof, as a
// usage error naming the field.
TEST(OptionsIsValid, JobsReportInvalidOptionsAsUsageErrors) {
  api::CertifyJob job;
  job.model = testing::SourceDir() + "/models/corridor.safetensors";
  job.property.safe_set = api::SafeSetSource{api::SafeSetSource::Kind::kScenario, "corridor"};
  job.property.goal_speed_bound = -1;
  EXPECT_DC_ERROR(api::RunCertify(job), ExitCode::kUsage, "goal_speed_bound");
  EXPECT_THROW(api::RunCertify(job), InvalidOptions);
  api::PlanJob plan;
  plan.model = "shear";
  plan.start = "0,0";
  plan.goal = "1,1";
  plan.options.samples = 1;
  EXPECT_DC_ERROR(api::ResolvePlan(plan), ExitCode::kUsage, "plan: samples must be >= 2, got 1");
  plan.options.samples = 201;
  plan.integration.max_steps = 0;
  EXPECT_THROW(api::ResolvePlan(plan), InvalidOptions);
}

}  // namespace
}  // namespace diffeocert
