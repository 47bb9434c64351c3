// Training controls on short corridor runs: the structural kappa cap holds on
// the saved model, the distortion penalty lowers the sampled local kappa,
// interrupted-and-resumed equals uninterrupted, the configuration's field
// table, and the portable random numbers the runs draw.
#include <gtest/gtest.h>
#include <unistd.h>

#include <atomic>
#include <cmath>
#include <filesystem>
#include <nlohmann/json.hpp>

#include <diffeocert/src/bilipnet.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/portable_random.h>
#include <diffeocert/src/safetensors.h>
#include <diffeocert/train/trainer.h>

namespace diffeocert::train {
namespace {

const SafeSet& Corridor() {
  static const SafeSet set = SafeSet::Corridor();
  return set;
}

TrainConfig SmallConfig() {
  TrainConfig c;
  c.depth = 3;
  c.units = {8, 8};
  c.epochs = 12;
  c.batch_size = 64;
  c.peak_learning_rate = 1e-2;
  c.seed = 5;
  c.threads = 2;
  c.data.safe_samples = 600;
  c.data.boundary_samples = 600;
  c.data.outside_samples = 200;
  c.data.near_boundary_samples = 200;
  c.data.seed = 2;
  c.coverage_boundary_samples = 4000;
  c.coverage_grid_step = 0.2;
  return c;
}

const LabelledData& SmallData() {
  static const LabelledData d = MakeTrainingData(SmallConfig(), Corridor());
  return d;
}

std::string TempPath(const std::string& name) {
  return (std::filesystem::temp_directory_path() / ("diffeocert_" + std::to_string(::getpid()) + "_" + name)).string();
}

TEST(KappaCapTest, HoldsStructurallyOnTheSavedModel) {
  TrainConfig c = SmallConfig();
  c.kappa_cap = 50;  // the initialisation (128 / 0.1) is above it: clamped from the start
  const TrainResult r = Train(c, SmallData());
  const std::string path = TempPath("capped.safetensors");
  WriteModel(path, r);
  // Read back as a user would (float32 on disk).
  const auto net = BiLipNet::Load(path);
  std::remove(path.c_str());
  const StructuralBounds b = *net->structural_bounds();
  const double bound = LogTauUpperBound(c);
  EXPECT_LE(bound * c.depth, std::log(50.0));
  double sum_logtau = 0;
  for (const auto& m : net->params().mon) {
    EXPECT_GE(m.logtau, 0.0);
    EXPECT_LE(m.logtau, bound);
    sum_logtau += m.logtau;
  }
  // nu_g / mu_g = exp(sum logtau) <= cap exactly; the double products agree to rounding.
  EXPECT_LE(sum_logtau, std::log(50.0));
  EXPECT_LE(b.nu / b.mu, 50.0 * (1 + 1e-12));
  // The cap was active (the run wanted more): some layer sits at the bound.
  int at_bound = 0;
  for (const auto& m : net->params().mon) at_bound += m.logtau == bound;
  EXPECT_GT(at_bound, 0);
  // Without the cap the same run ends above it.
  c.kappa_cap = 0;
  const TrainResult free = Train(c, SmallData());
  EXPECT_GT(StructuralNu(free.params) / StructuralMu(free.params), 50.0);
}

TEST(DistortionPenaltyTest, LowersTheSampledLocalKappa) {
  TrainConfig c = SmallConfig();
  c.epochs = 40;
  c.coverage_every = 0;
  const TrainResult plain = Train(c, SmallData(), {}, &Corridor());
  c.distortion_weight = 1.0;
  c.distortion_target = 4.0;
  const TrainResult penalised = Train(c, SmallData(), {}, &Corridor());
  const EpochLog& a = plain.log.back();
  const EpochLog& b = penalised.log.back();
  ASSERT_TRUE(std::isfinite(a.kappa_local) && std::isfinite(b.kappa_local));
  std::printf("sampled local kappa: %.4g without the penalty, %.4g with it (coverage %.3f / %.3f)\n", a.kappa_local,
              b.kappa_local, a.coverage, b.coverage);
  EXPECT_LT(b.kappa_local, 0.7 * a.kappa_local);
  EXPECT_TRUE(std::isfinite(b.distortion));
  EXPECT_FALSE(std::isfinite(a.distortion));  // not computed without the penalty
}

TEST(CheckpointTest, InterruptedAndResumedEqualsUninterrupted) {
  TrainConfig c = SmallConfig();
  c.epochs = 9;
  c.distortion_weight = 0.5;
  c.demo_weight = 0.5;
  c.demo_goals = 3;
  c.demo_points = 50;
  TrainOptions whole;
  whole.set = &Corridor();
  const TrainResult full = Train(c, SmallData(), whole);

  // Stop after epoch 4 (the flag is raised from the progress callback, as a
  // signal handler would between epochs).
  std::atomic<bool> stop{false};
  TrainCheckpoint saved;
  int checkpoints = 0;
  TrainOptions first;
  first.set = &Corridor();
  first.stop = &stop;
  first.on_epoch = [&](const EpochProgress& p) {
    if (p.epoch == 4) stop = true;
  };
  first.on_checkpoint = [&](const TrainCheckpoint& k) {
    saved = k;
    ++checkpoints;
  };
  const TrainResult part = Train(c, SmallData(), first);
  EXPECT_TRUE(part.interrupted);
  EXPECT_EQ(part.epochs_done, 4);
  EXPECT_EQ(checkpoints, 1);
  ASSERT_EQ(saved.epoch, 4);

  // Through the file, as `train --resume` does.
  const std::string path = TempPath("run.ckpt");
  WriteCheckpoint(path, saved);
  const TrainCheckpoint back = ReadCheckpoint(path);
  std::remove(path.c_str());
  EXPECT_EQ(back.theta, saved.theta);
  EXPECT_EQ(back.adam.m2, saved.adam.m2);
  EXPECT_EQ(back.adam.step, saved.adam.step);
  EXPECT_EQ(back.seconds, saved.seconds);
  ASSERT_EQ(back.log.size(), saved.log.size());
  EXPECT_EQ(back.log.back().loss, saved.log.back().loss);

  TrainOptions second;
  second.set = &Corridor();
  second.resume = &back;
  const TrainResult resumed = Train(c, SmallData(), second);
  EXPECT_FALSE(resumed.interrupted);
  EXPECT_EQ(FlattenParams(resumed.params), FlattenParams(full.params));
  EXPECT_EQ(resumed.final_loss, full.final_loss);
  ASSERT_EQ(resumed.log.size(), full.log.size());
  for (size_t i = 0; i < full.log.size(); ++i) {
    EXPECT_EQ(resumed.log[i].loss, full.log[i].loss) << i;
    EXPECT_EQ(resumed.log[i].steps, full.log[i].steps) << i;
  }
  EXPECT_EQ(SerializeSafetensors(ModelTensorFile(resumed)), SerializeSafetensors(ModelTensorFile(full)));

  // A checkpoint of another run is refused.
  TrainConfig other = c;
  other.seed = 6;
  try {
    Train(other, SmallData(), second);
    ADD_FAILURE() << "resumed a checkpoint of another configuration";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::kDataError);
    EXPECT_NE(std::string(e.what()).find("configuration"), std::string::npos) << e.what();
  }
}

TEST(CheckpointTest, CorruptFilesAreDataErrors) {
  const std::string path = TempPath("bad.ckpt");
  TensorFile f;
  f.metadata["format"] = "bilipnet";
  WriteSafetensors(path, f);
  try {
    ReadCheckpoint(path);
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::kDataError);
    EXPECT_NE(std::string(e.what()).find(path), std::string::npos) << e.what();
  }
  std::remove(path.c_str());
  EXPECT_THROW(ReadCheckpoint(path), Error);  // missing
}

