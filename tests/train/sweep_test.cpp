// The training sweep: the committed sweep file holds the shipped recipes, the
// Pareto marking on planted rows, sweep-file errors, and a tiny sweep that
// trains, evaluates (certified), writes its table and plot, and is reused.
#include <diffeocert/train/sweep.h>

#include <gtest/gtest.h>
#include <unistd.h>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <sstream>

#include <diffeocert/src/bilipnet.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/safetensors.h>
#include <diffeocert/train/trainer.h>

namespace diffeocert::train {
namespace {

namespace fs = std::filesystem;

const std::string kModels = std::string(DIFFEOCERT_SOURCE_DIR) + "/models/";

std::string TempDir(const std::string& name) {
  const fs::path d = fs::temp_directory_path() / ("diffeocert_" + std::to_string(::getpid()) + "_" + name);
  fs::remove_all(d);
  fs::create_directories(d);
  return d.string();
}

void WriteText(const std::string& path, const std::string& text) { std::ofstream(path) << text; }

std::string ReadText(const std::string& path) {
  std::ifstream f(path);
  std::stringstream s;
  s << f.rdbuf();
  return s.str();
}

int CountLines(const std::string& s) { return static_cast<int>(std::count(s.begin(), s.end(), '\n')); }

TEST(SweepTest, CommittedSweepHoldsBothShippedRecipes) {
  // models/corridor.train.json (the shipped model) is one setting of the committed sweep, so the
  // sweep table's row (docs/training.md) is the shipped model; its base is the high-coverage model's recipe.
  const Sweep sweep = ReadSweep(kModels + "corridor.sweep.json");
  ASSERT_GE(sweep.settings.size(), 4u);
  const std::string shipped = TrainConfigToJson(ReadTrainConfig(kModels + "corridor.train.json"), -1);
  int matches = 0;
  for (const SweepSetting& s : sweep.settings) matches += TrainConfigToJson(s.config, -1) == shipped;
  EXPECT_EQ(matches, 1);
  TrainConfig high = ReadTrainConfig(kModels + "corridor-high-coverage.train.json");
  EXPECT_EQ(high.distortion_weight, 0.0);
  EXPECT_EQ(high.kappa_cap, 0.0);
  // The sweep's settings differ from it only in what they say (epochs and logging for all).
  high.epochs = sweep.settings[0].config.epochs;
  high.log_every = sweep.settings[0].config.log_every;
  high.coverage_every = sweep.settings[0].config.coverage_every;
  int plain = 0;
  for (const SweepSetting& s : sweep.settings)
    if (s.overrides == "{}") {
      ++plain;
      EXPECT_EQ(TrainConfigToJson(s.config, -1), TrainConfigToJson(high, -1)) << s.name;
    }
  EXPECT_EQ(plain, 1);
}

TEST(SweepTest, ShippedModelsWereTrainedWithTheirCommittedRecipes) {
  for (const std::string name : {"corridor", "corridor-high-coverage"}) {
    const TensorFile f = ReadSafetensors(kModels + name + ".safetensors");
    const auto it = f.metadata.find("diffeocert_train_config");
    ASSERT_NE(it, f.metadata.end()) << name;
    EXPECT_EQ(TrainConfigToJson(TrainConfigFromJson(it->second, name), -1),
              TrainConfigToJson(ReadTrainConfig(kModels + name + ".train.json"), -1))
        << name;
  }
}

TEST(SweepTest, ShippedModelMeetsTheTargetsARobotNeeds) {
  // Issue 12's targets: coverage >= 0.9, certified kappa over X' <= 1e3, median path length
  // <= 1.2 x the geodesic; the certificate is recomputed here from the committed file.
  const auto net = BiLipNet::Load(kModels + "corridor.safetensors");
  const TrainConfig c = ReadTrainConfig(kModels + "corridor.train.json");
  const PlannerReport p = EvaluatePlanner(*net, geometry::SafeSet::Corridor(), c.normalization, c.goal_world);
  ASSERT_EQ(p.verdict, "certified");
  ASSERT_EQ(p.constants_method, "certified");
  std::printf("shipped: coverage %.4f, kappa over X' %.4g (hull %.4g), velocity <= %.4g m/s, path ratio %.3f\n",
              p.coverage, p.kappa_x_prime, p.kappa_local, p.velocity_bound_world, p.paths.length_ratio_median);
  EXPECT_GE(p.coverage, 0.9);
  EXPECT_GE(p.coverage_lower, 0.9);  // ... proved
  EXPECT_LT(p.coverage_upper - p.coverage_lower, 1e-8);
  EXPECT_NEAR(p.coverage, p.coverage_lower, 1e-5);
  // The report's JSON keeps the proof.
  const PlannerReport back = PlannerReportFromJson(PlannerReportJson(p, 0), "report.json");
  EXPECT_EQ(back.coverage_lower, p.coverage_lower);
  EXPECT_EQ(back.coverage_upper, p.coverage_upper);
  EXPECT_LE(p.kappa_x_prime, 1e3);
  EXPECT_LE(p.paths.length_ratio_median, 1.2);
  EXPECT_GE(p.paths.length_ratio_median, 1.0);
  EXPECT_EQ(p.paths.pairs, 780);
}

SweepRow Row(const std::string& name, double coverage, double kappa) {
  SweepRow r;
  r.name = name;
  r.report.coverage = coverage;
  r.report.kappa_local = kappa;
  return r;
}

TEST(SweepTest, ParetoFrontOfPlantedRows) {
  std::vector<SweepRow> rows = {Row("a", 0.90, 100),  Row("b", 0.95, 1000), Row("c", 0.85, 200),  // c: below a
                                Row("d", 0.0, 1),                                                 // not certified
                                Row("e", 0.95, 1000),                                             // ties b
                                Row("f", 0.99, 5000), Row("g", 0.90, 150)};                       // g: below a
  MarkPareto(&rows);
  std::string front;
  for (const SweepRow& r : rows)
    if (r.pareto) front += r.name;
  EXPECT_EQ(front, "abef");
}

TEST(SweepTest, BadSweepFilesAreDataErrorsNamingTheSetting) {
  const std::string d = TempDir("sweep_bad");
  auto expect_error = [&](const std::string& text, const std::string& fragment) {
    const std::string path = d + "/s.json";
    WriteText(path, text);
    try {
      ReadSweep(path);
      ADD_FAILURE() << "no error for " << text;
    } catch (const Error& e) {
      EXPECT_EQ(e.code(), ExitCode::kDataError);
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
    }
  };
  expect_error("{\"settings\": []}", "s.json: settings");
  expect_error("{\"settings\": [{\"name\": \"a\"}], \"extra\": 1}", "s.json: extra: unknown key");
  expect_error("{\"settings\": [{\"name\": \"a/b\"}]}", "s.json: settings[0]: name");
  expect_error("{\"settings\": [{\"name\": \"a\"}, {\"name\": \"a\"}]}", "settings[1]: name: \"a\" appears twice");
  expect_error("{\"settings\": [{\"name\": \"a\", \"overrides\": {\"epoch\": 3}}]}", "settings[0]: overrides");
  expect_error("{\"settings\": [{\"name\": \"a\", \"overrides\": {\"kappa_cap\": 0.5}}]}", "kappa_cap");
  expect_error("[1, 2]", "s.json: expected a JSON object");
  // A missing base file is missing input (66), naming it.
  WriteText(d + "/s.json", "{\"base\": \"missing.json\", \"settings\": [{\"name\": \"a\"}]}");
  try {
    ReadSweep(d + "/s.json");
    ADD_FAILURE() << "no error for a missing base";
  } catch (const Error& e) {
    EXPECT_EQ(e.code(), ExitCode::kNoInput);
    EXPECT_NE(std::string(e.what()).find("missing.json"), std::string::npos) << e.what();
  }
  fs::remove_all(d);
}

TEST(SweepTest, TinySweepTrainsCertifiesWritesTheTableAndIsReused) {
  const std::string d = TempDir("sweep_tiny");
  TrainConfig base;
  base.depth = 2;
  base.units = {8};
  base.epochs = 30;
  base.batch_size = 64;
  base.threads = 2;
  base.coverage_every = 0;
  base.data.safe_samples = 400;
  base.data.boundary_samples = 400;
  base.data.outside_samples = 100;
  base.data.near_boundary_samples = 100;
  WriteText(d + "/base.json", TrainConfigToJson(base));
  WriteText(d + "/sweep.json",
            "{\"base\": \"base.json\", \"overrides\": {\"seed\": 3},"
            " \"settings\": [{\"name\": \"plain\"}, {\"name\": \"cap-20\", \"overrides\": {\"kappa_cap\": 20}}]}");
  const Sweep sweep = ReadSweep(d + "/sweep.json");
  ASSERT_EQ(sweep.settings.size(), 2u);
  EXPECT_EQ(sweep.settings[1].config.seed, 3);
  EXPECT_EQ(sweep.settings[1].config.kappa_cap, 20.0);
  const geometry::SafeSet corridor = geometry::SafeSet::Corridor();
  const std::string out = d + "/out";
  std::vector<std::string> said;
  const std::vector<SweepRow> rows = RunSweep(sweep, corridor, out, [&](const std::string& s) { said.push_back(s); });
  ASSERT_EQ(rows.size(), 2u);
  for (const SweepRow& r : rows) {
    EXPECT_FALSE(r.reused);
    EXPECT_TRUE(fs::exists(out + "/" + r.name + ".safetensors"));
    EXPECT_TRUE(fs::exists(out + "/" + r.name + ".log.jsonl"));
    EXPECT_GT(r.train_seconds, 0);
    const PlannerReport& p = r.report;
    if (p.verdict != "certified") continue;  // a 30-epoch model may not separate: then nothing else is claimed
    EXPECT_GT(p.coverage, 0);
    EXPECT_EQ(p.constants_method, "certified");
    // Proved constants are bracketed by the structural ones and ordered.
    EXPECT_GE(p.sigma_min, p.structural_mu * (1 - 1e-12));
    EXPECT_LE(p.sigma_max_hull, p.structural_nu * (1 + 1e-12));
    EXPECT_LE(p.sigma_max, p.sigma_max_hull * (1 + 1e-12));
    EXPECT_NEAR(p.kappa_local, p.sigma_max_hull / p.sigma_min, 1e-9 * p.kappa_local);
    EXPECT_LE(p.kappa_x_prime, p.kappa_local * (1 + 1e-12));
    EXPECT_LE(p.kappa_local, p.kappa_structural * (1 + 1e-12));
    EXPECT_GE(p.paths.length_ratio_median, 0.995);  // no path is shorter than the geodesic
  }
  // The cap holds structurally on the shipped file of its row.
  EXPECT_LE(rows[1].report.kappa_structural, 20 * (1 + 1e-9));
  const std::string md = ReadText(out + "/sweep.md");
  EXPECT_EQ(CountLines(md), 4);
  EXPECT_NE(md.find("| plain | `{}` |"), std::string::npos) << md;
  EXPECT_NE(md.find("| cap-20 | `{\"kappa_cap\":20}` |"), std::string::npos) << md;
  EXPECT_EQ(CountLines(ReadText(out + "/sweep.csv")), 3);
  const std::string svg = ReadText(out + "/pareto.svg");
  EXPECT_EQ(svg.rfind("<svg", 0), 0u);
  EXPECT_NE(svg.find(">plain</text>"), std::string::npos);
  // Run again: nothing is retrained, the rows are the same.
  const std::vector<SweepRow> again = RunSweep(sweep, corridor, out);
  ASSERT_EQ(again.size(), 2u);
  for (size_t i = 0; i < 2; ++i) {
    EXPECT_TRUE(again[i].reused);
    EXPECT_EQ(again[i].train_seconds, rows[i].train_seconds);
    EXPECT_EQ(again[i].report.coverage, rows[i].report.coverage);
    EXPECT_EQ(again[i].report.kappa_local, rows[i].report.kappa_local);
    EXPECT_EQ(again[i].report.paths.length_ratio_median, rows[i].report.paths.length_ratio_median);
  }
  EXPECT_EQ(ReadText(out + "/sweep.md"), md);
  fs::remove_all(d);
}

}  // namespace
}  // namespace diffeocert::train
