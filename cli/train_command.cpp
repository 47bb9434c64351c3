// diffeocert train: a BiLipNet for a safe set, in the users' file layout;
// with --sweep, a small grid of settings with a table and a Pareto plot. The
// flags become an api::TrainJob (api/train_job.h); this file adds what a
// process owns: the stop signals, the progress line on a terminal, stderr.
#include <signal.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cstdio>
#include <iostream>
#include <limits>

#include "cli/cli_support.h"
#include <diffeocert/api/train_job.h>

namespace diffeocert::cli {

namespace {

// Set by SIGINT / SIGTERM; the training loop checks it after every epoch.
std::atomic<bool> g_stop{false};
std::atomic<int> g_signal{0};
static_assert(std::atomic<bool>::is_always_lock_free, "the signal flag must be lock-free");

extern "C" void OnStopSignal(int sig) {
  g_signal.store(sig);
  g_stop.store(true);
}

// Installs the handlers for the lifetime of the object. SA_RESETHAND: a
// second Ctrl-C kills the process at once.
class StopSignals {
 public:
  StopSignals() {
    struct sigaction sa {};
    sa.sa_handler = OnStopSignal;
    sigemptyset(&sa.sa_mask);
    sa.sa_flags = SA_RESETHAND;
    sigaction(SIGINT, &sa, &old_int_);
    sigaction(SIGTERM, &sa, &old_term_);
  }
  ~StopSignals() {
    sigaction(SIGINT, &old_int_, nullptr);
    sigaction(SIGTERM, &old_term_, nullptr);
  }