TEST(ConfigTableTest, EveryFieldRoundTripsAndIsChecked) {
  TrainConfig c;
  c.kappa_cap = 300;
  c.distortion_weight = 0.25;
  c.distortion_target = 30;
  c.demo_weight = 0.1;
  c.demo_goals = 4;
  c.data.rrt_max_iterations = 77;
  c.data.seed = 123456789012345ull;
  c.sphere_world.enabled = true;
  c.sphere_world.margin = 0.05;
  const std::string text = TrainConfigToJson(c);
  const TrainConfig d = TrainConfigFromJson(text, "cfg.json");
  EXPECT_EQ(TrainConfigToJson(d), text);
  EXPECT_EQ(d.kappa_cap, 300);
  EXPECT_EQ(d.data.seed, 123456789012345ull);
  EXPECT_TRUE(d.sphere_world.enabled);
  EXPECT_EQ(d.sphere_world.margin, 0.05);
  // Every key the writer emits is one the reader knows (and vice versa: the
  // reader rejects unknown keys), top level and nested.
  const auto j = nlohmann::json::parse(text);
  EXPECT_EQ(j.size(), 42u);                    // with sphere_world and robot_radius
  EXPECT_EQ(j.at("sphere_world").size(), 6u);  // with penalty_ramp_epochs and disk_penalty
  // robot_radius is recorded in a model only when it is not 0: a point robot's
  // record is what it was before the field existed.
  EXPECT_FALSE(nlohmann::json::parse(RecordedTrainConfigJson(c)).contains("robot_radius"));
  TrainConfig disk = c;
  disk.robot_radius = 0.25;
  EXPECT_EQ(nlohmann::json::parse(RecordedTrainConfigJson(disk))["robot_radius"], 0.25);
  EXPECT_EQ(TrainConfigFromJson(RecordedTrainConfigJson(disk), "model").robot_radius, 0.25);
  EXPECT_TRUE(j.contains("distortion_target"));
  EXPECT_TRUE(j.at("data").contains("near_boundary_band"));
  auto expect_error = [](const std::string& json, const std::string& fragment) {
    try {
      TrainConfigFromJson(json, "cfg.json");
      ADD_FAILURE() << "no error for " << json;
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ExitCode::kDataError);
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  expect_error("{\"kappa_cap\": 0.5}", "kappa_cap");
  expect_error("{\"distortion_target\": 0.9}", "distortion_target");
  expect_error("{\"distortion_weight\": -1}", "distortion_weight");
  expect_error("{\"demo_batch\": 0}", "demo_batch");
  expect_error("{\"robot_radius\": -0.1}", "robot_radius: must be finite and >= 0");
  expect_error("{\"data\": {\"safe_samples\": 0}}", "data.safe_samples");
  expect_error("{\"data\": {\"near_boundary_band\": 0}}", "data.near_boundary_band");
  expect_error("{\"data\": {\"colour\": 1}}", "data.colour");
  expect_error("{\"normalization\": {\"scale\": [1, 2], \"skew\": 0}}", "normalization.skew");
  expect_error("{\"init_nu\": 0.05}", "init_nu");
  expect_error("{\"variant\": \"lognu-tau\"}", "variant");
  // A key with a newline in it (the train_config fuzzer's finding): named escaped, on one line.
  expect_error("{\"activati\\n\": \"relu\"}", "cfg.json: activati\\x0a: unknown key");
  // Validate names the field too (usage error, for values set in code).
  TrainConfig bad;
  bad.coverage_grid_step = 0;
  try {
    bad.Validate();
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::kUsage);
    EXPECT_EQ(std::string(e.what()), "train config: coverage_grid_step: must be finite and > 0");
  }
  // Overrides merge key by key.
  const TrainConfig m = MergeTrainConfig(c, "{\"depth\": 4, \"data\": {\"safe_samples\": 100}}", "sweep");
  EXPECT_EQ(m.depth, 4);
  EXPECT_EQ(m.data.safe_samples, 100);
  EXPECT_EQ(m.data.boundary_samples, c.data.boundary_samples);
  EXPECT_EQ(m.kappa_cap, 300);
}

