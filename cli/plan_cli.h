// The CLI side of plan and of `merge` for partial plans (cli/plan_command.cpp):
// flags in, api/plan_job.h and api/plan_merge.h do the work, the outcome out.
#pragma once

#include <CLI/CLI.hpp>
#include <string>
#include <vector>

#include <diffeocert/api/plan_job.h>
#include <diffeocert/api/plan_merge.h>

namespace diffeocert::cli {

// Writes the outcome's --csv and --svg (when given), then its JSON to `json`
// (stdout when empty or "-"), its warnings to stderr first; returns its exit code.
int WritePlanOutcome(const api::PlanOutcome& outcome, const std::string& json, const std::string& csv,
                     const std::string& svg);

// The flags merge takes for plans (--model and --safe-set are merge's own,
// shared with certificate parts).
struct PlanMergeFlags {
  std::string csv, svg;
  api::PlanMergeInputs inputs;
};
void AddPlanMergeOptions(CLI::App* merge, PlanMergeFlags* flags);
// Merges the partial plans into the plan one run gives; `json` is the merge's
// --json, `reproducible` its flag. Returns the exit code of the plan.
int MergePlanParts(const std::vector<std::string>& parts, const std::string& json, bool reproducible,
                   const PlanMergeFlags& flags);

}  // namespace diffeocert::cli
