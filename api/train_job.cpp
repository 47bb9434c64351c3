// The train job (api/train_job.h). Messages and their order are the CLI's:
// the configuration's errors first, then the outputs', then the inputs'.
#include <diffeocert/api/train_job.h>

#include <tbb/global_control.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdarg>
#include <cstdio>
#include <filesystem>
#include <sstream>
#include <vector>

#include <diffeocert/api/output_paths.h>
#include <diffeocert/src/bilipnet.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/file_io.h>
#include <diffeocert/src/normalization.h>
#include <diffeocert/src/parse_number.h>
#include <diffeocert/train/own_map.h>
#include <diffeocert/train/sphere_world_training.h>
#include <diffeocert/train/sweep.h>
#include <diffeocert/train/training_log.h>

namespace diffeocert::api {

namespace {

namespace fs = std::filesystem;

__attribute__((format(printf, 1, 2))) std::string Printf(const char* format, ...) {
  va_list args, copy;
  va_start(args, format);
  va_copy(copy, args);
  const int n = std::vsnprintf(nullptr, 0, format, copy);
  va_end(copy);
  std::string out(static_cast<size_t>(std::max(n, 0)) + 1, '\0');
  std::vsnprintf(out.data(), out.size(), format, args);
  va_end(args);
  out.resize(static_cast<size_t>(std::max(n, 0)));
  return out;
}

void Note(const TrainJob& job, const std::string& line) {
  if (job.on_note) job.on_note(line);
}

// An output file must be creatable: its folder exists and is writable, and
// it is not itself a folder. Checked before hours of training, not after.
void CheckOutputFile(const std::string& path, const std::string& flag) {
  if (path.empty()) ThrowUsageError(flag + ": empty path");
  const fs::path p(path);
  std::error_code ec;
  if (fs::is_directory(p, ec)) ThrowUsageError(flag + " " + path + ": is a directory");
  const fs::path dir = p.has_parent_path() ? p.parent_path() : fs::path(".");
  if (!fs::is_directory(dir, ec))
    ThrowUsageError(flag + " " + path + ": directory " + dir.string() + " does not exist");
  if (::access(dir.c_str(), W_OK | X_OK) != 0)
    ThrowUsageError(flag + " " + path + ": directory " + dir.string() + " is not writable");
  if (fs::exists(p, ec) && ::access(p.c_str(), W_OK) != 0) ThrowUsageError(flag + " " + path + ": not writable");
}

geometry::SafeSet ReadMap(const std::string& name) {
  return name == "corridor" ? geometry::SafeSet::Corridor() : geometry::SafeSet::ReadFile(name);
}

std::string PlannerReportLine(const train::PlannerReport& r) {
  return Printf(
      "%s at r = %.6g, coverage %.4f; kappa = M_hull / m %.3g, velocity bound %.3g m/s (lambda %g; %s); paths: "
      "length / geodesic %.3f (median) %.3f (p95), max / median speed %.2f (median) %.2f (p95) over %d pairs",
      r.verdict.c_str(), r.radius, r.coverage, r.kappa_local, r.velocity_bound_world, r.lambda,
      r.constants_method.c_str(), r.paths.length_ratio_median, r.paths.length_ratio_p95, r.paths.speed_ratio_median,
      r.paths.speed_ratio_p95, r.paths.pairs);
}

// Dense sampling of what ships (certify proves): one line, and a warning
// line when a ring leaves its disk.
void NoteSphereWorldSample(const TrainJob& job, const ResolvedTrain& r, const train::TrainResult& result) {
  const auto net = BiLipNet::Load(job.out);
  const train::SphereWorldSample s = train::SampleSphereWorld(*net, *r.set, r.config.normalization, r.config.goal_world,
                                                              result.sphere_world, 0.005, 0.05);
  std::string margins;
  bool inside = s.ball_margin > 0 && s.min_gap > 0;
  for (const auto& d : s.disks) {
    margins += (margins.empty() ? "" : ", ") + Printf("%.4g", d.margin());
    inside = inside && d.margin() > 0;
  }
  Note(job, Printf("sphere world (sampled every 5 mm, %d ring points; certify proves): %zu disks, ring margins rho - "
                   "max |g - c| %s; outer ring min |g - c_0| %.4g, ball margin %.4g, smallest gap between disks "
                   "%.4g; grid coverage of Z %.4f (single ball %.4f)",
                   s.ring_points, s.disks.size(), margins.c_str(), s.outer_min, s.ball_margin, s.min_gap, s.coverage,
                   s.coverage_single_ball));
  if (!inside)
    Note(job,
         "warning: by sampling, a hole ring leaves its disk or the disks overlap or leave the ball: certify will not "
         "prove these disks; train longer or raise sphere_world.weight");
}

TrainOutcome RunSweepMode(const TrainJob& job) {
  const train::Sweep sweep = train::ReadSweep(job.sweep);
  std::error_code ec;
  if (fs::exists(job.out, ec) && !fs::is_directory(job.out, ec))
    ThrowUsageError("--out " + job.out + ": with --sweep it names a folder, and this is a file");
  const std::string set_name = sweep.settings.front().config.safe_set;
  for (const auto& s : sweep.settings)
    if (s.config.safe_set != set_name) ThrowUsageError("--sweep: every setting must use the same safe_set");
  const geometry::SafeSet set = ReadMap(set_name);
  const auto rows = train::RunSweep(sweep, set, job.out, [&job](const std::string& s) { Note(job, s); });
  TrainOutcome out;
  out.summary = "wrote " + job.out + "/sweep.md, sweep.csv, pareto.svg (" + std::to_string(rows.size()) + " settings)";
  Note(job, out.summary);
  return out;
}

TrainOutcome WriteConfigMode(const TrainJob& job) {
  const ResolvedTrainConfig c = ResolveTrainConfig(job);
  WriteFileAtomically(job.write_config, train::TrainConfigToDocumentedJson(c.config));
  TrainOutcome out;
  out.summary = "wrote " + job.write_config + " (edit it, then train --config " + job.write_config + " --out M)";
  Note(job, out.summary);
  return out;
}

}  // namespace

bool TrainJob::IsValid(std::string* error) const {
  if (out.empty() && write_config.empty()) return Invalid(error, "--out is required");
  if (!scenario.empty() && scenario != "corridor")
    return Invalid(error, "--scenario: unknown scenario \"" + scenario + "\" (known: corridor)");
  if (!scenario.empty() && !safe_set.empty()) return Invalid(error, "--safe-set excludes --scenario");
  if (!label_source.empty() && label_source != "rrt" && label_source != "geodesic")
    return Invalid(error, "--label-source: expected rrt or geodesic, got \"" + label_source + "\"");
  if (epochs && *epochs < 1) return Invalid(error, "--epochs must be >= 1, got " + std::to_string(*epochs));
  if (seed && *seed < 0) return Invalid(error, "--seed must be >= 0, got " + std::to_string(*seed));
  if (threads < 0 || threads > 1024)
    return Invalid(error, "--threads must be 0 (the configuration's) or 1 to 1024, got " + std::to_string(threads));
  if (checkpoint_every < 0)
    return Invalid(error, "--checkpoint-every must be >= 0, got " + std::to_string(checkpoint_every));
  if (robot_radius && !(*robot_radius >= 0 && std::isfinite(*robot_radius)))
    return Invalid(error, "--robot-radius must be a finite number >= 0");
  return true;
}

ResolvedTrainConfig ResolveTrainConfig(const TrainJob& job) {
  ThrowUnlessValid(job);
  ResolvedTrainConfig r;
  train::TrainConfig& config = r.config;
  const bool given = job.config_value.has_value() || !job.config.empty();
  config = job.config_value     ? *job.config_value
           : job.config.empty() ? train::ShippedRecipe()
                                : train::ReadTrainConfig(job.config);
  r.goal_source = job.config_value ? "goal_world of " + job.config_name
                  : !given         ? "the shipped recipe's goal_world"
                                   : "goal_world of " + job.config;
  if (!job.goal.empty()) {
    const std::vector<double> g = ParseNumberList(job.goal, "--goal");
    if (g.size() != 2) ThrowUsageError("--goal: expected X,Y (two numbers), got " + job.goal);
    config.goal_world = Eigen::Vector2d(g[0], g[1]);
    r.goal_source = "--goal";
  }
  if (!job.safe_set.empty()) {
    r.own_map = geometry::SafeSet::ReadFile(job.safe_set);
    // Without a configuration the map sets the coordinates and the own-map recipe applies (train/own_map.h).
    if (!given) {
      if (job.goal.empty())
        ThrowUsageError("--safe-set " + job.safe_set + " without --config needs --goal X,Y: a point inside the map (" +
                        train::DescribeExtent(r.own_map->BoundingBox()) + ")");
      config = train::ConfigForMap(train::OwnMapRecipe(job.sphere_world), job.safe_set, *r.own_map, config.goal_world);
    }
    config.safe_set = job.safe_set;
  }
  if (!job.scenario.empty()) config.safe_set = job.scenario;
  if (!job.data.empty()) config.data_file = job.data;
  if (job.label_source == "rrt") config.data.labels = train::LabelSource::kRrt;
  if (job.label_source == "geodesic") config.data.labels = train::LabelSource::kGeodesic;
  if (job.epochs) config.epochs = *job.epochs;
  if (job.seed) config.seed = static_cast<uint64_t>(*job.seed);
  if (job.threads > 0) config.threads = job.threads;
  if (job.sphere_world) config.sphere_world.enabled = true;
  if (job.robot_radius) config.robot_radius = *job.robot_radius;
  config.Validate();
  return r;
}

ResolvedTrain ResolveTrain(const TrainJob& job) {
  ResolvedTrainConfig c = ResolveTrainConfig(job);
  ResolvedTrain r;
  r.config = c.config;
  r.goal_source = c.goal_source;
  const train::TrainConfig& config = r.config;
  // Every output path is checked before any work.
  r.log_path = job.log.empty() ? job.out + ".log.jsonl" : job.log;
  r.checkpoint_path = job.checkpoint.empty() ? job.out + ".ckpt" : job.checkpoint;
  const std::string report_path = job.report.empty() ? job.out + ".report.json" : job.report;
  CheckOutputFile(job.out, "--out");
  CheckOutputFile(r.log_path, "--log");
  CheckOutputFile(r.checkpoint_path, "--checkpoint");
  if (!job.no_report) {
    CheckOutputFile(report_path, "--report");
    r.report_path = report_path;
  }
  // Every output against every input and every other output (a checkpoint
  // over the config, a log over the model). The data file and the safe set
  // may come from the config: named so.
  auto input = [&](const std::string& flag, const std::string& given, const std::string& key,
                   const std::string& value) {
    return NamedPath{
        given.empty() ? key + " of " + (job.config_value ? job.config_name : "--config " + job.config) : flag, value};
  };
  const std::vector<NamedPath> outputs = {
      {"--out", job.out}, {"--log", r.log_path}, {"--checkpoint", r.checkpoint_path}, {"--report", r.report_path}};
  CheckOutputsAreNotInputs({{"--config", job.config},
                            input("--safe-set", job.safe_set, "safe_set", config.safe_set),
                            input("--data", job.data, "data_file", config.data_file)},
                           outputs);
  // --resume reads the checkpoint that --checkpoint then replaces: that one pair is the point.
  CheckOutputsAreNotInputs({{"--resume", job.resume}}, {outputs[0], outputs[1], outputs[3]});
  if (!job.resume.empty()) r.resume = train::ReadCheckpoint(job.resume);

  r.thread_limit =
      std::make_shared<tbb::global_control>(tbb::global_control::max_allowed_parallelism, std::max(1, config.threads));
  r.map = c.own_map ? std::move(*c.own_map) : ReadMap(config.safe_set);
  // A disk robot trains where its centre may go: the map eroded by its radius.
  r.set = train::SafeSetForRobot(*r.map, config.robot_radius);
  r.set_name = config.robot_radius > 0
                   ? config.safe_set + " eroded by the robot radius " + FormatDouble(config.robot_radius)
                   : config.safe_set;
  if (config.data_file.empty()) train::CheckGoalInside(*r.set, r.set_name, config.goal_world, r.goal_source);
  if (config.robot_radius > 0)
    Note(job, Printf("robot radius %s: training in the map eroded by it (area %.6g -> %.6g)",
                     FormatDouble(config.robot_radius).c_str(), r.map->Area(), r.set->Area()));
  r.data = train::MakeTrainingData(config, *r.set);
  Note(job, std::to_string(r.data.CountSafe()) + " safe, " + std::to_string(r.data.CountUnsafe()) +
                " unsafe samples; depth " + std::to_string(config.depth) + ", " + std::to_string(config.epochs) +
                " epochs" + (r.resume ? ", resuming after epoch " + std::to_string(r.resume->epoch) : ""));
  return r;
}

train::TrainResult RunTrain(const TrainJob& job, const ResolvedTrain& r) {
  train::TrainOptions options;
  options.set = &*r.set;
  options.stop = job.stop;
  options.checkpoint_every = job.checkpoint_every;
  const std::string checkpoint_path = r.checkpoint_path;
  options.on_checkpoint = [checkpoint_path](const train::TrainCheckpoint& c) {
    train::WriteCheckpoint(checkpoint_path, c);
  };
  if (r.resume) options.resume = &*r.resume;
  options.on_epoch = job.on_epoch;
  options.on_log = job.on_log;
  return train::Train(r.config, r.data, options);
}

TrainOutcome FinishTrain(const TrainJob& job, const ResolvedTrain& r, const train::TrainResult& result) {
  TrainOutcome out;
  if (result.interrupted) {
    out.interrupted = true;
    out.summary = "interrupted after epoch " + std::to_string(result.epochs_done) + " of " +
                  std::to_string(r.config.epochs) + "; checkpoint " + r.checkpoint_path + " (continue with --resume " +
                  r.checkpoint_path + ")";
    return out;
  }
  train::WriteModel(job.out, result);
  train::WriteTrainingLog(r.log_path, result.log);
  std::ostringstream summary;  // the stream's default number format, as the CLI always printed it
  summary << "wrote " << job.out << " (training " << FormatTrainingDuration(result.seconds) << ", CPU "
          << FormatTrainingDuration(result.cpu_seconds) << ", final loss " << result.final_loss << ", "
          << result.safe_violations << " safe / " << result.unsafe_violations << " unsafe samples on the wrong side)";
  out.summary = summary.str();
  Note(job, out.summary);
  if (r.config.sphere_world.enabled && job.on_note) NoteSphereWorldSample(job, r, result);
  if (!job.no_report) {
    // Evaluate what ships: the float32 file read back.
    const auto net = BiLipNet::Load(job.out);
    out.report = train::EvaluatePlanner(*net, *r.set, r.config.normalization, r.config.goal_world);
    WriteFileAtomically(r.report_path, train::PlannerReportJson(*out.report) + "\n");
    Note(job, PlannerReportLine(*out.report));
  }
  std::error_code ec;
  fs::remove(r.checkpoint_path, ec);  // the run finished: its checkpoint is stale
  return out;
}

TrainOutcome RunTrainJob(const TrainJob& job) {
  ThrowUnlessValid(job);
  if (!job.sweep.empty()) return RunSweepMode(job);
  if (!job.write_config.empty()) return WriteConfigMode(job);
  const ResolvedTrain r = ResolveTrain(job);
  return FinishTrain(job, r, RunTrain(job, r));
}

std::string FormatTrainingDuration(double s) {
  if (s < 60) return Printf("%.0f s", s);
  if (s < 3600) return Printf("%d min %02d s", static_cast<int>(s) / 60, static_cast<int>(s) % 60);
  return Printf("%d h %02d min", static_cast<int>(s) / 3600, (static_cast<int>(s) / 60) % 60);
}

}  // namespace diffeocert::api
