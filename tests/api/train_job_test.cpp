// `train` as a job (api/train_job.h), called as a library: an L-shaped room
// of one's own without a configuration resolves to the bounding box's closed
// form normalisation, which the model then records with the goal and the box
// (and evaluate reads back); a tiny run's loss falls, its file is the float32
// rounding of the parameters in memory, its report is what evaluate says of
// the file; a stop leaves a checkpoint that resumes to the same weights; and
// what the job refuses, by flag.
#include <diffeocert/api/train_job.h>

#include <gtest/gtest.h>

#include <atomic>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <limits>
#include <utility>
#include <vector>

#include "tests/support/test_support.h"
#include <diffeocert/api/evaluate_job.h>
#include <diffeocert/api/model_normalization.h>
#include <diffeocert/src/bilipnet.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/safetensors.h>

namespace diffeocert::api {
namespace {

namespace fs = std::filesystem;

// The L: [0, 4] x [0, 1] and [0, 1] x [0, 3]; bounding box [0, 4] x [0, 3].
const char kLRoom[] = "POLYGON((0 0, 4 0, 4 1, 1 1, 1 3, 0 3, 0 0))";

std::string WriteText(const std::string& path, const std::string& text) {
  std::ofstream(path) << text;
  return path;
}

// A configuration small enough to train in a fraction of a second.
train::TrainConfig TinyConfig() {
  train::TrainConfig c;
  c.depth = 2;
  c.units = {8};
  c.epochs = 40;
  c.batch_size = 64;
  c.threads = 2;
  c.coverage_every = 0;
  c.data.safe_samples = 300;
  c.data.boundary_samples = 300;
  c.data.outside_samples = 100;
  c.data.near_boundary_samples = 100;
  return c;
}

TrainJob TinyJob(const std::string& dir) {
  TrainJob job;
  job.config = WriteText(dir + "/tiny.json", train::TrainConfigToJson(TinyConfig()));
  job.out = dir + "/m.safetensors";
  return job;
}

TEST(TrainJob, OwnMapWithoutConfigTakesTheBoxClosedFormAndTheModelRecordsIt) {
  const std::string dir = testing::TempDir();
  TrainJob job;
  job.safe_set = WriteText(dir + "/l.wkt", kLRoom);
  job.goal = "0.5,2.5";
  job.epochs = 2;
  job.no_report = true;
  job.out = dir + "/l.safetensors";
  std::vector<std::string> notes;
  job.on_note = [&](const std::string& n) { notes.push_back(n); };
  const ResolvedTrain r = ResolveTrain(job);
  // x_model = (x - centre) / max(width, height) + 0.5 with centre (2, 1.5), longer side 4.
  EXPECT_EQ(r.config.normalization.scale, Eigen::Vector2d(0.25, 0.25));
  EXPECT_EQ(r.config.normalization.offset, Eigen::Vector2d(0.5 - 2 * 0.25, 0.5 - 1.5 * 0.25));
  EXPECT_EQ(r.config.goal_world, Eigen::Vector2d(0.5, 2.5));
  EXPECT_EQ(r.goal_source, "--goal");
  EXPECT_EQ(r.config.safe_set, job.safe_set);
  EXPECT_EQ(r.config.epochs, 2);
  EXPECT_EQ(r.log_path, job.out + ".log.jsonl");
  EXPECT_EQ(r.checkpoint_path, job.out + ".ckpt");
  EXPECT_EQ(r.report_path, "");
  EXPECT_NEAR(r.set->Area(), 4 + 2, 1e-12);  // the L's area: no robot radius, no erosion
  // Every generated safe sample lies in the L.
  for (Eigen::Index i = 0; i < r.data.points.cols(); ++i)
    if (r.data.label(i) == LabelledData::kSafe) {
      const Eigen::Vector2d p = r.data.points.col(i);
      EXPECT_TRUE(p.x() >= 0 && p.x() <= 4 && p.y() >= 0 && p.y() <= 3 && (p.x() <= 1 || p.y() <= 1)) << p.transpose();
    }
  ASSERT_EQ(notes.size(), 1u);
  EXPECT_EQ(notes[0], std::to_string(r.data.CountSafe()) + " safe, " + std::to_string(r.data.CountUnsafe()) +
                          " unsafe samples; depth 6, 2 epochs");

  const TrainOutcome out = FinishTrain(job, r, RunTrain(job, r));
  EXPECT_FALSE(out.interrupted);
  EXPECT_FALSE(out.report.has_value());
  EXPECT_EQ(out.summary.rfind("wrote " + job.out + " (training ", 0), 0u) << out.summary;
  EXPECT_FALSE(fs::exists(job.out + ".report.json"));
  EXPECT_FALSE(fs::exists(r.checkpoint_path));
  // The model records the coordinates, the goal and the box, read as certify reads them.
  const auto net = BiLipNet::Load(job.out);
  const ModelHints hints = ReadMapHints(*net, job.out);
  ASSERT_TRUE(hints.normalization && hints.goal_world && hints.box_lo && hints.box_hi);
  EXPECT_EQ(hints.normalization->scale, Eigen::Vector2d(0.25, 0.25));
  EXPECT_EQ(hints.normalization->offset, Eigen::Vector2d(0, 0.125));
  EXPECT_EQ(*hints.goal_world, Eigen::Vector2d(0.5, 2.5));
  EXPECT_EQ(*hints.box_lo, Eigen::Vector2d(0, 0));
  EXPECT_EQ(*hints.box_hi, Eigen::Vector2d(4, 3));
  EXPECT_EQ(hints.safe_set, job.safe_set);
  EXPECT_FALSE(hints.robot_radius.has_value());
  // evaluate takes the same defaults from the file.
  EvaluateJob e;
  e.model = job.out;
  e.safe_set = job.safe_set;
  const ResolvedEvaluate er = ResolveEvaluate(e);
  EXPECT_EQ(er.normalization.scale, hints.normalization->scale);
  EXPECT_EQ(er.normalization.offset, hints.normalization->offset);
  EXPECT_EQ(er.goal_world, Eigen::Vector2d(0.5, 2.5));
  fs::remove_all(dir);
}

TEST(TrainJob, RobotRadiusErodesTheMapAndIsRecorded) {
  const std::string dir = testing::TempDir();
  TrainJob job;
  job.safe_set = WriteText(dir + "/l.wkt", kLRoom);
  job.goal = "0.5,2.5";
  job.robot_radius = 0.1;
  job.out = dir + "/l.safetensors";
  std::vector<std::string> notes;
  job.on_note = [&](const std::string& n) { notes.push_back(n); };
  const ResolvedTrain r = ResolveTrain(job);
  EXPECT_EQ(r.config.robot_radius, 0.1);
  EXPECT_EQ(r.set_name, job.safe_set + " eroded by the robot radius 0.1");
  // The exact erosion by rho: the two inset rectangles [rho, 4 - rho] x [rho, 1 - rho] and
  // [rho, 1 - rho] x [rho, 3 - rho], and at the reflex corner (1, 1) the square [1 - rho, 1]^2
  // less the quarter disk about the corner. The polygon computed lies inside the erosion by 0.1
  // and contains the erosion by the circumradius of the 32-gon around the disk.
  const auto area = [](double rho) {
    const double w = 1 - 2 * rho;
    return (4 - 2 * rho) * w + w * (3 - 2 * rho) - w * w + rho * rho * (1 - M_PI / 4);
  };
  EXPECT_LE(r.set->Area(), area(0.1));
  EXPECT_GE(r.set->Area(), area(0.1 / std::cos(M_PI / 32)));
  char expected[128];
  std::snprintf(expected, sizeof expected, "robot radius 0.1: training in the map eroded by it (area 6 -> %.6g)",
                r.set->Area());
  ASSERT_FALSE(notes.empty());
  EXPECT_EQ(notes[0], expected);
  fs::remove_all(dir);
}

TEST(TrainJob, GoalOutsideTheMapNamesTheExtent) {
  const std::string dir = testing::TempDir();
  TrainJob job;
  job.safe_set = WriteText(dir + "/l.wkt", kLRoom);
  job.out = dir + "/l.safetensors";
  // Without a goal: the map's extent, to pick one from.
  EXPECT_DC_ERROR(ResolveTrain(job), ExitCode::kUsage, "--safe-set " + job.safe_set,
                  "needs --goal X,Y: a point inside the map (x in [0, 4], y in [0, 3])");
  // In the bounding box, outside the L (its notch).
  job.goal = "3,2.5";
  EXPECT_DC_ERROR(ResolveTrain(job), ExitCode::kDataError, "goal (3, 2.5) from --goal is not inside the safe set",
                  "(its extent: x in [0, 4], y in [0, 3])");
  job.goal = "1,2,3";
  EXPECT_DC_ERROR(ResolveTrain(job), ExitCode::kUsage, "--goal: expected X,Y (two numbers), got 1,2,3");
  EXPECT_FALSE(fs::exists(job.out));
  fs::remove_all(dir);
}

TEST(TrainJob, IsValidNamesTheFlag) {
  TrainJob valid;
  valid.out = "m.safetensors";
  std::string why = "unchanged";
  EXPECT_TRUE(valid.IsValid(&why)) << why;
  EXPECT_EQ(why, "unchanged");
  const std::vector<std::pair<std::string, std::function<void(TrainJob*)>>> breaks = {
      {"--out is required", [](TrainJob* j) { j->out.clear(); }},
      {"--epochs", [](TrainJob* j) { j->epochs = 0; }},
      {"--seed", [](TrainJob* j) { j->seed = -1; }},
      {"--threads", [](TrainJob* j) { j->threads = 1025; }},
      {"--checkpoint-every", [](TrainJob* j) { j->checkpoint_every = -1; }},
      {"--robot-radius must be a finite number >= 0",
       [](TrainJob* j) { j->robot_radius = std::numeric_limits<double>::quiet_NaN(); }},
      {"--robot-radius", [](TrainJob* j) { j->robot_radius = -0.5; }},
      {"--scenario", [](TrainJob* j) { j->scenario = "maze"; }},
      {"--safe-set excludes --scenario",
       [](TrainJob* j) {
         j->scenario = "corridor";
         j->safe_set = "l.wkt";
       }},
      {"--label-source", [](TrainJob* j) { j->label_source = "astar"; }},
  };
  for (const auto& [field, spoil] : breaks) {
    TrainJob job = valid;
    spoil(&job);
    EXPECT_FALSE(job.IsValid(&why)) << field;
    EXPECT_NE(why.find(field), std::string::npos) << field << ": " << why;
    EXPECT_EQ(why.find('\n'), std::string::npos) << why;
    EXPECT_THROW(ResolveTrain(job), InvalidOptions) << field;
    EXPECT_DC_ERROR(RunTrainJob(job), ExitCode::kUsage, field);
  }
  // --write-config needs no --out.
  TrainJob write = valid;
  write.out.clear();
  write.write_config = "c.json";
  EXPECT_TRUE(write.IsValid(&why)) << why;
}

TEST(TrainJob, TinyRunLearnsWritesTheFloat32ParamsAndReportsWhatEvaluateSays) {
  const std::string dir = testing::TempDir();
  TrainJob job = TinyJob(dir);
  std::vector<double> epoch_losses;
  job.on_epoch = [&](const train::EpochProgress& p) { epoch_losses.push_back(p.loss); };
  const ResolvedTrain r = ResolveTrain(job);
  EXPECT_EQ(r.report_path, job.out + ".report.json");
  const train::TrainResult result = RunTrain(job, r);
  ASSERT_EQ(result.log.size(), 40u);
  ASSERT_EQ(epoch_losses.size(), 40u);
  EXPECT_EQ(result.epochs_done, 40);
  EXPECT_LT(result.log.back().loss, 0.05 * result.log.front().loss)
      << result.log.front().loss << " -> " << result.log.back().loss;
  const TrainOutcome out = FinishTrain(job, r, result);
  ASSERT_TRUE(out.report.has_value());

  // The file is the float32 rounding of the parameters in memory, nothing else.
  TensorFile rounded = result.params.ToTensorFile();
  for (auto& [name, t] : rounded.tensors)
    for (double& v : t.values) v = static_cast<float>(v);
  const BiLipNet expected(BiLipNetParams::FromTensorFile(rounded, "rounded"));
  const BiLipNet in_memory(result.params);
  const auto shipped = BiLipNet::Load(job.out);
  PointBatch x(2, 5);
  x << 0.1, 0.3, 0.5, 0.7, 0.9, 0.2, 0.8, 0.5, 0.4, 0.6;
  PointBatch y_file, y_expected, y_memory;
  shipped->Evaluate(x, &y_file);
  expected.Evaluate(x, &y_expected);
  in_memory.Evaluate(x, &y_memory);
  EXPECT_EQ(y_file, y_expected);
  EXPECT_LT((y_file - y_memory).cwiseAbs().maxCoeff(), 1e-5 * (1 + y_memory.cwiseAbs().maxCoeff()));

  // The log file has one line per logged epoch; the checkpoint is gone.
  std::ifstream log(r.log_path);
  int lines = 0;
  for (std::string line; std::getline(log, line);) ++lines;
  EXPECT_EQ(lines, 40);
  EXPECT_FALSE(fs::exists(r.checkpoint_path));
  // The report written is the outcome's, and evaluate of the file (the
  // corridor, the model's recorded goal and normalisation) says the same.
  const nlohmann::json written = testing::ReadJson(r.report_path);
  EXPECT_EQ(testing::WithoutTimings(written),
            testing::WithoutTimings(nlohmann::json::parse(train::PlannerReportJson(*out.report))));
  EvaluateJob e;
  e.model = job.out;
  e.scenario = "corridor";
  const EvaluateOutcome ev = RunEvaluateJob(e);
  EXPECT_EQ(testing::WithoutTimings(ev.json), testing::WithoutTimings(written));
  EXPECT_EQ(ev.report.radius, out.report->radius);
  EXPECT_EQ(ev.report.coverage, out.report->coverage);
  fs::remove_all(dir);
}

TEST(TrainJob, StopLeavesACheckpointThatResumesToTheSameWeights) {
  const std::string dir = testing::TempDir();
  TrainJob whole = TinyJob(dir);
  whole.no_report = true;
  whole.out = dir + "/whole.safetensors";
  RunTrainJob(whole);

  TrainJob job = TinyJob(dir);
  job.no_report = true;
  std::atomic<bool> stop{false};
  job.stop = &stop;
  job.on_epoch = [&](const train::EpochProgress& p) {
    if (p.epoch == 13) stop = true;
  };
  const ResolvedTrain r = ResolveTrain(job);
  const TrainOutcome stopped = FinishTrain(job, r, RunTrain(job, r));
  EXPECT_TRUE(stopped.interrupted);
  EXPECT_EQ(stopped.summary, "interrupted after epoch 13 of 40; checkpoint " + r.checkpoint_path +
                                 " (continue with --resume " + r.checkpoint_path + ")");
  EXPECT_FALSE(fs::exists(job.out));
  ASSERT_TRUE(fs::exists(r.checkpoint_path));

  TrainJob resume = TinyJob(dir);
  resume.no_report = true;
  resume.resume = r.checkpoint_path;
  std::vector<std::string> notes;
  resume.on_note = [&](const std::string& n) { notes.push_back(n); };
  EXPECT_FALSE(RunTrainJob(resume).interrupted);
  ASSERT_FALSE(notes.empty());
  EXPECT_NE(notes[0].find(", resuming after epoch 13"), std::string::npos) << notes[0];
  const TensorFile a = ReadSafetensors(whole.out), b = ReadSafetensors(resume.out);
  ASSERT_EQ(a.tensors.size(), b.tensors.size());
  for (const auto& [name, t] : a.tensors) EXPECT_EQ(t.values, b.tensors.at(name).values) << name;
  fs::remove_all(dir);
}

TEST(TrainJob, WriteConfigWritesTheResolvedConfigurationAndOutputsAreChecked) {
  const std::string dir = testing::TempDir();
  TrainJob job;
  job.safe_set = WriteText(dir + "/l.wkt", kLRoom);
  job.goal = "0.5,2.5";
  job.seed = 7;
  job.write_config = dir + "/c.json";
  const TrainOutcome out = RunTrainJob(job);
  EXPECT_EQ(out.summary,
            "wrote " + job.write_config + " (edit it, then train --config " + job.write_config + " --out M)");
  const train::TrainConfig written = train::ReadTrainConfig(job.write_config);
  EXPECT_EQ(train::TrainConfigToJson(written), train::TrainConfigToJson(ResolveTrainConfig(job).config));
  EXPECT_EQ(written.seed, 7u);
  EXPECT_EQ(written.normalization.scale, Eigen::Vector2d(0.25, 0.25));

  // Outputs before any work: a log over the configuration, a missing folder.
  TrainJob over = TinyJob(dir);
  over.log = over.config;
  EXPECT_DC_ERROR(ResolveTrain(over), ExitCode::kUsage, "--log " + over.config, "is the same file as the input");
  TrainJob nowhere = TinyJob(dir);
  nowhere.out = dir + "/missing/m.safetensors";
  EXPECT_DC_ERROR(ResolveTrain(nowhere), ExitCode::kUsage, "--out " + nowhere.out, "does not exist");
  fs::remove_all(dir);
}

}  // namespace
}  // namespace diffeocert::api
