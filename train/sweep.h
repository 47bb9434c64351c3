// A small grid of training settings, trained one after another, each model
// evaluated as a user would pick it (train/planner_report.h), and a table and
// a Pareto plot (coverage against local kappa and against the velocity bound).
//
// Sweep file (JSON):
//   {"base": "corridor.train.json",        // optional; relative to the sweep file; default: built-in defaults
//    "overrides": {"epochs": 1000},        // optional; applied to every setting
//    "settings": [{"name": "plain", "overrides": {}},
//                 {"name": "cap1e3", "overrides": {"kappa_cap": 1000}}, ...]}
// Outputs in the output folder: <name>.safetensors, <name>.log.jsonl,
// <name>.report.json per setting, and sweep.md (Markdown table), sweep.csv,
// pareto.svg. A setting whose model and report already exist with the same
// configuration is not retrained (so an interrupted sweep continues).
#pragma once

#include <functional>
#include <string>
#include <vector>

#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/train/config.h>
#include <diffeocert/train/planner_report.h>

namespace diffeocert::train {

struct SweepSetting {
  std::string name;       // [A-Za-z0-9_.-]+
  std::string overrides;  // JSON object text
  TrainConfig config;     // base + sweep overrides + setting overrides
};

struct Sweep {
  std::vector<SweepSetting> settings;
};

// Error(kDataError) "<path>: ..." for a malformed file or setting.
Sweep ReadSweep(const std::string& path);

struct SweepRow {
  std::string name, overrides;
  double train_seconds = 0, train_cpu_seconds = 0;
  bool reused = false;
  PlannerReport report;
  bool pareto = false;  // not dominated in (coverage up, kappa down)
};

// Trains and evaluates every setting in `map` (eroded by the setting's
// robot_radius when > 0); `status` gets one line per step.
std::vector<SweepRow> RunSweep(const Sweep& sweep, const geometry::SafeSet& map, const std::string& out_dir,
                               const std::function<void(const std::string&)>& status = {});

// Marks the rows on the (coverage, kappa) Pareto front.
void MarkPareto(std::vector<SweepRow>* rows);
std::string SweepMarkdown(const std::vector<SweepRow>& rows);
std::string SweepCsv(const std::vector<SweepRow>& rows);
// Two panels: local kappa and velocity bound (log scales) against coverage.
std::string ParetoSvg(const std::vector<SweepRow>& rows);

}  // namespace diffeocert::train
