// diffeocert train: a BiLipNet for a safe set, in the users' file layout;
// with --sweep, a small grid of settings with a table and a Pareto plot.
#include <signal.h>
#include <tbb/global_control.h>
#include <unistd.h>

#include <atomic>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <iostream>
#include <limits>
#include <optional>
#include <vector>

#include "cli/cli_support.h"
#include <diffeocert/geometry/safe_set.h>
#include <diffeocert/src/bilipnet.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/normalization.h>
#include <diffeocert/src/parse_number.h>
#include <diffeocert/train/own_map.h>
#include <diffeocert/train/planner_report.h>
#include <diffeocert/train/sweep.h>
#include <diffeocert/train/trainer.h>

namespace diffeocert::cli {

namespace {

namespace fs = std::filesystem;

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

std::string Duration(double s) {
  char b[32];
  if (s < 60)
    std::snprintf(b, sizeof b, "%.0f s", s);
  else if (s < 3600)
    std::snprintf(b, sizeof b, "%d min %02d s", static_cast<int>(s) / 60, static_cast<int>(s) % 60);
  else
    std::snprintf(b, sizeof b, "%d h %02d min", static_cast<int>(s) / 3600, (static_cast<int>(s) / 60) % 60);
  return b;
}

void PrintReport(const train::PlannerReport& r) {
  std::fprintf(stderr,
               "diffeocert train: %s at r = %.6g, coverage %.4f; kappa = M_hull / m %.3g, velocity bound %.3g m/s "
               "(lambda %g; %s); paths: length / geodesic %.3f (median) %.3f (p95), max / median speed "
               "%.2f (median) %.2f (p95) over %d pairs\n",
               r.verdict.c_str(), r.radius, r.coverage, r.kappa_local, r.velocity_bound_world, r.lambda,
               r.constants_method.c_str(), r.paths.length_ratio_median, r.paths.length_ratio_p95,
               r.paths.speed_ratio_median, r.paths.speed_ratio_p95, r.paths.pairs);
}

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
  return {
      app, [=]() {
        const geometry::SafeSet corridor = geometry::SafeSet::Corridor();
        if (f->out.empty() && f->write_config.empty()) ThrowUsageError("--out is required");
        if (!f->sweep.empty()) {
          const train::Sweep sweep = train::ReadSweep(f->sweep);
          std::error_code ec;
          if (fs::exists(f->out, ec) && !fs::is_directory(f->out, ec))
            ThrowUsageError("--out " + f->out + ": with --sweep it names a folder, and this is a file");
          const std::string set_name = sweep.settings.front().config.safe_set;
          for (const auto& s : sweep.settings)
            if (s.config.safe_set != set_name) ThrowUsageError("--sweep: every setting must use the same safe_set");
          const geometry::SafeSet set = set_name == "corridor" ? corridor : geometry::SafeSet::ReadFile(set_name);
          const bool quiet = f->quiet;
          const auto rows = train::RunSweep(sweep, set, f->out, [quiet](const std::string& s) {
            if (!quiet) std::cerr << "diffeocert train --sweep: " << s << "\n";
          });
          if (!quiet)
            std::cerr << "diffeocert train --sweep: wrote " << f->out << "/sweep.md, sweep.csv, pareto.svg ("
                      << rows.size() << " settings)\n";
          return 0;
        }
        train::TrainConfig config = f->config.empty() ? train::ShippedRecipe() : train::ReadTrainConfig(f->config);
        std::optional<geometry::SafeSet> own_map;
        std::string goal_source = f->config.empty() ? "the shipped recipe's goal_world" : "goal_world of " + f->config;
        if (!f->goal.empty()) {
          const std::vector<double> g = ParseNumberList(f->goal, "--goal");
          if (g.size() != 2) ThrowUsageError("--goal: expected X,Y (two numbers), got " + f->goal);
          config.goal_world = Eigen::Vector2d(g[0], g[1]);
          goal_source = "--goal";
        }
        if (!f->safe_set.empty()) {
          own_map = geometry::SafeSet::ReadFile(f->safe_set);
          // Without a configuration the map sets the coordinates (train/own_map.h).
          if (f->config.empty()) {
            if (f->goal.empty())
              ThrowUsageError("--safe-set " + f->safe_set +
                              " without --config needs --goal X,Y: a point inside the map (" +
                              train::DescribeExtent(own_map->BoundingBox()) + ")");
            config = train::ConfigForMap(config, f->safe_set, *own_map, config.goal_world);
          }
          config.safe_set = f->safe_set;
        }
        if (!f->scenario.empty()) config.safe_set = f->scenario;
        if (!f->data.empty()) config.data_file = f->data;
        if (f->label_source == "rrt") config.data.labels = train::LabelSource::kRrt;
        if (f->label_source == "geodesic") config.data.labels = train::LabelSource::kGeodesic;
        if (f->epochs > 0) config.epochs = f->epochs;
        if (f->seed >= 0) config.seed = static_cast<uint64_t>(f->seed);
        if (f->threads > 0) config.threads = f->threads;
        if (f->sphere_world) config.sphere_world.enabled = true;
        if (robot_radius->count() > 0) {
          if (!(f->robot_radius >= 0 && std::isfinite(f->robot_radius)))
            ThrowUsageError("--robot-radius must be a finite number >= 0");
          config.robot_radius = f->robot_radius;
        }
        config.Validate();
        if (!f->write_config.empty()) {
          WriteFileAtomically(f->write_config, train::TrainConfigToDocumentedJson(config));
          if (!f->quiet)
            std::cerr << "diffeocert train: wrote " << f->write_config << " (edit it, then train --config "
                      << f->write_config << " --out M)\n";
          return 0;
        }
        // Every output path is checked before any work.
        const std::string log_path = f->log.empty() ? f->out + ".log.jsonl" : f->log;
        const std::string ckpt_path = f->checkpoint.empty() ? f->out + ".ckpt" : f->checkpoint;
        const std::string report_path = f->report.empty() ? f->out + ".report.json" : f->report;
        CheckOutputFile(f->out, "--out");
        CheckOutputFile(log_path, "--log");
        CheckOutputFile(ckpt_path, "--checkpoint");
        if (!f->no_report) CheckOutputFile(report_path, "--report");
        // Every output against every input and every other output (a
        // checkpoint over the config, a log over the model). The data
        // file and the safe set may come from the config: named so.
        auto input = [&](const std::string& flag, const std::string& given, const std::string& key,
                         const std::string& value) {
          return NamedPath{given.empty() ? key + " of --config " + f->config : flag, value};
        };
        const std::vector<NamedPath> outputs = {{"--out", f->out},
                                                {"--log", log_path},
                                                {"--checkpoint", ckpt_path},
                                                {"--report", f->no_report ? "" : report_path}};
        CheckOutputsAreNotInputs({{"--config", f->config},
                                  input("--safe-set", f->safe_set, "safe_set", config.safe_set),
                                  input("--data", f->data, "data_file", config.data_file)},
                                 outputs);
        // --resume reads the checkpoint that --checkpoint then replaces: that one pair is the point.
        CheckOutputsAreNotInputs({{"--resume", f->resume}}, {outputs[0], outputs[1], outputs[3]});
        train::TrainCheckpoint resume;
        if (!f->resume.empty()) resume = train::ReadCheckpoint(f->resume);

        tbb::global_control threads(tbb::global_control::max_allowed_parallelism, std::max(1, config.threads));
        const geometry::SafeSet map = own_map                         ? *own_map
                                      : config.safe_set == "corridor" ? corridor
                                                                      : geometry::SafeSet::ReadFile(config.safe_set);
        // A disk robot trains where its centre may go: the map eroded by its radius.
        const geometry::SafeSet set = train::SafeSetForRobot(map, config.robot_radius);
        const std::string set_name = config.robot_radius > 0 ? config.safe_set + " eroded by the robot radius " +
                                                                   FormatDouble(config.robot_radius)
                                                             : config.safe_set;
        if (config.data_file.empty()) train::CheckGoalInside(set, set_name, config.goal_world, goal_source);
        if (config.robot_radius > 0 && !f->quiet)
          std::fprintf(stderr,
                       "diffeocert train: robot radius %s: training in the map eroded by it (area %.6g -> %.6g)\n",
                       FormatDouble(config.robot_radius).c_str(), map.Area(), set.Area());
        const LabelledData data = train::MakeTrainingData(config, set);
        const bool quiet = f->quiet;
        const bool tty = !quiet && ::isatty(STDERR_FILENO);
        if (!quiet)
          std::cerr << "diffeocert train: " << data.CountSafe() << " safe, " << data.CountUnsafe()
                    << " unsafe samples; depth " << config.depth << ", " << config.epochs << " epochs"
                    << (f->resume.empty() ? "" : ", resuming after epoch " + std::to_string(resume.epoch)) << "\n";
        train::TrainOptions options;
        options.set = &set;
        options.stop = &g_stop;
        options.checkpoint_every = f->checkpoint_every;
        options.on_checkpoint = [&](const train::TrainCheckpoint& c) { train::WriteCheckpoint(ckpt_path, c); };
        if (!f->resume.empty()) options.resume = &resume;
        auto last_draw = std::chrono::steady_clock::now() - std::chrono::seconds(1);
        if (tty)
          options.on_epoch = [&](const train::EpochProgress& p) {
            const auto now = std::chrono::steady_clock::now();
            if (p.epoch != p.epochs && now - last_draw < std::chrono::milliseconds(200)) return;
            last_draw = now;
            std::fprintf(stderr, "\r\033[Kepoch %d/%d  loss %.6f  %s, %s left", p.epoch, p.epochs, p.loss,
                         Duration(p.seconds).c_str(), Duration(p.seconds_left).c_str());
            std::fflush(stderr);
          };
        g_stop = false;
        train::TrainResult result;
        {
          const StopSignals signals;
          result = train::Train(config, data, options);
        }
        if (tty) std::fprintf(stderr, "\n");
        if (result.interrupted) {
          const int sig = g_signal.load();
          std::cerr << "diffeocert train: interrupted after epoch " << result.epochs_done << " of " << config.epochs
                    << "; checkpoint " << ckpt_path << " (continue with --resume " << ckpt_path << ")\n";
          return 128 + (sig > 0 ? sig : SIGINT);
        }
        train::WriteModel(f->out, result);
        train::WriteTrainingLog(log_path, result.log);
        if (!quiet)
          std::cerr << "diffeocert train: wrote " << f->out << " (training " << Duration(result.seconds) << ", CPU "
                    << Duration(result.cpu_seconds) << ", final loss " << result.final_loss << ", "
                    << result.safe_violations << " safe / " << result.unsafe_violations
                    << " unsafe samples on the wrong side)\n";
        if (config.sphere_world.enabled && !quiet) {
          // Dense sampling of what ships (certify proves).
          const auto net = BiLipNet::Load(f->out);
          const train::SphereWorldSample s = train::SampleSphereWorld(
              *net, set, config.normalization, config.goal_world, result.sphere_world, 0.005, 0.05);
          std::string margins;
          bool inside = s.ball_margin > 0 && s.min_gap > 0;
          for (const auto& d : s.disks) {
            char b[32];
            std::snprintf(b, sizeof b, "%.4g", d.margin());
            margins += (margins.empty() ? "" : ", ") + std::string(b);
            inside = inside && d.margin() > 0;
          }
          std::fprintf(stderr,
                       "diffeocert train: sphere world (sampled every 5 mm, %d ring points; certify proves): %zu "
                       "disks, ring margins rho - max |g - c| %s; outer ring min |g - c_0| %.4g, ball margin "
                       "%.4g, smallest gap between disks %.4g; grid coverage of Z %.4f (single ball %.4f)\n",
                       s.ring_points, s.disks.size(), margins.c_str(), s.outer_min, s.ball_margin, s.min_gap,
                       s.coverage, s.coverage_single_ball);
          if (!inside)
            std::fprintf(stderr,
                         "diffeocert train: warning: by sampling, a hole ring leaves its disk or the disks "
                         "overlap or leave the ball: certify will not prove these disks; train longer or raise "
                         "sphere_world.weight\n");
        }
        if (!f->no_report) {
          // Evaluate what ships: the float32 file read back.
          const auto net = BiLipNet::Load(f->out);
          const train::PlannerReport r = train::EvaluatePlanner(*net, set, config.normalization, config.goal_world);
          WriteFileAtomically(report_path, train::PlannerReportJson(r) + "\n");
          if (!quiet) PrintReport(r);
        }
        std::error_code ec;
        fs::remove(ckpt_path, ec);  // the run finished: its checkpoint is stale
        return 0;
      }};
}

}  // namespace diffeocert::cli