 private:
  struct sigaction old_int_ {
  }, old_term_{};
};

}  // namespace

Command AddTrainCommand(CLI::App& root) {
  auto* app = root.add_subcommand("train", "Train a BiLipNet whose sublevel set separates safe from unsafe samples");
  struct Flags {
    std::string config, scenario, safe_set, data, out, log, label_source, resume, checkpoint, report, sweep;
    std::string goal, write_config;
    int epochs = -1, threads = 0, checkpoint_every = 0;
    int64_t seed = -1;
    double robot_radius = 0;
    bool quiet = false, no_report = false, sphere_world = false;
  };
  auto f = std::make_shared<Flags>();
  app->add_option("--config", f->config,
                  "Training configuration JSON (default: the shipped recipe, models/corridor.train.json; with "
                  "--safe-set, normalised to the map's bounding box)");
  app->add_option("--goal", f->goal, "Training goal X,Y in world units, inside the safe set (overrides goal_world)");
  app->add_option("--write-config", f->write_config,
                  "Write the configuration this run would use, with a description per field (\"_doc\"), and exit");
  auto* robot_radius = app->add_option(
      "--robot-radius", f->robot_radius,
      "A disk robot's radius (world units): train in the safe set eroded by it; recorded in the model, which "
      "certify then erodes by (overrides robot_radius)");
  auto* sc =
      app->add_option("--scenario", f->scenario, "Built-in scenario (corridor)")->check(CLI::IsMember({"corridor"}));
  app->add_option("--safe-set", f->safe_set, "Safe set (WKT / GeoJSON) to generate data in")->excludes(sc);
  app->add_option("--data", f->data, "Train on this labelled data (CSV x,y,label,cost or the reference .mat)");
  app->add_option("--label-source", f->label_source, "Cost-to-go labels of generated data: rrt | geodesic")
      ->check(CLI::IsMember({"rrt", "geodesic"}));
  // Checked when given (0, -1 and --seed -1 used to be ignored silently).
  app->add_option("--epochs", f->epochs, "Override the configuration's epochs")
      ->check(CLI::Range(1, std::numeric_limits<int>::max()));
  app->add_option("--seed", f->seed, "Override the configuration's seed")
      ->check(CLI::Range(int64_t{0}, std::numeric_limits<int64_t>::max()));
  AddThreadsOption(app, &f->threads, "Worker threads, 1 to 1024");
  app->add_option("--out", f->out, "Output model (.safetensors); with --sweep: the output folder");
  app->add_option("--log", f->log, "Training log, one JSON object per logged epoch (default: <out>.log.jsonl)");
  app->add_option("--report", f->report,
                  "Planner report: certified coverage, local constants, path quality (default: <out>.report.json)");
  app->add_flag("--no-report", f->no_report, "Skip the planner report");
  app->add_option("--checkpoint", f->checkpoint,
                  "Checkpoint written on SIGINT/SIGTERM and every --checkpoint-every epochs (default: <out>.ckpt)");
  app->add_option("--checkpoint-every", f->checkpoint_every, "Epochs between checkpoints (0: only on interrupt)")
      ->check(CLI::NonNegativeNumber);
  app->add_option("--resume", f->resume, "Continue the run of this checkpoint (same configuration and data)");
  app->add_option("--sweep", f->sweep, "Train and evaluate every setting of this sweep file (see train/sweep.h)");
  app->add_flag("--quiet", f->quiet, "No progress or summary on stderr");
  app->add_flag("--sphere-world", f->sphere_world,
                "Train onto a sphere world: every hole of the safe set maps into a disk of its own inside the ball "
                "(sets sphere_world.enabled; docs/training.md#sphere-worlds)");
  return {app, [=]() {
            api::TrainJob job;
            job.config = f->config;
            job.scenario = f->scenario;
            job.safe_set = f->safe_set;
            job.goal = f->goal;
            job.data = f->data;
            job.label_source = f->label_source;
            if (f->epochs > 0) job.epochs = f->epochs;
            if (f->seed >= 0) job.seed = f->seed;
            job.threads = f->threads;
            if (robot_radius->count() > 0) job.robot_radius = f->robot_radius;
            job.sphere_world = f->sphere_world;
            job.out = f->out;
            job.log = f->log;
            job.checkpoint = f->checkpoint;
            job.report = f->report;
            job.no_report = f->no_report;
            job.checkpoint_every = f->checkpoint_every;
            job.resume = f->resume;
            job.write_config = f->write_config;
            job.sweep = f->sweep;
            job.stop = &g_stop;
            const std::string prefix = f->sweep.empty() ? "diffeocert train: " : "diffeocert train --sweep: ";
            if (!f->quiet) job.on_note = [prefix](const std::string& line) { std::cerr << prefix << line << "\n"; };
            if (!job.sweep.empty() || !job.write_config.empty()) {
              api::RunTrainJob(job);
              return 0;
            }
            const api::ResolvedTrain resolved = api::ResolveTrain(job);
            const bool tty = !f->quiet && ::isatty(STDERR_FILENO);
            auto last_draw = std::chrono::steady_clock::now() - std::chrono::seconds(1);
            if (tty)
              job.on_epoch = [&](const train::EpochProgress& p) {
                const auto now = std::chrono::steady_clock::now();
                if (p.epoch != p.epochs && now - last_draw < std::chrono::milliseconds(200)) return;
                last_draw = now;
                std::fprintf(stderr, "\r\033[Kepoch %d/%d  loss %.6f  %s, %s left", p.epoch, p.epochs, p.loss,
                             api::FormatTrainingDuration(p.seconds).c_str(),
                             api::FormatTrainingDuration(p.seconds_left).c_str());
                std::fflush(stderr);
              };
            else if (!f->quiet)
              // A log (CI) gets a line a minute instead of a redrawn one, so a
              // long training shows that it runs and when it will end.
              job.on_epoch = [&, next = std::chrono::steady_clock::now() +
                                        std::chrono::seconds(60)](const train::EpochProgress& p) mutable {
                const auto now = std::chrono::steady_clock::now();
                if (p.epoch == p.epochs || now < next) return;
                next = now + std::chrono::seconds(60);
                std::fprintf(stderr, "diffeocert train: epoch %d/%d, loss %.6f, %s, %s left\n", p.epoch, p.epochs,
                             p.loss, api::FormatTrainingDuration(p.seconds).c_str(),
                             api::FormatTrainingDuration(p.seconds_left).c_str());
                std::fflush(stderr);
              };
            g_stop = false;
            train::TrainResult result;
            {
              const StopSignals signals;
              result = api::RunTrain(job, resolved);
            }
            if (tty) std::fprintf(stderr, "\n");
            const api::TrainOutcome outcome = api::FinishTrain(job, resolved, result);
            if (outcome.interrupted) {
              std::cerr << "diffeocert train: " << outcome.summary << "\n";
              const int sig = g_signal.load();
              return 128 + (sig > 0 ? sig : SIGINT);
            }
            return 0;
          }};
}

}  // namespace diffeocert::cli
