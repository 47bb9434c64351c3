#include <diffeocert/train/trainer.h>

#include <sys/resource.h>
#include <tbb/global_control.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <memory>
#include <random>
#include <sstream>

#include <diffeocert/revision.h>
#include <diffeocert/src/bilipnet.h>
#include <diffeocert/src/eigen_blocking.h>
#include <diffeocert/src/error.h>
#include <diffeocert/src/parse_number.h>
#include <diffeocert/src/portable_random.h>
#include <diffeocert/train/adam.h>
#include <diffeocert/train/bilipnet_gradient.h>

namespace diffeocert::train {

using Eigen::MatrixXd;
using Eigen::VectorXd;

namespace {

// jax.nn.initializers.glorot_normal for a (rows, cols) kernel: variance
// scaling 1/fan_avg with a normal truncated to +-2 std, std corrected by the
// truncation factor (as Flax/JAX do).
MatrixXd GlorotNormal(int rows, int cols, std::mt19937_64& rng) {
  const double fan_avg = 0.5 * (rows + cols);
  const double stddev = std::sqrt(1.0 / fan_avg) / 0.87962566103423978;
  MatrixXd m(rows, cols);
  // Row-major draw order, like the C-order arrays of the reference.
  for (int r = 0; r < rows; ++r)
    for (int c = 0; c < cols; ++c) {
      double v;
      do v = StandardNormal(rng);
      while (std::abs(v) > 2.0);
      m(r, c) = stddev * v;
    }
  return m;
}

// SplitMix64 finaliser: independent engine seeds for (seed, epoch, stream),
// so that an epoch's draws depend on nothing but its number (a resumed run
// needs no generator state).
uint64_t Mix(uint64_t x) {
  x += 0x9E3779B97F4A7C15ull;
  x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
  x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
  return x ^ (x >> 31);
}
double ProcessCpuSeconds() {
  rusage u{};
  getrusage(RUSAGE_SELF, &u);
  return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
         1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

std::mt19937_64 EpochStream(uint64_t seed, int epoch, uint64_t stream) {
  return std::mt19937_64(Mix(Mix(Mix(seed) ^ static_cast<uint64_t>(epoch)) ^ stream));
}

// Divergence is a property of the configuration (the learning rate, the
// weights), not a bug: exit 65 naming the settings to change; nothing is written.
[[noreturn]] void Diverged(const TrainConfig& config, int epoch, const char* what) {
  std::ostringstream o;
  o << "training diverged at epoch " << epoch << ": " << what << " is not finite (peak_learning_rate "
    << config.peak_learning_rate << "); lower peak_learning_rate (no model was written)";
  ThrowDataError(o.str());
}

}  // namespace

// ---------------------------------------------------------------------------
BiLipNetParams InitialParams(const TrainConfig& config, uint64_t seed) {
  config.Validate();
  std::mt19937_64 rng(seed);
  const int n = 2, D = config.depth;
  BiLipNetParams p;
  p.dim = n;
  p.units = config.units;
  p.variant = BiLipVariant::kLogMuLogTau;
  const double mu = std::pow(config.init_mu, 1.0 / D), nu = std::pow(config.init_nu, 1.0 / D);
  const double logtau = std::min(std::log(nu / mu), LogTauUpperBound(config));
  int sum_units = 0;
  for (int u : config.units) sum_units += u;
  // Same order as the reference's parameter creation: uni_k, then mon_k.
  for (int k = 0; k <= D; ++k) {
    UniLayerParams u;
    u.W = GlorotNormal(n, n, rng);
    u.a = u.W.norm();
    u.b = VectorXd::Zero(n);
    p.uni.push_back(std::move(u));
    if (k == D) break;
    MonLayerParams m;
    m.logtau = logtau;
    m.logmu = std::log(mu);
    m.by = VectorXd::Zero(n);
    m.Fq = GlorotNormal(n, sum_units, rng);
    m.fq = m.Fq.norm();
    for (size_t j = 0; j < config.units.size(); ++j) {
      const int nj = config.units[j], np = j == 0 ? 0 : config.units[j - 1];
      m.Fab.push_back(GlorotNormal(nj + np, nj, rng));
      m.fab.push_back(m.Fab.back().norm());
      m.b.push_back(VectorXd::Zero(nj));
    }
    p.mon.push_back(std::move(m));
  }
  return p;
}

LabelledData MakeTrainingData(const TrainConfig& config, const geometry::SafeSet& set) {
  config.Validate();
  if (config.data_file.empty()) return GenerateLabelledData(set, config.goal_world, config.data);
  LabelledData d = ReadLabelledData(config.data_file);
  if (config.data.outside_samples > 0 || config.data.near_boundary_samples > 0) {
    std::mt19937_64 rng(config.data.seed);
    const Box box = config.data.box ? *config.data.box : set.BoundingBox();
    d.Append(SampleUnsafe(set, config.data.outside_samples, config.data.near_boundary_samples,
                          config.data.near_boundary_band, box, rng));
  }
  return d;
}

LossBreakdown EvaluateLoss(const TrainConfig& config, const BiLipNetParams& params, const LabelledData& data_world,
                           BiLipNetParams* gradient, const geometry::SafeSet* set) {
  const PreparedData p = PrepareData(config, data_world, set);
  const DifferentiableBiLipNet net(params);
  std::vector<int> idx(p.x.cols());
  for (size_t i = 0; i < idx.size(); ++i) idx[i] = static_cast<int>(i);
  WeightGradient wg;
  if (gradient) wg = net.ZeroWeightGradient();
  BatchIndices batch;
  batch.loss = idx.data();
  batch.loss_count = static_cast<int>(idx.size());
  const LossTerms t = LossAndGradient(net, config, p, nullptr, batch, gradient ? &wg : nullptr, false);
  if (gradient) *gradient = net.ParamGradient(wg);
  return LossBreakdown{t.safe + t.unsafe + t.disks, t.safe, t.unsafe, t.safe_violations, t.unsafe_violations};
}

TrainResult Train(const TrainConfig& config, const LabelledData& data_world,
                  std::function<void(const EpochLog&)> progress, const geometry::SafeSet* coverage_set) {
  TrainOptions o;
  o.on_log = std::move(progress);
  o.set = coverage_set;
  return Train(config, data_world, o);
}

TrainResult Train(const TrainConfig& config, const LabelledData& data_world, const TrainOptions& options) {
  config.Validate();
  PinEigenBlocking();  // gradients and steps: the same bits on every CPU
  const auto t0 = std::chrono::steady_clock::now();
  const double cpu0 = ProcessCpuSeconds();
  double seconds_before = 0, cpu_before = 0;  // of the runs a checkpoint continues
  auto elapsed = [&] {
    return seconds_before + std::chrono::duration<double>(std::chrono::steady_clock::now() - t0).count();
  };
  auto cpu_elapsed = [&] { return cpu_before + ProcessCpuSeconds() - cpu0; };
  tbb::global_control threads(tbb::global_control::max_allowed_parallelism, static_cast<size_t>(config.threads));
  const bool parallel = config.threads > 1;
  const PreparedData prep = PrepareData(config, data_world, options.set);
  if (config.demo_weight > 0 && options.set == nullptr)
    ThrowUsageError("train config: demo_weight: demonstrations need the safe set");
  Demonstrations demos;
  if (config.demo_weight > 0) demos = MakeDemonstrations(config, *options.set);
  std::unique_ptr<CoverageProbe> probe;
  if (options.set)
    probe = std::make_unique<CoverageProbe>(*options.set, config.goal_world, config.normalization,
                                            config.coverage_boundary_samples, config.coverage_grid_step);

  TrainResult result;
  result.config_json = RecordedTrainConfigJson(config);
  result.labels = prep.scaling;
  result.safe_samples = prep.n_safe;
  result.unsafe_samples = prep.n_unsafe;
  result.demonstrations = demos.size();
  const std::string data_hash = TrainingDataHash(data_world);

  BiLipNetParams params = InitialParams(config, config.seed);
  VectorXd theta = FlattenParams(params);
  const int N = static_cast<int>(prep.x.cols());
  const int B = std::min(config.batch_size, N);
  const int steps_per_epoch = (N + B - 1) / B;
  const int64_t total_steps = static_cast<int64_t>(steps_per_epoch) * config.epochs;
  Adam adam(config, theta.size(), total_steps);
  if (config.kappa_cap > 0)
    adam.AddConstraint({LogTauIndices(params), 0.0, LogTauUpperBound(config)});
  else
    adam.AddConstraint({LogTauIndices(params), 0.0, std::numeric_limits<double>::infinity()});

  int first_epoch = 1;
  if (options.resume) {
    const TrainCheckpoint& c = *options.resume;
    if (c.config_json != result.config_json)
      ThrowDataError("checkpoint: it was written by a run with another configuration");
    if (c.data_sha256 != data_hash) ThrowDataError("checkpoint: it was written by a run on other training data");
    if (c.theta.size() != theta.size() || c.epoch < 0 || c.epoch > config.epochs)
      ThrowDataError("checkpoint: parameter count or epoch does not match the configuration");
    theta = c.theta;
    adam.Restore(c.adam);
    UnflattenParams(theta, &params);
    result.log = c.log;
    seconds_before = c.seconds;
    cpu_before = c.cpu_seconds;
    first_epoch = c.epoch + 1;
  }
  auto checkpoint = [&](int epoch) {
    TrainCheckpoint c;
    c.config_json = result.config_json;
    c.data_sha256 = data_hash;
    c.epoch = epoch;
    c.theta = theta;
    c.adam = adam.state();
    c.log = result.log;
    c.seconds = elapsed();
    c.cpu_seconds = cpu_elapsed();
    return c;
  };

  std::vector<int> perm(N), distortion_idx(config.distortion_batch), demo_idx(config.demo_batch);
  const bool distortion = config.distortion_weight > 0;
  const bool demo = config.demo_weight > 0 && demos.size() > 0;
  double lr = 0;
  int epoch = first_epoch;
  const double run_start = elapsed();
  for (; epoch <= config.epochs; ++epoch) {
    std::mt19937_64 shuffle_rng = EpochStream(config.seed, epoch, 1);
    std::mt19937_64 aux_rng = EpochStream(config.seed, epoch, 2);
    for (int i = 0; i < N; ++i) perm[i] = i;
    for (int i = N - 1; i > 0; --i) std::swap(perm[i], perm[UniformIndex(shuffle_rng, static_cast<uint64_t>(i) + 1)]);
    double sum_loss = 0, sum_safe = 0, sum_unsafe = 0, sum_distortion = 0, sum_demo = 0, sum_disks = 0;
    for (int s = 0; s < steps_per_epoch; ++s) {
      const int begin = s * B, count = std::min(B, N - begin);
      BatchIndices batch;
      batch.loss = perm.data() + begin;
      batch.loss_count = count;
      batch.disks_share = DiskPenaltyShare(config.sphere_world.penalty_ramp_epochs, epoch, s, steps_per_epoch);
      if (distortion) {
        for (int& i : distortion_idx) i = prep.distortion_index[UniformIndex(aux_rng, prep.distortion_index.size())];
        batch.distortion = distortion_idx.data();
        batch.distortion_count = config.distortion_batch;
      }
      if (demo) {
        for (int& i : demo_idx) i = static_cast<int>(UniformIndex(aux_rng, static_cast<uint64_t>(demos.size())));
        batch.demo = demo_idx.data();
        batch.demo_count = config.demo_batch;
      }
      const DifferentiableBiLipNet net(params, parallel);
      WeightGradient wg = net.ZeroWeightGradient();
      const LossTerms t = LossAndGradient(net, config, prep, demo ? &demos : nullptr, batch, &wg, parallel);
      if (!std::isfinite(t.loss)) Diverged(config, epoch, "the loss");
      sum_loss += t.loss * count;
      sum_safe += t.safe * count;
      sum_unsafe += t.unsafe * count;
      sum_distortion += t.distortion * count;
      sum_demo += t.demo * count;
      sum_disks += t.disks * count;
      const VectorXd grad = FlattenParams(net.ParamGradient(wg, parallel));
      lr = adam.Step(grad, &theta);
      // A non-finite step (an overflowing gradient) is caught here, before
      // any checkpoint or model can hold it.
      if (!theta.allFinite()) Diverged(config, epoch, "a parameter");
      UnflattenParams(theta, &params);
    }
    const bool last = epoch == config.epochs;
    if (last || epoch % config.log_every == 0) {
      EpochLog e;
      e.epoch = epoch;
      e.steps = adam.state().step;
      e.loss = sum_loss / N;
      e.loss_safe = sum_safe / N;
      e.loss_unsafe = sum_unsafe / N;
      if (distortion) e.distortion = sum_distortion / N;
      if (demo) e.demo = sum_demo / N;
      if (config.sphere_world.enabled) {
        e.loss_disks = sum_disks / N;
        const SphereWorld now = TrainedDisks(params, config.normalization, prep.sphere_plan, *options.set);
        const DiskGaps gaps =
            MeasureDiskGaps(now, BiLipNet(params).Evaluate(VectorXd(prep.goal)), prep.sphere_plan.ball_radius);
        e.disk_min_gap = gaps.min_gap;
        e.disk_ball_room = gaps.ball_room;
      }
      e.learning_rate = lr;
      e.mu = StructuralMu(params);
      e.nu = StructuralNu(params);
      if (probe && (last || (config.coverage_every > 0 && epoch % config.coverage_every == 0))) {
        const CoverageEstimate c = probe->Estimate(DifferentiableBiLipNet(params, parallel), parallel);
        e.r_star = c.r_star;
        e.coverage = c.coverage;
        if (c.jacobian_points > 0) {
          e.sigma_min = c.sigma_min;
          e.sigma_max = c.sigma_max;
          e.kappa_local = c.kappa_local;
          e.velocity_bound_world = c.velocity_bound_world;
        }
      }
      e.seconds = elapsed();
      result.log.push_back(e);
      if (options.on_log) options.on_log(e);
    }
    if (options.on_epoch) {
      EpochProgress p;
      p.epoch = epoch;
      p.epochs = config.epochs;
      p.loss = sum_loss / N;
      p.seconds = elapsed();
      const double per_epoch = (p.seconds - run_start) / (epoch - first_epoch + 1);
      p.seconds_left = per_epoch * (config.epochs - epoch);
      options.on_epoch(p);
    }
    const bool stop = options.stop && options.stop->load();
    if (options.on_checkpoint && !last &&
        (stop || (options.checkpoint_every > 0 && epoch % options.checkpoint_every == 0)))
      options.on_checkpoint(checkpoint(epoch));
    if (stop && !last) {
      result.interrupted = true;
      ++epoch;
      break;
    }
  }
  result.epochs_done = epoch - 1;
  result.steps = adam.state().step;
  // Exact loss of the final parameters over all data (hinge terms).
  {
    const DifferentiableBiLipNet net(params, parallel);
    std::vector<int> idx(N);
    for (int i = 0; i < N; ++i) idx[i] = i;
    BatchIndices all;
    all.loss = idx.data();
    all.loss_count = N;
    const LossTerms t = LossAndGradient(net, config, prep, nullptr, all, nullptr, parallel);
    if (!std::isfinite(t.safe + t.unsafe)) Diverged(config, result.epochs_done, "the final loss");
    result.final_loss = t.safe + t.unsafe;
    result.final_loss_safe = t.safe;
    result.final_loss_unsafe = t.unsafe;
    result.safe_violations = t.safe_violations;
    result.unsafe_violations = t.unsafe_violations;
  }
  params.metadata.clear();
  params.metadata["format"] = "bilipnet";
  params.metadata["diffeocert_train_config"] = result.config_json;
  // Which trainer made the weights: a retrain by another revision may differ
  // (scripts/check-shipped-models.sh compares the weights, not this).
  params.metadata["diffeocert_revision"] = DIFFEOCERT_REVISION;
  if (config.sphere_world.enabled) {
    result.sphere_world = TrainedDisks(params, config.normalization, prep.sphere_plan, *options.set);
    params.metadata["sphere_world"] = SphereWorldToJson(result.sphere_world);
  }
  // The footprint the model was trained for, which certify erodes by when
  // not told otherwise (src/model_metadata.h).
  if (config.robot_radius > 0) params.metadata["robot_radius"] = FormatDouble(config.robot_radius);
  result.params = std::move(params);
  result.seconds = elapsed();
  result.cpu_seconds = cpu_elapsed();
  return result;
}

TensorFile ModelTensorFile(const TrainResult& result) {
  BiLipNetParams p = result.params;
  p.metadata["format"] = "bilipnet";
  p.metadata["diffeocert_train_config"] = result.config_json;
  p.metadata["diffeocert_revision"] = DIFFEOCERT_REVISION;
  return p.ToTensorFile();
}

void WriteModel(const std::string& path, const TrainResult& result) { WriteSafetensors(path, ModelTensorFile(result)); }

}  // namespace diffeocert::train
