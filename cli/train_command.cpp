// diffeocert train: a BiLipNet for a safe set, in the users' file layout.
#include <tbb/global_control.h>

#include <cstdio>
#include <iostream>

#include "cli/cli_support.h"
#include "geometry/safe_set.h"
#include "src/error.h"
#include "train/trainer.h"

namespace diffeocert::cli {

Command AddTrainCommand(CLI::App& root) {
  auto* app = root.add_subcommand("train", "Train a BiLipNet whose sublevel set separates safe from unsafe samples");
  struct Flags {
    std::string config, scenario, safe_set, data, out, log, label_source;
    int epochs = -1, threads = 0;
    int64_t seed = -1;
    bool quiet = false;
  };
  auto f = std::make_shared<Flags>();
  app->add_option("--config", f->config, "Training configuration JSON (see models/corridor.train.json)");
  auto* sc = app->add_option("--scenario", f->scenario, "Built-in scenario (corridor)")->check(CLI::IsMember({"corridor"}));
  app->add_option("--safe-set", f->safe_set, "Safe set (WKT / GeoJSON) to generate data in")->excludes(sc);
  app->add_option("--data", f->data, "Train on this labelled data (CSV x,y,label,cost or the reference .mat)");
  app->add_option("--label-source", f->label_source, "Cost-to-go labels of generated data: rrt | geodesic")
      ->check(CLI::IsMember({"rrt", "geodesic"}));
  app->add_option("--epochs", f->epochs, "Override the configuration's epochs");
  app->add_option("--seed", f->seed, "Override the configuration's seed");
  AddThreadsOption(app, &f->threads, "Worker threads, 1 to 1024");
  app->add_option("--out", f->out, "Output model (.safetensors)")->required();
  app->add_option("--log", f->log, "Training log, one JSON object per epoch (default: <out>.log.jsonl)");
  app->add_flag("--quiet", f->quiet, "No per-epoch progress on stderr");
  return {app, [=]() {
            CheckOutputsAreNotInputs({{"--config", f->config}, {"--safe-set", f->safe_set}, {"--data", f->data}},
                                     {{"--out", f->out}, {"--log", f->log.empty() ? f->out + ".log.jsonl" : f->log}});
            train::TrainConfig config = f->config.empty() ? train::TrainConfig{} : train::ReadTrainConfig(f->config);
            if (!f->safe_set.empty()) config.safe_set = f->safe_set;
            if (!f->scenario.empty()) config.safe_set = f->scenario;
            if (!f->data.empty()) config.data_file = f->data;
            if (f->label_source == "rrt") config.data.labels = train::LabelSource::kRrt;
            if (f->label_source == "geodesic") config.data.labels = train::LabelSource::kGeodesic;
            if (f->epochs > 0) config.epochs = f->epochs;
            if (f->seed >= 0) config.seed = static_cast<uint64_t>(f->seed);
            if (f->threads > 0) config.threads = f->threads;
            config.Validate();
            tbb::global_control threads(tbb::global_control::max_allowed_parallelism, std::max(1, config.threads));
            const geometry::SafeSet set = config.safe_set == "corridor" ? geometry::SafeSet::Corridor()
                                                                        : geometry::SafeSet::ReadFile(config.safe_set);
            const LabelledData data = train::MakeTrainingData(config, set);
            std::cerr << "diffeocert train: " << data.CountSafe() << " safe, " << data.CountUnsafe()
                      << " unsafe samples; depth " << config.depth << ", " << config.epochs << " epochs\n";
            const bool quiet = f->quiet;
            const train::TrainResult result = train::Train(
                config, data,
                [quiet](const train::EpochLog& e) {
                  if (quiet) return;
                  std::fprintf(stderr, "epoch %4d  loss %.6f (safe %.6f, unsafe %.6f)  lr %.2e  mu %.4g nu %.4g  %.1fs",
                               e.epoch, e.loss, e.loss_safe, e.loss_unsafe, e.learning_rate, e.mu, e.nu, e.seconds);
                  if (e.coverage == e.coverage) std::fprintf(stderr, "  coverage~%.3f", e.coverage);
                  std::fprintf(stderr, "\n");
                },
                &set);
            train::WriteModel(f->out, result);
            train::WriteTrainingLog(f->log.empty() ? f->out + ".log.jsonl" : f->log, result.log);
            std::cerr << "diffeocert train: wrote " << f->out << " (" << result.seconds << " s, final loss "
                      << result.final_loss << ", " << result.safe_violations << " safe / " << result.unsafe_violations
                      << " unsafe samples on the wrong side)\n";
            return 0;
          }};
}

}  // namespace diffeocert::cli
