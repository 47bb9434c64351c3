// `train` as a job: a BiLipNet for a safe set, in the users' file layout
// (model, training log, checkpoint, planner report), in three stages:
//   ResolveTrain: the job -> the training configuration (the shipped recipe,
//                 or --config, with the map's own coordinates for --safe-set
//                 without --config: train/own_map.h), every output path
//                 checked against the inputs before any work, the checkpoint
//                 to resume, the safe set eroded by the robot radius, the goal
//                 checked inside it, and the training data;
//   RunTrain:     the training loop (train/trainer.h), stoppable, with
//                 checkpoints;
//   FinishTrain:  the model and its log written, the sphere world sampled
//                 (when notes are wanted), the planner report of the float32
//                 file read back, the stale checkpoint removed.
// RunTrainJob also runs the job's two other modes: write_config (the
// configuration with a description per field, and stop) and sweep (a grid of
// settings, train/sweep.h).
#pragma once

#include <atomic>
#include <cstdint>
#include <functional>
#include <memory>
#include <optional>
#include <string>

#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/labelled_data.h>
#include <diffeocert/train/checkpoint.h>
#include <diffeocert/train/config.h>
#include <diffeocert/train/planner_report.h>
#include <diffeocert/train/trainer.h>

namespace diffeocert::api {

// As the CLI's flags give them (the goal as text, parsed by the resolver
// with the flag's name in messages); an unset field keeps the
// configuration's value.
struct TrainJob {
  std::string config;  // a training configuration JSON (empty: train::ShippedRecipe())
  // A configuration already read (Python's dict), in place of the file
  // `config`; config_name names it in messages.
  std::optional<train::TrainConfig> config_value;
  std::string config_name = "the given configuration";
  std::string scenario;      // "corridor" or empty
  std::string safe_set;      // a WKT / GeoJSON file (not with scenario)
  std::string goal;          // "X,Y" in world units (overrides goal_world)
  std::string data;          // labelled data (CSV or .mat) instead of generated data
  std::string label_source;  // "rrt", "geodesic" or empty
  std::optional<int> epochs;
  std::optional<int64_t> seed;
  int threads = 0;  // 0: the configuration's
  std::optional<double> robot_radius;
  bool sphere_world = false;  // sets sphere_world.enabled

  // Outputs. log, checkpoint and report default to <out>.log.jsonl,
  // <out>.ckpt and <out>.report.json.
  std::string out, log, checkpoint, report;
  bool no_report = false;
  int checkpoint_every = 0;  // epochs between checkpoints (0: only when stopped)
  std::string resume;        // continue the run of this checkpoint

  // The other modes: write the resolved configuration here and stop; or
  // train every setting of this sweep file into the folder `out`.
  std::string write_config, sweep;

  // How to run (nothing here changes the result). Training stops after the
  // epoch in which *stop becomes true, with a checkpoint.
  const std::atomic<bool>* stop = nullptr;
  std::function<void(const train::EpochProgress&)> on_epoch;
  std::function<void(const train::EpochLog&)> on_log;  // every logged epoch (config.log_every)
  // Notes (what was written, the planner report's line, the sphere world's
  // sampling), one line each without a prefix; none, and no sphere-world
  // sampling, when empty.
  std::function<void(const std::string&)> on_note;

  // False with a one-line message naming the flag when a value is out of
  // range or a required output is missing (Ceres' Solver::Options::IsValid).
  bool IsValid(std::string* error) const;
};

// The training configuration the job describes, validated, with where its
// goal came from (for CheckGoalInside's message) and the map of --safe-set
// as read. Throws Error(kUsage) for an invalid job or --safe-set without
// --config and --goal, Error(kDataError / kNoInput) for bad or missing files.
struct ResolvedTrainConfig {
  train::TrainConfig config;
  std::string goal_source;
  std::optional<geometry::SafeSet> own_map;
};
ResolvedTrainConfig ResolveTrainConfig(const TrainJob& job);

struct ResolvedTrain {
  train::TrainConfig config;
  std::string goal_source;
  std::string log_path, checkpoint_path, report_path;  // report_path empty with no_report
  std::optional<train::TrainCheckpoint> resume;
  // TBB's process-wide parallelism capped at config.threads while this lives
  // (data generation, training, the report).
  std::shared_ptr<void> thread_limit;
  std::optional<geometry::SafeSet> map;  // the map as given
  std::optional<geometry::SafeSet> set;  // eroded by config.robot_radius: where the data are
  std::string set_name;                  // for messages
  LabelledData data;
};
// The configuration, then every output path (creatable, not an input, not
// another output), before any work; Error(kUsage) naming the flag.
ResolvedTrain ResolveTrain(const TrainJob& job);

// The training run (result.interrupted when job.stop was set; the checkpoint
// is then at resolved.checkpoint_path).
train::TrainResult RunTrain(const TrainJob& job, const ResolvedTrain& resolved);

struct TrainOutcome {
  bool interrupted = false;
  std::optional<train::PlannerReport> report;  // unless no_report (or interrupted)
  // One line: "wrote m.safetensors (training 3 s, CPU 5 s, final loss ...)",
  // or "interrupted after epoch 12 of 4000; checkpoint ... (continue with
  // --resume ...)".
  std::string summary;
};
// Writes the model, the log and the report (Error(kCantCreate) when one
// cannot be written); after an interrupt, writes nothing.
TrainOutcome FinishTrain(const TrainJob& job, const ResolvedTrain& resolved, const train::TrainResult& result);

// Resolve, run, finish; or write the configuration; or run the sweep.
TrainOutcome RunTrainJob(const TrainJob& job);

// "42 s", "3 min 07 s", "2 h 05 min": training times in messages.
std::string FormatTrainingDuration(double seconds);

}  // namespace diffeocert::api
