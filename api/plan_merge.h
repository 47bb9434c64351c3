// `plan --shard K/N` and the merge of its partial plans (schema
// "diffeocert.partial-plan/1", docs/certificate-schema.md): all-pairs planning
// split by pair over processes or machines, merged into the plan one run
// gives (the same bytes, by the same code: api/plan_job.h's Resolve, Run and
// Finish).
#pragma once

#include <nlohmann/json.hpp>
#include <string>
#include <vector>

#include <diffeocert/api/plan_job.h>
#include <diffeocert/reports/split_parts.h>
#include <diffeocert/verify/edge_shard.h>

namespace diffeocert::api {

// Shard `shard` of the job's pairs: its partial plan (no wall times when the
// job is reproducible), with how many pairs it holds of how many.
struct PlanShardOutcome {
  nlohmann::json part;
  size_t shard_pairs = 0, pairs = 0;
};
// Error(kUsage) for a moving goal (one trajectory, nothing to split), and
// ResolvePlan's errors.
PlanShardOutcome RunPlanShard(const PlanJob& job, const verify::EdgeShard& shard);

// The parts' kind, from their "schema": true when all are partial plans,
// false when none is; Error(kDataError) when they are mixed.
bool ArePlanParts(const std::vector<std::string>& parts);

// Where the merge reads an input the parts' recorded path does not reach
// (empty: the recorded one); each is checked against the parts' request.
struct PlanMergeInputs {
  std::string model, certificate, safe_set, starts, goals;
};
struct PlanPart {
  std::string source;
  nlohmann::json j;
  reports::PartShard shard;
};
// The parts, checked to be one split of one job (same tool version, job and
// request; every shard once), and that job on `inputs` (Error(kUsage) for an
// input the parts were planned without); `reproducible` or the job's.
struct PlanParts {
  std::vector<PlanPart> parts;
  PlanJob job;
};
PlanParts ReadPlanParts(const std::vector<std::string>& paths, const PlanMergeInputs& inputs, bool reproducible);
// Re-resolves the job (checked against the parts' request), reads every pair
// (each sample re-checked against the safe set) and finishes the plan as one
// run does.
PlanOutcome MergePlanParts(const PlanParts& parts, const PlanOutputs& outputs = {});

}  // namespace diffeocert::api
