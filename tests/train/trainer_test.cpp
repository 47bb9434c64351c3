// The trainer: loss gradient, a few-second training run whose loss
// decreases, determinism, the configuration JSON and the model file.
#include <diffeocert/train/trainer.h>

#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <nlohmann/json.hpp>

#include <diffeocert/src/bilipnet.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/safetensors.h>
#include <diffeocert/train/bilipnet_gradient.h>

namespace diffeocert::train {
namespace {

const SafeSet& Corridor() {
  static const SafeSet set = SafeSet::Corridor();
  return set;
}

TrainConfig TinyConfig() {
  TrainConfig c;
  c.depth = 2;
  c.units = {8, 8};
  c.epochs = 8;
  c.batch_size = 64;
  c.peak_learning_rate = 1e-2;
  c.seed = 5;
  c.threads = 2;
  c.data.safe_samples = 400;
  c.data.boundary_samples = 400;
  c.data.outside_samples = 100;
  c.data.near_boundary_samples = 0;
  c.data.seed = 2;
  c.coverage_boundary_samples = 2000;
  c.coverage_grid_step = 0.25;
  return c;
}

const LabelledData& TinyData() {
  static const LabelledData d = MakeTrainingData(TinyConfig(), Corridor());
  return d;
}

TEST(TrainerTest, LossGradientMatchesCentralDifferences) {
  // The whole pipeline: normalisation, labels, hinge terms, the goal's g(x*).
  TrainConfig c = TinyConfig();
  c.depth = 2;
  c.units = {4, 3};
  c.unsafe_delta = 0.5;
  LabelledData d = TinyData();
  BiLipNetParams p = InitialParams(c, 1);
  // Make both hinge terms active.
  for (auto& m : p.mon) m.logmu += 1.0;
  BiLipNetParams grad;
  const LossBreakdown l = EvaluateLoss(c, p, d, &grad);
  ASSERT_GT(l.safe, 0);
  ASSERT_GT(l.unsafe, 0);
  const Eigen::VectorXd an = FlattenParams(grad);
  Eigen::VectorXd theta = FlattenParams(p), fd(theta.size());
  const double h = 1e-6;
  for (Eigen::Index i = 0; i < theta.size(); ++i) {
    BiLipNetParams plus = p, minus = p;
    Eigen::VectorXd t = theta;
    t[i] += h;
    UnflattenParams(t, &plus);
    t[i] -= 2 * h;
    UnflattenParams(t, &minus);
    fd[i] = (EvaluateLoss(c, plus, d).loss - EvaluateLoss(c, minus, d).loss) / (2 * h);
  }
  EXPECT_LT((fd - an).norm() / an.norm(), 1e-5);
}

TEST(TrainerTest, InitialisationFollowsTheReference) {
  TrainConfig c = TinyConfig();
  c.depth = 4;
  const BiLipNetParams p = InitialParams(c, 3);
  ASSERT_EQ(p.depth(), 4);
  EXPECT_NEAR(StructuralMu(p), c.init_mu, 1e-12);
  EXPECT_NEAR(StructuralNu(p), c.init_nu, 1e-9);
  for (const auto& u : p.uni) {
    EXPECT_DOUBLE_EQ(u.a, u.W.norm());
    EXPECT_TRUE(u.b.isZero());
  }
  for (const auto& m : p.mon) {
    EXPECT_DOUBLE_EQ(m.fq, m.Fq.norm());
    EXPECT_TRUE(m.by.isZero());
    for (size_t j = 0; j < m.Fab.size(); ++j) {
      EXPECT_DOUBLE_EQ(m.fab[j], m.Fab[j].norm());
      EXPECT_TRUE(m.b[j].isZero());
      // Truncated normal: every entry within 2 std of 0.
      const double std = std::sqrt(2.0 / (m.Fab[j].rows() + m.Fab[j].cols())) / 0.87962566103423978;
      EXPECT_LE(m.Fab[j].cwiseAbs().maxCoeff(), 2 * std + 1e-15);
    }
  }
  // Same seed, same parameters; another seed, others.
  EXPECT_EQ(FlattenParams(InitialParams(c, 3)), FlattenParams(p));
  EXPECT_NE(FlattenParams(InitialParams(c, 4)), FlattenParams(p));
}

TEST(TrainerTest, ShortTrainingDecreasesTheLoss) {
  const TrainConfig c = TinyConfig();
  const double initial = EvaluateLoss(c, InitialParams(c, c.seed), TinyData()).loss;
  int calls = 0;
  const TrainResult r = Train(
      c, TinyData(),
      [&](const EpochLog& e) {
        ++calls;
        EXPECT_EQ(e.epoch, calls);
        EXPECT_GT(e.mu, 0);
        EXPECT_GT(e.nu, e.mu);
      },
      &Corridor());
  EXPECT_EQ(calls, c.epochs);
  ASSERT_EQ(static_cast<int>(r.log.size()), c.epochs);
  EXPECT_LT(r.final_loss, 0.5 * initial) << "initial " << initial;
  EXPECT_LT(r.log.back().loss, r.log.front().loss);
  EXPECT_EQ(r.steps, int64_t{c.epochs} * ((TinyData().size() + c.batch_size - 1) / c.batch_size));
  EXPECT_EQ(r.safe_samples, 400);
  EXPECT_EQ(r.unsafe_samples, 500);
  EXPECT_NEAR(r.final_loss, r.final_loss_safe + r.final_loss_unsafe, 1e-12);
  const LossBreakdown check = EvaluateLoss(c, r.params, TinyData());
  EXPECT_NEAR(check.loss, r.final_loss, 1e-12 * std::max(1.0, check.loss));
  // The last epoch carries a coverage estimate.
  EXPECT_TRUE(std::isfinite(r.log.back().coverage));
  EXPECT_GE(r.log.back().coverage, 0.0);
  EXPECT_LE(r.log.back().coverage, 1.0);
  EXPECT_GT(r.log.back().r_star, 0.0);
  EXPECT_EQ(r.params.metadata.at("format"), "bilipnet");
}

TEST(TrainerTest, LogEveryKeepsEveryKthEpochAndTheLast) {
  TrainConfig c = TinyConfig();
  c.epochs = 7;
  c.log_every = 3;
  c.coverage_every = 3;
  int calls = 0;
  const TrainResult r = Train(
      c, TinyData(), [&](const EpochLog&) { ++calls; }, &Corridor());
  ASSERT_EQ(r.log.size(), 3u);
  EXPECT_EQ(calls, 3);
  EXPECT_EQ(r.log[0].epoch, 3);
  EXPECT_EQ(r.log[1].epoch, 6);
  EXPECT_EQ(r.log[2].epoch, 7);
  EXPECT_TRUE(std::isfinite(r.log[0].coverage));
  // Logging does not change the training.
  c.log_every = 1;
  EXPECT_EQ(FlattenParams(Train(c, TinyData()).params), FlattenParams(r.params));
}

TEST(TrainerTest, DeterministicForASeedWhateverTheThreads) {
  TrainConfig c = TinyConfig();
  c.epochs = 2;
  c.batch_size = 300;  // several chunks per batch
  const TrainResult a = Train(c, TinyData());
  const TrainResult b = Train(c, TinyData());
  EXPECT_EQ(FlattenParams(a.params), FlattenParams(b.params));
  EXPECT_EQ(a.final_loss, b.final_loss);
  c.threads = 1;
  const TrainResult s = Train(c, TinyData());
  EXPECT_EQ(FlattenParams(a.params), FlattenParams(s.params));
  // ... and the model files are the same bytes: the recorded configuration leaves the
  // thread count out (it decides how, not what), the revision is the binary's.
  const std::string dir = ::testing::TempDir();
  WriteModel(dir + "/threads2.safetensors", a);
  WriteModel(dir + "/threads1.safetensors", s);
  const TensorFile f2 = ReadSafetensors(dir + "/threads2.safetensors");
  const TensorFile f1 = ReadSafetensors(dir + "/threads1.safetensors");
  EXPECT_EQ(f1.sha256, f2.sha256);
  EXPECT_EQ(f1.metadata.at("diffeocert_train_config").find("threads"), std::string::npos);
  EXPECT_FALSE(f1.metadata.at("diffeocert_revision").empty());
  c.threads = 2;
  c.seed = 6;
  const TrainResult other = Train(c, TinyData());
  EXPECT_NE(FlattenParams(a.params), FlattenParams(other.params));
}

TEST(TrainerTest, DefaultsAreThePaperRecipe) {
  // models/corridor-high-coverage.train.json spells the defaults out (plus logging options); the
  // shipped models/corridor.train.json adds distortion control to it.
  const std::string path = std::string(DIFFEOCERT_SOURCE_DIR) + "/models/corridor-high-coverage.train.json";
  if (!std::filesystem::exists(path)) GTEST_SKIP() << path << " not found";
  TrainConfig shipped = ReadTrainConfig(path);
  TrainConfig defaults;
  shipped.log_every = defaults.log_every;
  shipped.coverage_every = defaults.coverage_every;
  EXPECT_EQ(TrainConfigToJson(shipped), TrainConfigToJson(defaults));
}

TEST(TrainerTest, ConfigJsonRoundTripsAndRejectsJunk) {
  TrainConfig c = TinyConfig();
  c.units = {5, 7, 3};
  c.goal_world = Eigen::Vector2d(1.5, -2);
  c.data.labels = LabelSource::kRrt;
  c.data.box = Box{Point2(-8, -8), Point2(8, 8)};
  c.unsafe_delta = 3.5;
  c.data_file = "x.mat";
  const std::string text = TrainConfigToJson(c);
  const TrainConfig d = TrainConfigFromJson(text, "cfg.json");
  EXPECT_EQ(TrainConfigToJson(d), text);
  EXPECT_EQ(d.units, c.units);
  EXPECT_EQ(d.data.labels, LabelSource::kRrt);
  ASSERT_TRUE(d.data.box.has_value());
  EXPECT_EQ(d.data.box->hi, Point2(8, 8));
  auto expect_error = [](const std::string& json, const std::string& fragment) {
    try {
      TrainConfigFromJson(json, "cfg.json");
      ADD_FAILURE() << "no error for " << json;
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ExitCode::kDataError);
      EXPECT_NE(std::string(e.what()).find("cfg.json"), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  expect_error("{\"depht\": 3}", "depht");
  expect_error("{\"depth\": \"3\"}", "depth");
  expect_error("{\"depth\": 0}", "depth");
  expect_error("{\"data\": {\"labels\": \"prm\"}}", "data.labels");
  expect_error("{\"units\": [4, -1]}", "units");
  expect_error("[1, 2]", "object");
  expect_error("{", "JSON");
}

TEST(TrainerTest, ModelFileHasUsersLayoutAndConfigMetadata) {
  TrainConfig c = TinyConfig();
  c.epochs = 1;
  const TrainResult r = Train(c, TinyData());
  const std::string path = (std::filesystem::temp_directory_path() /
                            ("diffeocert_train_model_" + std::to_string(::getpid()) + ".safetensors"))
                               .string();
  WriteModel(path, r);
  const TensorFile f = ReadSafetensors(path);
  EXPECT_EQ(f.metadata.at("format"), "bilipnet");
  const TrainConfig back = TrainConfigFromJson(f.metadata.at("diffeocert_train_config"), "meta");
  EXPECT_EQ(back.units, c.units);
  EXPECT_TRUE(f.tensors.count("params.BiLipBlock.mon_1.Fab1"));
  EXPECT_TRUE(f.tensors.count("params.BiLipBlock.uni_2.W"));
  EXPECT_TRUE(f.tensors.count("params.BiLipBlock.mon_0.logtau"));
  const BiLipNetParams p = BiLipNetParams::FromTensorFile(f, path);
  // F32 on disk: the map agrees to float precision.
  const Eigen::MatrixXd x = 0.5 * (Eigen::MatrixXd::Random(2, 50).array() + 1);
  const Eigen::MatrixXd y0 = DifferentiableBiLipNet(r.params).Evaluate(x);
  Eigen::MatrixXd y1;
  BiLipNet(p).Evaluate(x, &y1);
  EXPECT_LT((y0 - y1).cwiseAbs().maxCoeff(), 1e-4 * std::max(1.0, y0.cwiseAbs().maxCoeff()));
  std::remove(path.c_str());
  // The log: one JSON object per line.
  const std::string log = TrainingLogJsonLines(r.log);
  const auto j = nlohmann::json::parse(log.substr(0, log.find('\n')));
  EXPECT_EQ(j.at("epoch").get<int>(), 1);
  EXPECT_TRUE(j.contains("loss_safe"));
  EXPECT_TRUE(j.contains("nu"));
}

TEST(TrainerTest, BadDataIsADataError) {
  const TrainConfig c = TinyConfig();
  LabelledData d = TinyData();
  d.cost[0] = NAN;  // a safe sample without a cost
  ASSERT_EQ(d.label[0], LabelledData::kSafe);
  EXPECT_THROW(Train(c, d), Error);
  LabelledData safe_only = ParseLabelledCsv("0,6,0,0\n1,6,0,1\n", "s.csv");
  try {
    Train(c, safe_only);
    ADD_FAILURE();
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::kDataError);
    EXPECT_NE(std::string(e.what()).find("s.csv"), std::string::npos);
  }
}

}  // namespace
}  // namespace diffeocert::train
