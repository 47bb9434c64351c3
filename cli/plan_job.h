// diffeocert plan in three stages, so that `plan --shard K/N` and `merge` of
// partial plans (cli/plan_merge.cpp) run exactly the code a single run does:
//   ResolvePlan: the flags -> model, normalisation, safe set, X', starts and
//                goals (checked against a certificate), with a record of the
//                resolved inputs by SHA-256 (PlanRequestJson);
//   RunPairs:    the per-pair work (trajectories, safe-set samples, geodesic
//                distances, closed loop, gradient-flow paths) for a list of
//                pair indices: all of them, or one shard's;
//   FinishPlan:  the global work (moving-goal bound, gradient-flow search,
//                verdict, summary) and the outputs, from every pair's results.
#pragma once

#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include "cli/cli_support.h"
#include "geometry/safe_set.h"
#include "reports/certificate_reader.h"
#include "src/planner.h"
#include "verify/edge_shard.h"
#include "verify/map_enclosure.h"

namespace diffeocert::cli {

// The plan command's flags: its job (PlanJobToJson records every one that
// shapes the output) and where the outputs go.
struct PlanFlags {
  std::string certificate, model, scenario, safe_set;
  std::string start, goal, starts, goals, goal_path;
  std::string center, radius;  // X' without a certificate (figures and the gradient-flow comparison)
  std::string flow = "natural-gradient";
  double goal_speed_bound = 0;
  bool cold_inverse = false, closed_loop = false, skip_outside = false, compare_gradient_flow = false;
  bool reproducible = false;
  int threads = 0;
  int svg_max_trajectories = 400;
  std::string shard;  // "K/N" or empty
  std::string json, csv, svg;
  PlanOptions options;
  IntegrationOptions integration;
  NormalizationFlags normalization;
};

// Points with where each came from, for messages.
struct NamedPoints {
  Eigen::Matrix2Xd points;
  std::vector<std::string> names;
};

struct ResolvedPlan {
  PlanOptions options;  // validated, flow and warm start from the flags
  bool moving = false;  // --goal-path (Thm 2): one trajectory
  std::optional<reports::PlanningCertificate> cert;
  std::string model_path, model_sha256, certificate_sha256;
  std::unique_ptr<DiffeoMap> map;
  // The map's enclosure, shared by the proofs of one run (membership of the
  // starts and goals, the gradient-flow witness): a BiLipNet's weight
  // rounding bounds are computed once, on first use.
  std::unique_ptr<verify::MapEnclosure> enclosure;
  Normalization normalization = Normalization::Identity(2);
  std::optional<geometry::SafeSet> set;
  std::optional<Eigen::Vector2d> center;
  std::optional<double> radius;
  // --certificate: the boundary proof's lower bound recomputed now about the
  // certificate's centre, and whether its safe set was re-read from its source.
  double reproved_lower_bound = 0;
  bool safe_set_reread = false;
  NamedPoints starts, goals;  // after --skip-outside
  std::optional<GoalPath> goal_path;
  // Everything resolved that the output depends on: inputs by SHA-256 and
  // point counts, normalisation, X', options (see PlanRequestJson).
  nlohmann::json request;

  size_t pairs() const { return moving ? 1 : static_cast<size_t>(starts.points.cols() * goals.points.cols()); }
  std::string PairName(size_t p, const PlanFlags& f) const;
};

// Per-pair results, for the pairs `pairs` (global indices, increasing).
struct PairResults {
  std::vector<Eigen::Index> pairs;
  std::vector<Trajectory> trajectories;
  std::optional<MovingGoalTrajectory> moving_plan;
  std::vector<int64_t> outside;    // samples outside the safe set
  std::vector<int> first_outside;  // first such sample, -1: none
  std::vector<double> geodesic;    // NaN: none (no safe set, goal outside)
  std::vector<double> deviation;   // closed loop: max |x_cl - x|
  std::vector<int64_t> cl_steps;
  std::vector<std::optional<double>> cl_stop;
  std::vector<std::vector<Eigen::Vector2d>> gradient_paths;  // --compare-gradient-flow
  std::vector<int64_t> gradient_leaves;
  PlanStats stats;

  void Resize(size_t n);
};

// Throws Error(kUsage) for flags that do not go together, Error(kDataError),
// Error(kNoInput) for bad or missing inputs, Error(kViolated/kInconclusive)
// for a start or goal not proved inside X' of a certificate.
ResolvedPlan ResolvePlan(const PlanFlags& f);
PairResults RunPairs(const PlanFlags& f, const ResolvedPlan& r, const std::vector<Eigen::Index>& pairs);
// Writes --json/--csv/--svg of `f` from every pair's results (in pair
// order); returns the exit code.
int FinishPlan(const PlanFlags& f, const ResolvedPlan& r, const PairResults& all);

// Shard K of N owns the blocks of pairs b (PairBlockSize, src/planner.h: the
// pairs p = i * goals + j, start-major, in blocks of K(P) consecutive pairs:
// the multiple of 4 at or above P / 32, from 4 to 128) with b % N == K - 1: round
// robin, so every shard gets floor or ceil of blocks / N blocks, and each
// block is planned as the single run plans it (the same batch, so the same
// bits).
std::vector<Eigen::Index> ShardPairs(size_t pairs, const verify::EdgeShard& shard);

// The job: every flag that shapes the output (not --threads, not the output
// paths), and back. PlanJobFromJson throws Error(kDataError) "<source>: job: ...".
nlohmann::json PlanJobToJson(const PlanFlags& f);
PlanFlags PlanJobFromJson(const nlohmann::json& j, const std::string& source);

// plan --shard K/N: writes the partial plan of the shard (cli/plan_merge.cpp).
int WritePlanShard(const PlanFlags& f, const verify::EdgeShard& shard);

// merge of partial plans (cli/plan_merge.cpp). The flags merge takes for plans.
struct PlanMergeFlags {
  std::string csv, svg, model, certificate, safe_set, starts, goals;
};
void AddPlanMergeOptions(CLI::App* merge, PlanMergeFlags* flags);
// The parts' kind, from their "schema": true when all are partial plans,
// false when none is; Error(kDataError) when they are mixed.
bool ArePlanParts(const std::vector<std::string>& parts);
// Merges the partial plans into the plan one run gives; `json` is the merge's
// --json, `reproducible` its flag. Returns the exit code of the plan.
int MergePlanParts(const std::vector<std::string>& parts, const std::string& json, bool reproducible,
                   const PlanMergeFlags& flags);
// Certificate-only merge flags given with plan parts (and plan-only flags
// with certificate parts) are refused by the merge: Error(kUsage).

}  // namespace diffeocert::cli
