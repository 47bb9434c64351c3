// `plan` as a job, shared by the CLI and the Python module, in three stages
// so that `plan --shard K/N` and the merge of partial plans (api/plan_merge.h)
// run exactly the code a single run does:
//   ResolvePlan: the job -> model, hashes, normalisation, safe set, X', starts
//                and goals (checked against a certificate), each with where
//                it came from, and a record of the resolved inputs by SHA-256
//                (ResolvedPlan::request);
//   RunPlan:     the per-pair work (planner/all_pairs.h) for a list of pair
//                indices: all of them, or one shard's;
//   FinishPlan:  the global work (moving-goal bound, gradient-flow search,
//                verdict, summary) and the outcome: the plan's JSON (schema
//                diffeocert.plan/1), the CSV and the SVG when asked for, a
//                brief text report, the exit code.
#pragma once

#include <functional>
#include <memory>
#include <nlohmann/json.hpp>
#include <optional>
#include <string>
#include <vector>

#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/planner/all_pairs.h>
#include <diffeocert/planner/sphere_world_paths.h>
#include <diffeocert/planner/trajectories.h>
#include <diffeocert/reports/certificate_reader.h>
#include <diffeocert/src/map.h>
#include <diffeocert/src/normalization.h>
#include <diffeocert/verify/edge_shard.h>
#include <diffeocert/verify/map_enclosure.h>

namespace diffeocert::api {

// What to plan: every setting that shapes the output (PlanJobToJson records
// each one), as the CLI's flags give them (points and numbers as text, parsed
// and checked by ResolvePlan with the flags' names in messages).
struct PlanJob {
  std::string certificate, model, scenario, safe_set;
  std::string start, goal, starts, goals, goal_path;
  std::string center, radius;  // X' without a certificate (figures and the gradient-flow comparison)
  std::string flow = "natural-gradient";
  double goal_speed_bound = 0;
  bool cold_inverse = false, closed_loop = false, skip_outside = false, compare_gradient_flow = false;
  bool reproducible = false;  // no wall times: byte-identical for the same inputs
  // With a sphere-world certificate, --closed-loop integrates the navigation
  // function's feedback (planner/sphere_world_feedback.h) with this exponent k.
  double navigation_exponent = kDefaultNavigationExponent;
  static constexpr double kDefaultNavigationExponent = 8.0;
  int svg_max_trajectories = 400;
  // --speed-limit V (world units per second; 0: none): the same paths on the
  // clock of the flow scaled by min(1, V / |f|) (planner/speed_limit.h).
  double speed_limit = 0;
  PlanOptions options;
  IntegrationOptions integration;
  std::string input_scale, input_offset;  // --input-scale / --input-offset
  // Notes said while resolving (a default taken from the certificate, a start
  // skipped by skip_outside), one line each without a prefix; also kept in
  // ResolvedPlan::notes.
  std::function<void(const std::string&)> on_note;
};

// The certificate's lambda unless `lambda_given`, and the horizon 10 / lambda
// unless `t_final_given` (the z-line decays as e^{-lambda t}: at lambda 1 the
// default 10 s); each default taken is said through job->on_note.
void ApplyPlanDefaults(PlanJob* job, bool lambda_given, bool t_final_given);

// Points with where each came from, for messages.
struct NamedPoints {
  Eigen::Matrix2Xd points;
  std::vector<std::string> names;
};

// Where a resolved input came from ("--model", "certificate C.json", "model
// metadata", "scenario corridor", ...).
struct InputSources {
  std::string model, normalization, safe_set, center, x_prime;
};

struct ResolvedPlan {
  PlanOptions options;             // validated, flow and warm start from the job
  IntegrationOptions integration;  // validated, relative tolerance = absolute
  bool moving = false;             // goal_path (Thm 2): one trajectory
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
  // With a certificate: the boundary proof's lower bound recomputed now about
  // the certificate's centre, and whether its safe set was re-read from its source.
  double reproved_lower_bound = 0;
  bool safe_set_reread = false;
  // A sphere-world certificate (properties.sphere_world): its disks, re-proved
  // now with its centre and radius (the boundary proof then runs over the
  // rings assigned to the exterior), and the planner's graph of Z: plans
  // follow Z's shortest paths (planner/sphere_world_paths.h), not segments.
  std::optional<SphereWorld> sphere_world;
  std::unique_ptr<SphereWorldGraph> sphere_graph;
  double reproved_min_disk_gap = 0;  // min over disk pairs of |c_i - c_j| - rho_i - rho_j, proved now
  NamedPoints starts, goals;         // after skip_outside
  std::optional<GoalPath> goal_path;
  InputSources sources;
  std::vector<std::string> notes;  // as said through PlanJob::on_note
  // Everything resolved that the output depends on: inputs by SHA-256 and
  // point counts, normalisation, X', options.
  nlohmann::json request;

  size_t pairs() const { return moving ? 1 : static_cast<size_t>(starts.points.cols() * goals.points.cols()); }
  std::string PairName(size_t p, const PlanJob& job) const;
  // The pairs' common problem (points into this).
  planner::PairProblem Problem(const PlanJob& job) const;
};

// Throws Error(kUsage) for settings that do not go together, Error(kDataError),
// Error(kNoInput) for bad or missing inputs, Error(kViolated/kInconclusive)
// for a start or goal not proved inside X' of a certificate.
ResolvedPlan ResolvePlan(const PlanJob& job);
// The pairs `pairs` (increasing; whole blocks, see ShardPairs). Error(kInternal)
// when a sample of a plan safe by its certificate lies outside the safe set.
planner::PairResults RunPlan(const PlanJob& job, const ResolvedPlan& r, const std::vector<Eigen::Index>& pairs);

// The outputs to make beside the JSON (each costs: the SVG measures X').
struct PlanOutputs {
  bool csv = false, svg = false;
};
struct PlanOutcome {
  nlohmann::json plan;   // schema diffeocert.plan/1 (no wall times when reproducible)
  std::string csv, svg;  // when asked for
  int exit_code = 0;     // 0, or 1: samples outside the safe set or a moving goal's bound broken
  // One line each: the first sample outside the safe set.
  std::vector<std::string> warnings;
  // Brief text report: "12 pairs, 12 arrived (median 7.31 s), safe by certificate".
  std::string summary;
};
// From every pair's results (in pair order).
PlanOutcome FinishPlan(const PlanJob& job, const ResolvedPlan& r, const planner::PairResults& all,
                       const PlanOutputs& outputs = {});
// Resolve, run every pair, finish.
PlanOutcome RunPlanJob(const PlanJob& job, const PlanOutputs& outputs = {});

// Shard K of N owns the blocks of pairs b (PairBlockSize, planner/trajectories.h:
// the pairs p = i * goals + j, start-major, in blocks of K(P) consecutive
// pairs: the multiple of 4 at or above P / 32, from 4 to 128) with
// b % N == K - 1: round robin, so every shard gets floor or ceil of blocks / N
// blocks, and each block is planned as the single run plans it (the same
// batch, so the same bits).
std::vector<Eigen::Index> ShardPairs(size_t pairs, const verify::EdgeShard& shard);

// The job: every setting that shapes the output (not on_note), and back.
// PlanJobFromJson throws Error(kDataError) "<source>: job: ...".
nlohmann::json PlanJobToJson(const PlanJob& job);
PlanJob PlanJobFromJson(const nlohmann::json& j, const std::string& source);

}  // namespace diffeocert::api