TEST(PortableRandomTest, PinnedNumbers) {
  // These values are what mt19937_64 (specified by the standard) gives
  // through src/portable_random.h; they are the same with libstdc++ and
  // libc++ (checked with clang++ -stdlib=libc++; std::normal_distribution's
  // first draw from the same engine is 1.30 with libstdc++ and 0.717 with libc++).
  std::mt19937_64 rng(42);
  EXPECT_EQ(rng(), 13930160852258120406ull);
  EXPECT_EQ(UnitUniform(rng), 0.63903139385469743);
  EXPECT_EQ(UniformIn(rng, -8.0, 8.0), 4.0343232119684256);
  EXPECT_EQ(StandardNormal(rng), 0.44435599535113213);
  EXPECT_EQ(UniformIndex(rng, 10), 8u);
  // The generated corridor data: first safe sample and first near-wall unsafe sample.
  DataGenerationOptions o = DefaultTrainingData();
  o.safe_samples = 3;
  o.boundary_samples = 0;
  o.outside_samples = 0;
  o.near_boundary_samples = 2;
  const LabelledData d = GenerateLabelledData(Corridor(), Point2(0, 6), o);
  ASSERT_EQ(d.size(), 5);
  EXPECT_EQ(d.points(0, 0), -5.8579736957994779);
  EXPECT_EQ(d.points(1, 0), -5.8174874181408445);
  EXPECT_NEAR(d.cost[0], 16.147583566466022, 1e-12);  // geodesic: sqrt, not pinned bit-for-bit
  // Near-wall samples go through the safe set's distance query (its edge grid): pinned to rounding.
  EXPECT_NEAR(d.points(0, 3), 0.11102347606990606, 1e-12);
  EXPECT_EQ(d.points(1, 3), 8.2820770879144128);
}

}  // namespace
}  // namespace diffeocert::train
